//! Seeded normal deviates for the simulations (ChaCha8 + Box–Muller, so no `rand_distr`
//! dependency): the same seed gives the same data on every machine.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// Two independent standard normal samples from one Box–Muller draw
/// $r = \sqrt{-2\ln u_1}$, $(r\cos 2\pi u_2,\ r\sin 2\pi u_2)$.
///
/// Not inlined: compiled once, the sine and cosine of the one angle become one `sincos`
/// call (the same values, half the argument reductions); inlined into a large loop they
/// stayed two calls.
#[inline(never)]
pub fn normal_pair(rng: &mut ChaCha8Rng) -> (f64, f64) {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random::<f64>();
    let r = (-2.0 * u1.ln()).sqrt();
    let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
    (r * c, r * s)
}
