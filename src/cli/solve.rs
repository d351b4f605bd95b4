//! `uavmilp solve`: one plan (or a refinement, or a receding-horizon run) and its outputs,
//! all rendered before any is written; Ctrl-C stops the solver and keeps its incumbent.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;

use uavmilp::observe::{Observer, Quiet};
use uavmilp::output::export::{ExportOptions, Format};
use uavmilp::output::plot::{self, Track};
use uavmilp::output::{self, csv, json};
use uavmilp::{PlanOptions, Scenario, model, refine, risk};

use super::args::{SolveArgs, load};
use super::outputs::{self, Kind, Outputs, say, sayln, tellln};
use super::{exit_code, progress, summary};

pub(crate) fn run(args: SolveArgs) -> anyhow::Result<ExitCode> {
    // The request: the scenario with every override of the command line, validated once
    // all are applied and before any work.
    let mut scenario = load(args.scenario.as_deref())?;
    let mut extra = Vec::new();
    if let Some(mu) = args.mu_risk {
        anyhow::ensure!(
            mu.is_finite() && mu >= 0.0,
            "--mu-risk {mu}: expected a finite number ≥ 0"
        );
        scenario.objective.mu_risk = mu;
        extra.push(format!("--mu-risk {mu}"));
    }
    let scenario = args
        .solver
        .apply(scenario, args.scenario.as_deref(), &extra)?;
    let base = args.solver.options()?;
    anyhow::ensure!(
        args.threads >= 1,
        "--threads {}: expected at least 1 solver thread",
        args.threads
    );
    let receding = receding_options(&args, &scenario)?;
    let exports = export_formats(&args.export, &scenario)?;
    if let Some(path) = &args.write_lp {
        anyhow::ensure!(
            path.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("lp")),
            "--write-lp {}: expected a file name ending in .lp (the model is written in CPLEX LP \
             format only)",
            path.display()
        );
    }
    // Every output is checked before any work: distinct files, folders that take them.
    let mut outputs = Outputs::default();
    outputs.add("--json", args.json.as_ref(), Kind::Text);
    outputs.add("--csv", args.csv.as_ref(), Kind::Text);
    outputs.add("--plot", args.plot.as_ref(), Kind::Picture);
    for path in &args.export {
        outputs.add("--export", Some(path), Kind::File);
    }
    outputs.add("--write-lp", args.write_lp.as_ref(), Kind::File);
    outputs.check()?;
    if let Some(path) = &args.write_lp {
        let detection = risk::RiskFunction::from_scenario(&scenario);
        let table = risk::RiskTable::from_scenario(&scenario, &detection);
        let built = model::build(&scenario, &table);
        output::write_atomic(path, built.milp.to_lp_string().as_bytes())
            .with_context(|| "--write-lp".to_string())?;
    }
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A second Ctrl-C ends the process at once.
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    }
    let options = PlanOptions {
        threads: args.threads,
        log: args.log,
        interrupt: Some(interrupt),
        ..base
    };
    let mut refinement = None;
    let mut polished = None;
    let mut certificate = None;
    let (scenario, report, receding_run) = match (receding, args.refine) {
        (None, None) if args.certify.is_some() => {
            let tol = args.certify.unwrap_or_default();
            let c = super::certify::certified(
                &scenario,
                &options,
                tol,
                !args.no_heading_cuts,
                args.radial_wedges,
                args.quiet,
            )?;
            let report = c.report.clone();
            certificate = Some(c);
            (scenario, report, None)
        }
        (None, None) => {
            let report = uavmilp::plan(&scenario, &options)?;
            let report = if args.polish {
                let (report, p) = super::certify::polished(&scenario, report, args.quiet)?;
                polished = p;
                report
            } else {
                report
            };
            (scenario, report, None)
        }
        (None, Some(tol)) => {
            let r = refine_rounds(&scenario, &options, tol, args.refine_on.into(), args.quiet)?;
            let pair = (r.scenario.clone(), r.report.clone());
            refinement = Some(r);
            (pair.0, pair.1, None)
        }
        (Some(r), _) => {
            let limit = scenario.time.horizon_steps as usize;
            let bar = progress::Receding::new(limit);
            let run = uavmilp::receding::plan_receding(&scenario, &r, &options, &bar)?;
            bar.finish();
            (scenario, run.report.clone(), Some(run))
        }
    };
    // Every output is rendered before any is written, then all are written together, or none.
    let mut files = Vec::new();
    if let Some(path) = &args.json {
        let text = match (&receding_run, &refinement) {
            (Some(run), _) => json::to_json_receding(run),
            (None, Some(r)) => json::to_json_refined(r),
            (None, None) => match (&certificate, &polished) {
                (Some(c), _) => c.to_json(),
                (None, Some(p)) => super::certify::polished_json(&report, p),
                (None, None) => json::to_json(&report),
            },
        };
        files.push((path.clone(), text.into_bytes()));
    }
    if let Some(path) = &args.csv {
        files.push((
            path.clone(),
            csv::to_csv_for(&scenario, &report).into_bytes(),
        ));
    }
    let mut refused = Vec::new();
    let export_options = ExportOptions {
        allow_cut_corners: args.allow_cut_corners,
    };
    for (path, format) in &exports {
        match format.render_with(&scenario, &report, &export_options) {
            Ok(text) => files.push((path.clone(), text.into_bytes())),
            Err(e) => refused.push(format!("{}: {e}", path.display())),
        }
    }
    if !refused.is_empty() {
        for why in &refused {
            tellln!("uavmilp: {why}");
        }
        tellln!("uavmilp: nothing written: a run writes all its outputs or none");
        if !args.quiet {
            say!(
                "{}",
                summary::summary(&scenario, &report, certificate.as_ref())
            );
        }
        return Ok(ExitCode::from(super::EXIT_NO_TRAJECTORY));
    }
    if let Some(path) = &args.plot {
        let label = match &receding_run {
            Some(run) => format!(
                "receding {}:{}{}, μ2 = {}",
                run.options.horizon_steps,
                run.options.execute_steps,
                if run.options.cost_to_go {
                    ""
                } else {
                    " without cost-to-go"
                },
                scenario.objective.mu_risk
            ),
            None => format!("μ2 = {}", scenario.objective.mu_risk),
        };
        let track = Track {
            label,
            report: &report,
        };
        files.push((
            path.clone(),
            plot::render_trajectories(&scenario, &[track], path)?,
        ));
    }
    outputs::write(files)?;
    if !args.quiet {
        say!(
            "{}",
            summary::summary(&scenario, &report, certificate.as_ref())
        );
        if let Some(run) = &receding_run {
            say!("{}", summary::receding(run));
        }
        if let Some(c) = &certificate {
            println!("{:<11} {}", "certificate", c.summary_line());
        }
    }
    Ok(exit_code(report.has_verified_trajectory()))
}

