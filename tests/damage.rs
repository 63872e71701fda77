//! Damage laws against the seed paper's eq. (7), crack-band theory and
//! docs/physics.md §5; the elastic path is untouched by the damage machinery.

use sph_fracture::damage::{
    DamageHistory, DamageLaw, FractureMaterial, Kurumatani, NoDamage, Oliver, D_MAX,
};
use sph_fracture::scenes::pull_bar;
use sph_fracture::tensor::SymTensor2;
use sph_fracture::Error;

fn concrete() -> FractureMaterial {
    FractureMaterial::koyna_concrete()
}

fn uniaxial(sigma: f64) -> SymTensor2 {
    let m = concrete();
    let e = sigma / m.young_modulus;
    SymTensor2::new(e, -m.poisson_ratio * e, 0.0, -m.poisson_ratio * e)
}

#[test]
fn kurumatani_equals_seed_equation_7() {
    let m = concrete();
    let h = 0.5;
    let law = Kurumatani::new(m).unwrap().with_band_width(h).unwrap();
    let k0 = m.tensile_strength / m.young_modulus;
    assert!((k0 - 1.028e-4).abs() < 1e-6, "seed's ε0 ≈ 1e-4: {k0}");
    for n in 0..=400 {
        let kappa = k0 * (0.5 + n as f64 * 0.05);
        let expected = if kappa <= k0 {
            0.0
        } else {
            (1.0 - (k0 / kappa)
                * (-(m.young_modulus * k0 * h / m.fracture_energy) * (kappa - k0)).exp())
            .min(D_MAX)
        };
        assert!((law.damage(kappa) - expected).abs() <= 1e-12, "κ = {kappa}");
    }
    assert_eq!(law.damage(k0), 0.0);
    assert_eq!(law.damage(1.0), D_MAX);
    assert!(
        (law.energy_ratio(h) - 1.82).abs() < 0.005,
        "{}",
        law.energy_ratio(h)
    );
}

#[test]
fn oliver_formula_and_snap_back_refusal() {
    let m = concrete();
    let lch = m.characteristic_length();
    assert!((lch - 0.305).abs() < 1e-3, "ℓ_ch = {lch}");
    let h = 0.25;
    let law = Oliver::new(m).unwrap().with_band_width(h).unwrap();
    let k0 = m.threshold();
    let a = 1.0 / (m.young_modulus * m.fracture_energy / (h * m.tensile_strength.powi(2)) - 0.5);
    for n in 1..200 {
        let kappa = k0 * (1.0 + n as f64 * 0.1);
        let expected = (1.0 - (k0 / kappa) * (a * (1.0 - kappa / k0)).exp()).min(D_MAX);
        assert!((law.damage(kappa) - expected).abs() <= 1e-12);
    }
    // h = 0.5 m is under 2 ℓ_ch = 0.61 m: allowed; 0.7 m snaps back.
    assert!(Oliver::new(m).unwrap().with_band_width(0.5).is_ok());
    let e = Oliver::new(m).unwrap().with_band_width(0.7).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::IncompatibleParts(_)));
    assert!(msg.contains("0.7") && msg.contains("0.61"), "{msg}");
    assert!(
        msg.contains("refine the spacing") && msg.contains("lower the tensile strength"),
        "{msg}"
    );
}

#[test]
fn equivalent_strain_of_uniaxial_tension_and_compression() {
    let m = concrete();
    let law = Kurumatani::new(m).unwrap().with_band_width(0.5).unwrap();
    let s = 2.0e6;
    let t = law.equivalent_strain(&uniaxial(s));
    let c = law.equivalent_strain(&uniaxial(-s));
    assert!((t - s / m.young_modulus).abs() < 1e-9 * t);
    assert!((c - s / (m.strength_ratio() * m.young_modulus)).abs() < 1e-9 * c);
    assert_eq!(NoDamage.equivalent_strain(&uniaxial(s)), 0.0);
}

#[test]
fn no_healing_on_unloading() {
    let m = concrete();
    let law = Kurumatani::new(m).unwrap().with_band_width(0.5).unwrap();
    let mut h = DamageHistory::new(1, law.threshold());
    let e = m.young_modulus;
    let d1 = h.update(&law, 0, &uniaxial(3.0 * m.tensile_strength), 0.0, 0.0, 1.0);
    assert!(d1 > 0.0);
    let kappa = h.kappa[0];
    for s in [1.0e6, 0.0, -5.0e6, 2.0e6] {
        let d = h.update(&law, 0, &uniaxial(s), 0.0, 0.5 * s * s / e, 1.0);
        assert_eq!(d, d1, "damage changed on unloading to {s} Pa");
        assert_eq!(h.kappa[0], kappa);
    }
}

#[test]
fn fracture_energy_of_a_bar_follows_crack_band_theory() {
    let m = concrete();
    let lch = m.characteristic_length();
    // A 10 m bar: N = 20, 40, 80 give dx = 0.5 m (the seed's), 0.25 m and
    // 0.125 m.
    for n in [20, 40, 80] {
        let k = pull_bar(m, Kurumatani::new, n, 10.0, None).unwrap();
        let o = pull_bar(m, Oliver::new, n, 10.0, None).unwrap();
        let theory = 1.0 + k.band_width / (2.0 * lch);
        println!(
            "bar N = {n} (dx = {} m): Kurumatani {:.4} (theory {theory:.4}), Oliver {:.4} (theory 1)",
            k.band_width, k.ratio, o.ratio
        );
        assert!(
            (k.ratio / theory - 1.0).abs() < 0.05,
            "Kurumatani N={n}: {} vs {theory}",
            k.ratio
        );
        assert!((o.ratio - 1.0).abs() < 0.05, "Oliver N={n}: {}", o.ratio);
        assert!((k.peak_stress / (0.99 * m.tensile_strength) - 1.0).abs() < 1e-3);
    }
    // Without regularisation (the band width frozen at 0.5 m) the
    // dissipation falls as 1/N.
    let r20 = pull_bar(m, Oliver::new, 20, 10.0, Some(0.5)).unwrap().ratio;
    let r80 = pull_bar(m, Oliver::new, 80, 10.0, Some(0.5)).unwrap().ratio;
    println!("unregularised Oliver: N = 20 {r20:.3}, N = 80 {r80:.3}");
    assert!((r20 / r80 - 4.0).abs() < 0.1, "{r20} / {r80}");
}
