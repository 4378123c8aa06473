//! Frequency response of modal models: $G(j\omega)$, singular values, Bode magnitude and
//! phase.
//!
//! # Purpose
//! Evaluates (2-6a,b) / (4-3) in transfer-function form,
//! $$G(j\omega) = D_k(j\omega)\sum_i \frac{c_i b_i^\mathsf{T}}{\omega_i^2 - \omega^2 + j\,2\zeta_i\omega_i\omega},$$
//! where $D_k = \operatorname{diag}((j\omega)^{k_p})$ applies each output's derivative
//! order (0 position, 1 rate, 2 acceleration; Section 2: "+20 dB/decade (+40 dB/decade)
//! to the magnitude and +90 deg (+180 deg) to the phase").
//!
//! # Method
//! The residues $R_i = c_i b_i^\mathsf{T}$ are formed once; each frequency costs one
//! complex reciprocal per mode and $n_o n_i$ multiply-adds per mode, then a one-sided
//! Jacobi SVD ([`crate::linalg::svd_small`]) for the singular values. No state-space
//! matrix is built, so the cost is linear in the number of modes.

use crate::linalg::c64;
use crate::linalg::svd_small;
use crate::model::ModalModel;

/// `n` points from `w_min` to `w_max` (rad/s), equally spaced in $\log_{10}\omega$.
///
/// Returns an empty vector for `n == 0` and `[w_min]` for `n == 1`.
pub fn log_grid(w_min: f64, w_max: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![w_min],
        _ => {
            let (a, b) = (w_min.log10(), w_max.log10());
            (0..n)
                .map(|k| 10f64.powf(a + (b - a) * k as f64 / (n - 1) as f64))
                .collect()
        }
    }
}

/// A log grid with the model's mode frequencies inserted (sorted, duplicates removed), so
/// that plotted resonance peaks reach their true height.
pub fn log_grid_with_modes(model: &ModalModel, w_min: f64, w_max: f64, n: usize) -> Vec<f64> {
    let mut w = log_grid(w_min, w_max, n);
    for m in &model.modes {
        let wi = m.omega_rad_per_s;
        if wi >= w_min && wi <= w_max {
            w.push(wi);
        }
    }
    w.sort_by(|a, b| a.total_cmp(b));
    w.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    w
}

/// Precomputed residues of a modal model for fast repeated evaluation of $G(j\omega)$.
#[derive(Debug, Clone)]
pub struct ModalResponse {
    n_out: usize,
    n_in: usize,
    /// Per mode: $(\omega_i^2, 2\zeta_i\omega_i)$.
    poles: Vec<(f64, f64)>,
    /// Per mode: $c_i b_i^\mathsf{T}$, column-major $n_o \times n_i$.
    residues: Vec<f64>,
    /// Derivative order of each output.
    orders: Vec<u32>,
}

impl ModalResponse {
    /// Prepares the model for evaluation.
    pub fn new(model: &ModalModel) -> Self {
        let n_out = model.n_outputs();
        let n_in = model.n_inputs();
        let mut residues = Vec::with_capacity(model.n_modes() * n_out * n_in);
        let mut poles = Vec::with_capacity(model.n_modes());
        for m in &model.modes {
            poles.push((m.omega_rad_per_s * m.omega_rad_per_s, m.two_zeta_omega()));
            for q in 0..n_in {
                for p in 0..n_out {
                    residues.push(m.c[p] * m.b[q]);
                }
            }
        }
        let orders = model.outputs.iter().map(|o| o.kind.derivative_order()).collect();
        ModalResponse {
            n_out,
            n_in,
            poles,
            residues,
            orders,
        }
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.n_out
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_in
    }

    /// Writes $G(j\omega)$ (column-major $n_o \times n_i$) into `out`.
    pub fn eval_into(&self, omega: f64, out: &mut [c64]) {
        self.eval_s_into(c64::new(0.0, omega), out);
    }

    /// Writes $G(s)$ at a complex frequency $s$ (column-major) into `out`; used by the
    /// Nyquist contour, which leaves the imaginary axis around poles.
    pub fn eval_s_into(&self, s: c64, out: &mut [c64]) {
        let nn = self.n_out * self.n_in;
        debug_assert_eq!(out.len(), nn);
        out.iter_mut().for_each(|z| *z = c64::new(0.0, 0.0));
        let s2 = s * s;
        for (k, &(w2, tzw)) in self.poles.iter().enumerate() {
            let g = (s2 + s * tzw + w2).inv();
            let r = &self.residues[k * nn..(k + 1) * nn];
            for (o, &rij) in out.iter_mut().zip(r) {
                *o += g * rij;
            }
        }
        for (p, &ord) in self.orders.iter().enumerate() {
            if ord == 0 {
                continue;
            }
            let f = s.powu(ord);
            for q in 0..self.n_in {
                out[q * self.n_out + p] *= f;
            }
        }
    }

