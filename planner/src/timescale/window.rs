//! The exact time-optimal profile: the envelope of all feasible profiles where it is
//! feasible itself, clarabel on windows around the few intervals where it is not.
//!
//! **Envelope.** [`reachability::envelope`] gives `u` with `b ≤ u` pointwise for every
//! feasible profile `b`. For fixed `b` the cone variables' best value is the traversal time
//! `T(b) = Σ 2Δs_k/(√b_k + √b_{k+1})` (`c_k = √b_k`, `d_k = 1/(c_k + c_{k+1})`), which is
//! non-increasing in every `b_k`. So if `u` satisfies every row it is the cone program's
//! optimum. On straight pieces it always does: there every row bounds `b_{k+1} − b_k`
//! (one coefficient positive, one negative), a set closed under pointwise maxima, whose
//! greatest element the envelope is.
//!
//! **Windows.** On blend arcs a joint with a small `q′_j` and a large `q″_j` gives a row
//! with two positive coefficients (`c₀b_k + c₁b_{k+1} ≤ 1`, a trade-off between
//! neighbours), and `u` may violate it: `u_k` and `u_{k+1}` are each reachable, not both.
//! Take a *window*: grid points `p..=q` containing every interval where `u` violates a
//! row. Its *window problem* is the cone program on those points with all their rows,
//! its speed caps tightened to `b ≤ u`, and nothing fixed at `p` or `q`. Let `h` be its
//! optimum and `z` be `h` in the window and `u` outside.
//!
//! **Lemma.** If `h_p = u_p` and `h_q = u_q`, then `z` is the full problem's optimum.
//! *Proof.* `z` satisfies every row: rows of window intervals because `h` does, the others
//! because `u` does (no violated row lies outside the window, and they only see points
//! where `z = u`). For any feasible `b`: its window part is feasible for the window
//! problem (`b ≤ u`), so the window intervals take at least `T_W(h)`; outside, `b ≤ u`
//! and the time is non-increasing in `b`, so those intervals take at least their time at
//! `u`, which is `z`'s there, since `z = u` on every point an outside interval touches.
//! So `T(b) ≥ T(z)`. ∎
//!
//! So each window (the violated intervals, padded by [`PAD`] points) is solved by
//! clarabel ([`super::active`]); a window whose optimum pulls a boundary below `u` grows
//! on that side (as far as the envelope under the window's values stays below `u`: the
//! ramps into and out of it) and is solved again. At a rest both are 0, so a window reaching the
//! path's ends or a sharp corner always passes. The assembled profile is checked against
//! every row; if that fails, or after [`MAX_ROUNDS`], the whole problem goes to clarabel.
//! Precision: `u` is exact to a relative 2⁻⁶⁰ (bisection); clarabel's parts to its
//! tolerances (gap 1e-6).

use super::TimescaleError;
use super::active;
use super::grid::Grid;
use super::reachability;

/// A window boundary passes when the window's optimum is within this fraction of `u`:
/// clarabel's profiles (gap 1e-6) sit up to ~1e-4 below binding bounds on acceleration
/// ramps, while a real pull (the window too small) is ~1e-3 or more.
const BOUNDARY: f64 = 1e-4;

/// The envelope counts as violating a row beyond this relative excess (it is exact to
/// 2⁻⁶⁰, so anything above rounding is a real violation).
const ROW_CHECK: f64 = 1e-9;

/// Relative excess allowed on any row of the assembled profile.
const VIOLATION: f64 = 1e-6;

/// Window-growing rounds before the whole problem goes to clarabel.
const MAX_ROUNDS: usize = 8;

/// Grid points added on each side of a marked run before the first solve.
const PAD: usize = 2;

