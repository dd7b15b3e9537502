//! A clash-aware lower bound for fixed arm sequences (a leaf of the branch and bound).
//!
//! Whatever the timing of given sequences, and whatever route an arm takes between two
//! actions (direct, via home, via any station), each arm's timeline is a series of *stays*
//! (from the last arrival at a station to the first departure from it, its actions inside;
//! two actions in a row at one station make two stays, as the arm may step away between
//! them) joined by *hops*: a hop leaves its station at `d` on some travel out of it, which lasts
//! at least the shortest travel out; it arrives at `a >= d + closed travel`, its last travel
//! lasting at least the shortest travel in. Tasks wait for their predecessors and a
//! single-task `max_gap` caps the time between its two tasks. Two occupancies of the two
//! arms cannot overlap when they surely clash: two stays whose dwells clash, or a stay and
//! a hop's first (last) travel when *every* travel out of (into) that station clashes with
//! the dwell. A hop's route is branched on when its direct travel would clash: either it
//! is direct (the arm is on that travel from departure to arrival, which then clash with
//! the other arm's stays and direct travels as the oracle says), or it goes to another
//! station first: to the nearest one by the time through it ([`search::VIA`] of them, each a
//! branch: the direct travel there, a stay, and a hop of its own from there on), or to any
//! other, and then takes at least the time through the next nearest. Whatever else a
//! route does in between is relaxed. The least makespan of that
//! relaxation is found by branching on the clashing overlaps (either one first), with
//! earliest times from a longest-path pass over the time lags at the root; a branch's new
//! lag raises only the times it moves (from the parent's, along the lags out of them), and
//! a positive cycle, which means no timing exists, shows as the new lag's own tail being
//! raised. The search stops at `cap` nodes, the bound then being the least value of
//! its open nodes. Where a node's timing has no overlap left and no hop on another route,
//! it may be a plan as it stands ([`super::leafplan`]).
//!
//! The same relaxation of a node's sequences, the prefix of every plan below it
//! ([`prefix_bound`]), bounds those plans too: each arm's last trip home then stands for
//! the rest of its plan (any route, at least the closed travel home), and the rest's work
//! counts against the arms' prefix ends.

use super::clash::Occupancy;
use super::instance::{ArmId, HOME, Instance, StationId};
use super::leafplan::{Step, realize};
use super::schedule::{Schedule, Sequences};

mod search;
#[cfg(test)]
mod tests;

const EPS: f64 = 1e-9;

/// Per arm, which stations' travels out of (into) them all clash with a dwell of the
/// other arm: `out[a][p * n_other + r]` when every travel of arm `a` from `p` clashes with
/// the other arm dwelling at `r`; `into` the same for travels to `p`. Also the shortest
/// travel out of and into each station.
pub(super) struct LegTables {
    out: [Vec<bool>; 2],
    into: [Vec<bool>; 2],
    out_min: [Vec<f64>; 2],
    in_min: [Vec<f64>; 2],
    n: [usize; 2],
    /// `stay[p * n[1] + r]`: arm 0 dwelling at `p` surely clashes with arm 1 at `r`.
    stay: Vec<bool>,
}

/// The clashes of [`LegTables`] (all but the shortest travels): the oracle's answers
/// alone, so an instance keeps them once worked out, for every branch and bound run on
/// it and on its copies with other travel times ([`Instance`]'s `legs`).
#[derive(Debug)]
pub(super) struct LegClash {
    out: [Vec<bool>; 2],
    into: [Vec<bool>; 2],
    n: [usize; 2],
    stay: Vec<bool>,
}

