//! # Eigensystem Realization Algorithm (ERA)
//!
//! **Purpose.** Identify modal frequencies, damping ratios and mode shapes from free
//! decays (seed `002`, "FREQUENCY, DAMPING, AND MODE SHAPES — FREE-DECAY FOLLOWING
//! SINUSOIDAL EXCITATION — ALGORITHMS -- ERA"; Juang & Pappa, J. Guidance 8(5), 1985).
//!
//! **Equations.** With $r$ free decays of $p$ outputs, $Y_k\in\mathbb R^{p\times r}$ (column
//! $j$ = decay $j$ at sample $k$), the block Hankel matrices
//!
//! $$ H(k) = \begin{bmatrix} Y_k & Y_{k+1} & \cdots & Y_{k+\beta-1}\\ \vdots & & & \vdots\\
//! Y_{k+\alpha-1} & \cdots & & Y_{k+\alpha+\beta-2}\end{bmatrix} $$
//!
//! give $H(0) = U\Sigma V^\mathsf{T}$, truncated to order $n$, and the realisation
//! $A = \Sigma_n^{-1/2}U_n^\mathsf{T}H(1)V_n\Sigma_n^{-1/2}$,
//! $C = [I_p\ 0]\,U_n\Sigma_n^{1/2}$, $X_0 = \Sigma_n^{1/2}V_n^\mathsf{T}[I_r\ 0]^\mathsf{T}$.
//! Eigenvalues $z_k$ of $A$ map to $s_k = \ln z_k / \Delta t$, $\omega_k = |s_k|$,
//! $\zeta_k = -\operatorname{Re}s_k/|s_k|$; mode shapes $\phi_k = C\psi_k$.
//!
//! **Accuracy indicators.** MAC against a reference shape; MPC (modal phase collinearity,
//! $((\lambda_1-\lambda_2)/(\lambda_1+\lambda_2))^2$ of the 2×2 real/imaginary scatter
//! matrix); output EMAC (Pappa, Elliott & Schenk 1993): agreement of the last block row of
//! the modal observability matrix with $\phi_k z_k^{\alpha-1}$, magnitude ratio times a
//! phase weight $\max(0, 1-|\Delta\theta|/(\pi/4))$, averaged with weights $|\phi|^2$; and
//! the modal singular value (contribution) $|\phi_k|\,|x_{0,k}|\sqrt{\beta}$.
//!
//! **Arguments.** Outputs are weighted (e.g. by 1/range) before the SVD so sensors in
//! different units count alike; the shapes are returned unweighted.
//!
//! **Errors.** Too few samples for the Hankel size, order 0 or above the Hankel rank, a
//! failed SVD/eigendecomposition: [`CasesError`].

use super::CasesError;
use crate::linalg::c64;
use faer::Mat;
use faer::linalg::solvers::Solve;

/// ERA settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EraOptions {
    /// Block rows $\alpha$.
    pub block_rows: usize,
    /// Block columns $\beta$.
    pub block_cols: usize,
    /// Realisation order $n$.
    pub order: usize,
    /// Largest order of the stabilisation diagram (0: none).
    pub max_stab_order: usize,
}

/// One identified mode (a complex pair, or a real pole with `freq_hz` 0).
#[derive(Debug, Clone)]
pub struct EraMode {
    /// Frequency (Hz).
    pub freq_hz: f64,
    /// Damping ratio.
    pub zeta: f64,
    /// Discrete eigenvalue.
    pub z: c64,
    /// Continuous eigenvalue $s = \ln z/\Delta t$.
    pub s: c64,
    /// Mode shape $C\psi$ (unweighted outputs).
    pub shape: Vec<c64>,
    /// Modal amplitude per decay ($\Psi^{-1}X_0$ row).
    pub amplitude: Vec<c64>,
    /// Modal singular value (contribution to the Hankel matrix, weighted units).
    pub msv: f64,
    /// Output EMAC (0..1).
    pub emac: f64,
    /// MPC (0..1).
    pub mpc: f64,
}