/// The receding-horizon settings of a solve: `--receding H:E` (cost-to-go unless
/// `--no-cost-to-go`), else the scenario's `[receding]` table; checked before solving.
fn receding_options(
    args: &SolveArgs,
    scenario: &Scenario,
) -> anyhow::Result<Option<uavmilp::receding::RecedingOptions>> {
    let mut options = match &args.receding {
        Some(text) => {
            Some(uavmilp::receding::RecedingOptions::parse(text).map_err(|e| anyhow::anyhow!(e))?)
        }
        None => scenario.receding.map(Into::into),
    };
    match &mut options {
        Some(o) => {
            if args.no_cost_to_go {
                o.cost_to_go = false;
            }
            // The free-end plans have one encoding and the final leg is decomposed: another
            // formulation would be ignored, and the JSON would not say what was used.
            let formulation = args
                .solver
                .formulation
                .map(uavmilp::scenario::Formulation::from)
                .unwrap_or(scenario.model.formulation);
            let name = match formulation {
                uavmilp::scenario::Formulation::Decomposed => "decomposed",
                uavmilp::scenario::Formulation::Canonical => "canonical",
                uavmilp::scenario::Formulation::Paper => "paper",
            };
            anyhow::ensure!(
                formulation == uavmilp::scenario::Formulation::Decomposed,
                "{}: receding-horizon planning (--receding or [receding]) builds its own \
                 free-end models and a decomposed final leg; drop the formulation or the \
                 receding horizon",
                match args.solver.formulation {
                    Some(_) => format!("--formulation {name}"),
                    None => format!("model.formulation = \"{name}\""),
                }
            );
            anyhow::ensure!(
                args.refine.is_none(),
                "--refine: not with receding-horizon planning (--receding or [receding]) yet"
            );
            anyhow::ensure!(
                scenario.mission.waypoints.is_empty(),
                "receding-horizon planning: the scenario has {} mission.waypoints: \
                 waypoints are not supported with --receding or [receding] yet",
                scenario.mission.waypoints.len()
            );
        }
        None => anyhow::ensure!(
            !args.no_cost_to_go,
            "--no-cost-to-go: only with --receding H:E or a [receding] table"
        ),
    }
    Ok(options)
}

