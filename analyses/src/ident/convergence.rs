//! Identifiability regions: where the minimisation of $I^*$ converges (Figs 5-3, 5-4).
//!
//! # Purpose
//! * Fig. 5-3, (5-30..5-32): one SISO mode $G_* = b^2/(s^2+2\zeta\omega_* s+\omega_*^2)$
//!   identified by $G = b^2/(s^2+2\zeta\omega_* s+\omega^2)$ (only $\omega^2$ free). Newton–Raphson
//!   converges where $\partial^2J/\partial(\omega^2)^2 > 0$, analytically
//!   $|\omega^2_\text{start}/\omega_*^2 - 1| < 2\zeta$ (5-31); the gradient method converges
//!   from below for any start (5-32a) and from above while $\partial J/\partial\omega^2 > 0$,
//!   $\omega^2_\text{start}/\omega_*^2 - 1 < 4\zeta^{2/3}$ (5-32b).
//! * Fig. 5-4, (5-33): one SISO mode with $\omega$ known and $(2\zeta\omega, b)$ free; the
//!   region of the $(u, v) = (2\zeta\omega/(2\zeta\omega)_*, b/b_*)$ plane where the 2×2
//!   Hessian is positive definite. The report sketches it and calls the circle of radius 0.4
//!   around the truth "the practical region of convergence". With equal frequencies the pair
//!   kernel is $1/(\omega^2(a_1 + a_1^*))$, so
//!   $J \propto v^2/(2u) - 2v/(1+u) + \tfrac12$ and the Hessian determinant is positive iff
//!   $$v > \frac{u^2}{1+u}$$
//!   (independent of $\zeta$; derived here). The largest circle about (1, 1) inside that set
//!   has radius 0.3948 — the report's 0.4. [`damping_gain_region`] computes the set from the
//!   exact Hessian and the inscribed radius by bisection along rays.
//!
//! # Findings (tests below)
//! The exact NR region of Fig. 5-3 is $|x - 1| < 4\zeta/\sqrt3 \approx 2.31\zeta$ as
//! $\zeta \to 0$ (the inflection points of the resonance valley, a Lorentzian of half-width
//! $4\zeta$ in $x$); the report's $2\zeta$ (5-31) is a conservative rounding that lies inside
//! it. The gradient limit tends to the report's $4\zeta^{2/3}$ (2 % at $\zeta$ = 0.001,
//! 6 % at 0.005).
//!
//! # Method
//! $J$ and its partials from [`super::exact`] (closed-form 2×2 Lyapunov pair terms), so the
//! curves are exact, not sketches. Boundaries are located by bisection on the sign of the
//! relevant derivative.

use super::exact::{ExactOptions, ExpectedLikelihood, FreeKind};
use super::{IdentError, ParamKind};
use crate::model::ModalModel;
use serde::Serialize;

/// One-mode SISO truth and identification model (position output, $U_0 = R_0 = 1$).
fn siso(omega: f64, zeta: f64, b: f64) -> ModalModel {
    let text = format!(
        "name = \"siso\"\ntitle = \"one mode\"\n[provenance]\ndocument = \"(5-30), (5-33)\"\nseed = \"none\"\n\
         [[inputs]]\nname = \"u\"\nunit = \"N m\"\n[[outputs]]\nname = \"y\"\nunit = \"rad\"\nkind = \"position\"\n\
         [[modes]]\nid = 1\nomega_rad_per_s = {omega:e}\nzeta = {zeta:e}\nb = [{b:e}]\nc = [{b:e}]\n"
    );
    ModalModel::from_toml_str(&text).expect("valid one-mode model")
}

/// Fig. 5-3 curves over $x = \omega^2/\omega_*^2$.
#[derive(Debug, Clone, Serialize)]
pub struct FrequencyRegion {
    /// $\zeta$.
    pub zeta: f64,
    /// Grid of $x = \omega^2/\omega_*^2$.
    pub x: Vec<f64>,
    /// $J(x)$ normalised by $J(0^+)$-free scale $\tfrac12\lVert G_*\rVert^2$ (so $J/J_{\max}$ is O(1)).
    pub j: Vec<f64>,
    /// $\partial J/\partial\omega^2$ (scaled by $\omega_*^2$ and the same normaliser).
    pub dj: Vec<f64>,
    /// $\partial^2 J/\partial(\omega^2)^2$ (scaled by $\omega_*^4$ and the normaliser).
    pub d2j: Vec<f64>,
    /// Numerical NR region: $\partial^2J > 0$ on $(x_\text{lo}, x_\text{hi})$.
    pub nr_region: (f64, f64),
    /// Analytic NR region $1 \pm 2\zeta$ (5-31).
    pub nr_region_analytic: (f64, f64),
    /// Numerical upper limit of the gradient region: $\partial J > 0$ for $1 < x < x_g$.
    pub gradient_upper: f64,
    /// Analytic limit $1 + 4\zeta^{2/3}$ (5-32b).
    pub gradient_upper_analytic: f64,
    /// Whether $\partial J < 0$ everywhere on the grid below $x = 1$ (5-32a).
    pub gradient_converges_from_below: bool,
}