impl LegClash {
    fn new(inst: &Instance, n: [usize; 2]) -> LegClash {
        let mut c = LegClash {
            out: [vec![false; n[0] * n[1]], vec![false; n[1] * n[0]]],
            into: [vec![false; n[0] * n[1]], vec![false; n[1] * n[0]]],
            n,
            stay: (0..n[0] * n[1])
                .map(|i| {
                    let (p, r) = (i / n[1], i % n[1]);
                    inst.clashes_surely(0, Occupancy::Dwell(p), Occupancy::Dwell(r))
                })
                .collect(),
        };
        for a in 0..2 {
            let (na, nb) = (n[a], n[1 - a]);
            for p in 0..na {
                for r in 1..nb {
                    let dwell = Occupancy::Dwell(r);
                    c.out[a][p * nb + r] = (0..na)
                        .filter(|&x| x != p)
                        .all(|x| inst.clashes_surely(a, Occupancy::Travel(p, x), dwell));
                    c.into[a][p * nb + r] = (0..na)
                        .filter(|&x| x != p)
                        .all(|x| inst.clashes_surely(a, Occupancy::Travel(x, p), dwell));
                }
            }
        }
        c
    }
}

impl LegTables {
    /// The tables of a two-arm instance (`None` otherwise): the clashes the instance
    /// keeps ([`LegClash`]), worked out the first time, and its shortest travels.
    pub(super) fn new(inst: &Instance) -> Option<LegTables> {
        if inst.arms.len() != 2 {
            return None;
        }
        let n = [inst.arms[0].stations.len(), inst.arms[1].stations.len()];
        let kept = inst.legs.get_or_init(|| LegClash::new(inst, n));
        // (arms given other stations since: worked out again, not kept)
        let fresh;
        let c = if kept.n == n {
            kept
        } else {
            fresh = LegClash::new(inst, n);
            &fresh
        };
        let mut t = LegTables {
            out: c.out.clone(),
            into: c.into.clone(),
            out_min: [vec![f64::INFINITY; n[0]], vec![f64::INFINITY; n[1]]],
            in_min: [vec![f64::INFINITY; n[0]], vec![f64::INFINITY; n[1]]],
            n,
            stay: c.stay.clone(),
        };
        for (a, &na) in n.iter().enumerate() {
            let arm = &inst.arms[a];
            for p in 0..na {
                for x in (0..na).filter(|&x| x != p) {
                    t.out_min[a][p] = t.out_min[a][p].min(arm.travel(p, x));
                    t.in_min[a][p] = t.in_min[a][p].min(arm.travel(x, p));
                }
            }
        }
        Some(t)
    }
}

/// How far a relaxation's search goes: at most `cap` nodes (the bound then being the
/// least value of its open nodes), and the `via` nearest first stations on the way of a
/// hop's other routes each a branch of their own (with their travel there and a stay),
/// any other first station relaxed to the time through the next nearest. More names
/// cost more nodes where routes stay open, and leave fewer hops free to pass the other
/// arm unseen.
#[derive(Debug, Clone, Copy)]
pub(super) struct Effort {
    pub(super) cap: usize,
    pub(super) via: usize,
}

impl Effort {
    /// `cap` nodes, [`search::VIA`] first stations named.
    pub(super) const fn quick(cap: usize) -> Effort {
        Effort {
            cap,
            via: search::VIA,
        }
    }

    /// `cap` nodes, every first station named: no hop is left to "some other route".
    pub(super) const fn every(cap: usize) -> Effort {
        Effort {
            cap,
            via: usize::MAX,
        }
    }
}

/// A time point of the relaxation plus an offset.
type At = (usize, f64);

/// An interval of one arm's timeline, with what it occupies.
struct Iv {
    arm: ArmId,
    from: At,
    to: At,
    what: Piece,
    /// For a hop's direct travel: the hop (the interval exists only if the hop is direct).
    hop: Option<usize>,
}

/// A hop between two stays: departure and arrival nodes, its direct travel time and the
/// least time of any other route.
struct Hop {
    arm: ArmId,
    from: StationId,
    to: StationId,
    dep: usize,
    arr: usize,
    direct: f64,
}

/// What a hop's route is known to be.
#[derive(Clone, Copy, PartialEq)]
enum Route {
    Open,
    Direct,
    /// Through a given first station on the way (the rest of the way is a hop of its own).
    Via,
    Other,
}

#[derive(Clone, Copy)]
enum Piece {
    /// A stay at a station (not home).
    Stay(StationId),
    /// The first travel of a hop out of the station.
    Out(StationId),
    /// The last travel of a hop into the station.
    In(StationId),
    /// A hop's direct travel.
    Travel(StationId, StationId),
}

