//! Command-line parsing and the human summary. Exit codes: 0 a verified trajectory was
//! produced (optimal or an incumbent at a limit), 1 none (infeasible, a limit without an
//! incumbent, a solver failure, or a trajectory the verifier rejected), 2 bad input or usage.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use clap::{Args, Parser, Subcommand};

use uavmilp::output::{self, csv, json};
use uavmilp::scenario::Formulation;
use uavmilp::{PlanOptions, PlanStatus, Report, Scenario, model, risk, solution};

/// Exit code of bad input or usage.
pub const EXIT_BAD_INPUT: u8 = 2;
const EXIT_NO_TRAJECTORY: u8 = 1;

#[derive(Parser)]
#[command(
    name = "uavmilp",
    version,
    about = "UAV trajectory planning with MILP under radar detection risk"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a trajectory (the built-in paper-fig6 scenario when no file is given).
    Solve(SolveArgs),
    /// Validate a scenario and show its size, without solving.
    Check {
        /// Scenario file (TOML).
        scenario: PathBuf,
    },
}

#[derive(Args)]
struct SolveArgs {
    /// Scenario file (TOML); without it, the built-in paper-fig6 scenario.
    scenario: Option<PathBuf>,
    /// Risk weight μ2 (overrides objective.mu_risk).
    #[arg(long, value_name = "X")]
    mu_risk: Option<f64>,
    /// Relative MIP gap (overrides solver.mip_rel_gap).
    #[arg(long, value_name = "G")]
    gap: Option<f64>,
    /// Wall-clock limit of the solve in seconds (overrides solver.time_limit_s).
    #[arg(long, value_name = "S")]
    time_limit: Option<f64>,
    /// Model encoding (overrides model.formulation); all are exact.
    #[arg(long, value_enum, value_name = "NAME")]
    formulation: Option<FormulationArg>,
    /// Solver threads; 1 (the default) is deterministic.
    #[arg(long, value_name = "N", default_value_t = 1)]
    threads: usize,
    /// Write the JSON report here.
    #[arg(long, value_name = "PATH")]
    json: Option<PathBuf>,
    /// Write the trajectory as CSV here.
    #[arg(long, value_name = "PATH")]
    csv: Option<PathBuf>,
    /// Write the MILP in CPLEX LP format here (before solving).
    #[arg(long, value_name = "PATH")]
    write_lp: Option<PathBuf>,
    /// Print the solver's log on stderr.
    #[arg(long)]
    log: bool,
    /// Print nothing on stdout.
    #[arg(long)]
    quiet: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum FormulationArg {
    /// One strengthened MILP per arrival step, stopped by a bound (default).
    Decomposed,
    /// The canonical model of MODEL.md as one MILP.
    Canonical,
    /// The canonical model with the paper's cell encoding (Eqn 11, McCormick).
    Paper,
}

impl From<FormulationArg> for Formulation {
    fn from(f: FormulationArg) -> Formulation {
        match f {
            FormulationArg::Decomposed => Formulation::Decomposed,
            FormulationArg::Canonical => Formulation::Canonical,
            FormulationArg::Paper => Formulation::Paper,
        }
    }
}

/// Parses the command line and runs it.
pub fn run() -> anyhow::Result<ExitCode> {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_BAD_INPUT } else { 0 };
            let _ = e.print();
            return Ok(ExitCode::from(code));
        }
    };
    match cli.command {
        Command::Solve(args) => solve(args),
        Command::Check { scenario } => check(&scenario),
    }
}

fn load(path: Option<&Path>) -> anyhow::Result<Scenario> {
    Ok(match path {
        Some(p) => Scenario::from_file(p)?,
        None => Scenario::paper_fig6(),
    })
}

fn check(path: &Path) -> anyhow::Result<ExitCode> {
    let s = load(Some(path))?;
    let detection = risk::DetectionModel::from_scenario(&s);
    let table = risk::RiskTable::from_scenario(&s, &detection);
    let built = model::build(&s, &table);
    let size = solution::ModelSize::of(&built);
    let fit = table.fit_error(&detection, s.vehicle.v_max_kms(), 7, 16);
    println!("{}: valid", path.display());
    println!("  {}", solution::scenario_line(&s));
    println!(
        "  model: {} rows, {} columns, {} binaries; fit error up to {:.2} % (cell {})",
        size.rows,
        size.columns,
        size.binaries,
        100.0 * fit.max_rel_error,
        fit.worst_cell
    );
    if let Some(cause) = model::diagnose::obvious_infeasibility(&s, &table) {
        println!("  infeasible: {cause}");
    }
    Ok(ExitCode::SUCCESS)
}

