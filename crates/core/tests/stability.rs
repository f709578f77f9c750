//! Hard cases that must stay numerically stable: stepping just below the limit, rigid spin,
//! fragmentation, free flight, and large rotations of a bent beam (the elastica).

mod common;
use brittle_core::bond::{bond_psi, bond_strains};
use brittle_core::dynamics::{simulate, Control, StepConfig};
use brittle_core::effects::Effects;
use brittle_core::stability::stability_limit;
use brittle_core::statics::solve_static_loaded;
use brittle_core::system::System;
use brittle_core::*;
use common::*;

fn clamp_rows(s: &mut System, l: &Lattice) {
    for p in 0..s.particles() {
        if l.top_edge[p] || l.bottom_edge[p] {
            s.prescribe(p);
        }
    }
}

fn kick(s: &mut System, seed: u64, disp: f64, rot_scale_m: f64) {
    let mut r = rng(seed);
    for p in 0..s.particles() {
        if !s.is_prescribed(p) {
            s.ux[p] = uniform(&mut r, -disp, disp);
            s.uy[p] = uniform(&mut r, -disp, disp);
            s.phi[p] = uniform(&mut r, -disp, disp) / rot_scale_m;
        }
    }
    s.sync_half_angles();
}

fn cfg(dt: f64, steps: u64, fracture: bool, bound: f64) -> StepConfig {
    StepConfig { dt_s: dt, effects: Effects { fracture, damping_rate_per_s: 0.0 }, max_steps: steps, ledger_bound: bound, kernel: Default::default() }
}

/// 1e5 undamped steps at 0.99 of the estimated limit: the energy stays bounded. An unstable
/// mode at even 1 % above the true limit grows ~1.3× per step and would pass any bound within
/// a few hundred steps; the residual drift of a bounded run is the geometric nonlinearity at
/// strains ~1e-6 (allow 1e-4).
pub fn assert_bounded_at_099(name: &str, l: &Lattice) {
    let mut s = system(l);
    clamp_rows(&mut s, l);
    kick(&mut s, 3, 1e-8, l.spacing_m);
    let dt = 0.99 * stability_limit(&s, 400).dt_crit_s;
    let out = simulate(&mut s, &cfg(dt, 100_000, false, 1.0), &mut [], &mut |_| Control::Continue);
    assert!(out.unstable.is_none(), "{name}: {:?}", out.unstable);
    assert!(out.max_closure < 1e-4, "{name}: energy drifted by {:.2e}", out.max_closure);
}

#[test]
fn stability_dt_099_square_grid() {
    assert_bounded_at_099("square", &small_square(8, 0));
}

#[test]
fn stability_dt_099_honeycomb() {
    assert_bounded_at_099("honeycomb", &small_honeycomb(4, 0, 1));
}

#[test]
fn stability_dt_099_thin_segmented_walls() {
    // wall_segments = 4 with h/L = 0.02: short, slender beams set the limit.
    let g = honeycomb_grid(3, 0.305, 0.305 * 0.75, 0, 0.02).unwrap();
    let l = Lattice::from_grid(&g, 4, B, 7900.0, MassRule::Cell, Alpha::Fixed(1e-3)).unwrap();
    assert_bounded_at_099("thin walls, 4 segments", &l);
    let lp = Lattice::from_grid(&g, 4, B, 7900.0, MassRule::Cell, Alpha::Physical).unwrap();
    assert_bounded_at_099("thin walls, 4 segments, physical alpha", &lp);
}

#[test]
fn stability_rigid_spin() {
    // A free lattice spinning through three revolutions (φ reaches 6π). Rotation itself costs
    // nothing; the only strain is the centrifugal one, ε ≲ ρω²R²/E (R² ≤ 2e-4 m² here), so Ψ/(E/2)
    // stays below (2ρω²R²/E)² (2 for the dynamic overshoot of a sudden spin-up): at 200 rad/s that
    // is round-off against a unit strain (< 1e-12), at 2000 rad/s still ~1e-9. A formulation that
    // were not exactly rotation invariant would give ε ~ 1 − cos φ = O(1). The scheme conserves
    // the discrete angular momentum Σ m·x_{n+1}×u_n + J·ω_n exactly: 1e-9 allows for round-off.
    for omega in [200.0, 2000.0] {
        spin(omega);
    }
}

