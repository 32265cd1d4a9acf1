//! What went wrong at a cell or boundary edge during assembly, and how the lowest failure of
//! all parallel tasks is kept.
//!
//! Every task of a cell assembly checks, once its cells are summed, the entries it owns for NaN
//! and ±inf: one branch-free pass over values it has just written (in L2), about nine per cell
//! and matrix, cheaper than checking the 16 to 64 values of every element matrix. Only when
//! that finds one does the task compute its cells' element matrices again, in increasing
//! order, to name the lowest cell with a non-finite one (a non-finite element value makes the
//! sum it enters non-finite, and that sum is in the columns of some task whose cells include
//! this cell); if none has, finite contributions overflowed and the entry is named. A task that
//! stops at a degenerate cell looks at its cells before it in the same way. So the error names
//! the lowest failing cell whatever the number of threads.

use std::sync::{Mutex, PoisonError};

use crate::error::FemError;

/// A failure at the cell or boundary edge `at`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Failure {
    /// The cell (cell forms) or boundary edge (boundary forms); `usize::MAX` for a sum.
    pub(crate) at: usize,
    /// What failed.
    pub(crate) kind: Kind,
}

/// The kinds of [`Failure`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Kind {
    /// `det J ≤ 0` (or NaN) at a quadrature point.
    Degenerate { point: usize, det: f64 },
    /// A boundary edge of zero (or NaN) length.
    ZeroLength,
    /// A non-finite value of the element matrix or vector.
    NonFinite { value: f64 },
    /// A non-finite entry of the output, all element contributions being finite.
    Sum { row: usize, col: usize, value: f64 },
}

impl Failure {
    /// A non-finite sum at entry `(row, col)`: ranked after every cell failure.
    pub(crate) fn sum(row: usize, col: usize, value: f64) -> Self {
        Self {
            at: usize::MAX,
            kind: Kind::Sum { row, col, value },
        }
    }

    /// The order in which failures are reported: lowest cell (or edge) first, then lowest entry.
    fn key(&self) -> (usize, usize, usize) {
        match self.kind {
            Kind::Sum { row, col, .. } => (self.at, col, row),
            _ => (self.at, 0, 0),
        }
    }

    /// The error of a failure at a cell (`at` is a cell).
    pub(crate) fn cell_error(self, what: &'static str) -> FemError {
        self.error(what, self.at, None)
    }

    /// The error of a failure at a boundary edge owned by `cell`.
    pub(crate) fn edge_error(self, what: &'static str, cell: usize) -> FemError {
        self.error(what, cell, Some(self.at))
    }

    fn error(self, what: &'static str, cell: usize, edge: Option<usize>) -> FemError {
        match self.kind {
            Kind::Degenerate { point, det } => FemError::DegenerateCell {
                cell,
                point,
                jacobian: det,
            },
            Kind::ZeroLength => FemError::DegenerateEdge {
                edge: edge.unwrap_or(usize::MAX),
                cell,
            },
            Kind::NonFinite { value } => FemError::NonFinite { what, cell, value },
            Kind::Sum { row, col, value } => FemError::NonFiniteSum {
                what,
                row,
                col,
                value,
            },
        }
    }
}

/// Whether every value of `x` is finite, by one branch-free pass: `v·0` is `±0` for a finite `v`
/// and NaN for `±inf` or NaN, and four independent sums of these vectorise (two SIMD
/// multiply-adds per four values; `v.is_finite()` per value costs about four times as many
/// instructions).
#[inline(always)]
pub(crate) fn all_finite(x: &[f64]) -> bool {
    let mut s = [0.0f64; 4];
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            s[k] += c[k] * 0.0;
        }
    }
    for (k, v) in chunks.remainder().iter().enumerate() {
        s[k] += v * 0.0;
    }
    (s[0] + s[1]) + (s[2] + s[3]) == 0.0
}

/// The first NaN or infinite value of `x`.
#[inline(always)]
pub(crate) fn first_non_finite(x: &[f64]) -> Option<f64> {
    if all_finite(x) {
        None
    } else {
        x.iter().copied().find(|v| !v.is_finite())
    }
}

