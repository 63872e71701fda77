//! Lattice moments of the kernels (docs/validation.md, "Cases with known answers").
//!
//! For an interior particle of a square lattice of spacing `dx`, with
//! `V = dx²` and `x_ji = x_j - x_i`:
//!
//! - zeroth moment `Σ_j V W_ij` (the particle itself included) should be 1;
//! - gradient sum `Σ_j V ∇_i W_ij` should be 0 (exactly, by symmetry);
//! - first moment `Σ_j V x_ji ⊗ ∇_i W_ij` should be the identity.
//!
//! Measured (and asserted below) for the cubic spline:
//!
//! | h / dx | neighbours | `Σ V W - 1` | first moment `- I` |
//! |---|---|---|---|
//! | 1.3 | 20 | -5.3e-5 | +1.05e-2 |
//! | 0.9 (the seed's 0.45 m on 0.5 m) | 8 | -1.1e-4 | -1.76e-2 |
//!
//! So on a perfect interior lattice the seed's tight neighbourhood is only
//! about 1.8 % off in the first moment (the factor that scales every stress
//! divergence), not far worse than `h = 1.3 dx`; its trouble lies elsewhere
//! (free surfaces, disorder, stability), and kernel-gradient correction
//! removes the interior error to round-off for both.

use glam::{DMat2, DVec2};
use sph_fracture::kernel::{CubicSpline, Dimension, Kernel, WendlandC2};

struct Moments {
    zeroth: f64,
    gradient: DVec2,
    first: DMat2,
}

fn lattice_moments(k: &impl Kernel, dx: f64) -> Moments {
    let reach = (k.support_radius() / dx).ceil() as i64 + 1;
    let v = dx * dx;
    let mut m = Moments {
        zeroth: 0.0,
        gradient: DVec2::ZERO,
        first: DMat2::ZERO,
    };
    for j in -reach..=reach {
        for i in -reach..=reach {
            let x_ji = DVec2::new(i as f64, j as f64) * dx;
            let x_ij = -x_ji;
            let r = x_ij.length();
            m.zeroth += v * k.value(r);
            let g = k.gradient(x_ij);
            m.gradient += v * g;
            m.first += DMat2::from_cols(x_ji * g.x, x_ji * g.y) * v;
        }
    }
    m
}

fn first_moment_error(m: &DMat2) -> f64 {
    (*m - DMat2::IDENTITY)
        .to_cols_array()
        .iter()
        .fold(0.0_f64, |a, b| a.max(b.abs()))
}

#[test]
fn cubic_spline_moments_at_h_1_3_dx() {
    for dx in [0.5, 1e-3] {
        let k = CubicSpline::new(1.3 * dx, Dimension::Two).unwrap();
        let m = lattice_moments(&k, dx);
        let e1 = first_moment_error(&m.first);
        println!(
            "cubic h=1.3dx: ΣVW-1 = {:.3e}, first moment error {:.3e}",
            m.zeroth - 1.0,
            e1
        );
        assert!((m.zeroth - 1.0 + 5.3e-5).abs() < 1e-6, "ΣVW = {}", m.zeroth);
        assert!(m.gradient.length() * k.smoothing_length() < 1e-12);
        // The first moment is isotropic and 1.05 % high.
        assert!((m.first.x_axis.x - 1.0105).abs() < 1e-4, "{:?}", m.first);
        assert!((m.first.y_axis.y - m.first.x_axis.x).abs() < 1e-12);
        assert!(m.first.x_axis.y.abs() < 1e-12);
        assert!((e1 - 1.05e-2).abs() < 1e-4);
    }
}

/// Closed form of the lattice sums for `h = 0.9 dx`: support `1.8 dx` holds
/// the 4 edge neighbours at `dx` and the 4 diagonal ones at `√2 dx`.
#[test]
fn cubic_spline_moments_at_seed_neighbourhood_match_closed_form() {
    let dx = 0.5;
    let h = 0.45;
    let k = CubicSpline::new(h, Dimension::Two).unwrap();
    let m = lattice_moments(&k, dx);

    let alpha = 10.0 / (7.0 * std::f64::consts::PI * h * h);
    let w = |q: f64| alpha * 0.25 * (2.0 - q).powi(3); // 1 <= q < 2
    let dw = |q: f64| -alpha * 0.75 * (2.0 - q).powi(2) / h;
    let (q1, q2) = (dx / h, 2f64.sqrt() * dx / h);
    let zeroth = dx * dx * (alpha + 4.0 * w(q1) + 4.0 * w(q2));
    // Diagonal of the first moment: Σ V x² (-W'(r)/r); edge pairs contribute
    // 2 dx² on each axis, diagonal pairs 4 dx² on each axis.
    let first = dx * dx * (2.0 * dx * dx * (-dw(q1)) / dx + 4.0 * dx * dx * (-dw(q2)) / (q2 * h));
    assert!(
        (m.zeroth - zeroth).abs() < 1e-12,
        "{} vs closed form {}",
        m.zeroth,
        zeroth
    );
    assert!((m.first.x_axis.x - first).abs() < 1e-12);
    assert!((m.first.y_axis.y - first).abs() < 1e-12);
    assert!(m.first.x_axis.y.abs() < 1e-12 && m.first.y_axis.x.abs() < 1e-12);
    assert!(m.gradient.length() < 1e-12);

    println!(
        "cubic h=0.9dx: ΣVW = {:.4}, first moment diagonal = {:.4}",
        m.zeroth, first
    );
    // Documented deficit: the zeroth moment is 1.1e-4 low, and the first
    // moment, which scales every stress divergence, is 1.76 % low: an
    // uncorrected scheme on this neighbourhood under-predicts the interior
    // elastic force by that much (stiffness 1.8 % low, frequencies 0.9 %).
    assert!(
        (m.zeroth - 1.0 + 1.065e-4).abs() < 1e-6,
        "ΣVW = {}",
        m.zeroth
    );
    assert!((first - 0.9824).abs() < 1e-4, "first moment = {first}");
}

#[test]
fn corrected_first_moment_is_identity_to_round_off() {
    for ratio in [0.9, 1.3] {
        let dx = 0.5;
        let k = CubicSpline::new(ratio * dx, Dimension::Two).unwrap();
        let m = lattice_moments(&k, dx);
        let l = m.first.inverse();
        // Σ V x_ji ⊗ (L ∇W) = M Lᵀ; with M symmetric this is I.
        let corrected = m.first * l.transpose();
        assert!(first_moment_error(&corrected) < 1e-13);
    }
}

#[test]
fn wendland_moments_need_a_wider_kernel() {
    let dx = 1.0;
    let wide = lattice_moments(&WendlandC2::new(2.0 * dx, Dimension::Two).unwrap(), dx);
    let narrow = lattice_moments(&WendlandC2::new(1.3 * dx, Dimension::Two).unwrap(), dx);
    println!(
        "Wendland: h=2dx ΣVW-1 = {:.3e}, h=1.3dx ΣVW-1 = {:.3e}",
        wide.zeroth - 1.0,
        narrow.zeroth - 1.0
    );
    assert!((wide.zeroth - 1.0).abs() < 2e-3);
    assert!(first_moment_error(&wide.first) < 2e-3);
    assert!((narrow.zeroth - 1.0).abs() > (wide.zeroth - 1.0).abs());
}
