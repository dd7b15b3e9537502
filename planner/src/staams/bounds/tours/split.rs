//! The search over the splits of the remaining tasks between the two arms' tables.

/// One task as the split sees it: its bit in each arm's table, and what it adds on an arm
/// whose table leaves it out.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Place {
    pub(super) bit: [usize; 2],
    pub(super) extra: [f64; 2],
    /// What it adds on an arm whose table leaves it out to a tour from a station (at
    /// least `extra`).
    pub(super) gextra: [f64; 2],
    /// What it adds at least to the arm's tour, wherever it goes in it (its margin, or
    /// `gextra` where the table leaves it out); set per search, as the margin depends on
    /// where the arm's tour starts.
    pub(super) margin: [f64; 2],
}

/// One arm's part of a split: its table's set, what its tasks outside the table add, and
/// whether it has any task.
#[derive(Debug, Clone, Copy)]
pub(super) struct Part {
    pub(super) set: usize,
    pub(super) extra: f64,
    pub(super) gextra: f64,
    pub(super) any: bool,
}

impl Part {
    pub(super) const EMPTY: Part = Part {
        set: 0,
        extra: 0.0,
        gextra: 0.0,
        any: false,
    };

    /// This part with task `p` on arm `a`.
    pub(super) fn with(self, p: &Place, a: usize) -> Part {
        Part {
            set: self.set | p.bit[a],
            extra: self.extra + p.extra[a],
            gextra: self.gextra + p.gextra[a],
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
    /// The arm's least end with the tasks of `p`. The tours from the first task's start
    /// (`h`) are never longer than those from a station (`g`), so the floor counts only
    /// where it is later than the arm is free (and `h`, one more read far into memory per
    /// step, is left alone otherwise).
    pub(super) fn end(&self, p: Part) -> f64 {
        let v = self.time + self.g[p.set];
        if !p.any {
            return v;
        }
        if self.floor > self.time {
            (v + p.gextra).max(self.floor + self.h[p.set] + p.extra)
        } else {
            v + p.gextra
        }
    }

    /// The arm's least end with the tasks of `p`, its floor left out: the term that the
    /// margins of further tasks add to.
    fn tour(&self, p: Part) -> f64 {
        self.time + self.g[p.set] + p.gextra
    }
}

/// What the tasks from some point on add at least: their margins on arm 0 for those only
/// it can do, on arm 1 for those only it can do, and the least on either arm for the
/// others.
pub(super) type Left = [f64; 3];

/// Per position in `tasks`, what the tasks from there on add at least ([`Left`]), one
/// more for the end.
pub(super) fn left_from(tasks: &[Place], out: &mut [Left]) {
    out[tasks.len()] = [0.0; 3];
    for (i, p) in tasks.iter().enumerate().rev() {
        let [m0, m1] = p.margin;
        let mut v = out[i + 1];
        match (m0.is_finite(), m1.is_finite()) {
            (true, true) => v[2] += m0.min(m1),
            (true, false) => v[0] += m0,
            (false, true) => v[1] += m1,
            (false, false) => v[2] = f64::INFINITY,
        }
        out[i] = v;
    }
}

/// The least over the splits of `tasks` of the later arm's end, by branch and bound over
/// the tasks one by one: an arm's end only grows with its set (its tours, on metric
/// travel, are no shorter with one task more), so a partial split's two ends bound every
/// split that completes it; so does the average of its two tours with the least margin of
/// each task still to place ([`left_from`]: each task adds at least its margin to the
/// tour of the arm it goes to). Over the first 60 nodes of 19-task boards 1 and 2 (in the
/// order before the largest-first one): 18.3 M and 2.7 M steps without them, 11.3 M and
/// 2.2 M with them.
pub(super) struct SplitSearch<'a> {
    pub(super) side: [Side<'a>; 2],
    pub(super) tasks: &'a [Place],
    /// `left[i]`: what `tasks[i..]` add at least ([`left_from`]).
    pub(super) left: &'a [Left],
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
        // A partial split's ends, and the work still to place: each arm's tour grows by
        // the margins of the tasks it takes, so the later end is at least the average of
        // the two tours with the rest at its least.
        let [f0, f1, shared] = self.left[i + 1];
        let low = |s: [Part; 2]| {
            let (t0, t1) = (self.side[0].tour(s[0]) + f0, self.side[1].tour(s[1]) + f1);
            let ends = self.side[0].end(s[0]).max(self.side[1].end(s[1]));
            ends.max(t0).max(t1).max((t0 + t1 + shared) / 2.0)
        };
        // Before reading a child's tours far into memory: the parent's tours (read by now)
        // with the task's margin on its arm bound the child's `low` from below, so a child
        // this prunes `low` would prune too, and the search is the same. Most of a node
        // bound's time at 19-20 tasks is these reads; one worker, a 20 000-move local
        // search and 2 000 nodes (`STAAMS_WORKERS=1 STAAMS_NODES=2000 … staams_probe -- N
        // K 100 0.06 0.4 2 10 20000`), three runs each against the build before it, user
        // time of the whole solve: 19/1 4.73-5.30 -> 4.39-4.63 s, 19/2 2.10-2.25 ->
        // 1.79-1.86 s, 20/1 5.85-6.32 -> 5.05-5.41 s, the same plans and bounds.
        let here = [self.side[0].tour(parts[0]), self.side[1].tour(parts[1])];
        let cheap = |a: usize| {
            let (mut t0, mut t1) = (here[0] + f0, here[1] + f1);
            if a == 0 {
                t0 += p.margin[0];
            } else {
                t1 += p.margin[1];
            }
            t0.max(t1).max((t0 + t1 + shared) / 2.0)
        };
        let inf = f64::INFINITY;
        let l0 = if cheap(0) < self.best { low(to0) } else { inf };
        let l1 = if cheap(1) < self.best { low(to1) } else { inf };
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
