//! The total-Lagrangian force pass: the pair sum of stress, viscosity and
//! crack closure, written once over lanes, plus the hourglass control and
//! contact of the runs that ask for them.

use super::*;
use crate::formulation::closure_force;

/// What the force pass reads: the stress products, the particles' state
/// and the terms added per row.
#[derive(Clone, Copy)]
pub(super) struct ForceInput<'a> {
    /// `P_i B_iᵀ` per particle (Pa).
    pub piola_b: &'a MatrixColumns,
    /// Positions (m).
    pub x: &'a [DVec2],
    /// Velocities (m/s).
    pub v: &'a [DVec2],
    /// Densities (kg/m³).
    pub rho: &'a [f64],
    /// Masses (kg per unit thickness).
    pub mass: &'a [f64],
    /// Whether a bond of the particle is damaged: its crack closure is
    /// summed.
    pub damaged: &'a [bool],
    /// With viscosity: its parameters.
    pub viscosity: Option<ArtificialViscosity>,
    /// Force density per particle (N/m³ per unit thickness) added before
    /// the division by the density: hourglass control and contact.
    pub extra: Option<&'a [DVec2]>,
}

impl ForceInput<'_> {
    /// Whether every array has `n` entries, which the lane loads rely on
    /// (they do not check bounds), and `n` is below 2³⁰ (the gathers of
    /// vectors double their indices as `i32`).
    #[inline]
    pub(super) fn fits(&self, n: usize) -> bool {
        n < 1 << 30
            && self.piola_b.len() == n
            && self.x.len() == n
            && self.v.len() == n
            && self.rho.len() == n
            && self.mass.len() == n
            && self.damaged.len() == n
            && self.extra.is_none_or(|e| e.len() == n)
    }
}

