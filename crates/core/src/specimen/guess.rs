//! Where the static pre-load starts: every free degree of freedom on the affine field that fits
//! the prescribed values best (least squares over the held and loaded dofs, one field per dof
//! kind). It is the exact answer for a specimen without defects stretched uniformly (the
//! strip's uniform stretch), so Newton starts where the pre-cracks are the only correction and
//! converges on the first factorisation, as the built-in strip's does.

use faer::linalg::solvers::SolveLstsq;
use faer::Mat;

/// Below this ratio of the prescribed points' smaller to larger spread (the eigenvalues of
/// their covariance) the points are taken to lie on a line, and the field varies only along it.
pub const COLLINEAR_RATIO: f64 = 1e-12;

/// The affine field u(x, y) = a + b·(x − x̄) + c·(y − ȳ) that fits `points` (x, y, u) best,
/// as a function; `None` without points.
pub fn affine_fit(points: &[(f64, f64, f64)]) -> Option<impl Fn(f64, f64) -> f64> {
    let n = points.len();
    if n == 0 {
        return None;
    }
    let mean = |f: fn(&(f64, f64, f64)) -> f64| points.iter().map(f).sum::<f64>() / n as f64;
    let (xm, ym) = (mean(|p| p.0), mean(|p| p.1));
    let (sxx, syy, sxy) = (mean(|p| p.0 * p.0) - xm * xm, mean(|p| p.1 * p.1) - ym * ym, mean(|p| p.0 * p.1) - xm * ym);
    // The covariance's eigenvalues and its principal direction.
    let half = 0.5 * (sxx + syy);
    let disc = (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
    let (big, small) = (half + disc, half - disc);
    let dir = if sxy.abs() > 0.0 { let v = (big - syy, sxy); let l = v.0.hypot(v.1); (v.0 / l, v.1 / l) } else if sxx >= syy { (1.0, 0.0) } else { (0.0, 1.0) };
    let scale = big.sqrt().max(f64::MIN_POSITIVE);
    // Columns: 1, then the coordinates (both, or only the one along the line), scaled to O(1).
    let cols: Vec<Box<dyn Fn(f64, f64) -> f64>> = if big <= 0.0 {
        vec![Box::new(|_, _| 1.0)]
    } else if small <= COLLINEAR_RATIO * big {
        vec![Box::new(|_, _| 1.0), Box::new(move |x, y| ((x - xm) * dir.0 + (y - ym) * dir.1) / scale)]
    } else {
        vec![Box::new(|_, _| 1.0), Box::new(move |x, _| (x - xm) / scale), Box::new(move |_, y| (y - ym) / scale)]
    };
    let a = Mat::from_fn(n, cols.len(), |i, j| cols[j](points[i].0, points[i].1));
    let b = Mat::from_fn(n, 1, |i, _| points[i].2);
    let coef = a.qr().solve_lstsq(&b);
    let c: Vec<f64> = (0..cols.len()).map(|j| coef[(j, 0)]).collect();
    if !c.iter().all(|v| v.is_finite()) {
        return None;
    }
    Some(move |x: f64, y: f64| cols.iter().zip(&c).map(|(f, k)| f(x, y) * k).sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points of an exact affine field, on two lines (the strip's edges), on one line and at
    /// one point: the fit gives the field back to rounding (1e-15 of its size) where the points
    /// determine it, and along the line or the constant where they do not.
    #[test]
    fn the_fit_recovers_an_affine_field_from_two_lines_one_line_and_a_point() {
        let f = |x: f64, y: f64| 3e-4 + 2e-3 * x - 5e-3 * y;
        let two: Vec<(f64, f64, f64)> = (0..50).flat_map(|i| [0.0, 0.23].map(|y| (i as f64 * 0.006, y, f(i as f64 * 0.006, y)))).collect();
        let g = affine_fit(&two).unwrap();
        for (x, y) in [(0.1, 0.1), (0.3, 0.0), (0.0, 0.2)] {
            assert!((g(x, y) - f(x, y)).abs() < 1e-15, "{} against {}", g(x, y), f(x, y));
        }
        let one: Vec<(f64, f64, f64)> = (0..50).map(|i| (i as f64 * 0.006, 0.23, f(i as f64 * 0.006, 0.23))).collect();
        let g = affine_fit(&one).unwrap();
        assert!((g(0.17, 0.23) - f(0.17, 0.23)).abs() < 1e-15 && (g(0.17, 0.0) - f(0.17, 0.23)).abs() < 1e-15, "along the line, constant across it");
        let g = affine_fit(&[(0.1, 0.1, 7.0)]).unwrap();
        assert_eq!(g(5.0, -3.0), 7.0);
        assert!(affine_fit(&[]).is_none());
    }
}