fn spin(omega: f64) {
    let g = square_grid(6, 0.02, 0.02, 0, true).unwrap();
    let l = Lattice::from_grid(&g, 1, B, 7900.0, MassRule::Cell, Alpha::Fixed(1e-3)).unwrap();
    let mut s = system(&l);
    let (cx, cy) = (0.01, 0.01);
    for p in 0..s.particles() {
        let (rx, ry) = (l.x[p] - cx, l.y[p] - cy);
        s.vx[p] = -omega * ry;
        s.vy[p] = omega * rx;
        s.vphi[p] = omega;
    }
    let centrifugal = 2.0 * 7900.0 * omega * omega * 2e-4 / 196e9;
    let psi_bound = 0.5 * 196e9 * (centrifugal * centrifugal).max(1e-12);
    // Fracture on, with a threshold ten times the bound: a spurious strain would break bonds.
    for k in 0..s.slots() {
        s.bphi_crit[k] = 10.0 * psi_bound * s.barea[k] * s.length_m(k);
    }
    let dt = 0.5 * stability_limit(&s, 400).dt_crit_s;
    let steps = (3.0 * std::f64::consts::TAU / omega / dt).ceil() as u64;
    let ang = |s: &System| -> f64 {
        (0..s.particles())
            .map(|p| {
                // x_{n+1} = x_n + u_n·dt pairs with u_n in the conserved quantity.
                let x = l.x[p] + s.ux[p] - cx;
                let y = l.y[p] + s.uy[p] - cy;
                s.mass[p] * (x * s.vy[p] - y * s.vx[p]) + s.inertia[p] * s.vphi[p]
            })
            .sum()
    };
    let mut l0 = None;
    let mut worst_l: f64 = 0.0;
    let mut worst_psi: f64 = 0.0;
    let mut broke = 0usize;
    let out = simulate(&mut s, &cfg(dt, steps, true, 1.0), &mut [], &mut |info| {
        broke += info.broken.len();
        let lm = ang(info.system);
        let l_ref = *l0.get_or_insert(lm);
        worst_l = worst_l.max((lm - l_ref).abs() / l_ref.abs());
        if info.step % 97 == 0 {
            let sy = info.system;
            for k in sy.intact() {
                let st = bond_strains(&sy.frame(k), &sy.dof(sy.ends(k).0), &sy.dof(sy.ends(k).1));
                worst_psi = worst_psi.max(bond_psi(196e9, 196e9 / 2.6, 1e-3, &st));
            }
        }
        Control::Continue
    });
    assert!(out.unstable.is_none());
    let turned = s.phi[0] / std::f64::consts::TAU;
    assert!(turned > 2.9, "ω = {omega}: turned only {turned} revolutions");
    assert_eq!(broke, 0, "ω = {omega}: a rigid spin broke bonds");
    assert!(worst_psi < psi_bound, "ω = {omega}: Ψ = {worst_psi:.3e} above {psi_bound:.3e}");
    assert!(worst_l < 1e-9, "ω = {omega}: angular momentum drifted by {worst_l:.3e}");
}

