//! The pursuit tasks of seed 001 ("Pursuit Tracking Analysis"): command
//! $\theta_c/w = 1/(s^2 + 3s + 2.25)$ with $\sigma_w^2 = 13.5$, plants $K/s$ and $K/s^2$,
//! observations $y_p = [\varepsilon, \dot\varepsilon, \theta_c, \dot\theta_c]$, states
//! $[\theta_c, \dot\theta_c, \theta, \delta_p]$ and $[\theta_c, \dot\theta_c, \theta, \dot\theta, \delta_p]$.

use super::model::Task;
use faer::Mat;

/// Command filter coefficients: $\theta_c/w = 1/(s^2 + a_1 s + a_0)$.
pub const A1: f64 = 3.0;
/// See [`A1`].
pub const A0: f64 = 2.25;
/// Command noise intensity $\sigma_w^2$ (two-sided).
pub const SIGMA_W2: f64 = 13.5;

/// Closed-form command variances of $1/(s^2 + a_1s + a_0)$ driven by white noise of
/// intensity $W$: $E\{\theta_c^2\} = W/(2a_0a_1)$, $E\{\dot\theta_c^2\} = W/(2a_1)$,
/// $E\{\theta_c\dot\theta_c\} = 0$.
pub fn command_variances(a1: f64, a0: f64, w: f64) -> (f64, f64) {
    (w / (2.0 * a0 * a1), w / (2.0 * a1))
}

/// The plants of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Plant {
    /// $\theta/\delta_p = K/s$.
    Integrator,
    /// $\theta/\delta_p = K/s^2$.
    DoubleIntegrator,
}

impl Plant {
    /// `K/s` or `K/s²`.
    pub fn label(self) -> &'static str {
        match self {
            Plant::Integrator => "K/s",
            Plant::DoubleIntegrator => "K/s²",
        }
    }
}

fn m(rows: &[&[f64]]) -> Mat<f64> {
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// The pursuit task with plant gain `k`.
pub fn pursuit(plant: Plant, k: f64) -> Task {
    let a_c = m(&[&[0.0, 1.0], &[-A0, -A1]]);
    let d_c = m(&[&[0.0], &[1.0]]);
    let w_c = m(&[&[SIGMA_W2]]);
    let obs_names = ["ε (deg)", "dε/dt (deg/s)", "θ_c (deg)", "dθ_c/dt (deg/s)"]
        .map(String::from)
        .to_vec();
    match plant {
        Plant::Integrator => Task {
            name: "pursuit K/s".into(),
            a_c,
            d_c,
            w_c,
            a_p: m(&[&[0.0]]),
            b_p: m(&[&[k]]),
            c_obs: m(&[
                &[1.0, 0.0, -1.0, 0.0],
                &[0.0, 1.0, 0.0, -k],
                &[1.0, 0.0, 0.0, 0.0],
                &[0.0, 1.0, 0.0, 0.0],
            ]),
            c_cmd: m(&[&[1.0, 0.0, 0.0, 0.0]]),
            c_err: m(&[&[1.0, 0.0, -1.0, 0.0]]),
            state_names: ["θ_c (deg)", "dθ_c/dt (deg/s)", "θ (deg)", "δ_p (in)"]
                .map(String::from)
                .to_vec(),
            obs_names,
            control_names: vec!["δ_p (in)".into()],
        },
        Plant::DoubleIntegrator => Task {
            name: "pursuit K/s²".into(),
            a_c,
            d_c,
            w_c,
            a_p: m(&[&[0.0, 1.0], &[0.0, 0.0]]),
            b_p: m(&[&[0.0], &[k]]),
            c_obs: m(&[
                &[1.0, 0.0, -1.0, 0.0, 0.0],
                &[0.0, 1.0, 0.0, -1.0, 0.0],
                &[1.0, 0.0, 0.0, 0.0, 0.0],
                &[0.0, 1.0, 0.0, 0.0, 0.0],
            ]),
            c_cmd: m(&[&[1.0, 0.0, 0.0, 0.0, 0.0]]),
            c_err: m(&[&[1.0, 0.0, -1.0, 0.0, 0.0]]),
            state_names: ["θ_c (deg)", "dθ_c/dt (deg/s)", "θ (deg)", "dθ/dt (deg/s)", "δ_p (in)"]
                .map(String::from)
                .to_vec(),
            obs_names,
            control_names: vec!["δ_p (in)".into()],
        },
    }
}

/// The ten input frequencies of the sum of sines: "evenly spaced between 0.25–17 rad/sec".
/// The paper does not say on which scale; acoss spaces them evenly in log ω (the usual
/// practice for describing-function measurements, and a linear spacing would put nine of
/// ten where the command has almost no power), then moves each to the nearest whole
/// number of cycles in `record_s` seconds (so a 100 s record holds whole periods).
pub fn input_frequencies(record_s: f64) -> Vec<f64> {
    let (lo, hi) = (0.25f64, 17.0f64);
    let d = 2.0 * std::f64::consts::PI / record_s;
    (0..10)
        .map(|i| {
            let w = lo * (hi / lo).powf(i as f64 / 9.0);
            (w / d).round().max(1.0) * d
        })
        .collect()
}
