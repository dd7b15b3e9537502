//! The memory of a tour table: hundreds of megabytes written once, block by block.
//!
//! From the heap, each 4 KiB page of it costs a page fault on its first write: building
//! 20-task tables spent about as long in the kernel as in the dynamic program. An
//! anonymous mapping advised to transparent huge pages (`memmap2`, `MADV_HUGEPAGE`) faults
//! once per 2 MiB where the kernel allows it (`/sys/kernel/mm/transparent_hugepage/
//! enabled` of `madvise` or `always`; else it is small pages, as from the heap): both
//! arms' 20-task tables of boards 0-3 took half as long (0.57-0.72 s against 0.29-0.43 s,
//! the least of three builds). `memmap2` is the well-kept safe interface to `mmap` and
//! `madvise` (the workspace forbids `unsafe`), `bytemuck` views the mapping's bytes as
//! f64s.

use std::ops::{Deref, DerefMut};

use memmap2::{Advice, MmapMut};

/// `len` f64s, each `fill` at first.
pub(super) enum Floats {
    /// An anonymous mapping (page aligned, so a run of f64s) of `len` of them.
    Mapped(MmapMut, usize),
    /// Where no mapping was had (or none is worth it: below a huge page).
    Heap(Vec<f64>),
}

/// Below this many bytes the heap serves.
const MAP_FROM: usize = 4 << 20;

impl Floats {
    /// `len` f64s of `fill`.
    pub(super) fn new(len: usize, fill: f64) -> Floats {
        let bytes = len * std::mem::size_of::<f64>();
        if bytes >= MAP_FROM
            && let Ok(map) = MmapMut::map_anon(bytes)
        {
            // a hint: where the kernel declines, the small pages serve
            let _ = map.advise(Advice::HugePage);
            let mut f = Floats::Mapped(map, len);
            if fill != 0.0 {
                f.fill(fill);
            }
            return f;
        }
        Floats::Heap(vec![fill; len])
    }
}

impl Deref for Floats {
    type Target = [f64];

    fn deref(&self) -> &[f64] {
        match self {
            Floats::Mapped(map, len) => &bytemuck::cast_slice(&map[..])[..*len],
            Floats::Heap(v) => v,
        }
    }
}

impl DerefMut for Floats {
    fn deref_mut(&mut self) -> &mut [f64] {
        match self {
            Floats::Mapped(map, len) => &mut bytemuck::cast_slice_mut(&mut map[..])[..*len],
            Floats::Heap(v) => v,
        }
    }
}

impl Clone for Floats {
    fn clone(&self) -> Floats {
        let mut f = Floats::new(self.len(), 0.0);
        f.copy_from_slice(self);
        f
    }
}

impl std::fmt::Debug for Floats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Floats({} f64s)", self.len())
    }
}

#[cfg(test)]
mod tests {
    use super::{Floats, MAP_FROM};

    /// Below a mapping's worth the heap serves, above it a mapping (on Linux); either way
    /// every f64 starts at the fill, takes writes, and a clone is an equal copy of its own.
    #[test]
    fn floats_hold_their_fill_and_writes_wherever_they_live() {
        let big = MAP_FROM / 8 + 3;
        for (len, fill) in [(10, 2.5), (big, 0.0), (big, f64::INFINITY)] {
            let mut f = Floats::new(len, fill);
            assert_eq!(f.len(), len);
            if cfg!(target_os = "linux") {
                assert_eq!(
                    matches!(f, Floats::Mapped(..)),
                    len >= MAP_FROM / 8,
                    "{len}"
                );
            }
            assert!(f.iter().all(|&v| v == fill), "{len} of {fill}");
            f[len - 1] = 7.0;
            f[0] = -1.0;
            let c = f.clone();
            assert_eq!(c[..], f[..]);
            f[1] = 3.0;
            assert_ne!(c[1], 3.0, "the clone is a copy");
        }
    }
}
