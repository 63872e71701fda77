//! The predicted stable step (docs/physics.md §7) against where leapfrog really
//! fails, for every formulation, without and with stiffness damping: safe
//! at 0.9 times the prediction, unstable at twice it.

use sph_fracture::formulation::{FormulationSpec, TotalLagrangian, UpdatedLagrangian};
use sph_fracture::scenes::StabilityProbe;

fn check<Fs: FormulationSpec>(name: &str, spec: Fs, h_ratio: f64) {
    let probe = StabilityProbe::rock_block(h_ratio);
    let omega = probe.predicted(spec.clone(), 0.0).unwrap().omega_max;
    // No damping, and stiffness damping with ζ = 0.5 at ω_max.
    for zeta in [0.0, 0.5] {
        let beta = 2.0 * zeta / omega;
        let safe = probe.trial(spec.clone(), beta, 0.9).unwrap();
        let over = probe.trial(spec.clone(), beta, 2.0).unwrap();
        println!(
            "{name}, zeta {zeta}: limit {:.3e} s ({}), stable at 0.9x: {}, at 2x: {}",
            safe.limit.limit, safe.limit.governing, safe.stable, over.stable
        );
        assert!(
            safe.stable,
            "{name} (zeta {zeta}) unstable at 0.9x the predicted limit"
        );
        assert!(
            !over.stable,
            "{name} (zeta {zeta}) still stable at 2x: over-cautious"
        );
    }
}

#[test]
fn predicted_limit_is_safe_and_not_over_cautious_total_lagrangian() {
    check(
        "total-Lagrangian",
        TotalLagrangian::st_venant_kirchhoff(),
        1.3,
    );
}

#[test]
fn predicted_limit_is_safe_and_not_over_cautious_updated_lagrangian_seed() {
    check("updated-Lagrangian (seed)", UpdatedLagrangian::seed(), 0.9);
}

#[test]
fn predicted_limit_is_safe_and_not_over_cautious_updated_lagrangian_gray() {
    check(
        "updated-Lagrangian (artificial stress)",
        UpdatedLagrangian::gray(),
        1.3,
    );
}

#[test]
fn predicted_limit_is_safe_and_not_over_cautious_updated_lagrangian_corrected() {
    check(
        "updated-Lagrangian (kernel correction)",
        UpdatedLagrangian::gray().with_kernel_correction(),
        1.3,
    );
}

#[test]
fn bisection_finds_the_edge_between_the_bracket() {
    let probe = StabilityProbe::rock_block(1.3);
    let spec = TotalLagrangian::st_venant_kirchhoff();
    let c = probe
        .critical_factor(spec.clone(), 0.0, 0.5, 3.0, 0.01)
        .unwrap();
    println!("total-Lagrangian: largest stable step {c:.3} x the predicted limit");
    assert!((0.9..2.0).contains(&c), "critical factor {c}");
    assert!(probe.trial(spec.clone(), 0.0, c).unwrap().stable);
    assert!(!probe.trial(spec.clone(), 0.0, c * 1.02).unwrap().stable);
    // A bracket that does not bracket is refused.
    assert!(probe.critical_factor(spec, 0.0, 2.5, 3.0, 0.01).is_err());
}
