//! The process allocator: jemalloc, backing its memory with transparent huge pages.
//!
//! A step streams every particle and bond array once. On the 200 × 152 strip that is about
//! 10 MB in 2,500 pages of 4 kB, more than the core's second-level TLB holds, so every step
//! walks page tables again; backed by 2 MB pages the same arrays need a handful of entries
//! (measured: 3–6 % more bond-steps/s on that strip). Most Linux systems leave transparent huge
//! pages to `madvise` (the default of `/sys/kernel/mm/transparent_hugepage/enabled`), so the
//! program has to ask, and the system allocator asks only for blocks of 2 MB and more: the
//! strip's arrays are 0.25–0.5 MB each. jemalloc packs such blocks into extents it advises
//! (`thp:always`). Where memory lives never changes what it holds: the same bits either way.
//!
//! Each binary opts in with [`crate::huge_page_allocator!`]; libraries never set an allocator.

pub use tikv_jemallocator::Jemalloc;

/// jemalloc's options (`malloc_conf`): huge pages for its extents and its own metadata.
pub const MALLOC_CONF: &[u8] = b"thp:always,metadata_thp:always\0";

/// A `const char *` for jemalloc's `malloc_conf` symbol.
#[repr(transparent)]
pub struct ConfPtr(pub *const u8);

// SAFETY: the pointer is to a static, immutable, NUL-terminated string.
unsafe impl Sync for ConfPtr {}

/// Makes [`Jemalloc`] the binary's global allocator, with [`MALLOC_CONF`].
#[macro_export]
macro_rules! huge_page_allocator {
    () => {
        #[global_allocator]
        static GLOBAL_ALLOCATOR: $crate::huge_pages::Jemalloc = $crate::huge_pages::Jemalloc;

        /// Read by jemalloc when it starts.
        #[export_name = "_rjem_malloc_conf"]
        pub static JEMALLOC_CONF: $crate::huge_pages::ConfPtr = $crate::huge_pages::ConfPtr($crate::huge_pages::MALLOC_CONF.as_ptr());
    };
}