/// A point of the stabilisation diagram.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabPoint {
    /// Model order.
    pub order: usize,
    /// Frequency (Hz).
    pub freq_hz: f64,
    /// Damping ratio.
    pub zeta: f64,
    /// Stable in frequency (1 %) and damping (5 %) against the previous order.
    pub stable: bool,
}

/// ERA result.
#[derive(Debug, Clone)]
pub struct EraResult {
    /// Singular values of $H(0)$ (weighted).
    pub singular_values: Vec<f64>,
    /// Modes with $\operatorname{Im} s > 0$ (one per pair) and real poles, by frequency.
    pub modes: Vec<EraMode>,
    /// Stabilisation diagram.
    pub stabilization: Vec<StabPoint>,
    /// Order suggested by the largest gap $\sigma_n/\sigma_{n+1}$ among the first
    /// `max(order, max_stab_order)` singular values (the exact rank for exact data).
    pub gap_order: usize,
    /// Sample time of the data (s).
    pub dt_s: f64,
}

/// Block averaging by `d` (a boxcar anti-alias filter and decimation in one): sample $k$
/// of the result is the mean of samples $kd..kd+d-1$. A sum of exponentials stays a sum of
/// the same exponentials (rates $z^d$), so ERA on the result is exact for exact data.
pub fn block_average(y: &[f64], p: usize, d: usize) -> Vec<f64> {
    let n = y.len() / p;
    let m = n / d.max(1);
    let d = d.max(1);
    let mut out = vec![0.0; m * p];
    for k in 0..m {
        for j in 0..d {
            let row = &y[(k * d + j) * p..(k * d + j + 1) * p];
            for s in 0..p {
                out[k * p + s] += row[s];
            }
        }
        for s in 0..p {
            out[k * p + s] /= d as f64;
        }
    }
    out
}

fn hankel(decays: &[&[f64]], p: usize, weights: &[f64], shift: usize, a: usize, b: usize) -> Mat<f64> {
    let r = decays.len();
    Mat::from_fn(p * a, r * b, |i, j| {
        let (bi, s) = (i / p, i % p);
        let (bj, d) = (j / r, j % r);
        decays[d][(bi + bj + shift) * p + s] * weights[s]
    })
}

/// Discrete eigenvalue $z$ → $(s = \ln z/\Delta t,\ f = |s|/2\pi,\ \zeta = -\operatorname{Re}s/|s|)$.
pub(crate) fn eig_to_mode(z: c64, dt: f64) -> (c64, f64, f64) {
    let s = c64::new(z.norm().ln() / dt, z.im.atan2(z.re) / dt);
    let w = s.norm();
    let zeta = if w > 0.0 { -s.re / w } else { 0.0 };
    (s, w / (2.0 * std::f64::consts::PI), zeta)
}

/// Modal phase collinearity of a complex shape.
pub fn mpc(phi: &[c64]) -> f64 {
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for v in phi {
        sxx += v.re * v.re;
        syy += v.im * v.im;
        sxy += v.re * v.im;
    }
    let tr = sxx + syy;
    if tr <= 0.0 {
        return 0.0;
    }
    let disc = ((sxx - syy).powi(2) + 4.0 * sxy * sxy).sqrt();
    let (l1, l2) = (0.5 * (tr + disc), 0.5 * (tr - disc));
    ((l1 - l2) / (l1 + l2)).powi(2)
}

/// Modal assurance criterion $|\phi^\mathsf{H}\psi|^2/(\phi^\mathsf{H}\phi\,\psi^\mathsf{T}\psi)$ between a
/// complex shape and a real reference.
pub fn mac(phi: &[c64], reference: &[f64]) -> f64 {
    let mut dot = c64::new(0.0, 0.0);
    let (mut nphi, mut nref) = (0.0, 0.0);
    for (v, &r) in phi.iter().zip(reference) {
        dot += v.conj() * r;
        nphi += v.norm_sqr();
        nref += r * r;
    }
    if nphi <= 0.0 || nref <= 0.0 {
        return 0.0;
    }
    dot.norm_sqr() / (nphi * nref)
}