    /// $G(j\omega)$ as a column-major vector.
    pub fn eval(&self, omega: f64) -> Vec<c64> {
        let mut out = vec![c64::new(0.0, 0.0); self.n_out * self.n_in];
        self.eval_into(omega, &mut out);
        out
    }

    /// Singular values of $G(j\omega)$ on a grid, decreasing at each frequency.
    pub fn singular_values(&self, omega: &[f64]) -> SigmaResponse {
        let k = self.n_out.min(self.n_in);
        let mut g = vec![c64::new(0.0, 0.0); self.n_out * self.n_in];
        let mut sigma = vec![0.0; omega.len() * k];
        let small = k <= svd_small::MAX_DIM;
        for (w, s) in omega.iter().zip(sigma.chunks_mut(k)) {
            self.eval_into(*w, &mut g);
            if small {
                svd_small::singular_values_in_place(&mut g, self.n_out, self.n_in, s);
            } else {
                s.copy_from_slice(&svd_small::singular_values(&g, self.n_out, self.n_in));
            }
        }
        SigmaResponse {
            omega: omega.to_vec(),
            k,
            sigma,
        }
    }
}

/// Singular values $\sigma_1(\omega) \ge \dots \ge \sigma_k(\omega)$ on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct SigmaResponse {
    /// Frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Number of singular values per frequency, $\min(n_o, n_i)$.
    pub k: usize,
    /// Row-major `omega.len() × k`.
    pub sigma: Vec<f64>,
}

impl SigmaResponse {
    /// The singular values at grid point `i`.
    pub fn at(&self, i: usize) -> &[f64] {
        &self.sigma[i * self.k..(i + 1) * self.k]
    }

    /// The `j`-th singular value (0 = largest) over the grid.
    pub fn curve(&self, j: usize) -> Vec<f64> {
        (0..self.omega.len()).map(|i| self.sigma[i * self.k + j]).collect()
    }

    /// The `j`-th singular value over the grid in dB ($20\log_{10}\sigma$).
    pub fn curve_db(&self, j: usize) -> Vec<f64> {
        self.curve(j).into_iter().map(to_db).collect()
    }
}

/// Singular values of a modal model's $G(j\omega)$ on a grid.
pub fn singular_values(model: &ModalModel, omega: &[f64]) -> SigmaResponse {
    ModalResponse::new(model).singular_values(omega)
}

/// $20\log_{10}|x|$ (−∞ dB for 0).
pub fn to_db(x: f64) -> f64 {
    20.0 * x.abs().log10()
}

/// Bode magnitude (dB) and unwrapped phase (deg) of one channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Bode {
    /// Frequencies (rad/s).
    pub omega: Vec<f64>,
    /// $20\log_{10}|G_{pq}(j\omega)|$.
    pub magnitude_db: Vec<f64>,
    /// $\arg G_{pq}(j\omega)$ in degrees, unwrapped along the grid (no jumps > 180°),
    /// anchored so that the first sample lies in (−180°, 180°].
    pub phase_deg: Vec<f64>,
}

/// Bode magnitude and phase of $G_{pq}$ (output `p`, input `q`).
pub fn bode(model: &ModalModel, p: usize, q: usize, omega: &[f64]) -> Bode {
    let resp = ModalResponse::new(model);
    let mut g = vec![c64::new(0.0, 0.0); resp.n_out * resp.n_in];
    let mut mag = Vec::with_capacity(omega.len());
    let mut raw = Vec::with_capacity(omega.len());
    for &w in omega {
        resp.eval_into(w, &mut g);
        let z = g[q * resp.n_out + p];
        mag.push(to_db(z.norm()));
        raw.push(z.arg().to_degrees());
    }
    Bode {
        omega: omega.to_vec(),
        magnitude_db: mag,
        phase_deg: unwrap_deg(&raw),
    }
}

