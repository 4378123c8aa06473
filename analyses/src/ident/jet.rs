//! Second-order forward-mode differentiation in four variables.
//!
//! # Purpose
//! The pair terms of $I^*$ are rational functions of the four denominator coefficients
//! $(\omega_k^2, 2\zeta_k\omega_k, \omega_l^2, 2\zeta_l\omega_l)$ of two modes. A [`Jet`]
//! carries a value with its gradient and Hessian through `+ − × ÷`, which gives the
//! partials (5-21), (5-23) of the closed-form 2×2 Lyapunov solutions exactly (to rounding)
//! without writing them out by hand.
//!
//! # Method
//! $(fg)'' = f''g + 2f'g'^T{}_{\text{sym}} + fg''$; $1/g$ has gradient $-g'/g^2$ and Hessian
//! $-g''/g^2 + 2g'g'^T/g^3$.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Number of independent variables.
pub const N: usize = 4;

/// A value with its gradient and Hessian with respect to [`N`] variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jet {
    /// Value.
    pub v: f64,
    /// Gradient.
    pub g: [f64; N],
    /// Hessian (symmetric).
    pub h: [[f64; N]; N],
}

impl Jet {
    /// A constant.
    pub fn constant(v: f64) -> Self {
        Jet {
            v,
            g: [0.0; N],
            h: [[0.0; N]; N],
        }
    }

    /// The variable `i` at value `v`.
    pub fn var(v: f64, i: usize) -> Self {
        let mut j = Jet::constant(v);
        j.g[i] = 1.0;
        j
    }

    /// A value that is the sum of variables `idx` (each with unit derivative); used when two
    /// slots of a formula are the same physical parameter (a mode paired with itself).
    pub fn var_multi(v: f64, idx: &[usize]) -> Self {
        let mut j = Jet::constant(v);
        for &i in idx {
            j.g[i] += 1.0;
        }
        j
    }

    /// $1/x$.
    pub fn recip(self) -> Self {
        let inv = 1.0 / self.v;
        let inv2 = inv * inv;
        let mut out = Jet::constant(inv);
        for i in 0..N {
            out.g[i] = -self.g[i] * inv2;
        }
        for i in 0..N {
            for j in 0..N {
                out.h[i][j] = -self.h[i][j] * inv2 + 2.0 * self.g[i] * self.g[j] * inv2 * inv;
            }
        }
        out
    }

    /// Multiplication by a constant.
    pub fn scale(mut self, a: f64) -> Self {
        self.v *= a;
        for i in 0..N {
            self.g[i] *= a;
            for j in 0..N {
                self.h[i][j] *= a;
            }
        }
        self
    }
}

impl Add for Jet {
    type Output = Jet;
    fn add(mut self, o: Jet) -> Jet {
        self.v += o.v;
        for i in 0..N {
            self.g[i] += o.g[i];
            for j in 0..N {
                self.h[i][j] += o.h[i][j];
            }
        }
        self
    }
}

impl Sub for Jet {
    type Output = Jet;
    fn sub(self, o: Jet) -> Jet {
        self + (-o)
    }
}

impl Neg for Jet {
    type Output = Jet;
    fn neg(self) -> Jet {
        self.scale(-1.0)
    }
}

impl Mul for Jet {
    type Output = Jet;
    fn mul(self, o: Jet) -> Jet {
        let mut out = Jet::constant(self.v * o.v);
        for i in 0..N {
            out.g[i] = self.v * o.g[i] + o.v * self.g[i];
        }
        for i in 0..N {
            for j in 0..N {
                out.h[i][j] = self.v * o.h[i][j] + o.v * self.h[i][j] + self.g[i] * o.g[j] + o.g[i] * self.g[j];
            }
        }
        out
    }
}

impl Div for Jet {
    type Output = Jet;
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, o: Jet) -> Jet {
        self * o.recip()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rational_function_derivatives_match_finite_differences() {
        // f(x) = (x0 x1 + x2) / (x3² + x0 + 1) at a random-ish point.
        let f = |x: [f64; 4]| (x[0] * x[1] + x[2]) / (x[3] * x[3] + x[0] + 1.0);
        let x0 = [0.7, -1.3, 2.1, 0.4];
        let j = {
            let v: Vec<Jet> = (0..4).map(|i| Jet::var(x0[i], i)).collect();
            (v[0] * v[1] + v[2]) / (v[3] * v[3] + v[0] + Jet::constant(1.0))
        };
        assert!((j.v - f(x0)).abs() < 1e-15);
        let h = 1e-5;
        for i in 0..4 {
            let mut xp = x0;
            let mut xm = x0;
            xp[i] += h;
            xm[i] -= h;
            let fd = (f(xp) - f(xm)) / (2.0 * h);
            // central difference error O(h²·f''') ≈ 1e-10
            assert!((j.g[i] - fd).abs() < 1e-9, "g[{i}] {} vs {fd}", j.g[i]);
            for k in 0..4 {
                let mut xpp = x0;
                let mut xpm = x0;
                let mut xmp = x0;
                let mut xmm = x0;
                let hh = 1e-4;
                xpp[i] += hh;
                xpp[k] += hh;
                xpm[i] += hh;
                xpm[k] -= hh;
                xmp[i] -= hh;
                xmp[k] += hh;
                xmm[i] -= hh;
                xmm[k] -= hh;
                let fd2 = (f(xpp) - f(xpm) - f(xmp) + f(xmm)) / (4.0 * hh * hh);
                // O(hh²) truncation plus O(u/hh²) rounding ≈ 1e-8 relative to |f''| ~ 1
                assert!((j.h[i][k] - fd2).abs() < 1e-6, "h[{i}][{k}] {} vs {fd2}", j.h[i][k]);
            }
        }
    }
}
