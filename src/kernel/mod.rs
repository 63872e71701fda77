//! Smoothing kernels.
//!
//! A kernel is built for one smoothing length `h` (m) and one spatial
//! dimension; it then evaluates `W(r)` (1/m^d), `dW/dr` (1/m^(d+1)) and the
//! gradient `∇_i W_ij` for the separation `x_ij = x_i - x_j`. Solvers are
//! generic over [`Kernel`], so each call is statically dispatched.

mod cubic_spline;
mod wendland;

pub use cubic_spline::CubicSpline;
pub use wendland::WendlandC2;

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Number of spatial dimensions a kernel is normalised for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Dimension {
    /// A line: `∫ W dx = 1`.
    One,
    /// A plane: `∫ W dA = 1`.
    Two,
    /// Space: `∫ W dV = 1`.
    Three,
}

/// A radially symmetric smoothing kernel with compact support.
pub trait Kernel: Copy + Send + Sync + std::fmt::Debug {
    /// Smoothing length `h` (m).
    fn smoothing_length(&self) -> f64;

    /// Radius beyond which the kernel is exactly zero (m).
    fn support_radius(&self) -> f64;

    /// Kernel value `W(r)` (1/m^d) at distance `r ≥ 0` (m).
    fn value(&self, r: f64) -> f64;

    /// Radial derivative `dW/dr` (1/m^(d+1)) at distance `r ≥ 0` (m).
    fn derivative(&self, r: f64) -> f64;

    /// Gradient `∇_i W(|x_ij|)` with respect to `x_i` for the separation
    /// `x_ij = x_i - x_j` (m); zero at `r = 0`.
    #[inline]
    fn gradient(&self, x_ij: DVec2) -> DVec2 {
        let r = x_ij.length();
        if r > 0.0 {
            x_ij * (self.derivative(r) / r)
        } else {
            DVec2::ZERO
        }
    }

    /// For every separation `x[k]` (m): replaces it with the gradient
    /// [`Kernel::gradient`] (1/m^(d+1)) and writes the value
    /// [`Kernel::value`] at its length to `w[k]` (1/m^d). The same bits as
    /// the two calls pair by pair, which is what the default does; a kernel
    /// may compute several pairs at a time. `w` is at least as long as `x`.
    fn gradients_and_values(&self, x: &mut [DVec2], w: &mut [f64]) {
        for (x, w) in x.iter_mut().zip(w.iter_mut()) {
            *w = self.value(x.length());
            *x = self.gradient(*x);
        }
    }
}

#[cfg(test)]
pub(crate) mod tests_common {
    use super::{Dimension, Kernel};

    /// `∫ W` over all space for the given dimension, by the composite
    /// Simpson rule on the radial integral with `n` intervals.
    pub fn integral(k: &impl Kernel, dim: Dimension, n: usize) -> f64 {
        let rmax = k.support_radius();
        let dr = rmax / n as f64;
        let f = |r: f64| {
            let w = k.value(r);
            match dim {
                Dimension::One => 2.0 * w,
                Dimension::Two => 2.0 * std::f64::consts::PI * r * w,
                Dimension::Three => 4.0 * std::f64::consts::PI * r * r * w,
            }
        };
        let mut s = f(0.0) + f(rmax);
        for i in 1..n {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            s += w * f(i as f64 * dr);
        }
        s * dr / 3.0
    }

    /// Checks normalisation, compact support, and the derivative against a
    /// central finite difference of the value.
    pub fn check_kernel(k: &impl Kernel, dim: Dimension) {
        let total = integral(k, dim, 20_000);
        assert!((total - 1.0).abs() < 1e-9, "{dim:?}: ∫W = {total}");
        let rs = k.support_radius();
        assert_eq!(k.value(rs), 0.0);
        assert_eq!(k.value(1.5 * rs), 0.0);
        assert_eq!(k.derivative(rs * 1.01), 0.0);
        let step = 1e-6 * k.smoothing_length();
        for i in 1..200 {
            let r = rs * i as f64 / 200.0;
            let fd = (k.value(r + step) - k.value(r - step)) / (2.0 * step);
            let an = k.derivative(r);
            let scale = k.value(0.0) / k.smoothing_length();
            assert!(
                (fd - an).abs() < 1e-6 * scale,
                "{dim:?}: dW/dr at r = {r}: analytic {an}, finite difference {fd}"
            );
        }
        assert!(k.value(0.0) > 0.0 && k.derivative(0.0) <= 0.0);
    }
}
