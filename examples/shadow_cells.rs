//! Refines a terrain scenario's cells on the relative error of the whole exposure
//! (`refine::RefineCriterion::Exposure`, masked steps included) and prints each round — cells,
//! status, arrival, the linearised and the true masked exposure, the exact J — and the last
//! round's breakpoints as `risk.x_breaks_km` / `risk.y_breaks_km` lines (to plan with again).
//! `cargo run --release --example shadow_cells [SCENARIO.toml] [TIME_LIMIT_S] [ROUNDS] [TOL] [error]`
//! (default `benches/scenarios/terrain-jacksboro.toml`, 120 s per plan, 8 rounds, 0.1; `error`
//! refines on the largest relative error instead, for comparison).

use std::path::PathBuf;

use uavmilp::observe::Quiet;
use uavmilp::polish::exact_objective;
use uavmilp::refine::{RefineCriterion, RefineOptions, refine};
use uavmilp::{PlanOptions, Scenario, verify};

fn main() -> Result<(), uavmilp::Error> {
    let mut args = std::env::args().skip(1);
    let path = args.next().map_or_else(
        || PathBuf::from("benches/scenarios/terrain-jacksboro.toml"),
        PathBuf::from,
    );
    let mut number = |default: f64| {
        args.next()
            .and_then(|s| s.parse::<f64>().ok())
            .unwrap_or(default)
    };
    let limit = number(120.0);
    let rounds = number(8.0) as usize;
    let tol = number(0.1);
    let criterion = match args.next().as_deref() {
        Some("error") => RefineCriterion::Error,
        _ => RefineCriterion::Exposure,
    };
    let s = Scenario::from_file(&path)?;
    let options = PlanOptions {
        time_limit_s: Some(limit),
        ..PlanOptions::default()
    };
    let opts = RefineOptions {
        criterion,
        max_rounds: rounds,
        ..RefineOptions::new(tol)
    };
    let r = refine(&s, &options, &opts, &Quiet)?;
    println!(
        "| round | cells | status | arrival | linearised exposure | true masked exposure | exact J | binaries | solve |"
    );
    println!("|---:|---|---|---:|---:|---:|---:|---:|---:|");
    for round in &r.rounds {
        let exact_j = round
            .arrival_time_s
            .zip(round.exposure_true)
            .map(|(t, e)| s.objective.mu_time * t + s.objective.mu_risk * e);
        println!(
            "| {} | {} × {} | {} | {} s | {:.4} | {:.4} | {:.1} | {} | {:.1} s |",
            round.round,
            round.cells[0],
            round.cells[1],
            round.status.word(),
            round.arrival_time_s.unwrap_or(f64::NAN),
            round.exposure_linear.unwrap_or(f64::NAN),
            round.exposure_true.unwrap_or(f64::NAN),
            exact_j.unwrap_or(f64::NAN),
            round.binaries,
            round.solve_time_s
        );
    }
    println!("refinement: {}", r.stop);
    if let Some(tr) = &r.report.trajectory {
        let v = verify::verify(&r.scenario, tr);
        println!(
            "last round: exact J {:.3}, verifier {}",
            exact_objective(&r.scenario, tr),
            if v.passed { "passed" } else { "FAILED" }
        );
    }
    let list = |b: Vec<f64>| {
        b.iter()
            .map(|v| format!("{v}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("x_breaks_km = [{}]", list(r.scenario.x_breaks_km()));
    println!("y_breaks_km = [{}]", list(r.scenario.y_breaks_km()));
    Ok(())
}
