//! Scale table for the STAAMS solver on generated boards (seed 1), optionally beside CP-SAT.
//!
//! ```text
//! cargo run --release -p duet-planner --example staams_scale -- [--export DIR] [--cpsat DIR] [--seed K] [SECONDS] [N...]
//! ```
//! (`--seed K`: the generator's board seed, default 1).
//! prints, per size, the time to the first feasible plan, the makespan, the lower bound and
//! the gap after SECONDS (default 10). `--export DIR` writes each instance as
//! `DIR/board_N.json` for `bench/cpsat/staams_cpsat.py`, and beside it
//! `DIR/board_N.hint.json`, the solver's first plan (the best of its greedy constructions,
//! before any search: the sequences and each action's times), a start CP-SAT may be given
//! (`staams_cpsat.py --hint`); `--cpsat DIR` reads its
//! `board_N.cpsat.json` and `board_N.cpsat-hint.json` answers (CP-SAT cold, and started
//! from the hint), times CP-SAT's sequences with this crate's decoder (which adds the
//! travel clashes CP-SAT does not model), validates them and adds the columns.

use std::time::Duration;

use duet_planner::staams::{
    Entry, GeneratorConfig, Occupancy, Schedule, Segment, Sequences, SolveOptions, Visit, evaluate,
    export_instance, export_travel_clashes, generate, solve, validate,
};

/// Up to this many tasks the export has the travels' clashes too (`travel_dwell`,
/// `travel_travel`), and CP-SAT models every clash (10 tasks: 5 MB of JSON). At 14 tasks
/// (17 MB) CP-SAT timed neither its own plans nor the hinted decisions within 10 s.
const FULL_UP_TO: usize = 10;

fn flag(args: &mut Vec<String>, name: &str) -> Option<String> {
    let i = args.iter().position(|a| a == name)?;
    let v = args.get(i + 1).cloned();
    args.drain(i..(i + 2).min(args.len()));
    v
}

/// The solver's first plan of `inst` (no move, no node: its greedy constructions' best) as
/// JSON: per arm the visits (task, stations), and every action's times.
fn hint_json(inst: &duet_planner::Instance) -> Result<String, Box<dyn std::error::Error>> {
    let opts = SolveOptions {
        time_limit: Duration::from_secs(1),
        move_limit: Some(0),
        node_limit: Some(0),
        exact_up_to: 0,
        ..SolveOptions::default()
    };
    let ev = solve(inst, &opts, &mut |_| {})?;
    let arms: Vec<serde_json::Value> = ev
        .schedule
        .sequences
        .arms
        .iter()
        .map(|seq| {
            seq.iter()
                .map(|v| serde_json::json!({"task": v.task, "stations": v.stations.to_vec()}))
                .collect()
        })
        .collect();
    let entries: Vec<serde_json::Value> = ev
        .schedule
        .entries
        .iter()
        .map(|e| {
            serde_json::json!({"task": e.task, "action": e.action, "arm": e.arm,
                "station": e.station, "start": e.start, "end": e.end})
        })
        .collect();
    let doc = serde_json::json!({
        "makespan": ev.schedule.makespan,
        "arms": arms,
        "entries": entries,
    });
    Ok(serde_json::to_string(&doc)?)
}

/// CP-SAT's answer for board `n` (`DIR/board_N{suffix}.json`) as four columns: its first
/// plan's time, its objective, its plan timed by the decoder with every clash, its bound.
fn cpsat_columns(dir: &str, n: usize, suffix: &str, inst: &duet_planner::Instance) -> String {
    let path = format!("{dir}/board_{n}{suffix}.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return " – | – | – | – | – |".into();
    };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return format!(" {path}: unreadable | | | | |");
    };
    let num = |k: &str| v.get(k).and_then(serde_json::Value::as_f64);
    let mut seqs = Sequences::empty(inst.arms.len());
    if let Some(arms) = v.get("arms").and_then(|a| a.as_array()) {
        for (a, seq) in arms.iter().enumerate() {
            for x in seq.as_array().into_iter().flatten() {
                let Some(task) = x.get("task").and_then(|t| t.as_u64()) else {
                    return format!(" {path}: a visit without a task | | | | |");
                };
                let task = task as usize;
                let stations = x
                    .get("stations")
                    .and_then(|s| s.as_array())
                    .map(|s| {
                        s.iter()
                            .filter_map(|y| y.as_u64())
                            .map(|y| y as usize)
                            .collect()
                    })
                    .unwrap_or_default();
                if let Some(sq) = seqs.arms.get_mut(a) {
                    sq.push(Visit { task, stations });
                }
            }
        }
    }
    if num("objective").is_none() {
        return format!(
            " – | no solution ({}) | – | – | – |",
            v.get("status").and_then(|s| s.as_str()).unwrap_or("?")
        );
    }
    // Without the travel clashes CP-SAT's timing is only for the dwell clashes: the
    // decoder's (next column) is the one that counts.
    let modelled = v.get("travel_clashes").and_then(|t| t.as_bool()) == Some(true);
    let own = match own_schedule(&v, inst, seqs.clone()) {
        Ok(_) if !modelled => "– (dwell clashes only)".to_string(),
        Ok(s) => match validate(inst, &s) {
            Ok(()) => format!("{:.2}", s.makespan),
            Err(e) => format!("invalid: {e}"),
        },
        Err(e) => e,
    };
    let timed = match evaluate(inst, &seqs) {
        Ok(ev) if ev.feasible() && validate(inst, &ev.schedule).is_ok() => {
            format!("{:.2}", ev.schedule.makespan)
        }
        _ => "infeasible".into(),
    };
    let f = |x: Option<f64>, p: usize| x.map_or("–".into(), |x| format!("{x:.p$}"));
    format!(
        " {} | {} | {} | {} | {} |",
        f(num("first_feasible"), 2),
        f(num("objective"), 2),
        own,
        timed,
        f(num("bound"), 2)
    )
}