/// Rotates a complex shape to the real line (the phase that maximises the real part's
/// energy) and returns the real part.
pub fn realify(phi: &[c64]) -> Vec<f64> {
    let s: c64 = phi.iter().map(|v| *v * *v).sum();
    let theta = -0.5 * s.im.atan2(s.re);
    let rot = c64::new(theta.cos(), theta.sin());
    phi.iter().map(|v| (*v * rot).re).collect()
}

struct Realization {
    a: Mat<f64>,
    c: Mat<f64>,
    x0: Mat<f64>,
    obs_last: Mat<f64>,
}

fn realize(u: &Mat<f64>, sv: &[f64], v: &Mat<f64>, m1: &Mat<f64>, n: usize, p: usize, r: usize) -> Realization {
    let sq: Vec<f64> = sv[..n].iter().map(|s| s.sqrt()).collect();
    let a = Mat::from_fn(n, n, |i, j| m1[(i, j)] / (sq[i] * sq[j]));
    let c = Mat::from_fn(p, n, |i, j| u[(i, j)] * sq[j]);
    let x0 = Mat::from_fn(n, r, |i, j| sq[i] * v[(j, i)]);
    let rows = u.nrows();
    let obs_last = Mat::from_fn(p, n, |i, j| u[(rows - p + i, j)] * sq[j]);
    Realization { a, c, x0, obs_last }
}

fn complex(m: &Mat<f64>) -> Mat<c64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| c64::new(m[(i, j)], 0.0))
}

