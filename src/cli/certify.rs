//! `solve --polish` and `solve --certify TOL`: the drivers of `uavmilp::polish` and
//! `uavmilp::certify`, with their printed lines.

use uavmilp::certify::{self, Certificate, CertifyOptions};
use uavmilp::polish::{self, PolishOptions, Polished};
use uavmilp::{PlanOptions, Report, Scenario};

/// `--polish`: polishes the plan's verified trajectory on the exact risk and returns the
/// report of the polished trajectory (the plan's own when it has none to polish).
pub(super) fn polished(
    scenario: &Scenario,
    report: Report,
    quiet: bool,
) -> anyhow::Result<(Report, Option<Polished>)> {
    let Some(tr) = report
        .trajectory
        .as_ref()
        .filter(|_| report.has_verified_trajectory())
    else {
        if !quiet {
            println!("polish      nothing to polish: the plan has no verified trajectory");
        }
        return Ok((report, None));
    };
    let p = polish::polish(scenario, tr, &PolishOptions::default())?;
    if !quiet {
        println!("{}", polish_line(&p));
    }
    let out = certify::polished_report(scenario, &report, &p);
    Ok((out, Some(p)))
}

/// The summary line of a polish.
fn polish_line(p: &Polished) -> String {
    let change = if p.objective_before.abs() > 0.0 {
        100.0 * (p.objective_after - p.objective_before) / p.objective_before.abs()
    } else {
        0.0
    };
    format!(
        "polish      exact J {:.6} → {:.6} ({change:+.3} %), exposure {:.6e} → {:.6e}; {} LPs, {} steps accepted, {:.2} s; {}",
        p.objective_before,
        p.objective_after,
        p.exposure_before,
        p.exposure_after,
        p.iterations,
        p.accepted,
        p.time_s,
        p.stop
    )
}

/// The JSON report of a polished plan: its report with a `polish` section.
pub(super) fn polished_json(report: &Report, p: &Polished) -> String {
    let mut value = serde_json::to_value(uavmilp::output::json::JsonReport::of(report))
        .expect("reports serialise");
    if let serde_json::Value::Object(map) = &mut value {
        map.insert(
            "polish".into(),
            serde_json::to_value(p).expect("polishes serialise"),
        );
    }
    serde_json::to_string_pretty(&value).expect("reports serialise")
}

/// `--certify TOL`: the certificate, printing each round; its time limit is the solve's
/// (`--time-limit`, else the scenario's).
pub(super) fn certified(
    scenario: &Scenario,
    options: &PlanOptions,
    tol: f64,
    heading_cuts: bool,
    radial_wedges: Option<usize>,
    quiet: bool,
) -> anyhow::Result<Certificate> {
    anyhow::ensure!(
        tol.is_finite() && (0.0..1.0).contains(&tol),
        "--certify {tol}: expected a relative gap in [0, 1) such as 0.01"
    );
    let opts = CertifyOptions {
        time_limit_s: options.time_limit_s.unwrap_or(scenario.solver.time_limit_s),
        heading_cuts,
        radial_wedges,
        ..CertifyOptions::new(tol)
    };
    let show = |r: &certify::CertificateRound| {
        if quiet {
            return;
        }
        let num = |v: Option<f64>| v.map_or("none".to_string(), |v| format!("{v:.6}"));
        println!(
            "round {:<5} {} × {} cells, {} binaries, {} heading cuts{}, {}: LB {}, UB {} (its trajectory exact {}, polished {}), solve {:.2} s",
            r.round,
            r.cells[0],
            r.cells[1],
            r.binaries,
            r.heading_cuts,
            if r.proof_only {
                ", the last model proved further"
            } else {
                ""
            },
            r.status.word(),
            num(r.lower_bound),
            num(r.upper_bound),
            num(r.trajectory_exact),
            num(r.polished_exact),
            r.solve_time_s
        );
    };
    let c = certify::certify(scenario, options, &opts, &show)?;
    Ok(c)
}
