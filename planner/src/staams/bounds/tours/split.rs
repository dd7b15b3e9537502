//! The search over the splits of the remaining tasks between the two arms' tables.

/// One task as the split sees it: its bit in each arm's table, and what it adds on an arm
/// whose table leaves it out.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Place {
    pub(super) bit: [usize; 2],
    pub(super) extra: [f64; 2],
}

/// One arm's part of a split: its table's set, what its tasks outside the table add, and
/// whether it has any task.
#[derive(Debug, Clone, Copy)]
pub(super) struct Part {
    pub(super) set: usize,
    pub(super) extra: f64,
    pub(super) any: bool,
}

impl Part {
    pub(super) const EMPTY: Part = Part {
        set: 0,
        extra: 0.0,
        any: false,
    };

    /// This part with task `p` on arm `a`.
    pub(super) fn with(self, p: &Place, a: usize) -> Part {
        Part {
            set: self.set | p.bit[a],
            extra: self.extra + p.extra[a],
            any: true,
        }
    }
}

/// One arm's side of [`Tours::split`](super::Tours::split): its tour column, its tours from the first task's
/// start, when it is free, and the time before which no task starts.
pub(super) struct Side<'a> {
    pub(super) g: &'a [f64],
    pub(super) h: &'a [f64],
    pub(super) time: f64,
    pub(super) floor: f64,
}

impl Side<'_> {
    /// The arm's least end with the tasks of `p`.
    pub(super) fn end(&self, p: Part) -> f64 {
        let v = self.time + self.g[p.set];
        if p.any {
            v.max(self.floor + self.h[p.set]) + p.extra
        } else {
            v
        }
    }
}

/// The least over the splits of `tasks` of the later arm's end, by branch and bound over
/// the tasks one by one: an arm's end only grows with its set (its tours, on metric
/// travel, are no shorter with one task more), so a partial split's two ends bound every
/// split that completes it.
pub(super) struct SplitSearch<'a> {
    pub(super) side: [Side<'a>; 2],
    pub(super) tasks: &'a [Place],
    pub(super) best: f64,
    pub(super) stop: f64,
    /// Steps left; once none are, the partial splits not yet searched count with their
    /// own ends (`open`: the least of those), so the result stays a bound.
    pub(super) steps: u32,
    pub(super) open: f64,
}

impl SplitSearch<'_> {
    /// Tasks from `i` on still to place; `parts[a]`: arm `a`'s so far.
    pub(super) fn go(&mut self, i: usize, parts: [Part; 2]) {
        let Some(p) = self.tasks.get(i) else {
            let v = self.side[0].end(parts[0]).max(self.side[1].end(parts[1]));
            self.best = self.best.min(v);
            return;
        };
        let to0 = [parts[0].with(p, 0), parts[1]];
        let to1 = [parts[0], parts[1].with(p, 1)];
        let low = |s: [Part; 2]| self.side[0].end(s[0]).max(self.side[1].end(s[1]));
        let (l0, l1) = (low(to0), low(to1));
        let order = if l0 <= l1 {
            [(l0, to0), (l1, to1)]
        } else {
            [(l1, to1), (l0, to0)]
        };
        for (l, s) in order {
            if l < self.best && self.best > self.stop {
                if self.steps == 0 {
                    self.open = self.open.min(l);
                } else {
                    self.steps -= 1;
                    self.go(i + 1, s);
                }
            }
        }
    }
}