/// Runs ERA on `decays` (each row-major, samples × `p` outputs, equal lengths).
pub fn era(
    decays: &[&[f64]],
    p: usize,
    dt_s: f64,
    weights: &[f64],
    opts: &EraOptions,
) -> Result<EraResult, CasesError> {
    let r = decays.len();
    if r == 0 || p == 0 || weights.len() != p {
        return Err(CasesError::Numerical(
            "ERA needs at least one decay and one weight per output".into(),
        ));
    }
    let n_samples = decays.iter().map(|d| d.len() / p).min().unwrap_or(0);
    let (a_rows, b_cols) = (opts.block_rows, opts.block_cols);
    if a_rows == 0 || b_cols == 0 || a_rows + b_cols > n_samples {
        return Err(CasesError::InvalidParameter {
            field: "era block rows + columns".into(),
            value: format!("{} + {}", a_rows, b_cols),
            reason: format!("must be ≥ 1 each and at most the {n_samples} samples of the free decay"),
        });
    }
    let rank_max = (p * a_rows).min(r * b_cols);
    if opts.order == 0 || opts.order > rank_max {
        return Err(CasesError::InvalidParameter {
            field: "era order".into(),
            value: opts.order.to_string(),
            reason: format!("must be in 1..={rank_max} (the Hankel matrix size)"),
        });
    }
    let h0 = hankel(decays, p, weights, 0, a_rows, b_cols);
    let h1 = hankel(decays, p, weights, 1, a_rows, b_cols);
    let svd = h0
        .thin_svd()
        .map_err(|_| CasesError::Numerical("SVD of the Hankel matrix did not converge".into()))?;
    let u = svd.U().to_owned();
    let v = svd.V().to_owned();
    let sv: Vec<f64> = (0..rank_max).map(|i| svd.S()[i]).collect();
    let nmax = opts.order.max(opts.max_stab_order).min(rank_max);
    let un = u.subcols(0, nmax).to_owned();
    let vn = v.subcols(0, nmax).to_owned();
    let m1 = un.transpose() * &h1 * &vn;

    // Stabilisation diagram.
    let mut stabilization = Vec::new();
    let mut prev: Vec<(f64, f64)> = Vec::new();
    let mut order = 2;
    while opts.max_stab_order > 0 && order <= nmax {
        let m = m1.subrows(0, order).subcols(0, order).to_owned();
        let rz = realize(&un, &sv, &vn, &m, order, p, r);
        if let Ok(e) = rz.a.eigen() {
            let mut cur = Vec::new();
            for k in 0..order {
                let z = e.S()[k];
                if z.im > 0.0 {
                    let (_, f, zeta) = eig_to_mode(z, dt_s);
                    let stable = prev.iter().any(|&(pf, pz)| {
                        (f / pf - 1.0).abs() < 0.01 && (zeta - pz).abs() <= 0.05 * pz.abs().max(1e-12)
                    });
                    stabilization.push(StabPoint {
                        order,
                        freq_hz: f,
                        zeta,
                        stable,
                    });
                    cur.push((f, zeta));
                }
            }
            prev = cur;
        }
        order += 2;
    }

    // Realisation at the chosen order.
    let n = opts.order;
    let m = m1.subrows(0, n).subcols(0, n).to_owned();
    let rz = realize(&un, &sv, &vn, &m, n, p, r);
    let e =
        rz.a.eigen()
            .map_err(|_| CasesError::Numerical("eigendecomposition of the realised A did not converge".into()))?;
    let psi: Mat<c64> = e.U().to_owned();
    let zs: Vec<c64> = (0..n).map(|k| e.S()[k]).collect();
    let lu = psi.partial_piv_lu();
    let amp = lu.solve(&complex(&rz.x0));
    let cpsi = &complex(&rz.c) * &psi;
    let opsi = &complex(&rz.obs_last) * &psi;
    let mut modes = Vec::new();
    for k in 0..n {
        let z = zs[k];
        if z.im < 0.0 || (z.im == 0.0 && z.re <= 0.0) {
            continue;
        }
        let (s, f, zeta) = eig_to_mode(z, dt_s);
        let shape_w: Vec<c64> = (0..p).map(|i| cpsi[(i, k)]).collect();
        let amplitude: Vec<c64> = (0..r).map(|j| amp[(k, j)]).collect();
        let namp = amplitude.iter().map(|a| a.norm_sqr()).sum::<f64>().sqrt();
        let nphi = shape_w.iter().map(|a| a.norm_sqr()).sum::<f64>().sqrt();
        // EMAC (output): last block row vs phi z^(alpha-1).
        let zp = z.powi(a_rows as i32 - 1);
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..p {
            let pred = shape_w[i] * zp;
            let got = opsi[(i, k)];
            let (mp, mg) = (pred.norm(), got.norm());
            let wgt = shape_w[i].norm_sqr();
            den += wgt;
            if mp > 0.0 && mg > 0.0 {
                let ratio = (mp / mg).min(mg / mp);
                let dphi = (got * pred.conj()).arg().abs();
                let pw = (1.0 - dphi / (std::f64::consts::PI / 4.0)).max(0.0);
                num += wgt * ratio * pw;
            }
        }
        let shape: Vec<c64> = shape_w.iter().zip(weights).map(|(v, w)| *v / *w).collect();
        modes.push(EraMode {
            freq_hz: if z.im == 0.0 { 0.0 } else { f },
            zeta: if z.im == 0.0 { f64::NAN } else { zeta },
            z,
            s,
            mpc: mpc(&shape),
            shape,
            amplitude,
            msv: nphi * namp * (b_cols as f64).sqrt(),
            emac: if den > 0.0 { num / den } else { 0.0 },
        });
    }
    modes.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    // Singular values below 1e-13 σ₁ are rounding: the first one ends the numerical rank.
    let top = nmax.min(sv.len() - 1);
    let gap_order = (1..=top)
        .find(|&a| sv[a] <= 1e-13 * sv[0])
        .or_else(|| (1..=top).max_by(|&a, &b| (sv[a - 1] / sv[a]).total_cmp(&(sv[b - 1] / sv[b]))))
        .unwrap_or(n);
    Ok(EraResult {
        gap_order,
        singular_values: sv,
        modes,
        stabilization,
        dt_s,
    })
}

