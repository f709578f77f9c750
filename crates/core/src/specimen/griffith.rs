//! The Griffith energy Γ_G of a straight crack along a pre-crack's line: the energy per unit
//! crack area that the walls the line crosses hold at their threshold in pure tension. It is
//! the lower bound of a lattice's fracture energy (the initiation value K_IC²/E* lies above it
//! by the lattice's trapping) and the Γ against which a crack-speed curve's load Δ = √(G/Γ) is
//! counted, as Marder & Gross count it.
//!
//! Why it is measured on the specimen's own lattice: a regular lattice gives the closed form
//! (the square grid's t·Ψ0, say) and a disordered one its own line; the length it is divided by
//! is the crossings' count times their mean spacing, exact for equally spaced crossings.

use crate::cluster::CrackFrame;
use crate::lattice::Lattice;
use crate::toughness::Threshold;

/// What the line crosses in a band: the walls and Γ_G.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineEnergy {
    /// Walls crossing the line with their crossing inside the band.
    pub walls: usize,
    /// Γ_G, J/m² (NaN with fewer than two crossings).
    pub gamma_j_m2: f64,
}

/// Γ_G of the line of `frame` over the band `(lo, hi)` along it, on `lat` (uncut): every bond
/// whose ends lie on opposite sides of the line and whose crossing lies in the band is one
/// wall of `segments` equal beams (a wall split in beams crosses the line once), holding at
/// threshold Φ = L_w·A·σ_f²/(2E) (stress rule) or Φ = Ψ0·A·L_w (energy rule), A its width
/// times `thickness_m`. Γ_G = ΣΦ / (n·s̄·B), s̄ the crossings' mean spacing.
pub fn line_energy(lat: &Lattice, frame: &CrackFrame, (lo, hi): (f64, f64), segments: u32, thickness_m: f64, threshold: Threshold, e_pa: f64) -> LineEnergy {
    let mut crossings: Vec<f64> = Vec::new();
    let mut phi = 0.0;
    for b in 0..lat.bonds() {
        let (i, j) = (lat.bi[b] as usize, lat.bj[b] as usize);
        let (ai, ci) = frame.coords((lat.x[i], lat.y[i]));
        let (aj, cj) = frame.coords((lat.x[j], lat.y[j]));
        if (ci > 0.0) == (cj > 0.0) {
            continue;
        }
        let at = ai + ci / (ci - cj) * (aj - ai);
        if !(lo..hi).contains(&at) {
            continue;
        }
        crossings.push(at);
        let l_wall = segments as f64 * (lat.x[j] - lat.x[i]).hypot(lat.y[j] - lat.y[i]);
        let area = lat.bh[b] * thickness_m;
        phi += match threshold {
            Threshold::Strength(sf) => l_wall * area * sf * sf / (2.0 * e_pa),
            Threshold::Psi0(p0) => p0 * area * l_wall,
        };
    }
    let n = crossings.len();
    if n < 2 {
        return LineEnergy { walls: n, gamma_j_m2: f64::NAN };
    }
    let (first, last) = crossings.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let length = (last - first) * n as f64 / (n - 1) as f64;
    LineEnergy { walls: n, gamma_j_m2: phi / (length * thickness_m) }
}