fn solve(args: SolveArgs) -> anyhow::Result<ExitCode> {
    let mut scenario = load(args.scenario.as_deref())?;
    if let Some(mu) = args.mu_risk {
        anyhow::ensure!(
            mu.is_finite() && mu >= 0.0,
            "--mu-risk {mu}: expected a finite number ≥ 0"
        );
        scenario.objective.mu_risk = mu;
    }
    if let Some(g) = args.gap {
        anyhow::ensure!(
            g.is_finite() && (0.0..1.0).contains(&g),
            "--gap {g}: expected a number in [0, 1)"
        );
    }
    if let Some(t) = args.time_limit {
        anyhow::ensure!(
            t.is_finite() && t > 0.0,
            "--time-limit {t}: expected a positive number of seconds"
        );
    }
    if let Some(path) = &args.write_lp {
        let detection = risk::DetectionModel::from_scenario(&scenario);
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
        time_limit_s: args.time_limit,
        mip_rel_gap: args.gap,
        threads: args.threads,
        log: args.log,
        interrupt: Some(interrupt),
        formulation: args.formulation.map(Formulation::from),
    };
    let report = uavmilp::plan(&scenario, &options)?;
    if let Some(path) = &args.json {
        output::write_atomic(path, json::to_json(&report).as_bytes())?;
    }
    if let Some(path) = &args.csv {
        output::write_atomic(path, csv::to_csv(&report).as_bytes())?;
    }
    if !args.quiet {
        print!("{}", summary(&scenario, &report));
    }
    Ok(if report.has_verified_trajectory() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NO_TRAJECTORY)
    })
}

fn status_line(r: &Report) -> String {
    let gap = r
        .mip_gap
        .map_or(String::new(), |g| format!(", gap {:.2e}", g));
    match r.status {
        PlanStatus::Optimal => format!("optimal{gap}, {} nodes", r.nodes),
        PlanStatus::TimeLimit if r.trajectory.is_some() => {
            format!(
                "time limit reached — best trajectory found, NOT proven optimal{gap}, {} nodes",
                r.nodes
            )
        }
        PlanStatus::TimeLimit => "time limit reached without any trajectory".into(),
        PlanStatus::Interrupted if r.trajectory.is_some() => {
            format!("interrupted — best trajectory found, NOT proven optimal{gap}")
        }
        PlanStatus::Interrupted => "interrupted without any trajectory".into(),
        PlanStatus::Infeasible => "infeasible".into(),
        PlanStatus::Unbounded => "unbounded".into(),
        PlanStatus::Error => "solver error".into(),
    }
}

/// The short human summary printed on stdout.
fn summary(s: &Scenario, r: &Report) -> String {
    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("{k:<11} {v}\n"));
    line("scenario", solution::scenario_line(s));
    line("status", status_line(r));
    if let Some(m) = &r.message {
        line("why", m.clone());
    }
    if let (Some(step), Some(t)) = (r.arrival_step(), r.arrival_time_s()) {
        line("arrival", format!("step {step}, {t} s"));
    }
    if let Some(j) = r.objective {
        let bound = r
            .best_bound
            .map_or(String::new(), |b| format!(" (bound {b:.6})"));
        line("objective", format!("{j:.6}{bound}"));
    }
    if let Some(e) = &r.exposure {
        let err = e
            .max_rel_linearization_error
            .map_or("n/a (no radar)".into(), |x| format!("{:.2} %", 100.0 * x));
        line(
            "exposure",
            format!(
                "linearised {:.6e}, true {:.6e} D·s; largest linearisation error along the trajectory {err}",
                e.exposure_linear, e.exposure_true
            ),
        );
    }
    let solved = r
        .subproblems
        .iter()
        .filter(|p| p.status != "pruned")
        .count();
    line(
        "model",
        format!(
            "{} rows, {} columns, {} binaries ({:?} formulation, {} MILP(s) solved); risk fit error up to {:.2} % over the grid",
            r.model.rows,
            r.model.columns,
            r.model.binaries,
            r.formulation,
            solved,
            100.0 * r.fit_max_rel_error
        ),
    );
    line(
        "time",
        format!(
            "build {:.3} s, solve {:.3} s",
            r.build_time_s, r.solve_time_s
        ),
    );
    match &r.verification {
        Some(v) if v.passed => {
            let crossings = if v.segment_crossings.is_empty() {
                String::new()
            } else {
                format!(
                    "; note: {} segment(s) between samples cut an obstacle (set model.interstep_avoidance = true to forbid)",
                    v.segment_crossings.len()
                )
            };
            line("verifier", format!("passed{crossings}"));
        }
        Some(v) => {
            line(
                "verifier",
                format!(
                    "FAILED — {} violation(s); do not fly this trajectory",
                    v.violations.len()
                ),
            );
            for violation in v.violations.iter().take(10) {
                line("", format!("- {}", violation.message));
            }
        }
        None => {}
    }
    out
}