/// The format of every `--export` path, checked before solving: a known extension, and a
/// `[geo]` table for the formats that place the plan on the Earth.
fn export_formats(
    paths: &[PathBuf],
    scenario: &Scenario,
) -> anyhow::Result<Vec<(PathBuf, Format)>> {
    paths
        .iter()
        .map(|path| {
            let format = Format::of_path(path).ok_or_else(|| {
                let ext = path.extension().map_or("no extension".to_string(), |e| {
                    format!("unknown extension `.{}`", e.to_string_lossy())
                });
                anyhow::anyhow!(
                    "--export {}: {ext}: expected one of {}",
                    path.display(),
                    Format::EXTENSIONS.join(", ")
                )
            })?;
            anyhow::ensure!(
                !format.needs_geo() || scenario.geo.is_some(),
                "--export {}: {} export: {}",
                path.display(),
                format.name(),
                uavmilp::geo::MISSING_GEO
            );
            Ok((path.clone(), format))
        })
        .collect()
}

/// `solve --refine TOL`: plans round after round, printing each, and returns the refinement.
fn refine_rounds(
    scenario: &Scenario,
    options: &PlanOptions,
    tol: f64,
    criterion: refine::RefineCriterion,
    quiet: bool,
) -> anyhow::Result<refine::Refinement> {
    anyhow::ensure!(
        tol.is_finite() && tol > 0.0,
        "--refine {tol}: expected a positive relative error such as 0.1"
    );
    let rounds = Rounds {
        probability: criterion == refine::RefineCriterion::Probability,
    };
    let opts = refine::RefineOptions {
        criterion,
        ..refine::RefineOptions::new(tol)
    };
    let result = if quiet {
        refine::refine(scenario, options, &opts, &Quiet)?
    } else {
        refine::refine(scenario, options, &opts, &rounds)?
    };
    if !quiet {
        sayln!("refinement: {}", result.stop);
    }
    Ok(result)
}

/// Prints each round of a refinement on stdout as it ends.
struct Rounds {
    /// The rounds drive the detection probability's error (else the largest error of D_L).
    probability: bool,
}

impl Observer<refine::Round> for Rounds {
    fn finished(&self, _index: usize, r: &refine::Round) {
        let pct = |e: Option<f64>| e.map_or("n/a".into(), |e| format!("{:.2} %", 100.0 * e));
        let num = |e: Option<f64>| e.map_or("n/a".into(), |e| format!("{e:.4e}"));
        let p = match (r.detection_probability, self.probability) {
            (None, _) => String::new(),
            (Some(p), false) => format!("  P_detect {:.4} %", 100.0 * p),
            (Some(p), true) => format!(
                "  P_detect {:.4} % (linearised {}, off by {})",
                100.0 * p,
                pct(r.detection_probability_linear),
                pct(r.probability_rel_error)
            ),
        };
        sayln!(
            "round {:<2} {:>3} × {:<3} cells  {:<10}  error on path {:>9}  exposure linear {} / true {}{}  {} binaries  solve {:.2} s",
            r.round,
            r.cells[0],
            r.cells[1],
            r.status.word(),
            pct(r.max_rel_error),
            num(r.exposure_linear),
            num(r.exposure_true),
            p,
            r.binaries,
            r.solve_time_s
        );
    }
}