/// The position and value of the first NaN or infinite value of `x`.
#[inline]
pub(crate) fn position_non_finite(x: &[f64]) -> Option<(usize, f64)> {
    first_non_finite(x)?;
    x.iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
        .map(|(k, &v)| (k, v))
}

/// The first failure of the cells of a task (in increasing order) below `end`: a degenerate
/// point (`Err` of `element`) or a non-finite value of the element matrix or vector (`Ok(Some)`).
/// Only on the error path: `element` computes the cell again.
pub(crate) fn first_in_cells<E>(cells: &[u32], end: usize, element: E) -> Option<Failure>
where
    E: Fn(usize) -> Result<Option<f64>, (usize, usize, f64)>,
{
    cells
        .iter()
        .map(|&c| c as usize)
        .take_while(|&c| c < end)
        .find_map(|c| match element(c) {
            Ok(None) => None,
            Ok(Some(value)) => Some(Failure {
                at: c,
                kind: Kind::NonFinite { value },
            }),
            Err((_, point, det)) => Some(Failure {
                at: c,
                kind: Kind::Degenerate { point, det },
            }),
        })
}

/// The slot where parallel tasks leave their failures; the lowest is kept.
pub(crate) type Slot = Mutex<Option<Failure>>;

/// Keeps `f` if it ranks before the failure already in `slot`.
pub(crate) fn record(slot: &Slot, f: Failure) {
    // A poisoned lock only means another task panicked; the value is still meaningful.
    let mut g = slot.lock().unwrap_or_else(PoisonError::into_inner);
    if g.is_none_or(|old| f.key() < old.key()) {
        *g = Some(f);
    }
}

/// The failure left in `slot`, if any.
pub(crate) fn take(slot: Slot) -> Option<Failure> {
    slot.into_inner().unwrap_or_else(PoisonError::into_inner)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nan_and_inf_and_keeps_the_lowest() {
        assert_eq!(
            first_non_finite(&[1.0, -2.0, 1e308, f64::MIN_POSITIVE]),
            None
        );
        assert!(first_non_finite(&[1.0, f64::NAN, 2.0]).is_some_and(f64::is_nan));
        assert_eq!(
            first_non_finite(&[1.0, f64::NEG_INFINITY, f64::NAN]),
            Some(f64::NEG_INFINITY)
        );
        assert_eq!(
            position_non_finite(&[0.0, 3.0, f64::INFINITY]),
            Some((2, f64::INFINITY))
        );
        assert_eq!(position_non_finite(&[0.0; 5]), None);
        for n in 0..11 {
            let mut x: Vec<f64> = (0..n).map(|i| (i as f64 - 4.5) * 1e300).collect();
            assert!(all_finite(&x), "{n}");
            for k in 0..n {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let keep = x[k];
                    x[k] = bad;
                    assert!(!all_finite(&x), "{n} {k} {bad}");
                    x[k] = keep;
                }
            }
        }
        let slot = Slot::new(None);
        record(&slot, Failure::sum(1, 2, f64::INFINITY));
        let nan = |at| Failure {
            at,
            kind: Kind::NonFinite { value: f64::NAN },
        };
        record(&slot, nan(7));
        record(&slot, nan(9));
        record(&slot, Failure::sum(0, 0, f64::INFINITY));
        assert_eq!(take(slot).map(|f| f.at), Some(7));
        // Sums rank by column, then row, whatever the order they are recorded in.
        let sums = [(5, 3), (1, 4), (6, 3)];
        for first in 0..3 {
            let slot = Slot::new(None);
            for k in 0..3 {
                let (row, col) = sums[(first + k) % 3];
                record(&slot, Failure::sum(row, col, f64::INFINITY));
            }
            assert_eq!(
                take(slot).map(|f| f.kind),
                Some(Kind::Sum {
                    row: 5,
                    col: 3,
                    value: f64::INFINITY
                }),
                "{first}"
            );
        }
        // Of two failures that rank the same, the first recorded is kept.
        let slot = Slot::new(None);
        record(&slot, nan(4));
        let inf = Failure {
            at: 4,
            kind: Kind::NonFinite {
                value: f64::INFINITY,
            },
        };
        record(&slot, inf);
        assert!(take(slot).is_some_and(|f| f.at == 4 && f != inf));
    }
}
