//! Scale table for the STAAMS solver on generated boards (seed 1), optionally beside CP-SAT.
//!
//! ```text
//! cargo run --release -p duet-planner --example staams_scale -- [--export DIR] [--cpsat DIR] [SECONDS] [N...]
//! ```
//! prints, per size, the time to the first feasible plan, the makespan, the lower bound and
//! the gap after SECONDS (default 10). `--export DIR` writes each instance as
//! `DIR/board_N.json` for `bench/cpsat/staams_cpsat.py`; `--cpsat DIR` reads its
//! `board_N.cpsat.json` answers, times CP-SAT's sequences with this crate's decoder (which
//! adds the travel clashes CP-SAT does not model), validates them and adds the columns.

use std::time::Duration;

use duet_planner::staams::{
    GeneratorConfig, Sequences, SolveOptions, Visit, evaluate, export_json, generate, solve,
    validate,
};

fn flag(args: &mut Vec<String>, name: &str) -> Option<String> {
    let i = args.iter().position(|a| a == name)?;
    let v = args.get(i + 1).cloned();
    args.drain(i..(i + 2).min(args.len()));
    v
}

fn cpsat_columns(dir: &str, n: usize, inst: &duet_planner::Instance) -> String {
    let path = format!("{dir}/board_{n}.cpsat.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return " – | – | – | – |".into();
    };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return " unreadable | | | |".into();
    };
    let num = |k: &str| v.get(k).and_then(serde_json::Value::as_f64);
    let mut seqs = Sequences::empty(inst.arms.len());
    if let Some(arms) = v.get("arms").and_then(|a| a.as_array()) {
        for (a, seq) in arms.iter().enumerate() {
            for x in seq.as_array().into_iter().flatten() {
                let task = x.get("task").and_then(|t| t.as_u64()).unwrap_or(0) as usize;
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
            " – | no solution ({}) | – | – |",
            v.get("status").and_then(|s| s.as_str()).unwrap_or("?")
        );
    }
    let timed = match evaluate(inst, &seqs) {
        Ok(ev) if ev.feasible() && validate(inst, &ev.schedule).is_ok() => {
            format!("{:.2}", ev.schedule.makespan)
        }
        _ => "infeasible".into(),
    };
    let f = |x: Option<f64>, p: usize| x.map_or("–".into(), |x| format!("{x:.p$}"));
    format!(
        " {} | {} | {} | {} |",
        f(num("first_feasible"), 2),
        f(num("objective"), 2),
        timed,
        f(num("bound"), 2)
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let export = flag(&mut args, "--export");
    let cpsat = flag(&mut args, "--cpsat");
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
        head += " CP-SAT first (s) | CP-SAT objective (dwell clashes only) | CP-SAT plan timed with all clashes | CP-SAT bound |";
        rule += "---|---|---|---|";
    }
    println!("{head}\n{rule}");
    for n in sizes {
        let g = generate(&GeneratorConfig {
            tasks: n,
            seed: 1,
            ..GeneratorConfig::default()
        })?;
        if let Some(dir) = &export {
            std::fs::create_dir_all(dir)?;
            std::fs::write(format!("{dir}/board_{n}.json"), export_json(&g)?)?;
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
            line += &cpsat_columns(dir, n, &g.instance);
        }
        println!("{line}");
    }
    Ok(())
}
