//! The dense clash bitset between two arms' roadmap vertices.

use serde::{Deserialize, Serialize};

/// `clash(u, v)`: vertex `u` of arm A and vertex `v` of arm B may not be occupied (dwelt at or
/// passed through) at the same time. Row-major bitset, `rows = |V_A|`, `cols = |V_B|`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CollisionTable {
    rows: usize,
    cols: usize,
    words_per_row: usize,
    bits: Vec<u64>,
}

impl CollisionTable {
    /// An all-clear table.
    pub fn new(rows: usize, cols: usize) -> CollisionTable {
        let words_per_row = cols.div_ceil(64);
        CollisionTable {
            rows,
            cols,
            words_per_row,
            bits: vec![0; rows * words_per_row],
        }
    }

    /// Builds a table from one bit row per vertex of A (each `words_per_row` words).
    pub(crate) fn from_rows(cols: usize, rows: Vec<Vec<u64>>) -> CollisionTable {
        let mut t = CollisionTable::new(rows.len(), cols);
        for (u, r) in rows.into_iter().enumerate() {
            let start = u * t.words_per_row;
            t.bits[start..start + t.words_per_row].copy_from_slice(&r[..t.words_per_row]);
        }
        t
    }

    /// Number of words in one row.
    pub fn words_per_row(cols: usize) -> usize {
        cols.div_ceil(64)
    }

    /// Vertices of arm A.
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Vertices of arm B.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Whether vertex `u` of A and `v` of B clash.
    pub fn clash(&self, u: usize, v: usize) -> bool {
        let w = self.bits[u * self.words_per_row + v / 64];
        (w >> (v % 64)) & 1 == 1
    }

    /// Sets a clash.
    pub fn set(&mut self, u: usize, v: usize) {
        self.bits[u * self.words_per_row + v / 64] |= 1 << (v % 64);
    }

    /// Whether A moving along (or dwelling at) `path_a` and B along `path_b` may collide:
    /// any vertex pair clashes. Sound by the padding argument in [`crate::roadmap`].
    pub fn paths_clash(&self, path_a: &[usize], path_b: &[usize]) -> bool {
        path_a
            .iter()
            .any(|&u| path_b.iter().any(|&v| self.clash(u, v)))
    }

    /// Fraction of clashing pairs.
    pub fn density(&self) -> f64 {
        let ones: u64 = self.bits.iter().map(|w| w.count_ones() as u64).sum();
        ones as f64 / (self.rows * self.cols).max(1) as f64
    }
}