/// The time-optimal profile `b` on `grid`: the full cone program's optimum.
pub(crate) fn solve(grid: &Grid) -> Result<Vec<f64>, TimescaleError> {
    let g = reachability::envelope(grid, reachability::BISECTIONS);
    let bad = violated_intervals(grid, &g);
    if bad.is_empty() {
        return Ok(g);
    }
    let kk = grid.intervals();
    let mut windows = initial_windows(grid, &g, &bad);
    let mut z = g.clone();
    for _ in 0..MAX_ROUNDS {
        let mut grown = false;
        let pending: Vec<usize> = (0..windows.len()).filter(|&i| !windows[i].done).collect();
        let parts = match solve_windows(
            grid,
            &g,
            &pending.iter().map(|&i| windows[i]).collect::<Vec<_>>(),
        ) {
            Ok(parts) => parts,
            Err(e @ TimescaleError::Infeasible { .. }) => return Err(e),
            Err(_) => return active::solve(grid),
        };
        for (&i, h) in pending.iter().zip(parts) {
            let w = &mut windows[i];
            let pulled = |i: usize, k: usize| h[i] < g[k] * (1.0 - BOUNDARY);
            w.pull = (pulled(0, w.first), pulled(h.len() - 1, w.last));
            z[w.first..=w.last].copy_from_slice(&h);
            if w.pull == (false, false) {
                (z[w.first], z[w.last]) = (g[w.first], g[w.last]);
                w.done = true;
            } else {
                grown = true;
            }
        }
        if !grown {
            // z is h (clarabel's, a tolerance short of its bounds) joined to u: lower it
            // onto an exactly feasible profile, the envelope under caps z. Only rows with
            // two positive coefficients can fail at an envelope (see
            // [`reachability::envelope`]) and z satisfies those, so the result does too.
            let b = capped_envelope(grid, &z, reachability::BISECTIONS);
            return if feasible(grid, &b) {
                Ok(b)
            } else {
                active::solve(grid)
            };
        }
        // How far do the pulled boundary values reach? The envelope under caps z follows
        // the ramps out of each pulled window until they meet u: grow the window to there.
        let e = capped_envelope(grid, &z, reachability::GUESS_BISECTIONS);
        let low = |k: usize| e[k] < g[k] * (1.0 - BOUNDARY);
        for w in windows.iter_mut().filter(|w| !w.done) {
            let old = (w.first, w.last);
            if w.pull.0 {
                while w.first > 0 && low(w.first - 1) {
                    w.first -= 1;
                }
                w.first = w.first.saturating_sub(PAD);
            }
            if w.pull.1 {
                while w.last < kk && low(w.last + 1) {
                    w.last += 1;
                }
                w.last = (w.last + PAD).min(kk);
            }
            if (w.first, w.last) == old {
                // No prediction: double the window on its pulled sides.
                let width = (w.last - w.first).max(4);
                if w.pull.0 {
                    w.first = w.first.saturating_sub(width);
                }
                if w.pull.1 {
                    w.last = (w.last + width).min(kk);
                }
            }
        }
        windows = merge(windows);
        // A window to be solved again starts from u (a merge may cover solved parts).
        for w in windows.iter().filter(|w| !w.done) {
            z[w.first..=w.last].copy_from_slice(&g[w.first..=w.last]);
        }
    }
    active::solve(grid)
}

/// The envelope of `grid` with its speed caps tightened to `caps`, to a relative
/// `2^-bisections`.
fn capped_envelope(grid: &Grid, caps: &[f64], bisections: usize) -> Vec<f64> {
    let mut capped = grid.clone();
    for (cap, &c) in capped.vcap.iter_mut().zip(caps) {
        *cap = cap.min(c.max(0.0));
    }
    reachability::envelope(&capped, bisections)
}

/// Grid points `first..=last` solved by clarabel.
#[derive(Debug, Clone, Copy)]
struct Window {
    first: usize,
    last: usize,
    done: bool,
    /// Whether the last solve pulled the (left, right) boundary below `u`.
    pull: (bool, bool),
}

/// The intervals where `b` violates a row (beyond [`ROW_CHECK`]), in increasing order.
fn violated_intervals(grid: &Grid, b: &[f64]) -> Vec<usize> {
    (0..grid.intervals())
        .filter(|&k| {
            grid.rows_of(k).iter().any(|r| {
                let (c0, c1) = grid.coeffs(k, r);
                c0 * b[k] + c1 * b[k + 1] > r.ub + ROW_CHECK * r.ub.abs().max(1.0)
            })
        })
        .collect()
}

