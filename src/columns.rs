//! Per-particle vectors and matrices stored component by component.
//!
//! The lane passes load the same component of four consecutive particles
//! as one AVX2 vector. Stored as glam stores them (x then y, one particle
//! after the other), those four values are interleaved with the other
//! components, and every load needs shuffles to take them apart; stored
//! here, each component is a plain `f64` array and a load is one
//! instruction.

use glam::DMat2;

/// A per-particle 2-vector field: every particle's x component, then every
/// y component (units of the field).
#[derive(Debug, Clone, Default)]
pub(crate) struct VectorColumns {
    /// x components.
    pub x: Vec<f64>,
    /// y components.
    pub y: Vec<f64>,
}

impl VectorColumns {
    /// Number of entries.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.x.len().min(self.y.len())
    }
}

/// A per-particle 2×2 matrix field, one array per entry, in glam's order
/// (`x_axis.x`, `x_axis.y`, `y_axis.x`, `y_axis.y`; units of the field).
#[derive(Debug, Clone, Default)]
pub(crate) struct MatrixColumns {
    /// The four entries' arrays.
    pub e: [Vec<f64>; 4],
}

impl MatrixColumns {
    /// `n` copies of `m`.
    pub(crate) fn filled(n: usize, m: DMat2) -> Self {
        Self {
            e: m.to_cols_array().map(|v| vec![v; n]),
        }
    }

    /// The matrices `m`, entry by entry.
    pub(crate) fn from_matrices(m: &[DMat2]) -> Self {
        Self {
            e: [0, 1, 2, 3].map(|k| m.iter().map(|m| m.to_cols_array()[k]).collect()),
        }
    }

    /// Entry `i`.
    #[cfg(test)]
    pub(crate) fn get(&self, i: usize) -> DMat2 {
        let e = &self.e;
        DMat2::from_cols_array(&[e[0][i], e[1][i], e[2][i], e[3][i]])
    }

    /// Number of entries.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.e.iter().map(Vec::len).min().unwrap_or(0)
    }

    /// The four arrays split into consecutive chunks of `size` entries,
    /// for parallel writing (the tests' way to fill the columns).
    #[cfg(test)]
    pub(crate) fn par_chunks_mut(
        &mut self,
        size: usize,
    ) -> impl rayon::iter::IndexedParallelIterator<Item = MatrixChunk<'_>> {
        use rayon::prelude::*;
        let [a, b, c, d] = &mut self.e;
        (
            a.par_chunks_mut(size),
            b.par_chunks_mut(size),
            c.par_chunks_mut(size),
            d.par_chunks_mut(size),
        )
            .into_par_iter()
            .map(|(a, b, c, d)| MatrixChunk { e: [a, b, c, d] })
    }
}

/// A chunk of consecutive entries of a [`MatrixColumns`].
#[derive(Debug)]
pub(crate) struct MatrixChunk<'a> {
    /// The four entries' arrays over the chunk.
    pub e: [&'a mut [f64]; 4],
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn matrix_columns_hold_what_was_put_in() {
        let mut m = MatrixColumns::filled(1000, DMat2::IDENTITY);
        assert_eq!(m.len(), 1000);
        assert!((0..1000).all(|i| m.get(i) == DMat2::IDENTITY));
        let at = |i: usize| DMat2::from_cols_array(&[1.0, 2.0, 3.0, 4.0].map(|e| e * i as f64));
        m.par_chunks_mut(64).enumerate().for_each(|(c, mut chunk)| {
            for r in 0..chunk.e[0].len() {
                let v = at(64 * c + r).to_cols_array();
                for (e, v) in chunk.e.iter_mut().zip(v) {
                    e[r] = v;
                }
            }
        });
        assert!((0..1000).all(|i| m.get(i) == at(i)));
        let from: Vec<DMat2> = (0..10).map(at).collect();
        let c = MatrixColumns::from_matrices(&from);
        assert!((0..10).all(|i| c.get(i) == from[i]));
    }
}