/// What a leaf's search needs of the instance to branch on routes.
#[derive(Clone, Copy)]
struct Cx<'a> {
    inst: &'a Instance,
    relax: &'a Instance,
    legs: Option<&'a LegTables>,
}

struct Leaf<'a> {
    cx: Option<Cx<'a>>,
    nodes: usize,
    /// The time points the base lags are indexed for (those a route branch adds come
    /// after).
    base: usize,
    /// `t[v] >= t[u] + lag`: the base lags of every node of the search.
    edges: Vec<(usize, usize, f64)>,
    /// The base lags by their tail: `out[first[u]..first[u + 1]]` leave `u`.
    first: Vec<usize>,
    out: Vec<(usize, f64)>,
    /// Per time point, the lags the current search node adds out of it.
    extra: Vec<Vec<(usize, f64)>>,
    /// Scratch for [`Leaf::add_lag`].
    stack: Vec<usize>,
    /// Each arm's final arrival home.
    ends: Vec<usize>,
    ivs: Vec<Iv>,
    /// Pairs of intervals (arm 0, arm 1) that cannot overlap.
    clashing: Vec<(usize, usize)>,
    hops: Vec<Hop>,
    /// Per hop, its route in the current search node.
    routes: Vec<Route>,
    searched: usize,
    cap: usize,
    /// How deep the search is now (its branches nest), at most [`search::DEPTH`].
    depth: usize,
    /// How many first stations on the way a hop's other routes name ([`Effort::via`]).
    via: usize,
    /// Timings of the searched nodes with no overlap left and no hop on another route,
    /// with their values: candidate plans.
    terminals: Vec<(f64, Vec<f64>)>,
    /// Per arm, its hops and actions in the time points above (to build a plan from a
    /// timing).
    steps: Vec<Vec<Step>>,
    /// For the sequences' prefix of a longer plan ([`prefix_bound`]): what the rest adds.
    shift: Option<Shift>,
}

/// A prefix timing's value ([`prefix_bound`]): the larger of its return `home` and half of
/// both arms' prefix `ends` plus the `work` still to come.
pub(super) fn prefix_value(home: f64, ends: [f64; 2], work: f64) -> f64 {
    home.max((ends[0] + ends[1] + work) / 2.0)
}

/// The rest of a plan after a prefix, as [`prefix_bound`] counts it: per arm the end of
/// its last action in the prefix (`None`: it has none) and its relaxed free time, and a
/// lower bound on the arms' time after their prefixes, summed over both.
struct Shift {
    last: [Option<At>; 2],
    time: [f64; 2],
    work: f64,
    /// The searched timings where the search stopped below `ub` (no overlap left, or the
    /// cap): their values and the arms' prefix ends.
    frontier: Vec<(f64, [f64; 2])>,
}

impl<'a> Leaf<'a> {
    /// Arm `a`'s stay at `at` from `from` (if it began) to the end of its last action
    /// there.
    fn close_stay(&mut self, a: ArmId, at: StationId, from: Option<At>, end: At) {
        if let Some(from) = from {
            self.ivs.push(Iv {
                arm: a,
                from,
                to: end,
                what: Piece::Stay(at),
                hop: None,
            });
        }
    }

    /// A relaxation with no time points yet, for `arms` arms.
    fn new(cx: Option<Cx<'a>>, effort: Effort, arms: usize) -> Self {
        Leaf {
            cx,
            nodes: 0,
            base: 0,
            edges: Vec::new(),
            first: Vec::new(),
            out: Vec::new(),
            extra: Vec::new(),
            stack: Vec::new(),
            ends: Vec::new(),
            ivs: Vec::new(),
            clashing: Vec::new(),
            hops: Vec::new(),
            routes: Vec::new(),
            searched: 0,
            depth: 0,
            cap: effort.cap,
            via: effort.via,
            terminals: Vec::new(),
            steps: vec![Vec::new(); arms],
            shift: None,
        }
    }
}