impl<K: Kernel, C: Constitutive, S: NeighbourSearch, D: DamageLaw, BS: BondStore>
    TotalLagrangianSolver<K, C, S, D, BS>
{
    /// The inputs of the force pass for particles `p`, with this solver's
    /// stresses, viscosity and added terms.
    pub(super) fn force_input<'a>(&'a self, p: &'a Particles) -> ForceInput<'a> {
        ForceInput {
            piola_b: &self.piola_b,
            x: &p.position,
            v: &p.velocity,
            rho: &p.density,
            mass: &p.mass,
            damaged: &self.damaged_row,
            viscosity: self.opts.viscosity,
            extra: self.has_extra_force.then_some(&self.extra_force[..]),
        }
    }

    /// Accelerations (m/s²) of every particle from `input`, in parallel
    /// chunks in this solver's build.
    pub(super) fn force_pass(&self, input: ForceInput<'_>, acc: &mut [DVec2]) {
        lanes::for_each_chunk(
            acc,
            &ForceRows {
                solver: self,
                input,
            },
            self.build,
        );
    }

    /// Hourglass control and contact of particle `i` (N/m³ per unit
    /// thickness), at positions `x` with deformation gradients `f`:
    /// Ganzenmüller's hourglass force `Σ_j C_hg E V0_j f_ij W_ij (γ_ij ·
    /// x_ij) x_ij / ((|X_ij|² + 0.01 h²) r²)` with `γ_ij = ½ (F_i + F_j)
    /// X_ij - x_ij`, and with `contact`, the penalty `E (d - r) / (r V_i)
    /// x_ij` of each particle closer than `d` that is not a reference
    /// neighbour.
    pub(super) fn extra_force_of(
        &self,
        x: &[DVec2],
        f: &[DMat2],
        volume: &[f64],
        i: usize,
        contact: bool,
    ) -> DVec2 {
        let nl = &self.neighbours;
        let mut a = DVec2::ZERO;
        let chg = self.opts.hourglass;
        if chg > 0.0 {
            for k in nl.offsets[i]..nl.offsets[i + 1] {
                let j = nl.indices[k] as usize;
                let x_ij = x[i] - x[j];
                let r = x_ij.length();
                if r > 0.0 {
                    let big = self.reference[i] - self.reference[j];
                    let gamma = (f[i] + f[j]) * big * 0.5 - x_ij;
                    let r0sq = big.length_squared();
                    let c = chg * self.young * self.pair_volume[k] * self.w0[k]
                        / (r0sq + 0.01 * self.h * self.h);
                    a += x_ij * (c * gamma.dot(x_ij) / (r * r));
                }
            }
        }
        if let (Some(d), true) = (self.opts.contact_distance.map(|c| c * self.dx), contact) {
            for &j in self.contacts.neighbours(i) {
                if self.is_reference_pair(i, j) {
                    continue;
                }
                let x_ij = x[i] - x[j as usize];
                let r = x_ij.length();
                if r > 0.0 && r < d {
                    a += x_ij * (self.young * (d - r) / (r * volume[i]));
                }
            }
        }
        a
    }

    /// Accelerations (m/s²) of rows `first..first + out.len()` (`first` a
    /// multiple of [`lanes::LANES`]) from `input`: in a wide `build`, full
    /// blocks four lanes at a time, or two blocks with as many slots as
    /// eight lanes where the build has AVX-512F; the other rows one lane
    /// each.
    #[inline(always)]
    pub(super) fn force_rows(
        &self,
        input: &ForceInput<'_>,
        first: usize,
        out: &mut [DVec2],
        build: lanes::Build,
    ) {
        let n = self.reference.len();
        let wide = build.wide() && input.fits(n);
        let (av, with_viscosity) = match input.viscosity {
            Some(av) => (av, true),
            None => (ArtificialViscosity::seed(), false),
        };
        let mut r = 0;
        while r < out.len() {
            let i0 = first + r;
            let b = i0 / lanes::LANES;
            let end = (r + lanes::LANES).min(out.len());
            #[cfg(target_arch = "x86_64")]
            if let (true, Some(cap)) = (wide && b < self.lanes.blocks(), build.avx2()) {
                // The viscosity in a loop of its own where there are 16
                // vector registers (AVX2); with AVX-512's 32, one loop.
                let visc = (av, !build.eight());
                let (t, grads, close) = (&self.lanes, &self.grad_v_lanes, &self.closure_lanes);
                let octets = |c8| Octets::new(c8, t, grads, b).zip(Octets::new(c8, t, close, b));
                if let (Some(rows), true) = (build.avx512().and_then(octets), r + 8 <= out.len()) {
                    let weak = Some([self.closure_mask.block(b), self.closure_mask.block(b + 1)]);
                    let out = &mut out[r..r + 8];
                    match with_viscosity {
                        true => self.force_lanes::<_, true>(input, i0, rows, weak, visc, out),
                        false => self.force_lanes::<_, false>(input, i0, rows, weak, visc, out),
                    }
                    r += 8;
                    continue;
                }
                let rows = (Quads::new(cap, t, grads, b), Quads::new(cap, t, close, b));
                let weak = Some([self.closure_mask.block(b); 2]);
                let out = &mut out[r..end];
                match with_viscosity {
                    true => self.force_lanes::<_, true>(input, i0, rows, weak, visc, out),
                    false => self.force_lanes::<_, false>(input, i0, rows, weak, visc, out),
                }
                r = end;
                continue;
            }
            let _ = (wide, b);
            let nl = &self.neighbours;
            for (o, i) in out[r..end].iter_mut().zip(i0..) {
                let rows = (
                    Row::new(nl, &self.grad_v, i),
                    Row::new(nl, &self.closure_pairs, i),
                );
                let o = std::slice::from_mut(o);
                match with_viscosity {
                    true => self.force_lanes::<_, true>(input, i, rows, None, (av, false), o),
                    false => self.force_lanes::<_, false>(input, i, rows, None, (av, false), o),
                }
            }
            r = end;
        }
    }

    /// Accelerations (m/s²) of the rows `i0..` of `rows` (one lane per
    /// row): `(1 / ρ_i) [Σ_j (P_i B_iᵀ + P_j B_jᵀ) V0_j f_ij ∇W_ij - ρ_i
    /// Σ_j ρ_j Π_ij V0_j f_ij ∇W_ij + closure + extra]`, with viscosity
    /// `av` if `VISC`, and where one of the rows is damaged, the crack
    /// closure `(0.5 / m_i) ρ_i Σ` of the penalty of its weakened bonds
    /// that are shorter than at rest (summed over `close`, the same rows
    /// over the closure terms; with `weak`, only in the slots that the
    /// closure mask's words of the rows' blocks mark: the others add only
    /// zeros). With `split`, the viscosity is summed in a second loop over
    /// the slots, after the stress (its own sum, so the same results).
    /// Writes `out[0..N]`. Every width gives the same bits: each lane adds
    /// its own row's terms in the same order with the same operations.
    #[inline(always)]
    pub(super) fn force_lanes<R: LaneRows, const VISC: bool>(
        &self,
        input: &ForceInput<'_>,
        i0: usize,
        (rows, close): (R, R),
        weak: Option<[&[u64]; 2]>,
        (av, split): (ArtificialViscosity, bool),
        out: &mut [DVec2],
    ) {
        type V<R> = <R as LaneRows>::V;
        let n = V::<R>::N;
        #[cfg(test)]
        if n > 1 {
            self.lane_rows[1].add(n);
        }
        let cap = rows.cap();
        let h = self.h;
        let hh = V::<R>::splat(cap, 0.01 * h * h);
        let c0 = self.sound_speed;
        let (alpha_c, beta) = (
            V::<R>::splat(cap, av.alpha * c0),
            V::<R>::splat(cap, av.beta),
        );
        let (h, half) = (V::<R>::splat(cap, h), V::<R>::splat(cap, 0.5));
        let (pb, xc, vc, rho) = (&input.piola_b.e, input.x, input.v, input.rho);
        debug_assert!(i0 + n <= rho.len());
        // SAFETY: rows `i0..i0 + N` are below the particle count, the
        // length of every column and particle array (`ForceInput::fits`;
        // the one-lane loads check their bounds).
        let ((xix, xiy), (vix, viy), pbi, rho_i) = unsafe {
            (
                V::<R>::load_pairs_unchecked(cap, xc, i0),
                V::<R>::load_pairs_unchecked(cap, vc, i0),
                [
                    V::<R>::load_unchecked(cap, &pb[0], i0),
                    V::<R>::load_unchecked(cap, &pb[1], i0),
                    V::<R>::load_unchecked(cap, &pb[2], i0),
                    V::<R>::load_unchecked(cap, &pb[3], i0),
                ],
                V::<R>::load_unchecked(cap, rho, i0),
            )
        };
        let z = V::<R>::zero(cap);
        let (mut ax, mut ay, mut cx, mut cy) = (z, z, z, z);
        // Slot `s`'s stress term, added to `ax, ay`. Macros, not closures:
        // the closures were not inlined into the AVX2 build, whose lane
        // arithmetic they then called out of line (13 times slower).
        macro_rules! stress {
            ($s:expr) => {{
                let s = $s;
                // SAFETY: `s < len()`.
                let (j, gx, gy) = unsafe { rows.slot(s) };
                // SAFETY: every neighbour in the lane table is below the
                // particle count, the length of every column and of the
                // particle arrays (`ForceInput::fits`).
                let pbj = unsafe {
                    [
                        j.load(&pb[0]),
                        j.load(&pb[1]),
                        j.load(&pb[2]),
                        j.load(&pb[3]),
                    ]
                };
                // (P_i B_iᵀ + P_j B_jᵀ) g: a.x + (a+b).yx g.y, then +
                // (a+b).xx g.x, each a fused multiply–add.
                ax = (pbi[0] + pbj[0]).mul_add(gx, (pbi[2] + pbj[2]).mul_add(gy, ax));
                ay = (pbi[1] + pbj[1]).mul_add(gx, (pbi[3] + pbj[3]).mul_add(gy, ay));
            }};
        }
        // Slot `s`'s viscosity term, added to `cx, cy`.
        macro_rules! viscosity {
            ($s:expr) => {{
                let s = $s;
                // SAFETY: `s < len()`.
                let (j, gx, gy) = unsafe { rows.slot(s) };
                // SAFETY: as above.
                let ((xjx, xjy), (vjx, vjy), rho_j) =
                    unsafe { (j.load_pairs(xc), j.load_pairs(vc), j.load(rho)) };
                let (x, y) = (xix - xjx, xiy - xjy);
                let (u, v) = (vix - vjx, viy - vjy);
                let rho_bar = half * (rho_i + rho_j);
                // `ArtificialViscosity::pi_fused`, term for term.
                let vx = u.mul_add(x, v * y);
                let q = x.mul_add(x, y * y) + hh;
                let hv = h * vx;
                let pi = hv * beta.mul_sub(hv, alpha_c * q) / (q * q * rho_bar);
                let sv = vx.zero_where_non_negative(pi) * rho_j;
                cx = gx.mul_add(sv, cx);
                cy = gy.mul_add(sv, cy);
            }};
        }
        if VISC && split {
            // Two loops, each sum in its own: with both in one, AVX2's 16
            // registers do not hold their operands, and the spills cost
            // more than reading the slots twice. The sums are separate, so
            // the results are the same.
            for s in 0..rows.len() {
                stress!(s);
            }
            for s in 0..rows.len() {
                viscosity!(s);
            }
        } else {
            for s in 0..rows.len() {
                stress!(s);
                if VISC {
                    viscosity!(s);
                }
            }
        }
        if VISC {
            ax = ax - cx * rho_i;
            ay = ay - cy * rho_i;
        }
        if input.damaged[i0..i0 + n].contains(&true) {
            // The penalty of every weakened bond (the others, and the
            // padding, have rest length zero and add exact zeros: +0, to
            // sums that start at +0 and so are never -0; a slot where no
            // lane has a weakened bond is skipped), then `· (0.5 / m) · ρ`.
            let (mut kx, mut ky) = (z, z);
            let closing_margin = V::<R>::splat(cap, 1.0 + 1e-12);
            // Slot `s`'s closure term, added to `kx, ky`.
            macro_rules! closure {
                ($s:expr) => {{
                    let s = $s;
                    // SAFETY: `s < len()`.
                    let (j, c, r0) = unsafe { close.slot(s) };
                    // SAFETY: as in the loop above.
                    let (xjx, xjy) = unsafe { j.load_pairs(xc) };
                    let (x, y) = (xix - xjx, xiy - xjy);
                    let r2 = x * x + y * y;
                    // Only a bond shorter than at rest adds a closure: a
                    // slot where no lane's can be (an open crack) adds
                    // exact zeros and is skipped before its square root
                    // and division. `r = √r2 < r0` (rounded) implies `r2
                    // < r0² (1 + 2⁻⁵⁰)`; the margin of 1e-12 covers that
                    // and the rounding of the bound. (A rest length below
                    // 1e-154 m, whose square underflows, would be
                    // skipped: no lattice spacing is that small.)
                    if r2.any_below(r0 * r0 * closing_margin) {
                        let (fx, fy) = closure_force(x, y, c, r0);
                        kx += fx;
                        ky += fy;
                    }
                }};
            }
            match weak {
                Some(weak) => {
                    for (w, (&a, &b)) in weak[0].iter().zip(weak[1]).enumerate() {
                        let mut bits = a | b;
                        while bits != 0 {
                            let s = w * 64 + bits.trailing_zeros() as usize;
                            bits &= bits - 1;
                            // The mask marks slots of these blocks only.
                            if s >= close.len() {
                                break;
                            }
                            closure!(s);
                        }
                    }
                }
                None => {
                    for s in 0..close.len() {
                        closure!(s);
                    }
                }
            }
            // Only rows marked damaged at the last correction have a
            // closure.
            let mut marked = [0.0; 8];
            for (m, &d) in marked.iter_mut().zip(&input.damaged[i0..i0 + n]) {
                *m = if d { 1.0 } else { 0.0 };
            }
            // SAFETY: as for the density; `marked` holds eight values.
            let (m, marked) = unsafe {
                (
                    V::<R>::load_unchecked(cap, input.mass, i0),
                    V::<R>::load_unchecked(cap, &marked, 0),
                )
            };
            let scale = half / m;
            ax += z.where_below(marked, kx * scale * rho_i, z);
            ay += z.where_below(marked, ky * scale * rho_i, z);
        }
        if let Some(extra) = input.extra {
            // SAFETY: as for the density (`ForceInput::fits`).
            let (ex, ey) = unsafe { V::<R>::load_pairs_unchecked(cap, extra, i0) };
            ax += ex;
            ay += ey;
        }
        let inv = V::<R>::splat(cap, 1.0) / rho_i;
        V::<R>::store_pairs(ax * inv, ay * inv, out);
    }
}