/// A free square lattice given a violent expansion: many bonds break, fragments fly.
fn fragment() -> (Lattice, System, f64, usize, (f64, f64), f64) {
    let g = square_grid(12, 0.03, 0.03, 0, true).unwrap();
    let l = Lattice::from_grid(&g, 1, B, 7900.0, MassRule::Cell, Alpha::Fixed(1e-3)).unwrap();
    let mut s = system(&l);
    let mut r = rng(17);
    for p in 0..s.particles() {
        // Expansion at 2000 1/s plus noise: strain rates far beyond what the bonds can hold.
        s.vx[p] = 2000.0 * (l.x[p] - 0.015) + uniform(&mut r, -5.0, 5.0);
        s.vy[p] = 2000.0 * (l.y[p] - 0.015) + uniform(&mut r, -5.0, 5.0);
        s.vphi[p] = uniform(&mut r, -100.0, 100.0);
    }
    // Bonds break at a strain of about 1e-3.
    for k in 0..s.slots() {
        s.bphi_crit[k] = 0.5 * 196e9 * 1e-6 * s.barea[k] * s.length_m(k);
    }
    let p0 = (0..s.particles()).fold((0.0, 0.0), |a, p| (a.0 + s.mass[p] * s.vx[p], a.1 + s.mass[p] * s.vy[p]));
    let scale: f64 = (0..s.particles()).map(|p| s.mass[p] * s.vx[p].hypot(s.vy[p])).sum();
    let dt = 0.5 * stability_limit(&s, 400).dt_crit_s;
    let mut broken = 0usize;
    let out = simulate(&mut s, &cfg(dt, 20_000, true, 1e-3), &mut [], &mut |info| {
        broken += info.broken.len();
        Control::Continue
    });
    assert!(out.unstable.is_none(), "{:?}", out.unstable);
    (l, s, dt, broken, p0, scale)
}

#[test]
fn stability_fragmentation_conserves_momentum() {
    // Pairwise-opposite bond forces: Σ m·v changes only by round-off, ~1e-16 × Σ m|v| per step.
    let (_, s, _, broken, p0, scale) = fragment();
    assert!(broken > s.intact_bonds(), "only {broken} bonds broke, {} intact", s.intact_bonds());
    assert!((0..s.particles()).all(|p| [s.ux[p], s.uy[p], s.phi[p], s.vx[p], s.vy[p], s.vphi[p]].iter().all(|v| v.is_finite())));
    let p1: (f64, f64) = (0..s.particles()).fold((0.0, 0.0), |a, p| (a.0 + s.mass[p] * s.vx[p], a.1 + s.mass[p] * s.vy[p]));
    assert!((p1.0 - p0.0).abs() < 1e-10 * scale && (p1.1 - p0.1).abs() < 1e-10 * scale, "momentum {p0:?} → {p1:?} (scale {scale:.3e})");
}

#[test]
fn stability_free_flight_after_last_bond_breaks() {
    // With no bond left, a particle's force is exactly zero: its velocity must not change by a
    // single bit and its position must advance by exactly v·dt each step.
    let (l, mut s, dt, ..) = fragment();
    let mut connected = vec![false; s.particles()];
    for k in s.intact() {
        let (i, j) = s.ends(k);
        connected[i] = true;
        connected[j] = true;
    }
    let free: Vec<usize> = (0..s.particles()).filter(|&p| !connected[p]).collect();
    assert!(!free.is_empty(), "no particle lost all its bonds");
    let before: Vec<(f64, f64, f64, f64)> = free.iter().map(|&p| (s.ux[p], s.uy[p], s.vx[p], s.vy[p])).collect();
    let n = 500;
    simulate(&mut s, &cfg(dt, n, true, 1e-3), &mut [], &mut |_| Control::Continue);
    for (k, &p) in free.iter().enumerate() {
        let (ux, uy, vx, vy) = before[k];
        assert_eq!(s.vx[p].to_bits(), vx.to_bits());
        assert_eq!(s.vy[p].to_bits(), vy.to_bits());
        let (ex, ey) = (ux + n as f64 * vx * dt, uy + n as f64 * vy * dt);
        let tol = 1e-12 * (ex.abs() + ey.abs() + l.spacing_m);
        assert!((s.ux[p] - ex).abs() < tol && (s.uy[p] - ey).abs() < tol, "particle {p} left free flight");
    }
}