/// A lower bound on the makespan of every timing of `seqs` (see the module doc); `relax` is
/// `inst` with closed travel times, `legs` its [`LegTables`]. Values at or above `ub` are
/// not refined further. Also the best plan among the searched timings that are plans as
/// they stand (validated), if any is below `ub`.
pub(super) fn leaf_bound(
    inst: &Instance,
    relax: &Instance,
    legs: Option<&LegTables>,
    seqs: &Sequences,
    ub: f64,
    effort: Effort,
) -> (f64, Option<Schedule>) {
    let mut leaf = relaxation(inst, relax, legs, seqs, effort, None);
    let bound = leaf.least(ub);
    let mut terminals = std::mem::take(&mut leaf.terminals);
    terminals.sort_by(|x, y| x.0.total_cmp(&y.0));
    let plan = terminals
        .iter()
        .filter(|(v, _)| *v < ub - EPS)
        .find_map(|(_, es)| realize(inst, seqs, &leaf.steps, es))
        .filter(|p| p.makespan < ub - EPS);
    (bound, plan)
}

/// A lower bound on the makespan of every plan whose arm sequences begin with `seqs` (a
/// node of the branch and bound): the relaxation of [`leaf_bound`] on the prefix, where
/// each arm, after its last action there, goes home by any route (the rest of the plan,
/// unconstrained but for the closed travel home), and at least `work` more time is spent
/// by the two arms together after their prefixes end (no earlier than `time`, their
/// relaxed free times): a timing's value is the larger of its return home and half of
/// both arms' prefix ends plus `work`. So where the clashes of the prefix make an arm
/// wait, the wait counts against the capacity the rest needs. Values at or above `ub` are
/// not refined further.
///
/// Also the timings the search stopped at below `ub`, each as its value and the arms'
/// prefix ends (at least `time`), none later than another in both: every plan's prefix
/// ends are no earlier than one of them, so a bound that grows with the arms' free times
/// may be taken at each and the least kept.
#[allow(clippy::too_many_arguments)]
pub(super) fn prefix_bound(
    inst: &Instance,
    relax: &Instance,
    legs: Option<&LegTables>,
    seqs: &Sequences,
    ub: f64,
    effort: Effort,
    time: [f64; 2],
    work: f64,
) -> (f64, Vec<(f64, [f64; 2])>) {
    let shift = Shift {
        last: [None; 2],
        time,
        work,
        frontier: Vec::new(),
    };
    let mut leaf = relaxation(inst, relax, legs, seqs, effort, Some(shift));
    let v = leaf.least(ub);
    let mut points = leaf.shift.map(|s| s.frontier).unwrap_or_default();
    points.sort_by(|x, y| x.1[0].total_cmp(&y.1[0]).then(x.1[1].total_cmp(&y.1[1])));
    // least first in arm 0's end: a point is later than another in both where an
    // earlier one's arm 1 end is no later
    let mut kept: Vec<(f64, [f64; 2])> = Vec::with_capacity(points.len());
    for p in points {
        if !kept
            .iter()
            .any(|k| k.1[0] <= p.1[0] + EPS && k.1[1] <= p.1[1] + EPS && k.0 <= p.0 + EPS)
        {
            kept.push(p);
        }
    }
    (v, kept)
}

