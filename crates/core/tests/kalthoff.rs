//! The Kalthoff–Winkler impact: mirror symmetry, the kink angle of a shear-loaded notch, the
//! ledger with a driven edge, the angle fit, and refusals.

use brittle_core::kalthoff::{kalthoff_grid, line_through_origin, run_kalthoff, KalthoffScene};
use brittle_core::system::BreakRule;
use brittle_core::{CoreError, LatticeKind, Status};

#[test]
fn square_plate_cracks_kink_near_seventy_degrees_mirror_symmetric() {
    // 100 spacings across the impact direction (l0 = 1 mm), 90 µs. The plate, its notches and
    // the struck edge are mirror images about the centre line (the square grid has an odd
    // number of row spacings), and every operation of the step is mirrored, so the two cracks
    // must agree to round-off. The maximum hoop stress of a notch in pure mode II turns the
    // crack by 70.5° away from the struck side (Erdogan & Sih); the experiment shows ~70°. The
    // lattice runs its crack along grid lines, a staircase of 0° and 90° steps whose mean
    // direction is measured: 71.6° here, 72.5° at 200 spacings; 5° is that grid dependence
    // with room for both and less than the distance to either grid direction.
    let sc = KalthoffScene { max_time_s: 90e-6, ..KalthoffScene::benchmark(LatticeKind::Square, 101).unwrap() };
    let r = run_kalthoff(&sc).unwrap();
    assert_eq!(r.status, Status::Propagated);
    let (up, lo) = (r.upper.angle_deg.expect("upper angle"), r.lower.angle_deg.expect("lower angle"));
    assert!((up - lo).abs() < 1e-9, "mirror images: {up} vs {lo}");
    assert_eq!(r.upper.bonds, r.lower.bonds);
    assert!((up - 70.5).abs() < 5.0, "kink angle {up:.2}°");
    // The square grid's crack lies on the outer side but for its first straight-ahead bonds on
    // the notch line, which the outer fit leaves out: the two fits agree to a degree or two.
    let outer = r.upper.outer_angle_deg.expect("outer angle");
    assert!((outer - up).abs() < 2.0, "outer {outer:.2}° vs {up:.2}°");
    // Initiation after the shear wave reaches the tips (50 mm at c2 ≈ 3.1 km/s: 16 µs), and
    // well before the end of the run.
    let t0 = r.upper.initiation_s.unwrap();
    assert!(t0 > 16e-6 && t0 < 40e-6, "initiation at {:.1} µs", t0 * 1e6);
    // The cracks run most of the way to the plate's edge (75 mm at 70° from the tip).
    assert!(r.upper.length_m > 0.05, "crack length {:.3} m", r.upper.length_m);
    // The struck edge's work closes the ledger: measured 2.9e-7.
    assert!(r.ledger.external_j > 0.0);
    assert!(r.max_ledger_closure < 1e-6, "ledger closure {:.2e}", r.max_ledger_closure);
}

#[test]
fn compressed_bonds_breaking_punch_the_plug_out_instead() {
    // Why the benchmark breaks bonds in tension only: under the paper's rule Ψ ≥ Ψ0 whatever
    // the sign, the bonds the struck part pushes against (x just past the tips) break in
    // compression, and with no contact their particles pass through each other: a crack joins
    // the two tips straight across, at −90° (towards the centre line), and both notches share
    // one cluster.
    let sc = KalthoffScene { break_rule: BreakRule::Energy, ..KalthoffScene::benchmark(LatticeKind::Square, 101).unwrap() };
    let r = run_kalthoff(&sc).unwrap();
    let up = r.upper.angle_deg.expect("upper angle");
    assert!((up + 90.0).abs() < 3.0, "angle {up:.2}°");
    assert_eq!(r.upper.bonds, r.broken_bonds - r.off_crack_broken, "one cluster joins both notches");
}

#[test]
fn the_angle_fit_recovers_a_line_through_the_tip() {
    // Points along 70° with a deterministic ±0.2 mm zigzag: the total-least-squares line through
    // the origin recovers 70° to the zigzag's bias (zero: it alternates symmetrically), and the
    // rms distance is the zigzag's amplitude.
    let a = 70f64.to_radians();
    let pts: Vec<(f64, f64)> = (1..=40)
        .map(|k| {
            let (r, off) = (k as f64 * 1e-3, if k % 2 == 0 { 2e-4 } else { -2e-4 });
            (r * a.cos() - off * a.sin(), r * a.sin() + off * a.cos())
        })
        .collect();
    let (deg, rms) = line_through_origin(&pts);
    assert!((deg - 70.0).abs() < 0.05, "{deg}");
    assert!((rms - 2e-4).abs() < 1e-5, "{rms}");
    // The same points mirrored through the origin point the other way.
    let back: Vec<(f64, f64)> = pts.iter().map(|&(x, y)| (-x, -y)).collect();
    assert!((line_through_origin(&back).0 - (70.0 - 180.0)).abs() < 0.05);
}

#[test]
fn kalthoff_values_that_cannot_be_built_are_refused() {
    let bad = |r: Result<KalthoffScene, CoreError>, key: &str| match r {
        Err(CoreError::Bad { key: k, reason }) => assert_eq!(k, key, "{reason}"),
        other => panic!("{key}: expected a refusal, got {:?}", other.map(|_| ())),
    };
    bad(kalthoff_grid(LatticeKind::Square, 51, 0.1, 0.2, 0.2, 0.025, 0.1).map(|_| unreachable!()), "notch_length_m");
    bad(kalthoff_grid(LatticeKind::Honeycomb, 20, 0.1, 0.2, 0.05, 0.099, 0.1).map(|_| unreachable!()), "notch_offset_m");
    let ok = KalthoffScene::benchmark(LatticeKind::Square, 41).unwrap();
    for (sc, key) in [
        (KalthoffScene { impact_velocity_m_s: 0.0, ..ok.clone() }, "impact_velocity_m_s"),
        (KalthoffScene { max_time_s: f64::NAN, ..ok.clone() }, "max_time_s"),
        (KalthoffScene { damping_rate_per_s: -1.0, ..ok.clone() }, "damping_rate_per_s"),
        (KalthoffScene { time_step: brittle_core::TimeStep::FractionOfCritical(1.5), ..ok.clone() }, "dt_fraction"),
    ] {
        match run_kalthoff(&sc) {
            Err(CoreError::Bad { key: k, reason }) => assert_eq!(k, key, "{reason}"),
            other => panic!("{key}: expected a refusal, got {:?}", other.map(|r| r.status)),
        }
    }
}
