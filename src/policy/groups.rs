//! The memory units' parameter groups: which parameters belong to unit k, the group the
//! group-LASSO penalty, saliency and the 100x rule act on.
//!
//! A unit's group is a list of ranges of the flat parameter vector, the same size for
//! every unit. For today's memory (`W_m` over `[y_t; m_{t-1}]`) unit k's group is row k
//! of `W_m`, one range; a gated cell's unit owns a row of each gate's matrices and an
//! entry of each bias, several ranges. Every row-wise routine of the penalty runs on
//! the groups gathered into one `units x size` matrix (`gather`) and writes back with
//! `scatter`: for `W_m` that matrix is `W_m` itself, element for element.

use std::ops::Range;

/// Each memory unit's parameters, in a fixed order.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryGroups {
    /// Per unit, the ranges of its group in the flat vector.
    units: Vec<Vec<Range<usize>>>,
    /// The number of parameters in every group (the group size g).
    size: usize,
}

impl MemoryGroups {
    /// Unit k's group is row k of the row-major `rows x cols` matrix at `offset`.
    pub fn rows(offset: usize, rows: usize, cols: usize) -> Self {
        let units = (0..rows)
            .map(|k| std::iter::once(offset + k * cols..offset + (k + 1) * cols).collect())
            .collect();
        MemoryGroups { units, size: cols }
    }

    /// Groups from explicit ranges, refusing groups of different sizes.
    pub fn new(units: Vec<Vec<Range<usize>>>) -> Result<Self, String> {
        let len = |u: &Vec<Range<usize>>| u.iter().map(|r| r.len()).sum::<usize>();
        let size = units.first().map_or(0, len);
        if let Some(k) = units.iter().position(|u| len(u) != size) {
            return Err(format!(
                "memory unit {k} has {} parameters in its group, unit 0 has {size}",
                len(&units[k])
            ));
        }
        Ok(MemoryGroups { units, size })
    }

    /// Number of memory units.
    pub fn units(&self) -> usize {
        self.units.len()
    }

    /// Parameters per group (the `g` of `sqrt(g)`).
    pub fn size(&self) -> usize {
        self.size
    }

    /// Unit k's ranges in the flat vector.
    pub fn unit(&self, k: usize) -> &[Range<usize>] {
        &self.units[k]
    }

    /// Every range of every group, unit by unit, in gathering order.
    pub fn ranges(&self) -> impl Iterator<Item = &Range<usize>> {
        self.units.iter().flatten()
    }

    /// The groups of `v` (parameters, a gradient, a metric) as one row-major
    /// `units x size` matrix, unit k's row its ranges in order.
    pub fn gather<T: Copy>(&self, v: &[T]) -> Vec<T> {
        let mut out = Vec::with_capacity(self.units.len() * self.size);
        for u in &self.units {
            for r in u {
                out.extend_from_slice(&v[r.clone()]);
            }
        }
        out
    }

    /// Writes a `units x size` matrix from [`MemoryGroups::gather`] back into `v`.
    pub fn scatter<T: Copy>(&self, m: &[T], v: &mut [T]) {
        assert_eq!(
            m.len(),
            self.units.len() * self.size,
            "one entry per grouped parameter"
        );
        let mut at = 0;
        for u in &self.units {
            for r in u {
                v[r.clone()].copy_from_slice(&m[at..at + r.len()]);
                at += r.len();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_gather_as_the_matrix_itself_and_scatter_back() {
        let g = MemoryGroups::rows(2, 3, 4);
        let v: Vec<i32> = (0..20).collect();
        let m = g.gather(&v);
        assert_eq!(m, (2..14).collect::<Vec<_>>());
        let mut w = vec![0; 20];
        g.scatter(&m, &mut w);
        assert_eq!(&w[2..14], &v[2..14]);
        assert!(w[..2].iter().chain(&w[14..]).all(|&x| x == 0));
    }

    #[test]
    fn a_unit_may_own_several_ranges_and_sizes_must_agree() {
        let g = MemoryGroups::new(vec![vec![0..2, 10..11], vec![2..4, 11..12]]).unwrap();
        assert_eq!((g.units(), g.size()), (2, 3));
        let v: Vec<i32> = (0..12).collect();
        assert_eq!(g.gather(&v), vec![0, 1, 10, 2, 3, 11]);
        let err = MemoryGroups::new(vec![vec![0..2], vec![2..5]]).unwrap_err();
        assert!(err.contains("unit 1 has 3"), "{err}");
    }
}
