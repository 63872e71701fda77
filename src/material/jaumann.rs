//! Objective (Jaumann) rates for tensors carried by rotating material.

use crate::tensor::SymTensor2;
use glam::DMat2;

/// In-plane spin `ω = ½ (∂v_x/∂y - ∂v_y/∂x)` (1/s) of a velocity gradient
/// `L = ∇v` with `L[col][row]`, i.e. `L.col(j).row(i) = ∂v_i/∂x_j`.
#[inline]
pub fn spin_rate(grad_v: &DMat2) -> f64 {
    0.5 * (grad_v.y_axis.x - grad_v.x_axis.y)
}

/// Rate of a tensor `A` carried by material spinning at `ω` (1/s), the
/// Jaumann terms `A Ωᵀ + Ω A` with `Ω = [[0, ω], [-ω, 0]]`. The `zz`
/// component does not rotate.
#[inline]
pub fn jaumann_rate(a: &SymTensor2, omega: f64) -> SymTensor2 {
    // Ω A + A Ωᵀ with Ω = [[0, ω], [-ω, 0]]:
    // xx: 2ω a_xy, yy: -2ω a_xy, xy: ω (a_yy - a_xx).
    SymTensor2::new(
        2.0 * omega * a.xy,
        -2.0 * omega * a.xy,
        omega * (a.yy - a.xx),
        0.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn rigid_rotation_rotates_stress() {
        // Integrate dA/dt = Jaumann(A) for a rigid spin: A rotates with the
        // body, so its principal values are preserved.
        let omega = 0.7;
        let mut a = SymTensor2::new(3.0, 1.0, 0.0, 0.5);
        let dt = 1e-5;
        let steps = 100_000; // total rotation 0.7 rad
        for _ in 0..steps {
            // Midpoint rule.
            let half = a + jaumann_rate(&a, omega) * (0.5 * dt);
            a += jaumann_rate(&half, omega) * dt;
        }
        let p = a.principal();
        assert!((p.max - 3.0).abs() < 1e-8 && (p.min - 1.0).abs() < 1e-8);
        assert_eq!(a.zz, 0.5);
        // Velocity field v = ω × x for Ω as defined: v = (ω y, -ω x).
        let grad = DMat2::from_cols(DVec2::new(0.0, -omega), DVec2::new(omega, 0.0));
        assert!((spin_rate(&grad) - omega).abs() < 1e-15);
        // The principal direction turned by -ω t (clockwise for ω > 0).
        assert!((p.angle + 0.7).abs() < 1e-6, "angle {}", p.angle);
    }
}