/// Windows around the violated intervals, where a cheap feasible guess falls below `u`,
/// padded by [`PAD`] points and merged.
///
/// The guess: at each violated row scale `u_k` and `u_{k+1}` down until it holds, then take
/// the envelope under those caps (it lowers the ramps into and out of the dip). It lowers
/// both points where the optimum lowers about one, so its windows tend to be wide enough
/// for one round; the lemma does not rely on it.
fn initial_windows(grid: &Grid, u: &[f64], bad: &[usize]) -> Vec<Window> {
    let kk = grid.intervals();
    let mut caps = u.to_vec();
    for &k in bad {
        for r in grid.rows_of(k) {
            let (c0, c1) = grid.coeffs(k, r);
            let value = c0 * u[k] + c1 * u[k + 1];
            if c0 > 0.0 && c1 > 0.0 && value > r.ub {
                let scale = r.ub / value;
                caps[k] = caps[k].min(u[k] * scale);
                caps[k + 1] = caps[k + 1].min(u[k + 1] * scale);
            }
        }
    }
    let e = capped_envelope(grid, &caps, reachability::GUESS_BISECTIONS);
    let mut marked: Vec<bool> = e
        .iter()
        .zip(u)
        .map(|(&ek, &uk)| ek < uk * (1.0 - BOUNDARY))
        .collect();
    for &k in bad {
        marked[k] = true;
        marked[k + 1] = true;
    }
    let mut out = Vec::new();
    let mut k = 0;
    while k <= kk {
        if !marked[k] {
            k += 1;
            continue;
        }
        let start = k;
        while k <= kk && marked[k] {
            k += 1;
        }
        out.push(Window {
            first: start.saturating_sub(PAD),
            last: (k - 1 + PAD).min(kk),
            done: false,
            pull: (false, false),
        });
    }
    merge(out)
}

/// Merges overlapping windows (sorted by `first`); a merge of two is unsolved.
fn merge(mut windows: Vec<Window>) -> Vec<Window> {
    windows.sort_by_key(|w| w.first);
    let mut out: Vec<Window> = Vec::with_capacity(windows.len());
    for w in windows {
        match out.last_mut() {
            Some(prev) if w.first < prev.last => {
                prev.last = prev.last.max(w.last);
                prev.done = false;
            }
            _ => out.push(w),
        }
    }
    out
}

/// The window problems' optima (speed caps tightened to `u`), all in one cone program:
/// the windows' sub-grids stacked ([`Grid::stack`]), near-active rows taken at each
/// window's own reachability profile.
fn solve_windows(
    grid: &Grid,
    u: &[f64],
    windows: &[Window],
) -> Result<Vec<Vec<f64>>, TimescaleError> {
    let mut parts = Vec::with_capacity(windows.len());
    let mut guess = Vec::new();
    for w in windows {
        let mut sub = grid.slice(w.first, w.last);
        for (cap, &uk) in sub.vcap.iter_mut().zip(&u[w.first..=w.last]) {
            *cap = cap.min(uk);
        }
        guess.extend(reachability::solve_with(
            &sub,
            reachability::GUESS_BISECTIONS,
        )?);
        parts.push(sub);
    }
    let b = active::solve_from(&Grid::stack(&parts), &guess)?;
    let mut out = Vec::with_capacity(windows.len());
    let mut at = 0;
    for part in &parts {
        out.push(b[at..at + part.s.len()].to_vec());
        at += part.s.len();
    }
    Ok(out)
}