/// CP-SAT's own timing of its plan (`timelines`, `entries`) as a [`Schedule`], for the
/// validator; an error (as a column) where the answer has none or is malformed.
fn own_schedule(
    v: &serde_json::Value,
    inst: &duet_planner::Instance,
    sequences: Sequences,
) -> Result<Schedule, String> {
    let bad = |what: &str| format!("malformed `{what}`");
    let num = |x: &serde_json::Value| x.as_f64();
    let idx = |x: &serde_json::Value| x.as_u64().map(|i| i as usize);
    let lines = v
        .get("timelines")
        .and_then(|t| t.as_array())
        .ok_or("no timeline")?;
    let mut timelines = Vec::new();
    for line in lines {
        let mut segs = Vec::new();
        for seg in line.as_array().ok_or_else(|| bad("timelines"))? {
            let x = seg.as_array().ok_or_else(|| bad("timelines"))?;
            let (occupancy, times) = match (x.first().and_then(|k| k.as_str()), x.len()) {
                (Some("dwell"), 4) => {
                    (Occupancy::Dwell(idx(&x[1]).ok_or_else(|| bad("dwell"))?), 2)
                }
                (Some("travel"), 5) => (
                    Occupancy::Travel(
                        idx(&x[1]).ok_or_else(|| bad("travel"))?,
                        idx(&x[2]).ok_or_else(|| bad("travel"))?,
                    ),
                    3,
                ),
                _ => return Err(bad("timelines")),
            };
            let start = num(&x[times]).ok_or_else(|| bad("timelines"))?;
            let end = num(&x[times + 1]).ok_or_else(|| bad("timelines"))?;
            segs.push(Segment {
                occupancy,
                start,
                end,
            });
        }
        timelines.push(segs);
    }
    let mut entries = Vec::new();
    for e in v
        .get("entries")
        .and_then(|e| e.as_array())
        .ok_or("no entries")?
    {
        let get = |k: &str| e.get(k).ok_or_else(|| bad("entries"));
        let (arm, station) = (idx(get("arm")?), idx(get("station")?));
        let (Some(arm), Some(station)) = (arm, station) else {
            return Err(bad("entries"));
        };
        entries.push(Entry {
            task: idx(get("task")?).ok_or_else(|| bad("entries"))?,
            action: idx(get("action")?).ok_or_else(|| bad("entries"))?,
            arm,
            station,
            location: inst
                .location_of(arm, station)
                .ok_or_else(|| bad("entries"))?,
            start: num(get("start")?).ok_or_else(|| bad("entries"))?,
            end: num(get("end")?).ok_or_else(|| bad("entries"))?,
        });
    }
    entries.sort_by(|a, b| a.start.total_cmp(&b.start).then(a.arm.cmp(&b.arm)));
    let makespan = v
        .get("objective")
        .and_then(|o| o.as_f64())
        .ok_or("no objective")?;
    Ok(Schedule {
        makespan,
        entries,
        timelines,
        sequences,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let export = flag(&mut args, "--export");
    let cpsat = flag(&mut args, "--cpsat");
    let board: u64 = flag(&mut args, "--seed").map_or(Ok(1), |s| s.parse())?;
    let secs: f64 = args.first().map_or(Ok(10.0), |s| s.parse())?;
    let sizes: Vec<usize> = if args.len() > 1 {
        args[1..]
            .iter()
            .map(|s| s.parse())
            .collect::<Result<_, _>>()?
    } else {
        vec![10, 25, 50, 100, 200]
    };
    let mut head =
        "| N | first feasible (s) | makespan (s) | lower bound (s) | gap | optimal | time (s) |"
            .to_string();
    let mut rule = "|---|---|---|---|---|---|---|".to_string();
    if cpsat.is_some() {
        for from in ["", " from Duet's first plan"] {
            head += &format!(
                " CP-SAT{from}: first (s) | objective | its timing, validated | its plan timed by the decoder | bound |"
            );
            rule += "---|---|---|---|---|";
        }
    }
    println!("{head}\n{rule}");
    for n in sizes {
        let g = generate(&GeneratorConfig {
            tasks: n,
            seed: board,
            ..GeneratorConfig::default()
        })?;
        if let Some(dir) = &export {
            std::fs::create_dir_all(dir)?;
            let mut doc = export_instance(&g.instance);
            if n <= FULL_UP_TO
                && let (Some(d), serde_json::Value::Object(t)) =
                    (doc.as_object_mut(), export_travel_clashes(&g.instance))
            {
                d.extend(t);
            }
            std::fs::write(
                format!("{dir}/board_{n}.json"),
                serde_json::to_string(&doc)?,
            )?;
            std::fs::write(
                format!("{dir}/board_{n}.hint.json"),
                hint_json(&g.instance)?,
            )?;
        }
        let opts = SolveOptions {
            time_limit: Duration::from_secs_f64(secs),
            ..SolveOptions::default()
        };
        let out = solve(&g.instance, &opts, &mut |_| {})?;
        validate(&g.instance, &out.schedule)?;
        let mut line = format!(
            "| {n} | {:.4} | {:.2} | {:.2} | {:.1} % | {} | {:.2} |",
            out.time_to_first,
            out.makespan,
            out.lower_bound,
            100.0 * out.gap(),
            out.optimal,
            out.solve_time
        );
        if let Some(dir) = &cpsat {
            line += &cpsat_columns(dir, n, ".cpsat", &g.instance);
            line += &cpsat_columns(dir, n, ".cpsat-hint", &g.instance);
        }
        println!("{line}");
    }
    Ok(())
}
