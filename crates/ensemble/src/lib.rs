//! `brittle-ensemble`: from files to runs and statistics.
//!
//! Scene and study files (TOML, unknown keys refused) become core [`brittle_core::Scene`]s;
//! seeded perturbations move grid nodes reproducibly ([`perturb`]); a study is planned into runs
//! ([`study`]), run on a rayon pool with a journal that lets it resume ([`schedule`],
//! [`journal`]), and summarised with Student-t intervals, Welch tests, Wilson intervals, Fisher's exact
//! test and Holm's adjustment ([`aggregate`], [`stats`]).

pub mod huge_pages;
pub mod accuracy;
pub mod adaptive;
pub mod aggregate;
pub mod bursts;
pub mod error;
pub mod estimate;
pub mod hammer_file;
pub mod journal;
pub mod kalthoff_file;
pub mod network_file;
pub mod seeds_file;
pub mod perturb;
pub mod properties;
pub mod release;
pub mod pool;
pub mod scene_file;
pub mod shard;
pub mod specimen_file;
pub mod schedule;
pub mod stats;
pub mod study;
pub mod sweep;

pub use error::EnsembleError;
