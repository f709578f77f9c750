//! The break log: it changes nothing it records, every break is at or past its threshold, the
//! calibrated first break is exactly the calibration's margin past it, and the bursts of a
//! regular strip's crack are one.

mod common;
use brittle_core::*;

/// A square strip of 60 across, a pre-crack of 3 spacings, with and without the log: the same
/// bits (status, steps, velocity, ledger); every logged break at Ψ/Ψ0 ≥ 1 (the paper's rule
/// breaks at Ψ ≥ Ψ0; the step can carry a beam past it, never short of it); the first break,
/// the bond the calibration set at Ψ0 = (1 − 1e-9)·Ψ_max, at 1/(1 − 1e-9) to rounding (2e-16);
/// the log's breaks are the run's, in time order. The bursts cover every break once, each gap
/// inside one is at most the pause (a spacing at 0.1·c2) and each wait longer; on this strip
/// the crack starts slowly — its first two breaks 26 and 17 µs apart, longer than the 16.7 µs
/// pause — and then runs as one burst over nearly the whole run distance.
#[test]
fn the_break_log_changes_nothing_and_every_break_is_past_its_threshold() {
    let sc = common::small_strip(LatticeKind::Square, 60, 3, 0.1, 3e5);
    let plain = run_strip(&sc).unwrap();
    let logged = run_strip(&Scene { log_breaks: true, ..sc.clone() }).unwrap();
    assert_eq!((plain.status, plain.steps, plain.v_m_s.map(f64::to_bits)), (logged.status, logged.steps, logged.v_m_s.map(f64::to_bits)));
    assert_eq!(plain.ledger, logged.ledger);
    assert!(plain.breaks.is_none() && plain.bursts.is_none(), "nothing kept without the log");
    let b = logged.breaks.unwrap();
    assert_eq!(b.len() as u32, logged.broken_bonds);
    assert!(b.windows(2).all(|w| w[0].t_s <= w[1].t_s), "in time order");
    assert!(b.iter().all(|e| e.psi_over_psi0 >= 1.0 && e.energy_j > 0.0), "a break short of its threshold");
    let margin = 1.0 / (1.0 - strip::PSI0_MARGIN);
    assert!((b[0].psi_over_psi0 - margin).abs() < 2e-16, "first break at {} against {margin}", b[0].psi_over_psi0);
    assert_eq!(b[0].t_s, 0.0);
    let bursts = logged.bursts.unwrap();
    assert_eq!(logged.status, result::Status::Propagated);
    assert_eq!(bursts.iter().map(|x| x.breaks as usize).sum::<usize>(), b.len());
    let pause = breaks::burst_pause_s(logged.spacing_m, logged.c2_bulk_m_s);
    let mut k = 0;
    for burst in &bursts {
        let inside = &b[k..k + burst.breaks as usize];
        assert!(inside.windows(2).all(|w| w[1].t_s - w[0].t_s <= pause));
        assert!(burst.wait_s.is_none_or(|w| w > pause));
        k += burst.breaks as usize;
    }
    let running = bursts.last().unwrap();
    assert_eq!(bursts.len(), 3, "{bursts:?}");
    assert!(running.extent_m > 0.9 * logged.run_distance_m, "{} against {}", running.extent_m, logged.run_distance_m);
}

/// G over the velocity window, from the ledger: the energy the lattice released (damped,
/// broken) per unit of new crack surface while the front crossed the window. In the quasi-static
/// limit (damping 3e6 1/s: the crack creeps at 0.03·c2) it is the energy the strip stored ahead
/// of the crack, its lattice's own γf, counted another way: within 1.5 % on this 100-spacing
/// strip (measured 0.990; 0.99965 on the 200-spacing strip at a0 = 8, where the window and the
/// far-field band γf is read in both lie further from the strip's free ends). A fast crack
/// leaves part of the released energy in transit — in its moving field and in the wake's
/// vibrations not yet damped — so its G over the window is lower (0.86 of γf at 0.82·c2 on the
/// 200-spacing strip, 0.94 at 0.41·c2); the test checks that ordering on the same strip.
///
/// The running G(v) over 10 cells on the creeping strip: inside the window every point within
/// 4.5 % of γf (measured 0.962 … 0.998, mean 0.991, rising towards 1 as the crack lengthens)
/// and none above it by more than rounding and the wake's last vibrations (0.5 %); at the
/// start, with the crack still short against the strip's height, the released energy per unit
/// advance is a short crack's, well below the long crack's γf (measured 0.59 at the first
/// point): the strip's G(a) approaches γf only once a ≫ h.
#[test]
fn g_over_the_window_is_the_strips_gamma_f_when_the_crack_creeps() {
    let slow = Scene { log_breaks: true, ..common::small_strip(LatticeKind::Square, 100, 4, 0.1, 3e6) };
    let r = run_strip(&slow).unwrap();
    assert_eq!(r.status, result::Status::Propagated);
    assert!(r.v_over_c2.unwrap() < 0.05, "v/c2 = {:?}", r.v_over_c2);
    let ratio = r.g_window_j_m2.unwrap() / r.gamma_f_lattice_j_m2;
    assert!((ratio - 1.0).abs() < 0.015, "G/γf = {ratio}");
    let running = r.g_running.as_ref().unwrap();
    let inside: Vec<f64> = running.iter().filter(|p| p.front_m >= r.window_from_m && p.front_m <= r.window_to_m).map(|p| p.g_j_m2 / r.gamma_f_lattice_j_m2).collect();
    assert!(inside.len() >= 30, "{} points in the window", inside.len());
    assert!(inside.iter().all(|g| (g - 1.0).abs() < 0.045 && *g < 1.005), "running G/γf in the window: {inside:?}");
    let mean = inside.iter().sum::<f64>() / inside.len() as f64;
    assert!((mean - 1.0).abs() < 0.015, "mean running G/γf {mean}");
    assert!(running[0].g_j_m2 / r.gamma_f_lattice_j_m2 < 0.7, "a short crack's G: {:?}", running[0]);
    let fast = run_strip(&Scene { log_breaks: true, ..common::small_strip(LatticeKind::Square, 100, 4, 0.1, 3e5) }).unwrap();
    let fast_ratio = fast.g_window_j_m2.unwrap() / fast.gamma_f_lattice_j_m2;
    assert!(fast.v_over_c2.unwrap() > 0.2 && fast_ratio < ratio, "fast: v/c2 = {:?}, G/γf = {fast_ratio}", fast.v_over_c2);
    assert!(run_strip(&common::small_strip(LatticeKind::Square, 100, 4, 0.1, 3e5)).unwrap().g_window_j_m2.is_none(), "only with the log");
}

