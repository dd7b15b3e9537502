//! The branch and bound's pruning rules against small instances built by hand, and the
//! generated boards, budgets and reference search the other test modules share.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;
use std::time::{Duration, Instant};

use super::{Budget, ExactResult, branch_and_bound};
use crate::staams::{
    ActionSpec, Bounds, GeneratorConfig, Instance, InstanceBuilder, NoClash, evaluate, generate,
};

/// The generated 8-task board of `seed`, with its clashes or without.
pub(super) fn board(seed: u64, clash: bool) -> Instance {
    let g = generate(&GeneratorConfig {
        tasks: 8,
        seed,
        ..GeneratorConfig::default()
    })
    .unwrap();
    if clash {
        g.instance
    } else {
        g.instance.with_clash(Arc::new(NoClash))
    }
}

/// A budget of `seconds` (and `nodes`, where set) on `workers` threads.
pub(super) fn budget(seconds: f64, nodes: Option<u64>, workers: usize) -> Budget {
    Budget {
        deadline: Instant::now() + Duration::from_secs_f64(seconds),
        nodes,
        workers,
    }
}

/// The reference: a complete, node-limited (so one-thread, reproducible) search.
pub(super) fn one_thread(inst: &Instance, bounds: &Bounds) -> ExactResult {
    branch_and_bound(
        inst,
        bounds,
        None,
        budget(60.0, Some(50_000_000), 1),
        &mut |_, _| {},
    )
}

/// A complete search from no incumbent, node-limited (so on one thread, reproducible).
fn complete_search(inst: &Instance) -> ExactResult {
    let r = branch_and_bound(
        inst,
        &Bounds::new(inst),
        None,
        Budget {
            deadline: Instant::now() + Duration::from_secs(60),
            nodes: Some(1_000_000),
            workers: 1,
        },
        &mut |_, _| {},
    );
    assert!(r.complete);
    r
}

/// One arm, three dots of 1 s: `f` and `x` at `L`, `t` at `M`, and `t` within 0.5 s
/// of `f`'s end. Home is at 0 on a line, `L` at 1, `M` at 0.6 (travel one second a
/// unit), so `x, f, t` takes 5.0 s and `f, t, x` 5.8 s; `f, x, t` misses the gap.
/// After `f, x` and after `x, f` the arm is at `L` at the same time with the same last
/// start, and `t` is released sooner after `f, x`: the visited-state rule took
/// `f, x` to dominate `x, f`, though only `x, f` can go on to `t` in time. The search
/// proved 5.8 s.
#[test]
fn a_state_that_misses_a_gap_later_does_not_dominate_one_that_keeps_it() {
    let mut b = InstanceBuilder::new();
    let arm = b.arm("arm");
    let (l, m) = (b.location("L", None), b.location("M", None));
    let (sl, sm) = (b.station(arm, l), b.station(arm, m));
    let dot = |at| vec![ActionSpec::new("dot", Some([1.0, 1.0]), vec![at])];
    let f = b.task("f", vec![], dot(l));
    let _x = b.task("x", vec![], dot(l));
    let t = b.task("t", vec![], dot(m));
    b.precedence(vec![f], vec![t], Some(0.5));
    let pos = move |s: usize| -> f64 {
        match s {
            s if s == sl => 1.0,
            s if s == sm => 0.6,
            _ => 0.0,
        }
    };
    let inst = b
        .build(
            move |_, from, to| (pos(from) - pos(to)).abs(),
            Arc::new(NoClash),
        )
        .unwrap();
    let r = complete_search(&inst);
    let best = r.best.unwrap();
    assert!(
        evaluate(&inst, &best.schedule.sequences)
            .unwrap()
            .feasible()
    );
    assert!(
        (best.schedule.makespan - 5.0).abs() < 1e-9,
        "best {} (x, f, t takes 5.0 s)",
        best.schedule.makespan
    );
    assert!(r.lower_bound <= 5.0 + 1e-9, "bound {}", r.lower_bound);
}

/// Arm 0 dots `f` at `L`, then does `u` (a dot at `P` or `Q`, then one at `R`), then
/// dots `t` at `M` within 3.3 s of `f`'s end; `u` waits for arm 1's 9 s `p`. Through
/// `P` `u` ends sooner (0.1 s from `P` to `R`, 0.3 s from `Q`), but the work from `f`
/// to `t` is 3.4 s against 3.2 s through `Q`: only `Q` keeps the gap, with `f` done
/// late. The chain rule kept the sooner chain alone, and the search found no plan.
#[test]
fn a_chain_that_ends_sooner_with_more_travel_does_not_hide_one_that_keeps_a_gap() {
    let mut b = InstanceBuilder::new();
    let (a0, a1) = (b.arm("left"), b.arm("right"));
    let spots = [("L", (-1.0, 0.0)), ("P", (0.1, 0.0)), ("Q", (-0.3, 0.0))];
    let spots = spots.iter().chain(&[("R", (0.0, 0.0)), ("M", (0.0, 0.2))]);
    let mut xy = [vec![(-1.0, 1.0)], vec![(5.0, 5.0)]];
    let mut at = Vec::new();
    for &(name, p) in spots {
        let l = b.location(name, None);
        b.station(a0, l);
        xy[0].push(p);
        at.push(l);
    }
    let s1 = b.location("S1", None);
    b.station(a1, s1);
    xy[1].push((5.0, 4.0));
    let [l, p, q, r, m] = at[..] else { panic!() };
    let act = |at: Vec<usize>| ActionSpec::new("dot", Some([1.0, 1.0]), at);
    let f = b.task_on("f", vec![a0], vec![act(vec![l])]);
    let u = b.task_on("u", vec![a0], vec![act(vec![p, q]), act(vec![r])]);
    let t = b.task_on("t", vec![a0], vec![act(vec![m])]);
    let w = b.task_on(
        "p",
        vec![a1],
        vec![ActionSpec::new("dot", Some([9.0, 9.0]), vec![s1])],
    );
    b.precedence(vec![f], vec![u], None);
    b.precedence(vec![w], vec![u], None);
    b.precedence(vec![u], vec![t], None);
    b.precedence(vec![f], vec![t], Some(3.3));
    let inst = b
        .build(
            move |a, from, to| {
                let ((x0, y0), (x1, y1)) = (xy[a][from], xy[a][to]);
                f64::hypot(x0 - x1, y0 - y1)
            },
            Arc::new(NoClash),
        )
        .unwrap();
    let r = complete_search(&inst);
    // t ends at 13.5 s, and M is 1.28 s from home
    let best = r.best.unwrap();
    let m = best.schedule.makespan;
    assert!((m - 14.7806).abs() < 1e-3, "best {m} (through Q: 14.78 s)");
    assert!(r.lower_bound <= m + 1e-9, "bound {}", r.lower_bound);
}
