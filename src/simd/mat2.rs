//! 2×2 matrices in lanes, one matrix per lane, rounded as glam's.

use super::Lanes;
use crate::columns::MatrixChunk;
use glam::DMat2;

/// One 2×2 matrix per lane, entry by entry (`xx` is `x_axis.x`, `xy` is
/// `x_axis.y`, and so on, as glam stores them). Every operation rounds as
/// glam's `DMat2` operation of the same name, lane by lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneMat2<V> {
    /// `x_axis.x`.
    pub xx: V,
    /// `x_axis.y`.
    pub xy: V,
    /// `y_axis.x`.
    pub yx: V,
    /// `y_axis.y`.
    pub yy: V,
}

impl<V: Lanes> LaneMat2<V> {
    /// From the entries `[xx, xy, yx, yy]`.
    #[inline(always)]
    pub(crate) fn from_entries([xx, xy, yx, yy]: [V; 4]) -> Self {
        Self { xx, xy, yx, yy }
    }

    /// `m[i..i + N]`, one matrix per lane, without a bounds check (the
    /// one-lane type checks it).
    ///
    /// # Safety
    /// `i + N <= m.len()`.
    #[inline(always)]
    pub(crate) unsafe fn load_unchecked(cap: V::Cap, m: &[DMat2], i: usize) -> Self {
        // SAFETY: the caller's contract.
        Self::from_entries(unsafe { V::load_mat2s_unchecked(cap, m, i) })
    }

    /// The identity in every lane.
    #[inline(always)]
    pub(crate) fn identity(cap: V::Cap) -> Self {
        let (one, zero) = (V::splat(cap, 1.0), V::zero(cap));
        Self {
            xx: one,
            xy: zero,
            yx: zero,
            yy: one,
        }
    }

    /// The symmetric matrix with diagonal `xx`, `yy` and off-diagonal `xy`
    /// in every lane, as `SymTensor2::to_mat2` builds it.
    #[inline(always)]
    pub(crate) fn symmetric(xx: V, yy: V, xy: V) -> Self {
        Self { xx, xy, yx: xy, yy }
    }

    /// `self + o`, entry by entry (glam's `+`).
    #[inline(always)]
    pub(crate) fn add(&self, o: &Self) -> Self {
        Self {
            xx: self.xx + o.xx,
            xy: self.xy + o.xy,
            yx: self.yx + o.yx,
            yy: self.yy + o.yy,
        }
    }

    /// `self - o`, entry by entry (glam's `-`).
    #[inline(always)]
    pub(crate) fn sub(&self, o: &Self) -> Self {
        Self {
            xx: self.xx - o.xx,
            xy: self.xy - o.xy,
            yx: self.yx - o.yx,
            yy: self.yy - o.yy,
        }
    }

    /// `self · s` with a scalar per lane (glam's `* f64`).
    #[inline(always)]
    pub(crate) fn scale(&self, s: V) -> Self {
        Self {
            xx: self.xx * s,
            xy: self.xy * s,
            yx: self.yx * s,
            yy: self.yy * s,
        }
    }

    /// The transpose.
    #[inline(always)]
    pub(crate) fn transpose(&self) -> Self {
        Self {
            xx: self.xx,
            xy: self.yx,
            yx: self.xy,
            yy: self.yy,
        }
    }

    /// The matrix product `self · o`, rounded as glam's: each column of
    /// the product is `self.x_axis o.c.x + self.y_axis o.c.y`.
    #[inline(always)]
    pub(crate) fn mul(&self, o: &Self) -> Self {
        Self {
            xx: self.xx * o.xx + self.yx * o.xy,
            xy: self.xy * o.xx + self.yy * o.xy,
            yx: self.xx * o.yx + self.yx * o.yy,
            yy: self.xy * o.yx + self.yy * o.yy,
        }
    }

    /// The symmetric part as `SymTensor2::from_mat2_sym` takes it:
    /// `[xx, yy, 0.5 (y_axis.x + x_axis.y)]`.
    #[inline(always)]
    pub(crate) fn symmetric_part(&self) -> [V; 3] {
        [
            self.xx,
            self.yy,
            V::splat(self.xx.cap(), 0.5) * (self.yx + self.xy),
        ]
    }

