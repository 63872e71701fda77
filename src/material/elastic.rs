//! Isotropic linear elasticity in plane strain or plane stress.

use super::Constitutive;
use crate::error::{require_poisson, require_positive, Result};
use crate::tensor::SymTensor2;
use serde::{Deserialize, Serialize};

/// Which 2D idealisation of a 3D body is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PlaneCondition {
    /// `ε_zz = 0`, `σ_zz = ν (σ_xx + σ_yy)`: a long body such as a dam
    /// monolith.
    Strain,
    /// `σ_zz = 0`: a thin plate loaded in its plane.
    Stress,
}

/// Elastic constants and density of an isotropic material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElasticMaterial {
    /// Young's modulus `E` (Pa).
    pub young_modulus: f64,
    /// Poisson's ratio `ν` (dimensionless), in `(-1, 0.5)`.
    pub poisson_ratio: f64,
    /// Reference density `ρ0` (kg/m³).
    pub density: f64,
}

impl ElasticMaterial {
    /// Checks `E > 0`, `ρ0 > 0` and `-1 < ν < 0.5`.
    pub fn validate(&self) -> Result<()> {
        require_positive("young_modulus", self.young_modulus)?;
        require_positive("density", self.density)?;
        require_poisson(self.poisson_ratio)?;
        Ok(())
    }

    /// Shear modulus `G = E / (2 (1 + ν))` (Pa).
    pub fn shear_modulus(&self) -> f64 {
        self.young_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Bulk modulus `K = E / (3 (1 - 2ν))` (Pa).
    pub fn bulk_modulus(&self) -> f64 {
        self.young_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))
    }

    /// Lamé's first parameter `λ = E ν / ((1 + ν)(1 - 2ν))` (Pa).
    pub fn lame_lambda(&self) -> f64 {
        let nu = self.poisson_ratio;
        self.young_modulus * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    }
}

/// Hooke's law `σ = C : ε` for an isotropic material in plane strain or
/// plane stress.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearElastic {
    material: ElasticMaterial,
    plane: PlaneCondition,
    lambda_plane: f64,
    shear: f64,
}

impl LinearElastic {
    /// Linear elasticity for `material` under `plane`.
    pub fn new(material: ElasticMaterial, plane: PlaneCondition) -> Result<Self> {
        material.validate()?;
        let nu = material.poisson_ratio;
        let g = material.shear_modulus();
        // In-plane λ: plane stress replaces λ by 2Gλ/(λ + 2G) = Eν/(1-ν²).
        let lambda_plane = match plane {
            PlaneCondition::Strain => material.lame_lambda(),
            PlaneCondition::Stress => material.young_modulus * nu / (1.0 - nu * nu),
        };
        Ok(Self {
            material,
            plane,
            lambda_plane,
            shear: g,
        })
    }

    /// Plane-strain linear elasticity.
    pub fn plane_strain(material: ElasticMaterial) -> Result<Self> {
        Self::new(material, PlaneCondition::Strain)
    }

    /// Plane-stress linear elasticity.
    pub fn plane_stress(material: ElasticMaterial) -> Result<Self> {
        Self::new(material, PlaneCondition::Stress)
    }

    /// The elastic constants.
    pub fn material(&self) -> &ElasticMaterial {
        &self.material
    }
}

impl Constitutive for LinearElastic {
    #[inline]
    fn stress(&self, e: &SymTensor2) -> SymTensor2 {
        let tr = e.xx + e.yy;
        let l = self.lambda_plane * tr;
        let g2 = 2.0 * self.shear;
        let zz = match self.plane {
            // In plane strain the in-plane λ is the 3D one.
            PlaneCondition::Strain => self.lambda_plane * tr,
            PlaneCondition::Stress => 0.0,
        };
        SymTensor2::new(l + g2 * e.xx, l + g2 * e.yy, g2 * e.xy, zz)
    }

    fn density(&self) -> f64 {
        self.material.density
    }

    fn shear_modulus(&self) -> f64 {
        self.shear
    }