/// The relaxation of `seqs` ([`leaf_bound`]), or with `shift` of the prefix
/// ([`prefix_bound`]): the last trip home of each arm is then unrouted.
fn relaxation<'a>(
    inst: &'a Instance,
    relax: &'a Instance,
    legs: Option<&'a LegTables>,
    seqs: &Sequences,
    effort: Effort,
    shift: Option<Shift>,
) -> Leaf<'a> {
    let n = inst.tasks.len();
    let mut leaf = Leaf::new(Some(Cx { inst, relax, legs }), effort, seqs.arms.len());
    let prefix = shift.is_some();
    leaf.shift = shift;
    let node = |leaf: &mut Leaf| {
        leaf.nodes += 1;
        leaf.nodes - 1
    };
    // [task] -> (start node of its first action, (start node, duration) of its last)
    let mut span = vec![(usize::MAX, (usize::MAX, 0.0)); n];
    for (a, seq) in seqs.arms.iter().enumerate() {
        let acts: Vec<(usize, usize, StationId, f64)> = seq
            .iter()
            .flat_map(|v| {
                v.stations
                    .iter()
                    .enumerate()
                    .map(move |(k, &s)| (v.task, k, s, inst.duration(v.task, k)))
            })
            .collect();
        if acts.is_empty() {
            continue;
        }
        // Leave home: departure at d >= 0.
        let mut at = HOME;
        let mut depart = node(&mut leaf);
        let mut stay_from: Option<At> = None;
        let mut prev_end: Option<At> = None;
        for (i, &(task, k, s, dur)) in acts.iter().enumerate() {
            let start = node(&mut leaf);
            if s != at || prev_end.is_none() {
                let arrive = hop(
                    &mut leaf,
                    legs,
                    inst,
                    relax,
                    a,
                    (at, s),
                    depart,
                    prev_end,
                    stay_from,
                );
                leaf.edges.push((arrive, start, 0.0));
                stay_from = Some((arrive, 0.0));
                at = s;
            } else if let Some(end) = prev_end {
                // Same station again: the arm may step away in between, so the stay ends
                // with the last action and a new one starts with this one.
                leaf.edges.push((end.0, start, end.1));
                leaf.close_stay(a, at, stay_from, end);
                stay_from = Some((start, 0.0));
            }
            leaf.steps[a].push(Step::Act {
                task,
                k,
                station: s,
                start,
            });
            if span[task].0 == usize::MAX {
                span[task].0 = start;
            }
            span[task].1 = (start, dur);
            prev_end = Some((start, dur));
            // The next hop's departure (or the trip home after the last action).
            let last = i + 1 == acts.len();
            if last || acts[i + 1].2 != s {
                depart = node(&mut leaf);
            }
        }
        // Home after the last action; after a prefix, by whatever route the rest takes.
        if let (true, Some(end)) = (prefix, prev_end) {
            leaf.close_stay(a, at, stay_from, end);
            let home = node(&mut leaf);
            leaf.edges
                .push((end.0, home, end.1 + relax.arms[a].travel(at, HOME)));
            leaf.ends.push(home);
            if let Some(s) = leaf.shift.as_mut().filter(|_| a < 2) {
                s.last[a] = Some(end);
            }
        } else if prev_end.is_some() {
            let home = hop(
                &mut leaf,
                legs,
                inst,
                relax,
                a,
                (at, HOME),
                depart,
                prev_end,
                stay_from,
            );
            leaf.ends.push(home);
        }
    }
    for t in 0..n {
        let (first, _) = span[t];
        if first == usize::MAX {
            continue;
        }
        for &p in inst.preds(t) {
            let (last, dur) = span[p].1;
            if last != usize::MAX {
                leaf.edges.push((last, first, dur));
            }
        }
    }
    for p in &inst.precedences {
        if let (Some(g), [f], [t]) = (p.max_gap, p.first.as_slice(), p.then.as_slice()) {
            let ((last, dur), first) = (span[*f].1, span[*t].0);
            if last != usize::MAX && first != usize::MAX {
                // start(t) <= end(f) + g
                leaf.edges.push((first, last, -(g + dur)));
            }
        }
    }
    if inst.arms.len() == 2 {
        for i in 0..leaf.ivs.len() {
            leaf.pair_with_earlier(i);
        }
        // In the order of arm 0's intervals, then arm 1's: the order the search meets
        // overlaps in.
        leaf.clashing.sort_unstable();
    }
    leaf.routes = vec![Route::Open; leaf.hops.len()];
    leaf.index_lags();
    leaf
}