/// Result of [`refine`].
#[derive(Debug, Clone)]
pub struct Refined {
    /// Refined continuous eigenvalue of the target mode.
    pub s: c64,
    /// Frequency (Hz).
    pub freq_hz: f64,
    /// Damping ratio.
    pub zeta: f64,
    /// Refined complex shape (unweighted outputs).
    pub shape: Vec<c64>,
    /// Weighted residual cost before and after.
    pub cost: (f64, f64),
    /// Iterations.
    pub iterations: usize,
}

struct VpData<'a> {
    decays: &'a [&'a [f64]],
    p: usize,
    n: usize,
    dt: f64,
    w2: Vec<f64>,
}

/// Projections of the data on the shapes: $P_{jm}(k) = \sum_s w_s^2\phi_{ms}y_{js}(k)$,
/// the shape Gram sums and $\sum w^2y^2$; fixed while only the poles move.
struct Projected {
    proj: Vec<Vec<Vec<c64>>>,
    s1: Vec<Vec<c64>>,
    s2: Vec<Vec<c64>>,
    yy: f64,
}

fn geometric(q: c64, n: usize) -> c64 {
    let one = c64::new(1.0, 0.0);
    let d = one - q;
    if d.norm() < 1e-6 {
        // Series for q near 1: sum = n - n(n-1)/2 (1-q) + ...
        let nf = n as f64;
        return c64::new(nf, 0.0) - d * (nf * (nf - 1.0) / 2.0);
    }
    (one - q.powi(n as i32)) / d
}

impl VpData<'_> {
    fn project(&self, shapes: &[Vec<c64>]) -> Projected {
        let m = shapes.len();
        let mut proj = Vec::with_capacity(self.decays.len());
        let mut yy = 0.0;
        for d in self.decays {
            let mut pj = vec![vec![c64::new(0.0, 0.0); self.n]; m];
            for k in 0..self.n {
                let row = &d[k * self.p..(k + 1) * self.p];
                for (s, &y) in row.iter().enumerate() {
                    let wy = self.w2[s] * y;
                    yy += wy * y;
                    for (mi, sh) in shapes.iter().enumerate() {
                        pj[mi][k] += sh[s] * wy;
                    }
                }
            }
            proj.push(pj);
        }
        let gram = |conj: bool| -> Vec<Vec<c64>> {
            (0..m)
                .map(|a| {
                    (0..m)
                        .map(|b| {
                            (0..self.p)
                                .map(|s| {
                                    let v = if conj { shapes[b][s].conj() } else { shapes[b][s] };
                                    shapes[a][s] * v * self.w2[s]
                                })
                                .sum()
                        })
                        .collect()
                })
                .collect()
        };
        Projected {
            proj,
            s1: gram(false),
            s2: gram(true),
            yy,
        }
    }

    /// Variable-projection cost: for fixed poles and shapes, the complex amplitudes of
    /// every decay are linear least squares; returns the residual and the amplitudes.
    /// Regressors are $\operatorname{Re}(\alpha\phi_{ms}z_m^k)$, $\alpha\in\{1, i\}$, so
    /// their Gram matrix is a combination of geometric sums and the shape Gram sums.
    fn cost(&self, s: &[c64], pr: &Projected) -> (f64, Vec<Vec<c64>>) {
        let m = s.len();
        let nb = 2 * m;
        let z: Vec<c64> = s.iter().map(|v| (*v * self.dt).exp()).collect();
        let alpha = [c64::new(1.0, 0.0), c64::new(0.0, 1.0)];
        let mut g = Mat::<f64>::zeros(nb, nb);
        for a in 0..m {
            for b in 0..m {
                let g1 = pr.s1[a][b] * geometric(z[a] * z[b], self.n);
                let g2 = pr.s2[a][b] * geometric(z[a] * z[b].conj(), self.n);
                for (ia, al) in alpha.iter().enumerate() {
                    for (ib, be) in alpha.iter().enumerate() {
                        let v = 0.5 * (*al * *be * g1 + *al * be.conj() * g2).re;
                        g[(2 * a + ia, 2 * b + ib)] = v;
                    }
                }
            }
        }
        let tr: f64 = (0..nb).map(|i| g[(i, i)]).sum::<f64>() / nb as f64;
        for i in 0..nb {
            // Ridge at rounding level: a real pole's imaginary regressor is zero.
            g[(i, i)] += 1e-13 * tr.max(1e-300);
        }
        let lu = g.partial_piv_lu();
        let mut total = pr.yy;
        let mut amps = Vec::with_capacity(self.decays.len());
        for pj in &pr.proj {
            let mut h = Mat::<f64>::zeros(nb, 1);
            for mi in 0..m {
                let mut acc = c64::new(0.0, 0.0);
                let mut zk = c64::new(1.0, 0.0);
                for v in &pj[mi] {
                    acc += zk * *v;
                    zk *= z[mi];
                }
                h[(2 * mi, 0)] = acc.re;
                h[(2 * mi + 1, 0)] = (alpha[1] * acc).re;
            }
            let sol = lu.solve(&h);
            let fit: f64 = (0..nb).map(|i| sol[(i, 0)] * h[(i, 0)]).sum();
            total -= fit;
            amps.push(
                (0..m)
                    .map(|mi| c64::new(sol[(2 * mi, 0)], sol[(2 * mi + 1, 0)]))
                    .collect(),
            );
        }
        (total, amps)
    }
}