    fn bulk_modulus(&self) -> f64 {
        self.material.bulk_modulus()
    }

    fn p_wave_modulus(&self) -> f64 {
        self.lambda_plane + 2.0 * self.shear
    }

    fn plane(&self) -> PlaneCondition {
        self.plane
    }

    #[inline(always)]
    fn in_plane_stress_x4(&self, strain: [[f64; 4]; 3]) -> [[f64; 4]; 3] {
        // `stress`'s in-plane part, term for term, for the four at once.
        let [xx, yy, xy] = strain;
        let g2 = 2.0 * self.shear;
        let mut s = [[0.0; 4]; 3];
        for l in 0..4 {
            let tr = xx[l] + yy[l];
            let lam = self.lambda_plane * tr;
            s[0][l] = lam + g2 * xx[l];
            s[1][l] = lam + g2 * yy[l];
            s[2][l] = g2 * xy[l];
        }
        s
    }

    fn full_strain(&self, e: &SymTensor2) -> SymTensor2 {
        let zz = match self.plane {
            PlaneCondition::Strain => 0.0,
            PlaneCondition::Stress => {
                let nu = self.material.poisson_ratio;
                -nu / (1.0 - nu) * (e.xx + e.yy)
            }
        };
        SymTensor2::new(e.xx, e.yy, e.xy, zz)
    }

    #[inline(always)]
    fn full_strain_x4(&self, strain: [[f64; 4]; 3]) -> [[f64; 4]; 4] {
        // `full_strain`, term for term, for the four at once.
        let [xx, yy, xy] = strain;
        let zz = match self.plane {
            PlaneCondition::Strain => [0.0; 4],
            PlaneCondition::Stress => {
                let nu = self.material.poisson_ratio;
                let c = -nu / (1.0 - nu);
                std::array::from_fn(|l| c * (xx[l] + yy[l]))
            }
        };
        [xx, yy, xy, zz]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn concrete() -> ElasticMaterial {
        ElasticMaterial {
            young_modulus: 31.03e9,
            poisson_ratio: 0.2,
            density: 2643.0,
        }
    }

    /// A model that keeps the trait's default `in_plane_stress_x4`.
    #[derive(Debug, Clone, Copy)]
    struct Plain(LinearElastic);

    impl Constitutive for Plain {
        fn stress(&self, e: &SymTensor2) -> SymTensor2 {
            self.0.stress(e)
        }
        fn density(&self) -> f64 {
            self.0.density()
        }
        fn shear_modulus(&self) -> f64 {
            self.0.shear_modulus()
        }
        fn bulk_modulus(&self) -> f64 {
            self.0.bulk_modulus()
        }
        fn p_wave_modulus(&self) -> f64 {
            self.0.p_wave_modulus()
        }
        fn plane(&self) -> PlaneCondition {
            self.0.plane()
        }
        fn full_strain(&self, e: &SymTensor2) -> SymTensor2 {
            self.0.full_strain(e)
        }
    }

    /// Calls `check` with both plane conditions' models and 1 000 sets of
    /// four random in-plane strains (`[xx, yy, xy]`, each over the four;
    /// up to ±2e-3) from `seed`.
    fn for_random_strains(seed: u64, mut check: impl FnMut(LinearElastic, [[f64; 4]; 3])) {
        let mut seed = seed;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 4e-3
        };
        for m in [
            LinearElastic::plane_strain(concrete()).unwrap(),
            LinearElastic::plane_stress(concrete()).unwrap(),
        ] {
            for _ in 0..1000 {
                check(m, std::array::from_fn(|_| std::array::from_fn(|_| next())));
            }
        }
    }

    #[test]
    fn four_stresses_at_once_are_the_single_ones_bit_for_bit() {
        for_random_strains(7, |m, e| {
            let four = m.in_plane_stress_x4(e);
            assert_eq!(four, Plain(m).in_plane_stress_x4(e));
            for l in 0..4 {
                let s = m.stress(&SymTensor2::new(e[0][l], e[1][l], e[2][l], 0.0));
                let bits = |v: [f64; 3]| v.map(f64::to_bits);
                assert_eq!(
                    bits([four[0][l], four[1][l], four[2][l]]),
                    bits([s.xx, s.yy, s.xy])
                );
            }
        });
    }

