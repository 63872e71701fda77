//! The updated-Lagrangian pair sums: the momentum equation (stress,
//! viscosity, artificial stress) and the rates (velocity gradient,
//! continuity, XSPH), row by row and in lanes, and the damage update.

use super::*;

impl<
        K: Kernel,
        C: Constitutive,
        S: NeighbourSearch,
        D: DamageLaw,
        E: EquationOfState,
        BS: BondStore,
    > UpdatedLagrangianSolver<K, C, S, D, E, BS>
{
    /// Whether the force pass sums each row in four interleaved partial
    /// sums ([`Self::force_row`]): without kernel correction and the energy
    /// equation.
    pub(super) fn force_in_lanes(&self) -> bool {
        !self.opts.kernel_correction && !self.opts.energy_equation
    }

    /// Whether every array the lane groups read without bounds checks has
    /// the length of the neighbour list's particle count, below which all
    /// its indices lie (each list is checked by `lanes::check_list` when
    /// searched).
    #[inline]
    pub(super) fn lanes_fit(&self, p: &Particles) -> bool {
        let n = self.neighbours.len();
        [
            p.position.len(),
            p.velocity.len(),
            p.density.len(),
            p.mass.len(),
            self.stress_total.len(),
            self.art.len(),
            self.volume.len(),
        ]
        .iter()
        .all(|&len| len == n)
    }

    /// Pair `c = (i, j)`'s viscosity `Π_ij` (0 without) and its pair term
    /// `force - Π_ij ∇W + f^n (R_i + R_j) ∇W` for the stress part `force`
    /// of the term (the unit of `σ/ρ²` times 1/m). With `FUSED`, each
    /// product that is added is rounded with the sum ([`mul_add`]), as the
    /// lane passes compute it.
    #[inline(always)]
    pub(super) fn viscous_and_artificial<const FUSED: bool>(
        &self,
        p: &Particles,
        (i, j, c): (usize, usize, usize),
        force: DVec2,
    ) -> (f64, DVec2) {
        let g = self.pair_grad[c];
        let mut pi = 0.0;
        if let Some(av) = self.opts.viscosity {
            let rho_bar = 0.5 * (p.density[i] + p.density[j]);
            let (v_ij, x_ij) = (p.velocity[i] - p.velocity[j], p.position[i] - p.position[j]);
            pi = if FUSED {
                av.pi_fused(v_ij, x_ij, self.h, self.c0, rho_bar)
            } else {
                av.pi(v_ij, x_ij, self.h, self.c0, rho_bar)
            };
        }
        let mut t = DVec2::new(
            mul_add::<FUSED>(-g.x, pi, force.x),
            mul_add::<FUSED>(-g.y, pi, force.y),
        );
        if let Some(asr) = self.opts.artificial_stress {
            let f = asr.pair_factor(self.pair_w[c], self.inv_w_dx);
            let r = dot_vec::<FUSED>(&(self.art[i] + self.art[j]), g);
            t = DVec2::new(mul_add::<FUSED>(r.x, f, t.x), mul_add::<FUSED>(r.y, f, t.y));
        }
        (pi, t)
    }

    /// Adds pair `c` of row `i`'s share of the acceleration (m/s²),
    /// `m_j f_ij (σ_i/ρ_i² + σ_j/ρ_j² - Π_ij + f^n (R_i + R_j)) ∇_i W_ij`,
    /// without kernel correction, to `sum`, with fused multiply–adds as
    /// [`Self::force_groups`] computes it.
    #[inline(always)]
    pub(super) fn add_force_term(&self, p: &Particles, i: usize, c: usize, sum: &mut DVec2) {
        let j = self.neighbours.indices[c] as usize;
        let g = self.pair_grad[c];
        let force =
            dot_vec::<true>(&self.stress_total[i], g) + dot_vec::<true>(&self.stress_total[j], g);
        let (_, t) = self.viscous_and_artificial::<true>(p, (i, j, c), force);
        let mw = p.mass[j] * self.weight(c);
        *sum = DVec2::new(t.x.mul_add(mw, sum.x), t.y.mul_add(mw, sum.y));
    }

    /// Row `i`'s pair sum as four partial sums, pair `k` of the row into
    /// sum `k mod 4`, then `(s0 + s1) + (s2 + s3)`; with `wide` (AVX2) the
    /// full groups of four pairs run one pair per lane, with the same
    /// operations in the same order, so both give the same bits.
    #[inline(always)]
    pub(super) fn force_row(&self, p: &Particles, i: usize, wide: bool) -> DVec2 {
        let Range { start, end } = self.row(i);
        let mut first = start;
        let mut sums = [DVec2::ZERO; 4];
        #[cfg(target_arch = "x86_64")]
        if wide {
            first = start + (end - start) / 4 * 4;
            sums = self.force_groups(p, i, start..first);
        }
        let _ = wide;
        for (k, c) in (first..end).enumerate() {
            self.add_force_term(p, i, c, &mut sums[k % 4]);
        }
        let a = (sums[0] + sums[1]) + (sums[2] + sums[3]);
        match &self.springs {
            Some(springs) => {
                a + closure_acceleration(
                    springs,
                    i,
                    &p.position,
                    p.mass[i],
                    self.material.p_wave_modulus(),
                    self.dx,
                )
            }
            None => a,
        }
    }

    /// [`Self::add_force_term`] summed over `pairs` of row `i`, a whole number
    /// of groups of four, pair `4g + l` into lane `l`: the same operations
    /// in the same order, one pair per lane. AVX2 only, and only where
    /// [`Self::lanes_fit`] holds: the neighbours' data are read without
    /// bounds checks.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(super) fn force_groups(
        &self,
        p: &Particles,
        i: usize,
        pairs: std::ops::Range<usize>,
    ) -> [DVec2; 4] {
        use crate::simd::{F64x4, Vec2x4};
        let nl = &self.neighbours;
        let splat = F64x4::splat;
        let (xi, vi, rho_i) = (p.position[i], p.velocity[i], p.density[i]);
        let (si, ri) = (self.stress_total[i], self.art[i]);
        let (sxx, syy, sxy) = (splat(si.xx), splat(si.yy), splat(si.xy));
        let (rxx, ryy, rxy) = (splat(ri.xx), splat(ri.yy), splat(ri.xy));
        let (xix, xiy, vix, viy) = (splat(xi.x), splat(xi.y), splat(vi.x), splat(vi.y));
        let rho_i = splat(rho_i);
        let h = self.h;
        let hh = splat(0.01 * h * h);
        let (h, half) = (splat(h), splat(0.5));
        let visc = self.opts.viscosity;
        let (alpha_c, beta) = visc.map_or((splat(0.0), splat(0.0)), |av| {
            (splat(av.alpha * self.c0), splat(av.beta))
        });
        let asr = self.opts.artificial_stress;
        let inv_w_dx = splat(self.inv_w_dx);
        /// Lanes `f(j[0]), …, f(j[3])`.
        #[inline(always)]
        fn lanes_at(j: [usize; 4], f: impl Fn(usize) -> f64) -> F64x4 {
            F64x4::from_fn(|l| f(j[l]))
        }
        let (mut ax, mut ay) = (F64x4::zero(), F64x4::zero());
        for c in pairs.step_by(4) {
            let j: [usize; 4] = std::array::from_fn(|l| nl.indices[c + l] as usize);
            // Per-particle data at the neighbours, read unchecked.
            // SAFETY: every index of the list is below its particle count
            // (`check_list` at each search), which is the length of every
            // array read here (`lanes_fit`, checked by the caller).
            let (st, art) = (&self.stress_total, &self.art);
            let get = |v: &[SymTensor2], k: usize| unsafe { *v.get_unchecked(k) };
            // SAFETY: as above.
            let scalar = |v: &[f64]| unsafe { F64x4::gather_unchecked(v, j) };
            let g = Vec2x4::load(&self.pair_grad[c..c + 4]);
            let sjxx = lanes_at(j, |k| get(st, k).xx);
            let sjyy = lanes_at(j, |k| get(st, k).yy);
            let sjxy = lanes_at(j, |k| get(st, k).xy);
            let fx = sxy.mul_add(g.y, sxx * g.x) + sjxy.mul_add(g.y, sjxx * g.x);
            let fy = syy.mul_add(g.y, sxy * g.x) + sjyy.mul_add(g.y, sjxy * g.x);
            let mut pi = F64x4::zero();
            if visc.is_some() {
                // SAFETY: as above.
                let (xj, vj) = unsafe {
                    (
                        Vec2x4::gather_unchecked(&p.position, j),
                        Vec2x4::gather_unchecked(&p.velocity, j),
                    )
                };
                let rho_j = scalar(&p.density);
                let (x, y) = (xix - xj.x, xiy - xj.y);
                let (u, v) = (vix - vj.x, viy - vj.y);
                let rho_bar = half * (rho_i + rho_j);
                // ArtificialViscosity::pi_fused, term for term.
                let vx = u.mul_add(x, v * y);
                let q = x.mul_add(x, y * y) + hh;
                let hv = h * vx;
                let num = hv * beta.mul_sub(hv, alpha_c * q);
                pi = vx.zero_where_non_negative(num / (q * q * rho_bar));
            }
            let mut tx = g.x.neg_mul_add(pi, fx);
            let mut ty = g.y.neg_mul_add(pi, fy);
            if let Some(asr) = asr {
                let f = if asr.exponent == 4 {
                    // ArtificialStress::pair_factor, term for term.
                    let f = F64x4::load(&self.pair_w[c..c + 4]) * inv_w_dx;
                    let f2 = f * f;
                    f2 * f2
                } else {
                    F64x4::from_fn(|l| asr.pair_factor(self.pair_w[c + l], self.inv_w_dx))
                };
                let qxx = rxx + lanes_at(j, |k| get(art, k).xx);
                let qyy = ryy + lanes_at(j, |k| get(art, k).yy);
                let qxy = rxy + lanes_at(j, |k| get(art, k).xy);
                tx = qxy.mul_add(g.y, qxx * g.x).mul_add(f, tx);
                ty = qyy.mul_add(g.y, qxy * g.x).mul_add(f, ty);
            }
            let mj = scalar(&p.mass);
            let mjw = match &self.springs {
                Some(s) => mj * F64x4::from_fn(|l| s.factor(c + l)),
                None => mj,
            };
            ax = tx.mul_add(mjw, ax);
            ay = ty.mul_add(mjw, ay);
        }
        let (x, y) = (ax.to_array(), ay.to_array());
        std::array::from_fn(|l| DVec2::new(x[l], y[l]))
    }

    /// Velocity gradient `Σ_j V_j f_ij (v_j - v_i) ⊗ L_i ∇_i W_ij`, density
    /// rate `-Σ_j m_j f_ij (v_j - v_i) · ∇_i W_ij` and the XSPH sum
    /// `Σ_j m_j / ρ̄_ij W_ij (v_j - v_i)` (zero without XSPH) of row `i`.
    /// Without kernel correction each is summed as four partial sums, like
    /// [`Self::force_row`], in AVX2 lanes with `wide`.
    #[inline(always)]
    pub(super) fn rate_sums(
        &self,
        p: &Particles,
        i: usize,
        row: RowPairs<'_>,
        wide: bool,
    ) -> (DMat2, f64, DVec2) {
        let len = row.idx.len();
        if self.opts.kernel_correction {
            let mut sums = RateSums::default();
            for k in 0..len {
                self.add_rate_term::<false>(p, i, &row, k, &mut sums);
            }
            return (sums.grad, sums.drho, sums.xsph);
        }
        let mut first = 0;
        let mut sums = [RateSums::default(); 4];
        #[cfg(target_arch = "x86_64")]
        if wide {
            first = len / 4 * 4;
            sums = self.rate_groups(p, i, &row, first);
        }
        let _ = wide;
        for k in first..len {
            self.add_rate_term::<true>(p, i, &row, k, &mut sums[k % 4]);
        }
        let [a, b, c, d] = sums;
        (
            (a.grad + b.grad) + (c.grad + d.grad),
            (a.drho + b.drho) + (c.drho + d.drho),
            (a.xsph + b.xsph) + (c.xsph + d.xsph),
        )
    }

    /// Adds pair `k` of row `i` (`row`) to the rate sums `s`; with
    /// `FUSED`, each product that is added is rounded with the sum
    /// ([`mul_add`]), as [`Self::rate_groups`] computes it.
    #[inline(always)]
    pub(super) fn add_rate_term<const FUSED: bool>(
        &self,
        p: &Particles,
        i: usize,
        row: &RowPairs<'_>,
        k: usize,
        s: &mut RateSums,
    ) {
        let j = row.idx[k] as usize;
        let gw = row.grad[k];
        let v = p.velocity[j] - p.velocity[i];
        let w = self.weight(row.first + k);
        // outer(v, g) (V_j w), entry by entry, added to the sum.
        let g = self.corrected(self.correction[i], gw);
        let vw = self.volume[j] * w;
        let (m, fma) = (&mut s.grad, mul_add::<FUSED>);
        m.x_axis = DVec2::new(
            fma(v.x * g.x, vw, m.x_axis.x),
            fma(v.y * g.x, vw, m.x_axis.y),
        );
        m.y_axis = DVec2::new(
            fma(v.x * g.y, vw, m.y_axis.x),
            fma(v.y * g.y, vw, m.y_axis.y),
        );
        let v_dot_g = fma(v.y, gw.y, v.x * gw.x);
        s.drho = fma(-(p.mass[j] * w), v_dot_g, s.drho);
        if self.opts.xsph.is_some() {
            let rho_bar = 0.5 * (p.density[i] + p.density[j]);
            let kw = p.mass[j] / rho_bar * row.w[k];
            s.xsph = DVec2::new(fma(v.x, kw, s.xsph.x), fma(v.y, kw, s.xsph.y));
        }
    }

    /// [`Self::add_rate_term`] over the first `groups` pairs of row `i`
    /// (`row`, no kernel correction), a whole number of groups of four,
    /// pair `4g + l` into lane `l`. AVX2 only.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(super) fn rate_groups(
        &self,
        p: &Particles,
        i: usize,
        row: &RowPairs<'_>,
        groups: usize,
    ) -> [RateSums; 4] {
        use crate::simd::{F64x4, Vec2x4};
        let splat = F64x4::splat;
        let (vi, rho_i) = (p.velocity[i], p.density[i]);
        let (vix, viy, rho_i, half) = (splat(vi.x), splat(vi.y), splat(rho_i), splat(0.5));
        let xsph = self.opts.xsph.is_some();
        let z = F64x4::zero();
        let (mut gxx, mut gyx, mut gxy, mut gyy) = (z, z, z, z);
        let (mut d, mut sx, mut sy) = (z, z, z);
        for k in (0..groups).step_by(4) {
            let j: [usize; 4] = std::array::from_fn(|l| row.idx[k + l] as usize);
            let g = Vec2x4::load(&row.grad[k..k + 4]);
            // SAFETY: every index of the list is below its particle count
            // (`check_list` at each search), which is the length of every
            // array read here (`lanes_fit`, checked by the caller).
            let vj = unsafe { Vec2x4::gather_unchecked(&p.velocity, j) };
            let scalar = |v: &[f64]| unsafe { F64x4::gather_unchecked(v, j) };
            let (u, v) = (vj.x - vix, vj.y - viy);
            let mj = scalar(&p.mass);
            let vol = scalar(&self.volume);
            let (vw, mw) = match &self.springs {
                Some(s) => {
                    let w = F64x4::from_fn(|l| s.factor(row.first + k + l));
                    (vol * w, mj * w)
                }
                None => (vol, mj),
            };
            // outer(v_ji, g) (V_j w), entry by entry, added to the sum.
            gxx = (u * g.x).mul_add(vw, gxx);
            gyx = (v * g.x).mul_add(vw, gyx);
            gxy = (u * g.y).mul_add(vw, gxy);
            gyy = (v * g.y).mul_add(vw, gyy);
            d = mw.neg_mul_add(v.mul_add(g.y, u * g.x), d);
            if xsph {
                let rho_j = scalar(&p.density);
                let rho_bar = half * (rho_i + rho_j);
                let kw = mj / rho_bar * F64x4::load(&row.w[k..k + 4]);
                sx = u.mul_add(kw, sx);
                sy = v.mul_add(kw, sy);
            }
        }
        let (gxx, gyx, gxy, gyy) = (
            gxx.to_array(),
            gyx.to_array(),
            gxy.to_array(),
            gyy.to_array(),
        );
        let (d, sx, sy) = (d.to_array(), sx.to_array(), sy.to_array());
        std::array::from_fn(|l| RateSums {
            grad: DMat2::from_cols(DVec2::new(gxx[l], gyx[l]), DVec2::new(gxy[l], gyy[l])),
            drho: d[l],
            xsph: DVec2::new(sx[l], sy[l]),
        })
    }

    /// Rates of particle `i` into row `r` of `out`.
    #[inline(always)]
    pub(super) fn rate_row(
        &self,
        p: &Particles,
        i: usize,
        row: RowPairs<'_>,
        out: &mut RatesOut<'_>,
        r: usize,
        wide: bool,
    ) {
        let (g, d, x) = self.rate_sums(p, i, row, wide);
        out.grad[r] = g;
        out.drho[r] = d;
        if let Some(eps) = self.opts.xsph {
            out.xsph[r] = x * eps;
        }
        let rs = SymTensor2::from_mat2_sym(g, 0.0);
        let spin = jaumann_rate(&self.state[i], spin_rate(&g));
        out.rate[r] = match self.opts.stress {
            UlStress::TotalStrain => rs + spin,
            UlStress::EosDeviator => {
                (rs.deviatoric() * (2.0 * self.material.shear_modulus())) + spin
            }
        };
    }

    /// History, damage and dissipation of every particle from its total
    /// strain, then the bond factors.
    pub(super) fn update_damage(&mut self, p: &Particles) {
        self.history.update_all(
            &self.law,
            &self.material,
            &self.state,
            |i| p.mass[i] / p.density[i],
            self.can_damage.as_deref(),
        );
        if let Some(s) = &mut self.springs {
            s.update(&self.history.damage);
        }
    }
}