/// Refines the pole and shape of `modes[target]` by weighted nonlinear least squares on
/// the free decays (the maximum-likelihood fit for white measurement noise), with the
/// other `modes` kept in the model so their response does not leak into the target.
///
/// Model: $y_{j,s}(k) = \operatorname{Re}\sum_m \phi_{m,s}\,a_{j,m}\,e^{s_m k\Delta t}$; the
/// amplitudes $a_{j,m}$ are eliminated by linear least squares (variable projection), the
/// target's $s$ is found by Newton steps on $(\operatorname{Re}s, \operatorname{Im}s)$ with
/// finite-difference derivatives, and its shape $\phi_{\text{target}}$ re-solved per
/// sensor. `inv_sigma` are the per-output weights $1/\sigma_s$ (noise whitening). ERA's
/// damping estimates are biased upwards at low signal-to-noise ratio (noise inflates the
/// Hankel singular values); this step removes most of that bias.
pub fn refine(
    decays: &[&[f64]],
    p: usize,
    dt_s: f64,
    inv_sigma: &[f64],
    modes: &[EraMode],
    target: usize,
    max_iter: usize,
) -> Refined {
    let n = decays.iter().map(|d| d.len() / p).min().unwrap_or(0);
    let data = VpData {
        decays,
        p,
        n,
        dt: dt_s,
        w2: inv_sigma.iter().map(|w| w * w).collect(),
    };
    let mut s: Vec<c64> = modes.iter().map(|m| m.s).collect();
    let mut shapes: Vec<Vec<c64>> = modes.iter().map(|m| m.shape.clone()).collect();
    let mut pr = data.project(&shapes);
    let c0 = data.cost(&s, &pr).0;
    let mut cost = c0;
    let mut it = 0;
    for _ in 0..max_iter {
        it += 1;
        // Newton on (sigma, omega) of the target with central differences.
        let st = s[target];
        let hs = 1e-3 * st.im.abs().max(1e-9) * 0.01 + 1e-4 * st.re.abs();
        let hw = hs;
        let f = |dr: f64, di: f64, s: &mut Vec<c64>| {
            s[target] = st + c64::new(dr, di);
            data.cost(s, &pr).0
        };
        let mut sv = s.clone();
        let f00 = cost;
        let fp0 = f(hs, 0.0, &mut sv);
        let fm0 = f(-hs, 0.0, &mut sv);
        let f0p = f(0.0, hw, &mut sv);
        let f0m = f(0.0, -hw, &mut sv);
        let fpp = f(hs, hw, &mut sv);
        let fmm = f(-hs, -hw, &mut sv);
        let gx = (fp0 - fm0) / (2.0 * hs);
        let gy = (f0p - f0m) / (2.0 * hw);
        let hxx = (fp0 - 2.0 * f00 + fm0) / (hs * hs);
        let hyy = (f0p - 2.0 * f00 + f0m) / (hw * hw);
        let hxy = (fpp - fp0 - f0p + 2.0 * f00 - fm0 - f0m + fmm) / (2.0 * hs * hw);
        let det = hxx * hyy - hxy * hxy;
        let (mut dx, mut dy) = if det > 0.0 && hxx > 0.0 {
            (-(hyy * gx - hxy * gy) / det, -(hxx * gy - hxy * gx) / det)
        } else {
            (
                -gx * hs * hs / f00.abs().max(1e-300),
                -gy * hw * hw / f00.abs().max(1e-300),
            )
        };
        // Keep the step within 20 % of the damping and 0.5 % of the frequency.
        let lim_x = 0.2 * st.re.abs().max(1e-6);
        let lim_y = 0.005 * st.im.abs();
        dx = dx.clamp(-lim_x, lim_x);
        dy = dy.clamp(-lim_y, lim_y);
        let mut accepted = false;
        for _ in 0..8 {
            let mut trial = s.clone();
            trial[target] = st + c64::new(dx, dy);
            let ct = data.cost(&trial, &pr).0;
            if ct < cost {
                s = trial;
                cost = ct;
                accepted = true;
                break;
            }
            dx *= 0.5;
            dy *= 0.5;
        }
        // Shape update of the target given the poles and amplitudes.
        let (_, amps) = data.cost(&s, &pr);
        let z: Vec<c64> = s.iter().map(|v| (*v * dt_s).exp()).collect();
        let mut new_shape = shapes[target].clone();
        for (sidx, ns) in new_shape.iter_mut().enumerate() {
            let (mut g11, mut g12, mut g22, mut h1, mut h2) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for (j, d) in decays.iter().enumerate() {
                let mut zk: Vec<c64> = vec![c64::new(1.0, 0.0); s.len()];
                for k in 0..n {
                    let mut other = 0.0;
                    for (mi, zz) in zk.iter().enumerate() {
                        if mi != target {
                            other += (shapes[mi][sidx] * amps[j][mi] * *zz).re;
                        }
                    }
                    let e = amps[j][target] * zk[target];
                    // Re(phi e) = phi_re e_re - phi_im e_im
                    let (r1, r2) = (e.re, -e.im);
                    let y = d[k * p + sidx] - other;
                    g11 += r1 * r1;
                    g12 += r1 * r2;
                    g22 += r2 * r2;
                    h1 += r1 * y;
                    h2 += r2 * y;
                    for (zz, zm) in zk.iter_mut().zip(&z) {
                        *zz *= *zm;
                    }
                }
            }
            let det = g11 * g22 - g12 * g12;
            if det > 0.0 {
                *ns = c64::new((g22 * h1 - g12 * h2) / det, (g11 * h2 - g12 * h1) / det);
            }
        }
        let mut trial_shapes = shapes.clone();
        trial_shapes[target] = new_shape;
        let trial_pr = data.project(&trial_shapes);
        let cs = data.cost(&s, &trial_pr).0;
        let shape_improved = cs < cost;
        if shape_improved {
            shapes = trial_shapes;
            pr = trial_pr;
            cost = cs;
        }
        if !accepted && !shape_improved {
            break;
        }
        if (dx / st.re.abs().max(1e-12)).abs() < 1e-5 && (dy / st.im.abs()).abs() < 1e-9 {
            break;
        }
    }
    let st = s[target];
    let w = st.norm();
    Refined {
        s: st,
        freq_hz: w / (2.0 * std::f64::consts::PI),
        zeta: -st.re / w,
        shape: shapes[target].clone(),
        cost: (c0, cost),
        iterations: it,
    }
}