#[test]
fn stability_elastica_cantilever_bent_beyond_90_degrees() {
    // A cantilever of 20 particles (19 beams) with a tip moment M bends into a circle of radius
    // R = EI/M: tip at (R sin θ, R(1 − cos θ)) with θ = ML/EI (closed form). The discrete beam
    // puts its nodes on a circle of radius l/(2 sin(Δφ/2)), a relative difference Δφ²/24 ≈ 5e-4
    // at θ = 2 rad; the linear answer (x = L, y = ML²/2EI = L) is off by half the length.
    let n = 20;
    let len = 0.1;
    let l = len / (n - 1) as f64;
    let h = 0.005;
    let lat = Lattice {
        kind: LatticeKind::Square,
        x: (0..n).map(|k| k as f64 * l).collect(),
        y: vec![0.0; n],
        bi: (0..n as u32 - 1).collect(),
        bj: (1..n as u32).collect(),
        bh: vec![h; n - 1],
        bottom_edge: (0..n).map(|k| k == 0).collect(),
        top_edge: vec![false; n],
        mass_kg: vec![1e-3; n],
        alpha_m2: vec![1e-3; n],
        spacing_m: l,
        crack_y_m: 0.0,
        height_m: h,
        width_m: len,
        tip0_x_m: 0.0,
        a0_m: 0.0,
        row_pitch_m: l,
        bond_cells: vec![[brittle_core::cluster::NO_CELL; 2]; n - 1],
        cells: 0,
        precrack_cells: vec![],
        precrack_midpoints: vec![],
        element: brittle_core::lattice::ElementSpec::default(),
    };
    let mut s = system(&lat);
    s.prescribe(0);
    let ei = 196e9 * B * h * h * h / 12.0;
    let theta = 2.0;
    let mut f = vec![0.0; 3 * n];
    // Load in steps so Newton follows the large rotation.
    for k in 1..=8 {
        f[3 * (n - 1) + 2] = theta * k as f64 / 8.0 * ei / len;
        solve_static_loaded(&mut s, &f, 1e-10, 50).unwrap();
    }
    let r = len / theta;
    let (xt, yt) = (lat.x[n - 1] + s.ux[n - 1], s.uy[n - 1]);
    let (xe, ye) = (r * theta.sin(), r * (1.0 - theta.cos()));
    assert!(s.phi[n - 1] > std::f64::consts::FRAC_PI_2, "tip rotation {}", s.phi[n - 1]);
    assert!((s.phi[n - 1] - theta).abs() < 1e-9, "tip rotation {} vs {theta}", s.phi[n - 1]);
    let dphi = theta / (n - 1) as f64;
    let tol = 2.0 * dphi * dphi / 24.0 * len;
    assert!((xt - xe).abs() < tol && (yt - ye).abs() < tol, "tip ({xt:.5}, {yt:.5}) vs elastica ({xe:.5}, {ye:.5})");
    assert!((xt - len).abs() > 0.4 * len, "the linear answer would put the tip at x = L");
}

/// λ_max of M^(−½)·K·M^(−½) over the free dofs of `l` with its clamped rows held, exactly
/// (dense symmetric eigenvalues), 1/s².
fn exact_omega_max_sq(l: &Lattice) -> f64 {
    use brittle_core::statics::free_dof_map;
    use brittle_core::tangent::Tangent;
    let mut s = system(l);
    clamp_rows(&mut s, l);
    let (map, n) = free_dof_map(&s);
    let mut k = Tangent::pattern(&s, &map, n);
    k.assemble(&s, &map);
    let mut m = vec![0.0; n];
    for (d, &f) in map.iter().enumerate() {
        if f != u32::MAX {
            m[f as usize] = if d % 3 == 2 { s.inertia[d / 3] } else { s.mass[d / 3] };
        }
    }
    let mut a = faer::Mat::<f64>::zeros(n, n);
    let (mut e, mut col) = (vec![0.0; n], vec![0.0; n]);
    for c in 0..n {
        e.iter_mut().for_each(|v| *v = 0.0);
        e[c] = 1.0;
        k.mul(&e, &mut col);
        for r in 0..n {
            a[(r, c)] = col[r] / (m[r] * m[c]).sqrt();
        }
    }
    a.self_adjoint_eigenvalues(faer::Side::Lower).unwrap().into_iter().fold(f64::MIN, f64::max)
}