/// Whether intervals `x` and `y` of the two arms surely cannot overlap (see the module
/// doc).
fn surely_apart(inst: &Instance, legs: Option<&LegTables>, x: &Iv, y: &Iv) -> bool {
    match (x.what, y.what) {
        (Piece::Stay(p), Piece::Stay(r)) => match legs {
            Some(l) => {
                let (s0, s1) = if x.arm == 0 { (p, r) } else { (r, p) };
                l.stay.get(s0 * l.n[1] + s1).copied().unwrap_or(false)
            }
            None => inst.clashes_surely(x.arm, Occupancy::Dwell(p), Occupancy::Dwell(r)),
        },
        (Piece::Stay(r), Piece::Out(p)) | (Piece::Out(p), Piece::Stay(r)) => {
            let (mover, other) = if matches!(x.what, Piece::Out(_)) {
                (x.arm, y.arm)
            } else {
                (y.arm, x.arm)
            };
            legs.is_some_and(|l| r != HOME && l.out[mover][p * l.n[other] + r])
        }
        (Piece::Stay(r), Piece::In(p)) | (Piece::In(p), Piece::Stay(r)) => {
            let (mover, other) = if matches!(x.what, Piece::In(_)) {
                (x.arm, y.arm)
            } else {
                (y.arm, x.arm)
            };
            legs.is_some_and(|l| r != HOME && l.into[mover][p * l.n[other] + r])
        }
        (Piece::Travel(f, t), Piece::Stay(r)) if r != HOME => {
            inst.clashes_surely(x.arm, Occupancy::Travel(f, t), Occupancy::Dwell(r))
        }
        (Piece::Stay(r), Piece::Travel(f, t)) if r != HOME => {
            inst.clashes_surely(x.arm, Occupancy::Dwell(r), Occupancy::Travel(f, t))
        }
        (Piece::Travel(f, t), Piece::Travel(g, u)) => {
            inst.clashes_surely(x.arm, Occupancy::Travel(f, t), Occupancy::Travel(g, u))
        }
        _ => false,
    }
}

/// Adds arm `a`'s hop `from → to` leaving at node `depart`: the departure after the last
/// action (`prev_end`), the stay it ends (from `stay_from`), the arrival node (returned) at
/// least the closed travel later, and with `legs` its first and last travel and its direct
/// travel; and the hop as a step of the arm's plan.
#[allow(clippy::too_many_arguments)]
fn hop(
    leaf: &mut Leaf,
    legs: Option<&LegTables>,
    inst: &Instance,
    relax: &Instance,
    a: ArmId,
    (from, to): (StationId, StationId),
    depart: usize,
    prev_end: Option<At>,
    stay_from: Option<At>,
) -> usize {
    leaf.steps[a].push(Step::Hop {
        from,
        to,
        dep: depart,
    });
    if let Some(end) = prev_end {
        leaf.edges.push((end.0, depart, end.1));
        if let Some(start) = stay_from {
            leaf.ivs.push(Iv {
                arm: a,
                from: start,
                to: (depart, 0.0),
                what: Piece::Stay(from),
                hop: None,
            });
        }
    }
    leaf.nodes += 1;
    let arrive = leaf.nodes - 1;
    leaf.edges
        .push((depart, arrive, relax.arms[a].travel(from, to)));
    if let Some(l) = legs {
        add_hop(leaf, inst, a, (from, to), depart, arrive);
        leaf.ivs.push(Iv {
            arm: a,
            from: (depart, 0.0),
            to: (depart, l.out_min[a][from]),
            what: Piece::Out(from),
            hop: None,
        });
        leaf.ivs.push(Iv {
            arm: a,
            from: (arrive, -l.in_min[a][to]),
            to: (arrive, 0.0),
            what: Piece::In(to),
            hop: None,
        });
    }
    arrive
}

/// Registers the hop of arm `a` from `p` (departure node `dep`) to `q` (arrival `arr`):
/// its direct travel as an interval that exists once the hop is known to be direct.
fn add_hop(
    leaf: &mut Leaf,
    inst: &Instance,
    a: ArmId,
    (p, q): (StationId, StationId),
    dep: usize,
    arr: usize,
) {
    let direct = inst.arms[a].travel(p, q);
    if p == q || !direct.is_finite() {
        return;
    }
    leaf.ivs.push(Iv {
        arm: a,
        from: (dep, 0.0),
        to: (dep, direct),
        what: Piece::Travel(p, q),
        hop: Some(leaf.hops.len()),
    });
    leaf.hops.push(Hop {
        arm: a,
        from: p,
        to: q,
        dep,
        arr,
        direct,
    });
}