/// Whether `b` satisfies every row, speed cap and rest of `grid` (to [`VIOLATION`]).
fn feasible(grid: &Grid, b: &[f64]) -> bool {
    let caps = grid
        .vcap
        .iter()
        .zip(b)
        .all(|(&cap, &bk)| bk >= 0.0 && bk <= cap * (1.0 + VIOLATION));
    caps && (0..grid.intervals()).all(|k| {
        grid.rows_of(k).iter().all(|r| {
            let (c0, c1) = grid.coeffs(k, r);
            c0 * b[k] + c1 * b[k + 1] <= r.ub + VIOLATION * r.ub.abs().max(1.0)
        })
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::timescale::socp::{self, Objective};
    use crate::timescale::tests::random_case;
    use crate::timescale::{JointPath, Limits};
    use rand::SeedableRng;

    #[test]
    fn windows_give_the_full_problems_optimum() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
        let mut with_windows = 0;
        for case in 0..24 {
            let (_, _, grid) = random_case(&mut rng, case);
            let mut full = socp::solve(&grid, &Objective::TimeOptimal).unwrap();
            active::polish(&grid, &mut full);
            let b = solve(&grid).unwrap();
            assert!(feasible(&grid, &b), "case {case}: infeasible profile");
            let g = reachability::envelope(&grid, reachability::BISECTIONS);
            let bad = violated_intervals(&grid, &g);
            if !bad.is_empty() {
                with_windows += 1;
                let solved: usize = initial_windows(&grid, &g, &bad)
                    .iter()
                    .map(|w| w.last - w.first + 1)
                    .sum();
                eprintln!(
                    "case {case}: {} violated intervals, initial windows {solved} of {} points",
                    bad.len(),
                    grid.intervals() + 1
                );
            }
            let (tf, tw) = (grid.traversal_time(&full), grid.traversal_time(&b));
            eprintln!(
                "case {case}: full {tf} windows {tw} rel {:.2e}",
                (tw - tf) / tf
            );
            // The full solve is an interior-point optimum at a 1e-6 gap: the windowed one
            // may only be that much slower, and is never faster beyond row tolerances.
            assert!((tw - tf) / tf < 2e-6, "case {case}: {tw} vs full {tf}");
            assert!((tw - tf) / tf > -1e-5, "case {case}: {tw} vs full {tf}");
        }
        assert!(
            with_windows >= 6,
            "only {with_windows} cases needed clarabel"
        );
    }

    #[test]
    fn stacked_windows_solve_as_separate_problems() {
        let w = vec![
            vec![0.0, 0.3, 0.0, -1.2, 0.0, 0.8, 0.0],
            vec![0.6, 0.5, -0.3, -1.0, 0.4, 0.6, 0.5],
            vec![1.2, 0.2, -0.1, -1.5, 0.2, 1.0, 1.2],
            vec![0.9, -0.2, 0.4, -1.1, -0.5, 0.7, 0.3],
        ];
        let path = JointPath::new(w, 0.1).unwrap();
        let grid = Grid::new(&path, &Limits::iiwa14(""), 100).unwrap();
        let u = reachability::envelope(&grid, reachability::BISECTIONS);
        let windows = [(10, 30), (30, 45), (60, 90)].map(|(first, last)| Window {
            first,
            last,
            done: false,
            pull: (false, false),
        });
        let stacked = solve_windows(&grid, &u, &windows).unwrap();
        for (w, h) in windows.iter().zip(&stacked) {
            let alone = solve_windows(&grid, &u, &[*w]).unwrap().remove(0);
            let sub = grid.slice(w.first, w.last);
            let (ts, ta) = (sub.traversal_time(h), sub.traversal_time(&alone));
            assert_eq!(h.len(), w.last - w.first + 1);
            assert!(
                ((ts - ta) / ta).abs() < 2e-6,
                "{w:?}: stacked {ts} alone {ta}"
            );
        }
    }

    #[test]
    fn a_straight_path_needs_no_window() {
        let path = JointPath::new(
            vec![vec![0.0; 7], vec![1.0, -0.5, 0.3, 0.2, 0.0, 0.9, -1.0]],
            0.0,
        )
        .unwrap();
        let grid = Grid::new(&path, &Limits::iiwa14(""), 100).unwrap();
        let g = reachability::envelope(&grid, reachability::BISECTIONS);
        assert!(violated_intervals(&grid, &g).is_empty());
        let mut full = socp::solve(&grid, &Objective::TimeOptimal).unwrap();
        active::polish(&grid, &mut full);
        let (tf, tg) = (grid.traversal_time(&full), grid.traversal_time(&g));
        assert!(((tg - tf) / tf).abs() < 2e-6, "{tg} vs {tf}");
    }
}
