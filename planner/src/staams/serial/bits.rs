//! A matrix of bits, row by row: the pairs of occupancies an overlap search reaches, a bit
//! each (a cell's 3 500 x 3 700 pairs in 1.6 MB, where a byte each took 13 MB and the
//! search's random reads of it missed the caches).

/// `rows x cols` bits, each row `words` 64-bit words.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Bits {
    rows: usize,
    cols: usize,
    words: usize,
    data: Vec<u64>,
}

impl Bits {
    /// All clear.
    pub(super) fn new(rows: usize, cols: usize) -> Bits {
        let words = cols.div_ceil(64);
        Bits {
            rows,
            cols,
            words,
            data: vec![0; rows * words],
        }
    }

    /// The matrix whose rows are `data`, `cols.div_ceil(64)` words each.
    pub(super) fn from_words(rows: usize, cols: usize, data: Vec<u64>) -> Bits {
        let words = cols.div_ceil(64);
        debug_assert_eq!(data.len(), rows * words);
        Bits {
            rows,
            cols,
            words,
            data,
        }
    }

    /// Rows.
    pub(super) fn rows(&self) -> usize {
        self.rows
    }

    /// Columns.
    #[cfg(test)]
    pub(super) fn cols(&self) -> usize {
        self.cols
    }

    /// Bit `(r, c)`.
    #[cfg(test)]
    pub(super) fn get(&self, r: usize, c: usize) -> bool {
        self.data[r * self.words + (c >> 6)] >> (c & 63) & 1 == 1
    }

    /// Sets bit `(r, c)`.
    pub(super) fn set(&mut self, r: usize, c: usize) {
        self.data[r * self.words + (c >> 6)] |= 1 << (c & 63);
    }

    /// Row `r`'s words.
    pub(super) fn row(&self, r: usize) -> &[u64] {
        &self.data[r * self.words..(r + 1) * self.words]
    }

    /// The set columns of row `r`, lowest first.
    pub(super) fn ones(&self, r: usize) -> impl Iterator<Item = usize> + '_ {
        self.row(r)
            .iter()
            .enumerate()
            .flat_map(|(w, &x)| bits(x).map(move |b| w * 64 + b))
    }

    /// True where no bit is set.
    pub(super) fn is_empty(&self) -> bool {
        self.data.iter().all(|&x| x == 0)
    }

    /// The columns as rows.
    pub(super) fn transpose(&self) -> Bits {
        let mut t = Bits::new(self.cols, self.rows);
        for r in 0..self.rows {
            for c in self.ones(r) {
                t.set(c, r);
            }
        }
        t
    }
}

/// The set bits of `m`, lowest first.
pub(super) fn bits(mut m: u64) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (m != 0).then(|| {
            let k = m.trailing_zeros() as usize;
            m &= m - 1;
            k
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_are_set_read_listed_and_transposed() {
        let mut b = Bits::new(3, 130);
        for (r, c) in [(0, 0), (0, 63), (0, 64), (2, 129), (1, 7)] {
            b.set(r, c);
        }
        assert!(b.get(0, 63) && b.get(2, 129) && !b.get(1, 8));
        assert_eq!(b.ones(0).collect::<Vec<_>>(), vec![0, 63, 64]);
        assert_eq!(b.ones(2).collect::<Vec<_>>(), vec![129]);
        let t = b.transpose();
        assert_eq!((t.rows(), t.cols()), (130, 3));
        assert!(t.get(129, 2) && t.get(7, 1) && t.get(64, 0) && !t.get(0, 1));
        assert_eq!(t.transpose(), b);
        assert!(!b.is_empty() && Bits::new(2, 2).is_empty());
    }
}
