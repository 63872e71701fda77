//! The updated-Lagrangian pair sums: the momentum equation (stress,
//! viscosity, artificial stress) and the rates (velocity gradient,
//! continuity, XSPH), each written once over lanes of pairs, and the
//! damage update.

use super::*;
use crate::simd::{Avx2, Lanes};

/// Lanes `v[j[l]]` (or their field `f`, `f.g`) of the neighbours `j` of a group
/// of pairs, without bounds checks for wide lanes (the caller's contract:
/// every `j[l] < v.len()`, from `check_list` and `lanes_fit`); one lane
/// checks its bound.
macro_rules! gather {
    ($V:ty, $cap:expr, $v:expr, $j:expr $(, $($f:ident).+)?) => {
        <$V>::from_fn($cap, |l| {
            let e = if <$V>::N == 1 {
                $v[$j[0]]
            } else {
                // SAFETY: the caller's contract (see the macro).
                unsafe { *$v.get_unchecked($j[l]) }
            };
            e $($(.$f)+)?
        })
    };
}

impl<
        K: Kernel,
        C: Constitutive,
        S: NeighbourSearch,
        D: DamageLaw,
        E: EquationOfState,
        BS: BondStore,
    > UpdatedLagrangianSolver<K, C, S, D, E, BS>
{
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
            self.correction.len(),
        ]
        .iter()
        .all(|&len| len == n)
    }

    /// Row `i`'s acceleration (m/s²) and, with the energy equation, its
    /// rate of specific internal energy (W/kg; 0 without): the pair sums
    /// as four partial sums, pair `k` of the row into sum `k mod 4`, then
    /// `(s0 + s1) + (s2 + s3)`, plus the crack closure. With `wide` (the
    /// AVX2 capability) the full groups of four pairs run one pair per
    /// lane, the rest one pair at a time, through the same
    /// [`Self::force_lanes`], so both give the same bits.
    #[cfg_attr(not(target_arch = "x86_64"), allow(unused_mut))]
    #[inline(always)]
    pub(super) fn force_row(&self, p: &Particles, i: usize, wide: Option<Avx2>) -> (DVec2, f64) {
        let Range { start, end } = self.row(i);
        let mut first = start;
        let mut sums = [[0.0; 3]; 4];
        #[cfg(target_arch = "x86_64")]
        if let Some(cap) = wide {
            use crate::simd::F64x4;
            first = start + (end - start) / 4 * 4;
            let mut acc = [[F64x4::zero(cap); 3]];
            self.force_lanes::<F64x4, 1>(p, i, start..first, &mut acc);
            let [x, y, e] = acc[0].map(|v| v.to_array());
            sums = std::array::from_fn(|l| [x[l], y[l], e[l]]);
        }
        let _ = wide;
        self.force_lanes::<f64, 4>(p, i, first..end, &mut sums);
        let [s0, s1, s2, s3] = sums.map(|[x, y, e]| (DVec2::new(x, y), e));
        let a = (s0.0 + s1.0) + (s2.0 + s3.0);
        let e = (s0.1 + s1.1) + (s2.1 + s3.1);
        let a = match &self.springs {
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
        };
        (a, e)
    }

    /// Adds row `i`'s share of the acceleration (m/s²) from the pairs
    /// `pairs` to the partial sums `acc` (`[a_x, a_y, e]`):
    ///
    /// `Σ m_j f_ij (σ_i/ρ_i² L_i + σ_j/ρ_j² L_j - Π_ij + f^n (R_i + R_j)) ∇_i W_ij`
    ///
    /// (`L` the kernel corrections, identity without), and, with the energy
    /// equation, of the energy rate (W/kg)
    ///
    /// `-½ Σ m_j f_ij (v_i - v_j) · (σ_i/ρ_i² + σ_j/ρ_j² - Π_ij I) ∇_i W_ij`.
    ///
    /// A whole number of groups of `N` pairs, pair `c + l` of a group into
    /// lane `l`, group `g` into `acc[g mod M]`. Each product that is added
    /// is rounded with the sum (a fused multiply–add), so every width gives
    /// the same bits for the same pairs. Wide lanes read the neighbours'
    /// data without bounds checks, so they run only where
    /// [`Self::lanes_fit`] holds; one lane checks.
    #[inline(always)]
    pub(super) fn force_lanes<V: Lanes, const M: usize>(
        &self,
        p: &Particles,
        i: usize,
        pairs: Range<usize>,
        acc: &mut [[V; 3]; M],
    ) {
        let nl = &self.neighbours;
        let cap = acc[0][0].cap();
        let (xi, vi, rho_i) = (p.position[i], p.velocity[i], p.density[i]);
        let (si, ri, li) = (self.stress_total[i], self.art[i], self.correction[i]);
        let (sxx, syy, sxy) = (
            V::splat(cap, si.xx),
            V::splat(cap, si.yy),
            V::splat(cap, si.xy),
        );
        let (rxx, ryy, rxy) = (
            V::splat(cap, ri.xx),
            V::splat(cap, ri.yy),
            V::splat(cap, ri.xy),
        );
        let (xix, xiy, vix, viy) = (
            V::splat(cap, xi.x),
            V::splat(cap, xi.y),
            V::splat(cap, vi.x),
            V::splat(cap, vi.y),
        );
        // L_i's entries, column by column.
        let (lxx, lxy, lyx, lyy) = (
            V::splat(cap, li.x_axis.x),
            V::splat(cap, li.x_axis.y),
            V::splat(cap, li.y_axis.x),
            V::splat(cap, li.y_axis.y),
        );
        let rho_i = V::splat(cap, rho_i);
        let h = self.h;
        let hh = V::splat(cap, 0.01 * h * h);
        let (h, half) = (V::splat(cap, h), V::splat(cap, 0.5));
        let visc = self.opts.viscosity;
        let (alpha_c, beta) = visc.map_or((V::splat(cap, 0.0), V::splat(cap, 0.0)), |av| {
            (V::splat(cap, av.alpha * self.c0), V::splat(cap, av.beta))
        });
        let asr = self.opts.artificial_stress;
        let (kc, energy) = (self.opts.kernel_correction, self.opts.energy_equation);
        let inv_w_dx = V::splat(cap, self.inv_w_dx);
        let (st, art, corr) = (&self.stress_total[..], &self.art[..], &self.correction[..]);
        let mut group = 0;
        for c in pairs.step_by(V::N) {
            let mut j = [0usize; 8];
            for (l, j) in j.iter_mut().enumerate().take(V::N) {
                *j = nl.indices[c + l] as usize;
            }
            // Every `gather!` below: every index of the list is below its
            // particle count (`check_list` at each search), the length of
            // every array read (`lanes_fit`, which the caller checks for
            // wide lanes; one lane checks its bounds).
            // SAFETY: `c + N <= pairs.end`, within the pair arrays.
            let (gx, gy) = unsafe { V::load_pairs_unchecked(cap, &self.pair_grad, c) };
            let sjxx = gather!(V, cap, st, j, xx);
            let sjyy = gather!(V, cap, st, j, yy);
            let sjxy = gather!(V, cap, st, j, xy);
            // The stress term at L_i^T ∇W for i and L_j^T ∇W for j.
            let ((gix, giy), (gjx, gjy)) = if kc {
                let mxx = gather!(V, cap, corr, j, x_axis.x);
                let mxy = gather!(V, cap, corr, j, x_axis.y);
                let myx = gather!(V, cap, corr, j, y_axis.x);
                let myy = gather!(V, cap, corr, j, y_axis.y);
                (
                    (lxy.mul_add(gy, lxx * gx), lyy.mul_add(gy, lyx * gx)),
                    (mxy.mul_add(gy, mxx * gx), myy.mul_add(gy, myx * gx)),
                )
            } else {
                ((gx, gy), (gx, gy))
            };
            let fx = sxy.mul_add(giy, sxx * gix) + sjxy.mul_add(gjy, sjxx * gjx);
            let fy = syy.mul_add(giy, sxy * gix) + sjyy.mul_add(gjy, sjxy * gjx);
            let mut pi = V::zero(cap);
            let (u, v) = if visc.is_some() || energy {
                (
                    vix - gather!(V, cap, p.velocity, j, x),
                    viy - gather!(V, cap, p.velocity, j, y),
                )
            } else {
                (V::zero(cap), V::zero(cap))
            };
            if visc.is_some() {
                let (x, y) = (
                    xix - gather!(V, cap, p.position, j, x),
                    xiy - gather!(V, cap, p.position, j, y),
                );
                let rho_bar = half * (rho_i + gather!(V, cap, p.density, j));
                // ArtificialViscosity::pi_fused, term for term.
                let vx = u.mul_add(x, v * y);
                let q = x.mul_add(x, y * y) + hh;
                let hv = h * vx;
                let num = hv * beta.mul_sub(hv, alpha_c * q);
                pi = vx.zero_where_non_negative(num / (q * q * rho_bar));
            }
            let mut tx = gx.neg_mul_add(pi, fx);
            let mut ty = gy.neg_mul_add(pi, fy);
            if let Some(asr) = asr {
                let f = if asr.exponent == 4 {
                    // ArtificialStress::pair_factor, term for term.
                    // SAFETY: as for the gradients.
                    let f = unsafe { V::load_unchecked(cap, &self.pair_w, c) } * inv_w_dx;
                    let f2 = f * f;
                    f2 * f2
                } else {
                    V::from_fn(cap, |l| asr.pair_factor(self.pair_w[c + l], self.inv_w_dx))
                };
                let qxx = rxx + gather!(V, cap, art, j, xx);
                let qyy = ryy + gather!(V, cap, art, j, yy);
                let qxy = rxy + gather!(V, cap, art, j, xy);
                tx = qxy.mul_add(gy, qxx * gx).mul_add(f, tx);
                ty = qyy.mul_add(gy, qxy * gx).mul_add(f, ty);
            }
            let mj = gather!(V, cap, p.mass, j);
            let mjw = match &self.springs {
                Some(s) => mj * V::from_fn(cap, |l| s.factor(c + l)),
                None => mj,
            };
            let [ax, ay, e] = &mut acc[group];
            *ax = tx.mul_add(mjw, *ax);
            *ay = ty.mul_add(mjw, *ay);
            if energy {
                // (σ_i/ρ_i² + σ_j/ρ_j² - Π I) ∇W, dotted with v_i - v_j.
                let (txy, pxx, pyy) = (sxy + sjxy, sxx + sjxx - pi, syy + sjyy - pi);
                let tvx = txy.mul_add(gy, pxx * gx);
                let tvy = pyy.mul_add(gy, txy * gx);
                *e = (half * mjw).neg_mul_add(v.mul_add(tvy, u * tvx), *e);
            }
            group = (group + 1) % M;
        }
    }

    /// Velocity gradient `Σ_j V_j f_ij (v_j - v_i) ⊗ L_i^T ∇_i W_ij`, density
    /// rate `-Σ_j m_j f_ij (v_j - v_i) · ∇_i W_ij` and the XSPH sum
    /// `Σ_j m_j / ρ̄_ij W_ij (v_j - v_i)` (zero without XSPH) of row `i`.
    /// Each is summed as four partial sums, like [`Self::force_row`], in
    /// AVX2 lanes with `wide`.
    #[cfg_attr(not(target_arch = "x86_64"), allow(unused_mut))]
    #[inline(always)]
    pub(super) fn rate_sums(
        &self,
        p: &Particles,
        i: usize,
        row: RowPairs<'_>,
        wide: Option<Avx2>,
    ) -> (DMat2, f64, DVec2) {
        let len = row.idx.len();
        let mut first = 0;
        let mut sums = [RateSums::default(); 4];
        #[cfg(target_arch = "x86_64")]
        if let Some(cap) = wide {
            use crate::simd::F64x4;
            first = len / 4 * 4;
            let mut acc = [[F64x4::zero(cap); 7]];
            self.rate_lanes::<F64x4, 1>(p, i, &row, 0..first, &mut acc);
            // Lane by lane, not through `map`, whose closure would be
            // compiled without AVX and call the stores out of line.
            let mut e = [[0.0; 4]; 7];
            for (e, v) in e.iter_mut().zip(&acc[0]) {
                *e = v.to_array();
            }
            sums = std::array::from_fn(|l| RateSums::from_entries(e.map(|e| e[l])));
        }
        let _ = wide;
        let mut acc = sums.map(|s| s.entries());
        self.rate_lanes::<f64, 4>(p, i, &row, first..len, &mut acc);
        let sums = acc.map(RateSums::from_entries);
        let [a, b, c, d] = sums;
        (
            (a.grad + b.grad) + (c.grad + d.grad),
            (a.drho + b.drho) + (c.drho + d.drho),
            (a.xsph + b.xsph) + (c.xsph + d.xsph),
        )
    }

    /// Adds the pairs `ks` of row `i` (`row`) to the partial rate sums
    /// `acc` (each the entries of
    /// [`RateSums::entries`]): a whole number of groups of `N` pairs, pair
    /// `k + l` of a group into lane `l`, group `g` into `acc[g mod M]`,
    /// each product that is added rounded with the sum, so every
    /// width gives the same bits for the same pairs. Wide lanes read the
    /// neighbours' data without bounds checks, so they run only where
    /// [`Self::lanes_fit`] holds; one lane checks.
    #[inline(always)]
    pub(super) fn rate_lanes<V: Lanes, const M: usize>(
        &self,
        p: &Particles,
        i: usize,
        row: &RowPairs<'_>,
        ks: Range<usize>,
        acc: &mut [[V; 7]; M],
    ) {
        let cap = acc[0][0].cap();
        let (vi, rho_i) = (p.velocity[i], p.density[i]);
        let (vix, viy, rho_i, half) = (
            V::splat(cap, vi.x),
            V::splat(cap, vi.y),
            V::splat(cap, rho_i),
            V::splat(cap, 0.5),
        );
        let xsph = self.opts.xsph.is_some();
        let kc = self.opts.kernel_correction;
        let li = self.correction[i];
        // L_i's entries, column by column.
        let (lxx, lxy, lyx, lyy) = (
            V::splat(cap, li.x_axis.x),
            V::splat(cap, li.x_axis.y),
            V::splat(cap, li.y_axis.x),
            V::splat(cap, li.y_axis.y),
        );
        let mut group = 0;
        for k in ks.step_by(V::N) {
            let [gxx, gyx, gxy, gyy, d, sx, sy] = &mut acc[group];
            group = (group + 1) % M;
            let mut j = [0usize; 8];
            for (l, j) in j.iter_mut().enumerate().take(V::N) {
                *j = row.idx[k + l] as usize;
            }
            // SAFETY: `k + N <= ks.end`, within the row's pairs.
            let (gx, gy) = unsafe { V::load_pairs_unchecked(cap, row.grad, k) };
            // Every `gather!`: every index of the list is below its
            // particle count (`check_list` at each search), the length of
            // every array read (`lanes_fit`, which the caller checks for
            // wide lanes; one lane checks its bounds).
            let u = gather!(V, cap, p.velocity, j, x) - vix;
            let v = gather!(V, cap, p.velocity, j, y) - viy;
            let (mj, vol) = (gather!(V, cap, p.mass, j), gather!(V, cap, self.volume, j));
            let (vw, mw) = match &self.springs {
                Some(s) => {
                    let w = V::from_fn(cap, |l| s.factor(row.first + k + l));
                    (vol * w, mj * w)
                }
                None => (vol, mj),
            };
            // outer(v_ji, L_i^T ∇W) (V_j w), entry by entry, added to the
            // sum.
            let (cx, cy) = if kc {
                (lxy.mul_add(gy, lxx * gx), lyy.mul_add(gy, lyx * gx))
            } else {
                (gx, gy)
            };
            *gxx = (u * cx).mul_add(vw, *gxx);
            *gyx = (v * cx).mul_add(vw, *gyx);
            *gxy = (u * cy).mul_add(vw, *gxy);
            *gyy = (v * cy).mul_add(vw, *gyy);
            *d = mw.neg_mul_add(v.mul_add(gy, u * gx), *d);
            if xsph {
                let rho_bar = half * (rho_i + gather!(V, cap, p.density, j));
                // SAFETY: as for the gradients.
                let kw = mj / rho_bar * unsafe { V::load_unchecked(cap, row.w, k) };
                *sx = u.mul_add(kw, *sx);
                *sy = v.mul_add(kw, *sy);
            }
        }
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
        wide: Option<Avx2>,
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
            self.split,
            &self.state,
            self.damage_dt,
            |i| p.mass[i] / p.density[i],
            self.can_damage.as_deref(),
        );
        if let Some(s) = &mut self.springs {
            s.update(&self.history.damage);
            if self.reads_stretch {
                let threshold = self.law.threshold();
                s.update_stretch(&p.position, threshold, &mut Vec::new());
            }
        }
    }
}