    /// The determinant, rounded as glam's.
    #[inline(always)]
    pub(crate) fn determinant(&self) -> V {
        self.xx * self.yy - self.xy * self.yx
    }

    /// The four entries, in glam's order.
    #[inline(always)]
    pub(crate) fn entries(&self) -> [V; 4] {
        [self.xx, self.xy, self.yx, self.yy]
    }

    /// Stores the matrices in `out[0..N]`.
    #[inline(always)]
    pub(crate) fn store(&self, out: &mut [DMat2]) {
        let mut e = [[0.0; 8]; 4];
        for (e, v) in e.iter_mut().zip(self.entries()) {
            v.store(e);
        }
        for (l, m) in out[..V::N].iter_mut().enumerate() {
            *m = DMat2::from_cols_array(&[e[0][l], e[1][l], e[2][l], e[3][l]]);
        }
    }

    /// Stores the matrices in entries `r..r + N` of `out`.
    #[inline(always)]
    pub(crate) fn store_columns(&self, out: &mut MatrixChunk<'_>, r: usize) {
        for (e, v) in out.e.iter_mut().zip(self.entries()) {
            v.store(&mut e[r..]);
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::columns::MatrixColumns;
    use crate::tensor::SymTensor2;

    fn mats(seed: f64) -> Vec<DMat2> {
        (0..6)
            .map(|i| {
                let k = seed + i as f64;
                DMat2::from_cols_array(&[1.1 * k, -0.3 * k + 0.7, 0.25 * k * k, 2.0 - k])
            })
            .collect()
    }

    /// Matrix arithmetic in lanes of `V` rounds as glam's, bit for bit.
    pub(crate) fn check<V: Lanes>(cap: V::Cap) {
        let (m, o) = (mats(0.0), mats(3.5));
        // SAFETY: six matrices from index 1 hold at least `N` (at most 4
        // here).
        let (lm, ol) = unsafe {
            (
                LaneMat2::<V>::load_unchecked(cap, &m, 1),
                LaneMat2::<V>::load_unchecked(cap, &o, 1),
            )
        };
        let mut back = [DMat2::ZERO; 8];
        lm.store(&mut back);
        assert_eq!(&back[..V::N], &m[1..1 + V::N]);
        let k = V::from_fn(cap, |l| 0.5 + l as f64 / 3.0);
        let mut kk = [0.0; 8];
        k.store(&mut kk);
        let bits = |m: DMat2| m.to_cols_array().map(f64::to_bits);
        let lane = |x: LaneMat2<V>, l: usize| {
            let mut out = [DMat2::ZERO; 8];
            x.store(&mut out);
            out[l]
        };
        for l in 0..V::N {
            let (a, b) = (m[1 + l], o[1 + l]);
            let check =
                |lanes: LaneMat2<V>, glam: DMat2| assert_eq!(bits(lane(lanes, l)), bits(glam));
            check(lm.add(&ol), a + b);
            check(lm.sub(&ol), a - b);
            check(lm.mul(&ol), a * b);
            check(lm.transpose().mul(&ol), a.transpose() * b);
            check(lm.scale(k), a * kk[l]);
            check(LaneMat2::identity(cap), DMat2::IDENTITY);
            let mut sym = [[0.0; 8]; 3];
            for (s, v) in sym.iter_mut().zip(lm.symmetric_part()) {
                v.store(s);
            }
            let t = SymTensor2::from_mat2_sym(a, 0.0);
            assert_eq!([sym[0][l], sym[1][l], sym[2][l]], [t.xx, t.yy, t.xy]);
            let splat = |x| V::splat(cap, x);
            let full = LaneMat2::symmetric(splat(t.xx), splat(t.yy), splat(t.xy));
            check(full, t.to_mat2());
            let mut det = [0.0; 8];
            lm.determinant().store(&mut det);
            assert_eq!(det[l].to_bits(), a.determinant().to_bits());
        }
        let mut out = MatrixColumns::filled(6, DMat2::ZERO);
        let mut chunks: Vec<_> = {
            use rayon::prelude::*;
            out.par_chunks_mut(6).collect()
        };
        lm.store_columns(&mut chunks[0], 2);
        drop(chunks);
        for l in 0..V::N {
            assert_eq!(out.get(2 + l), m[1 + l]);
        }
    }

    #[test]
    fn one_lane_matrices_round_as_glam() {
        check::<f64>(());
    }
}
