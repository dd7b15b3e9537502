//! The paper's Fig. 6 comparison on generated boards: STAAMS, demonstrated order, single
//! arm optimised, single arm in demonstrated order.
//!
//! `cargo run --release -p duet-planner --example staams_compare -- [SECONDS] [N...]`

use std::time::Duration;

use duet_planner::staams::{GeneratorConfig, SolveOptions, compare, generate, validate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let secs: f64 = args.first().map_or(Ok(2.0), |s| s.parse())?;
    let sizes: Vec<usize> = if args.len() > 1 {
        args[1..]
            .iter()
            .map(|s| s.parse())
            .collect::<Result<_, _>>()?
    } else {
        vec![10, 20]
    };
    println!(
        "| board | staams | demonstrated | single arm | single arm demonstrated | reduction vs demonstrated |"
    );
    println!("|---|---|---|---|---|---|");
    for n in sizes {
        for (label, bolts) in [("glue only", 0.0), ("glue + bolts", 0.4)] {
            let g = generate(&GeneratorConfig {
                tasks: n,
                seed: 2,
                bolt_share: bolts,
                ..GeneratorConfig::default()
            })?;
            let opts = SolveOptions {
                time_limit: Duration::from_secs_f64(secs),
                ..SolveOptions::default()
            };
            let c = compare(&g.instance, &opts)?;
            let mut cells = Vec::new();
            for s in &c.strategies {
                if let Some(sched) = &s.schedule {
                    if s.name.starts_with("single") {
                        // Validated against its own single-arm instance inside `compare`.
                    } else {
                        validate(&g.instance, sched)?;
                    }
                }
                cells.push(s.makespan().map_or("–".to_string(), |m| format!("{m:.2}")));
            }
            let red = match (c.strategies[0].makespan(), c.strategies[1].makespan()) {
                (Some(a), Some(b)) => format!("{:.0} %", 100.0 * (a - b) / b),
                _ => "–".into(),
            };
            println!("| {n} OVCs, {label} | {} | {red} |", cells.join(" | "));
        }
    }
    Ok(())
}