    #[test]
    fn four_full_strains_at_once_are_the_single_ones_bit_for_bit() {
        for_random_strains(11, |m, e| {
            let four = m.full_strain_x4(e);
            assert_eq!(four, Plain(m).full_strain_x4(e));
            for l in 0..4 {
                let f = m.full_strain(&SymTensor2::new(e[0][l], e[1][l], e[2][l], 0.0));
                let bits = |v: [f64; 4]| v.map(f64::to_bits);
                assert_eq!(
                    bits([four[0][l], four[1][l], four[2][l], four[3][l]]),
                    bits([f.xx, f.yy, f.xy, f.zz])
                );
            }
        });
        // Plane stress has a strain out of the plane; plane strain none.
        let e = [[1e-4; 4], [-3e-5; 4], [2e-5; 4]];
        let stress = LinearElastic::plane_stress(concrete()).unwrap();
        assert_relative_eq!(
            stress.full_strain_x4(e)[3][2],
            -0.25 * 7e-5,
            max_relative = 1e-12
        );
        let strain = LinearElastic::plane_strain(concrete()).unwrap();
        assert_eq!(strain.full_strain_x4(e)[3], [0.0; 4]);
    }

    #[test]
    fn plane_strain_has_sigma_zz_nu_times_in_plane_sum() {
        let m = LinearElastic::plane_strain(concrete()).unwrap();
        let s = m.stress(&SymTensor2::new(1e-4, -3e-5, 2e-5, 0.0));
        assert_relative_eq!(s.zz, 0.2 * (s.xx + s.yy), max_relative = 1e-12);
        assert_relative_eq!(s.xy, 2.0 * m.shear_modulus() * 2e-5, max_relative = 1e-12);
    }

    #[test]
    fn plane_stress_uniaxial_stress_gives_e_times_strain() {
        let m = LinearElastic::plane_stress(concrete()).unwrap();
        let (e, nu) = (31.03e9, 0.2);
        // Uniaxial stress: ε_yy = -ν ε_xx.
        let s = m.stress(&SymTensor2::new(1e-4, -nu * 1e-4, 0.0, 0.0));
        assert_relative_eq!(s.xx, e * 1e-4, max_relative = 1e-12);
        assert!(s.yy.abs() < 1e-6 * s.xx);
        assert_eq!(s.zz, 0.0);
        let full = m.full_strain(&SymTensor2::new(1e-4, -nu * 1e-4, 0.0, 0.0));
        assert_relative_eq!(full.zz, -nu * 1e-4, max_relative = 1e-12);
    }

    #[test]
    fn koyna_wave_speed_matches_physics_notes() {
        // docs/validation.md, "The Koyna dam": c_p ≈ 3.61 km/s for the Koyna concrete.
        let m = LinearElastic::plane_strain(concrete()).unwrap();
        assert_relative_eq!(m.p_wave_speed(), 3612.0, max_relative = 1e-3);
    }

    #[test]
    fn energy_density_of_uniaxial_strain() {
        let m = LinearElastic::plane_strain(concrete()).unwrap();
        let e = SymTensor2::new(1e-4, 0.0, 0.0, 0.0);
        assert_relative_eq!(
            m.energy_density(&e),
            0.5 * m.p_wave_modulus() * 1e-8,
            max_relative = 1e-12
        );
    }

    #[test]
    fn invalid_constants_are_refused() {
        for nu in [0.5, -1.0, f64::NAN] {
            let mut c = concrete();
            c.poisson_ratio = nu;
            assert!(LinearElastic::plane_strain(c).is_err());
        }
        let mut c = concrete();
        c.young_modulus = 0.0;
        assert!(LinearElastic::plane_strain(c).is_err());
    }
}