/// Issue 22: the strip takes Δt_crit from its uncut lattice for every crack length, which is
/// safe only if removing beams never raises ω_max (the proof is in `stability`'s docs: the
/// masses do not change with the cut and each beam's reference stiffness is positive
/// semi-definite). Exact eigenvalues on small strips, square and honeycomb (one and three beams
/// per wall), regular and with every node jittered by 0.15 of a spacing, against every crack
/// length from one cell to most of the width: λ_cut ≤ λ_uncut to the eigen solver's rounding
/// (1e-12 relative), and the Lanczos estimate of the uncut strip within 1e-8 of the exact value.
#[test]
fn issue_22_removing_beams_never_raises_omega_max() {
    let jitter = |g: &mut Grid, seed: u64| {
        let mut r = rng(seed);
        let d = 0.15 * g.spacing_m;
        for p in 0..g.x.len() {
            g.x[p] += uniform(&mut r, -d, d);
            g.y[p] += uniform(&mut r, -d, d);
        }
    };
    let build = |g: &Grid, segments: u32| Lattice::from_grid(g, segments, B, 7900.0, MassRule::Cell, Alpha::Fixed(1e-4)).unwrap();
    let mut checked = 0;
    for (kind, cells, segments) in [(LatticeKind::Square, 10, 1), (LatticeKind::Honeycomb, 5, 1), (LatticeKind::Honeycomb, 3, 3)] {
        for seed in [0u64, 7] {
            let grid_with = |crack: usize| {
                let mut g = match kind {
                    LatticeKind::Square => square_grid(cells, 0.305, 0.23, crack, true).unwrap(),
                    LatticeKind::Honeycomb => honeycomb_grid(cells, 0.305, 0.23, crack, 0.1).unwrap(),
                    LatticeKind::Voronoi | LatticeKind::Triangular | LatticeKind::File => unreachable!("not in the list above"),
                };
                if seed != 0 {
                    jitter(&mut g, seed);
                }
                g
            };
            let mut uncut_grid = grid_with(1);
            uncut_grid.walls.iter_mut().for_each(|w| w.cut = false);
            let uncut = build(&uncut_grid, segments);
            let lam_uncut = exact_omega_max_sq(&uncut);
            let mut s = system(&uncut);
            clamp_rows(&mut s, &uncut);
            let est = stability_limit(&s, 400).omega_max_sq;
            assert!((est / lam_uncut - 1.0).abs() < 1e-8, "{kind:?} seed {seed}: Lanczos {est:.12e} against exact {lam_uncut:.12e}");
            for crack in 1..cells {
                let lam_cut = exact_omega_max_sq(&build(&grid_with(crack), segments));
                assert!(lam_cut <= lam_uncut * (1.0 + 1e-12), "{kind:?} seed {seed} crack {crack}: cut {lam_cut:.15e} above uncut {lam_uncut:.15e}");
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 2 * (9 + 4 + 2));
}

/// One horizontal bond of a square grid left intact, its left end held, its right end sent off
/// along it at `v0` (every other bond broken): a mass on a linear spring, x(t) = (v0/ω)·sin ωt,
/// which breaks at the stretch `x_c`. Returns the break instant the step reports, the flying
/// particle's speed after it, the exact values of both and Δt.
fn pull_apart(instant: brittle_core::system::BreakInstant, steps_before: f64, refine: f64) -> [f64; 5] {
    use brittle_core::bond::bond_energy;
    let l = small_square(5, 0);
    let mut s = system(&l);
    let k = (0..s.slots()).find(|&k| {
        let (i, j) = s.ends(k);
        (l.y[i] - l.y[j]).abs() < 1e-12 && !s.is_prescribed(i) && l.x[j] > l.x[i]
    });
    let k = k.unwrap();
    let (i, j) = s.ends(k);
    for q in 0..s.slots() {
        if q != k {
            s.break_bond(q);
        }
    }
    s.prescribe(i);
    s.break_instant = instant;
    // ω from the bond's own energy: axial stretch along the bond is exactly quadratic.
    let probe = 1e-7;
    s.ux[j] = probe;
    let e = bond_energy(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j));
    s.ux[j] = 0.0;
    let omega = (2.0 * e / probe.powi(2) / s.mass[j]).sqrt();
    // Δt = 0.02/ω: far inside the limit 2/ω. The break falls `steps_before` steps in (the
    // fraction says where inside its step), at ωt_c ≈ 1 rad.
    let dt = 0.02 / omega / refine;
    let t_c = steps_before * 0.02 / omega;
    let v0 = 1.0;
    let x_c = v0 / omega * (omega * t_c).sin();
    s.bphi_crit[k] = e * (x_c / probe).powi(2);
    s.vx[j] = v0;
    // Energy conservation: ½·m·v0² = ½·m·v² + Φ_crit once the bond has let go.
    let v_exact = (v0 * v0 - 2.0 * s.bphi_crit[k] / s.mass[j]).sqrt();
    let mut at = f64::NAN;
    let out = simulate(&mut s, &cfg(dt, (3.0 * steps_before * refine) as u64, true, 1e-3), &mut [], &mut |info| {
        if let Some(&t) = info.broken_at_s.first() {
            at = t;
        }
        Control::Continue
    });
    assert!(out.unstable.is_none() && at.is_finite(), "{:?}", out.unstable);
    [at, s.vx[j], t_c, v_exact, dt]
}

#[test]
fn stability_issue_41_a_bond_that_breaks_early_or_late_in_a_step_lets_go_at_its_crossing_instant() {
    // The step's break instant drops the bond's impulse at t_n − Δt/2 wherever in the step it
    // crossed: the break time errs by up to Δt and the speed the flying end keeps by f·(θ − ½)·Δt/m,
    // first order in Δt. The resolved instant lets go at the crossing itself: both errors second
    // order, so they fall 4× when Δt halves (allow 3×: the interpolated crossing's own error
    // is of that order), and they are far below the step's.
    use brittle_core::system::BreakInstant::{Resolved, Step};
    for theta in [0.1, 0.9] {
        let n = 50.0 + theta;
        let [t_s, v_s, t_c, v_c, dt] = pull_apart(Step, n, 1.0);
        let [t_r, v_r, ..] = pull_apart(Resolved, n, 1.0);
        let [t_r2, v_r2, _, _, dt2] = pull_apart(Resolved, n, 2.0);
        // The step reports t_n, (1 − θ)·Δt after the crossing (to the trajectory's O(Δt²)).
        assert!((t_s - t_c - (1.0 - theta) * dt).abs() < 0.05 * dt, "θ {theta}: step reports {t_s:e}, crossing {t_c:e}, Δt {dt:e}");
        let (et, et2) = ((t_r - t_c).abs(), (t_r2 - t_c).abs());
        assert!(et < 0.01 * dt && et2 < et / 3.0, "θ {theta}: resolved break time off by {et:e} at Δt {dt:e}, {et2:e} at {dt2:e}");
        let (es, er, er2) = ((v_s - v_c).abs(), (v_r - v_c).abs(), (v_r2 - v_c).abs());
        assert!(er < es / 10.0 && er2 < er / 3.0, "θ {theta}: speed after the break off by {es:e} (step), {er:e} and {er2:e} (resolved, Δt and Δt/2)");
    }
}