/// Unwraps a phase sequence in degrees: adds multiples of 360° so that consecutive
/// samples differ by at most 180°.
pub fn unwrap_deg(raw: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(raw.len());
    let mut offset = 0.0;
    let mut prev: Option<f64> = None;
    for &p in raw {
        if let Some(q) = prev {
            let mut d = p + offset - q;
            while d > 180.0 {
                offset -= 360.0;
                d -= 360.0;
            }
            while d <= -180.0 {
                offset += 360.0;
                d += 360.0;
            }
        }
        let v = p + offset;
        out.push(v);
        prev = Some(v);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{InputChannel, Mode, OutputChannel, OutputKind, Provenance};

    fn diag_model(kinds: [OutputKind; 2]) -> ModalModel {
        let mode = |id, w, z, b: [f64; 2], c: [f64; 2]| Mode {
            id,
            omega_rad_per_s: w,
            zeta: z,
            b: b.to_vec(),
            c: c.to_vec(),
            label: None,
            isolator: false,
            source: None,
            note: None,
            printed_b_mag: None,
            printed_c_mag: None,
        };
        ModalModel {
            name: "diag".into(),
            title: String::new(),
            ilas: false,
            provenance: Provenance::default(),
            inputs: (0..2)
                .map(|k| InputChannel {
                    name: format!("u{k}"),
                    unit: "N".into(),
                    description: String::new(),
                })
                .collect(),
            outputs: (0..2)
                .map(|k| OutputChannel {
                    name: format!("y{k}"),
                    unit: "m".into(),
                    kind: kinds[k],
                    description: String::new(),
                })
                .collect(),
            modes: vec![
                mode(1, 1.0, 0.01, [2.0, 0.0], [1.5, 0.0]),
                mode(2, 3.0, 0.02, [0.0, 1.0], [0.0, 4.0]),
                mode(3, 10.0, 0.05, [0.7, 0.0], [-0.3, 0.0]),
            ],
            groups: vec![],
        }
    }

    #[test]
    fn diagonal_model_singular_values_are_channel_magnitudes() {
        // For an exactly diagonal G the singular values are |G_11|, |G_22| sorted.
        let m = diag_model([OutputKind::Position; 2]);
        let w = log_grid(0.1, 100.0, 301);
        let s = singular_values(&m, &w);
        let b11 = bode(&m, 0, 0, &w);
        let b22 = bode(&m, 1, 1, &w);
        for (i, wi) in w.iter().enumerate() {
            let mut mags = [
                10f64.powf(b11.magnitude_db[i] / 20.0),
                10f64.powf(b22.magnitude_db[i] / 20.0),
            ];
            mags.sort_by(|a, b| b.total_cmp(a));
            for j in 0..2 {
                assert!((s.at(i)[j] - mags[j]).abs() <= 1e-14 * mags[0], "w = {wi}");
            }
        }
    }

    #[test]
    fn rate_output_adds_20_db_per_decade_and_90_deg() {
        let pos = diag_model([OutputKind::Position; 2]);
        let rate = diag_model([OutputKind::Rate; 2]);
        let acc = diag_model([OutputKind::Acceleration; 2]);
        let w = log_grid(0.1, 100.0, 101);
        let bp = bode(&pos, 0, 0, &w);
        let br = bode(&rate, 0, 0, &w);
        let ba = bode(&acc, 0, 0, &w);
        for (i, wi) in w.iter().enumerate() {
            let d = 20.0 * wi.log10();
            assert!((br.magnitude_db[i] - bp.magnitude_db[i] - d).abs() < 1e-9);
            assert!((ba.magnitude_db[i] - bp.magnitude_db[i] - 2.0 * d).abs() < 1e-9);
            let dphi = br.phase_deg[i] - bp.phase_deg[i];
            assert!(((dphi - 90.0 + 180.0).rem_euclid(360.0) - 180.0).abs() < 1e-9);
        }
    }

    #[test]
    fn one_mode_peak_is_residue_over_two_zeta_omega_squared() {
        // |g(jω_i)| = 1/(2ζω²) exactly at ω = ω_i.
        let m = diag_model([OutputKind::Position; 2]).with_modes(&[2]);
        let s = singular_values(&m, &[3.0]);
        let expected = 4.0 * 1.0 / (2.0 * 0.02 * 9.0);
        assert!((s.at(0)[0] - expected).abs() < 1e-12 * expected);
    }

    #[test]
    fn unwrap_removes_jumps() {
        let raw = [170.0, 179.0, -179.0, -170.0, 175.0];
        let u = unwrap_deg(&raw);
        assert_eq!(u, vec![170.0, 179.0, 181.0, 190.0, 175.0]);
    }

    #[test]
    fn grid_with_modes_contains_mode_frequencies() {
        let m = diag_model([OutputKind::Position; 2]);
        let w = log_grid_with_modes(&m, 0.1, 100.0, 50);
        for mode in &m.modes {
            assert!(w.contains(&mode.omega_rad_per_s));
        }
        assert!(w.windows(2).all(|p| p[0] < p[1]));
    }
}