/// Fig. 5-3: $J$, $\partial J$, $\partial^2 J$ over `x` and the convergence limits.
pub fn frequency_region(zeta: f64, x: &[f64]) -> Result<FrequencyRegion, IdentError> {
    if !(zeta > 0.0 && zeta < 1.0) {
        return Err(IdentError::InvalidOption {
            field: "zeta",
            value: format!("{zeta}"),
            reason: "must be in (0, 1)".into(),
        });
    }
    let w = 1.0;
    let truth = siso(w, zeta, 1.0);
    let opts = ExactOptions {
        free: Some(vec![FreeKind::Omega2]),
        ..ExactOptions::position(1.0, 1.0)
    };
    let lik = ExpectedLikelihood::new(&truth, &truth, &opts)?;
    let scale = 0.5 / (4.0 * zeta * w.powi(3)); // ½‖G*‖²
    let eval = |xi: f64| {
        let e = lik.evaluate(&[xi * w * w], true);
        let h = e.hessian.expect("requested")[(0, 0)];
        (e.value / scale, e.gradient[0] * w * w / scale, h * w.powi(4) / scale)
    };
    let mut j = Vec::with_capacity(x.len());
    let mut dj = Vec::with_capacity(x.len());
    let mut d2j = Vec::with_capacity(x.len());
    for &xi in x {
        let (a, b, c) = eval(xi);
        j.push(a);
        dj.push(b);
        d2j.push(c);
    }
    let bisect = |mut lo: f64, mut hi: f64, f: &dyn Fn(f64) -> f64| {
        let flo = f(lo);
        if (f(hi) > 0.0) == (flo > 0.0) {
            return f64::NAN;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if (f(mid) > 0.0) == (flo > 0.0) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let d2 = |xi: f64| eval(xi).2;
    let d1 = |xi: f64| eval(xi).1;
    // ∂²J > 0 at x = 1; search outwards for the sign changes.
    let lo_edge = bisect(1.0, (1.0 - 20.0 * zeta).max(1e-6), &d2);
    let hi_edge = bisect(1.0, 1.0 + 20.0 * zeta, &d2);
    // ∂J > 0 just above 1; find where it turns negative (a maximum of J).
    let mut probe = 1.0 + 1e-3 * zeta;
    let mut g_upper = f64::INFINITY;
    while probe < 4.0 {
        let next = probe * 1.01 + 1e-4;
        if d1(next) < 0.0 {
            g_upper = bisect(probe, next, &d1);
            break;
        }
        probe = next;
    }
    let below_ok = x
        .iter()
        .zip(&dj)
        .filter(|(xi, _)| **xi < 1.0 - 1e-9)
        .all(|(_, g)| *g < 0.0);
    Ok(FrequencyRegion {
        zeta,
        x: x.to_vec(),
        j,
        dj,
        d2j,
        nr_region: (lo_edge, hi_edge),
        nr_region_analytic: (1.0 - 2.0 * zeta, 1.0 + 2.0 * zeta),
        gradient_upper: g_upper,
        gradient_upper_analytic: 1.0 + 4.0 * zeta.powf(2.0 / 3.0),
        gradient_converges_from_below: below_ok,
    })
}

/// Fig. 5-4: where the (2ζω, b) Hessian is positive definite.
#[derive(Debug, Clone, Serialize)]
pub struct DampingGainRegion {
    /// $\zeta_*$.
    pub zeta: f64,
    /// Grid of $p = 2\zeta\omega/(2\zeta\omega)_*$.
    pub p: Vec<f64>,
    /// Grid of $q = b/b_*$.
    pub q: Vec<f64>,
    /// Smallest eigenvalue sign per grid point, `pd[i][j]` for `p[i]`, `q[j]`.
    pub pd: Vec<Vec<bool>>,
    /// Radius (in the normalised plane) of the largest circle about (1, 1) inside the PD set,
    /// from the exact Hessian (bisection along 720 rays).
    pub inscribed_radius: f64,
    /// The same from the analytic boundary $v = u^2/(1+u)$.
    pub inscribed_radius_analytic: f64,
    /// Boundary samples $(u, v_\text{numerical}, u^2/(1+u))$.
    pub boundary: Vec<(f64, f64, f64)>,
    /// Whether steepest descent reaches the truth (to 1e-4) from every start of a 5×5 grid
    /// over the plotted ranges ("the gradient method's region of convergence would
    /// correspond to the whole plane").
    pub single_minimum: bool,
}

/// Fig. 5-4 on the grid `p × q` (normalised $2\zeta\omega$ and $b$).
pub fn damping_gain_region(zeta: f64, p: &[f64], q: &[f64]) -> Result<DampingGainRegion, IdentError> {
    if !(zeta > 0.0 && zeta < 1.0) {
        return Err(IdentError::InvalidOption {
            field: "zeta",
            value: format!("{zeta}"),
            reason: "must be in (0, 1)".into(),
        });
    }
    let w = 1.0;
    let truth = siso(w, zeta, 1.0);
    let opts = ExactOptions {
        free: Some(vec![FreeKind::TwoZetaOmega, FreeKind::Influence]),
        ..ExactOptions::position(1.0, 1.0)
    };
    let lik = ExpectedLikelihood::new(&truth, &truth, &opts)?;
    // Parameters: 2ζω and the SISO product c*b (Case 1); (5-33b) keeps c* fixed, so
    // q = b/b* = (c*b)/(c*b)* enters linearly.
    debug_assert_eq!(
        lik.params().iter().map(|x| x.kind).collect::<Vec<_>>(),
        vec![ParamKind::TwoZetaOmega, ParamKind::Cb]
    );
    let a1 = 2.0 * zeta * w;
    // Smallest eigenvalue proxy: Hessian determinant and h11 in normalised coordinates.
    let test = |u: f64, v: f64| {
        let e = lik.evaluate(&[u * a1, v], true);
        let h = e.hessian.expect("requested");
        let h11 = h[(0, 0)] * a1 * a1;
        let h12 = h[(0, 1)] * a1;
        let h22 = h[(1, 1)];
        (h11 > 0.0 && h11 * h22 - h12 * h12 > 0.0, h11 * h22 - h12 * h12, e.value)
    };
    let mut pd = vec![vec![false; q.len()]; p.len()];
    let mut values = vec![vec![0.0; q.len()]; p.len()];
    for (i, &pi) in p.iter().enumerate() {
        for (j, &qj) in q.iter().enumerate() {
            let (ok, _, v) = test(pi, qj);
            pd[i][j] = ok;
            values[i][j] = v;
        }
    }
    let rays = 720;
    let mut radius = f64::INFINITY;
    for k in 0..rays {
        let th = 2.0 * std::f64::consts::PI * k as f64 / rays as f64;
        let (c, s) = (th.cos(), th.sin());
        let inside = |r: f64| {
            let u = 1.0 + r * c;
            u > 0.0 && test(u, 1.0 + r * s).0
        };
        if inside(3.0) {
            continue;
        }
        let (mut lo, mut hi) = (0.0, 3.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if inside(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        radius = radius.min(lo);
    }
    let mut radius_analytic = f64::INFINITY;
    for k in 1..200_000 {
        let u = k as f64 * 2e-5;
        let v = u * u / (1.0 + u);
        radius_analytic = radius_analytic.min(((u - 1.0).powi(2) + (v - 1.0).powi(2)).sqrt());
    }
    let boundary = (1..=20)
        .map(|k| {
            let u = 0.25 * k as f64;
            let (mut lo, mut hi) = (1e-6, 10.0);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                if test(u, mid).1 > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            (u, 0.5 * (lo + hi), u * u / (1.0 + u))
        })
        .collect();
    // "The gradient method's region of convergence would correspond to the whole plane":
    // steepest descent (Jacobi-scaled, Armijo backtracking) from a 5×5 grid of starts.
    let mut single_minimum = true;
    let (pmin, pmax) = (p.first().copied().unwrap_or(0.5), p.last().copied().unwrap_or(2.0));
    let (qmin, qmax) = (q.first().copied().unwrap_or(0.5), q.last().copied().unwrap_or(2.0));
    for i in 0..5 {
        for j in 0..5 {
            let mut x = [
                (pmin + (pmax - pmin) * i as f64 / 4.0) * a1,
                qmin + (qmax - qmin) * j as f64 / 4.0,
            ];
            let mut f = lik.value(&x);
            for _ in 0..20_000 {
                let e = lik.evaluate(&x, true);
                let h = e.hessian.expect("requested");
                let d = [-e.gradient[0] / h[(0, 0)].abs(), -e.gradient[1] / h[(1, 1)].abs()];
                let slope = e.gradient[0] * d[0] + e.gradient[1] * d[1];
                if -slope <= 1e-24 * lik.scale() {
                    break;
                }
                let mut t = 1.0;
                while t > 1e-12 {
                    let trial = [x[0] + t * d[0], x[1] + t * d[1]];
                    let ft = lik.value(&trial);
                    if ft <= f + 1e-4 * t * slope {
                        x = trial;
                        f = ft;
                        break;
                    }
                    t *= 0.5;
                }
                if t <= 1e-12 {
                    break;
                }
            }
            if (x[0] / a1 - 1.0).abs() > 1e-4 || (x[1] - 1.0).abs() > 1e-4 {
                single_minimum = false;
            }
        }
    }
    Ok(DampingGainRegion {
        zeta,
        p: p.to_vec(),
        q: q.to_vec(),
        pd,
        inscribed_radius: radius,
        inscribed_radius_analytic: radius_analytic,
        boundary,
        single_minimum,
    })
}

/// The positive-definiteness boundary $v(u)$ of Fig. 5-4 from the exact Hessian, by
/// bisection at each `u` (NaN where no boundary lies in (0, 10)).
pub fn pd_boundary(zeta: f64, u: &[f64]) -> Result<Vec<f64>, IdentError> {
    let truth = siso(1.0, zeta, 1.0);
    let opts = ExactOptions {
        free: Some(vec![FreeKind::TwoZetaOmega, FreeKind::Influence]),
        ..ExactOptions::position(1.0, 1.0)
    };
    let lik = ExpectedLikelihood::new(&truth, &truth, &opts)?;
    let a1 = 2.0 * zeta;
    let det = |u: f64, v: f64| {
        let h = lik.evaluate(&[u * a1, v], true).hessian.expect("requested");
        h[(0, 0)] * a1 * a1 * h[(1, 1)] - (h[(0, 1)] * a1).powi(2)
    };
    Ok(u.iter()
        .map(|&uu| {
            if uu <= 0.0 || det(uu, 10.0) <= 0.0 || det(uu, 1e-9) > 0.0 {
                return f64::NAN;
            }
            let (mut lo, mut hi) = (1e-9, 10.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if det(uu, mid) > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            0.5 * (lo + hi)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::freq::log_grid;

    /// (5-31), (5-32a,b): the numerical limits match the analytic ones to leading order in ζ.
    #[test]
    fn frequency_region_matches_analytic_bounds() {
        // (ζ, tolerance on the NR half-width relative to 4ζ/√3, on the gradient limit relative
        // to 4ζ^{2/3}): the limits are leading-order in ζ, so the tolerances grow with ζ as
        // the O(ζ) corrections seen numerically (0.2 %, 1 % / 2 %, 7 %).
        for (zeta, tol_nr, tol_g) in [(0.001, 0.003, 0.03), (0.005, 0.012, 0.08)] {
            let x = log_grid(0.5, 2.0, 301);
            let r = frequency_region(zeta, &x).unwrap();
            let half = 4.0 * zeta / 3f64.sqrt();
            assert!(
                ((1.0 - r.nr_region.0) / half - 1.0).abs() <= tol_nr,
                "ζ={zeta}: lower edge {}",
                r.nr_region.0
            );
            assert!(
                ((r.nr_region.1 - 1.0) / half - 1.0).abs() <= tol_nr,
                "ζ={zeta}: upper edge {}",
                r.nr_region.1
            );
            // The report's region 1 ± 2ζ is inside the exact one (conservative).
            assert!(r.nr_region.0 < r.nr_region_analytic.0 && r.nr_region.1 > r.nr_region_analytic.1);
            assert!(r.gradient_converges_from_below);
            let g = r.gradient_upper - 1.0;
            let ga = 4.0 * zeta.powf(2.0 / 3.0);
            assert!((g / ga - 1.0).abs() <= tol_g, "ζ={zeta}: gradient limit {g} vs {ga}");
        }
    }

    #[test]
    fn damping_gain_region_contains_report_circle() {
        let p: Vec<f64> = (0..41).map(|k| 0.2 + k as f64 * 0.05).collect();
        let q: Vec<f64> = (0..41).map(|k| 0.2 + k as f64 * 0.05).collect();
        for zeta in [0.005, 0.05] {
            let r = damping_gain_region(zeta, &p, &q).unwrap();
            assert!(r.pd[16][16], "PD at the truth");
            // Exact Hessian boundary = analytic v = u²/(1+u) (bisection to 1e-12; the Hessian
            // is exact to rounding, so 1e-6 relative is generous).
            for &(u, vn, va) in &r.boundary {
                assert!((vn - va).abs() <= 1e-6 * va, "ζ={zeta} u={u}: {vn} vs {va}");
            }
            // Inscribed circle: 0.3948 from both, the report's "radius 0.4" to its 1 digit.
            assert!(
                (r.inscribed_radius - r.inscribed_radius_analytic).abs() < 2e-3,
                "{}",
                r.inscribed_radius
            );
            assert!((r.inscribed_radius_analytic - 0.3948).abs() < 1e-4);
            assert!((r.inscribed_radius - 0.4).abs() < 0.05 / 2.0 + 0.006);
            assert!(r.single_minimum);
        }
    }
}
