//! Command-line parsing and the human summary. Exit codes: 0 a verified trajectory was
//! produced (optimal or an incumbent at a limit), 1 none (infeasible, a limit without an
//! incumbent, a solver failure, or a trajectory the verifier rejected), 2 bad input or usage.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use clap::{Args, Parser, Subcommand};

use uavmilp::output::export::Format;
use uavmilp::output::plot::{self, Track};
use uavmilp::output::{self, csv, json};
use uavmilp::scenario::{FitKind, Formulation};
use uavmilp::{PlanOptions, PlanStatus, Report, Scenario, model, risk, solution};
use uavmilp::{bench, refine, tradeoff};

mod certify;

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
    /// Solve once per risk weight (in parallel) and overlay the trajectories (Figure 6).
    Sweep(SweepArgs),
    /// The Pareto front of arrival time against exposure (ε-constraint on the budget).
    Front(FrontArgs),
    /// Maps of the exact D, the fitted D_L and their relative error (Figures 4 and 5).
    RiskMap(RiskMapArgs),
    /// Run the benchmark suite: every formulation on every scenario, interleaved.
    Bench(BenchArgs),
}

#[derive(Args)]
struct BenchArgs {
    /// Scenario files; without any, every file in benches/scenarios/.
    scenarios: Vec<PathBuf>,
    /// Formulations to compare, comma-separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "decomposed,canonical,paper"
    )]
    formulations: Vec<FormulationArg>,
    /// Runs of each formulation on each scenario (times are medians).
    #[arg(long, default_value_t = 1)]
    repeats: usize,
    /// Wall-clock limit of each solve in seconds.
    #[arg(long, default_value_t = 60.0)]
    time_limit: f64,
    /// Write the Markdown table here.
    #[arg(long, value_name = "PATH")]
    out: Option<PathBuf>,
    /// Write the rows as JSON here.
    #[arg(long, value_name = "PATH")]
    json: Option<PathBuf>,
}

/// Options shared by every command that solves.
#[derive(Args, Clone)]
struct SolverArgs {
    /// Relative MIP gap (overrides solver.mip_rel_gap).
    #[arg(long, value_name = "G")]
    gap: Option<f64>,
    /// Wall-clock limit of each solve in seconds (overrides solver.time_limit_s).
    #[arg(long, value_name = "S")]
    time_limit: Option<f64>,
    /// Model encoding (overrides model.formulation); all are exact.
    #[arg(long, value_enum, value_name = "NAME")]
    formulation: Option<FormulationArg>,
    /// Plane fit of the risk per cell (overrides risk.fit).
    #[arg(long, value_enum, value_name = "FIT")]
    fit: Option<FitArg>,
    /// Decomposed search without the grid-path exposure bounds and cuts (exact either way;
    /// for measuring what they bring).
    #[arg(long)]
    no_path_bounds: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum RefineOnArg {
    Error,
    Probability,
}

impl From<RefineOnArg> for refine::RefineCriterion {
    fn from(a: RefineOnArg) -> Self {
        match a {
            RefineOnArg::Error => refine::RefineCriterion::Error,
            RefineOnArg::Probability => refine::RefineCriterion::Probability,
        }
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum FitArg {
    /// Least squares on 3×3 positions × 8 headings at v_max (canonical).
    LeastSquares,
    /// The paper's five-point interpolation.
    FivePoint,
    /// Planes shifted up to never under-estimate the risk on their cells (any heading).
    Conservative,
    /// Planes proven never to over-estimate the risk: the MILP's bound is a lower bound on
    /// the exact-risk optimum.
    Optimistic,
}

#[derive(Args)]
struct SweepArgs {
    /// Scenario file (TOML); without it, the built-in paper-fig6 scenario.
    scenario: Option<PathBuf>,
    /// Risk weights μ2, comma-separated.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        default_value = "0,2.7e4,2.8e4"
    )]
    mu_risk: Vec<f64>,
    #[command(flatten)]
    solver: SolverArgs,
    /// Draw the trajectories here (.svg or .png).
    #[arg(long, value_name = "PATH")]
    plot: Option<PathBuf>,
    /// Write every report here as JSON.
    #[arg(long, value_name = "PATH")]
    json: Option<PathBuf>,
}

#[derive(Args)]
struct FrontArgs {
    /// Scenario file (TOML); without it, the built-in paper-fig6 scenario.
    scenario: Option<PathBuf>,
    /// Budgets between the two extremes (each gives one Pareto point at most).
    #[arg(long, value_name = "N", default_value_t = 6)]
    points: usize,
    #[command(flatten)]
    solver: SolverArgs,
    /// Draw the front here (.svg or .png).
    #[arg(long, value_name = "PATH")]
    plot: Option<PathBuf>,
    /// Draw the front's trajectories here (.svg or .png).
    #[arg(long, value_name = "PATH")]
    plot_trajectories: Option<PathBuf>,
    /// Write the front here as JSON.
    #[arg(long, value_name = "PATH")]
    json: Option<PathBuf>,
}

#[derive(Args)]
struct RiskMapArgs {
    /// Scenario file (TOML); without it, the built-in paper-fig6 scenario.
    scenario: Option<PathBuf>,
    /// Folder for detection, linearised and relative-error maps.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Picture format: svg or png.
    #[arg(long, default_value = "svg")]
    format: String,
}

#[derive(Args)]
struct SolveArgs {
    /// Scenario file (TOML); without it, the built-in paper-fig6 scenario.
    scenario: Option<PathBuf>,
    /// Risk weight μ2 (overrides objective.mu_risk).
    #[arg(long, value_name = "X")]
    mu_risk: Option<f64>,
    #[command(flatten)]
    solver: SolverArgs,
    /// Re-fit finer cells along the trajectory and re-solve until the largest relative
    /// error of D_L along it is at most TOL (e.g. 0.1), reporting each round.
    #[arg(long, value_name = "TOL")]
    refine: Option<f64>,
    /// What --refine drives below TOL: `error`, the largest relative error of D_L along the
    /// trajectory, or `probability`, the relative error |P_true − P_lin| / P_true of the
    /// mission's detection probability (radars with P_D models only).
    #[arg(
        long,
        value_name = "WHAT",
        requires = "refine",
        default_value = "error"
    )]
    refine_on: RefineOnArg,
    /// Polish the plan's trajectory on the exact risk (same arrival step, obstacle sides and
    /// waypoint steps; sequential LP with a trust region) and report its exact J before and
    /// after.
    #[arg(long, conflicts_with_all = ["refine", "certify", "receding"])]
    polish: bool,
    /// Certify the gap to the exact-risk optimum: lower bound from the optimistic fit's MILP,
    /// upper bound from polished trajectories, cells refined until (UB − LB)/UB ≤ TOL (e.g.
    /// 0.01) or a limit; --time-limit is the whole certificate's.
    #[arg(long, value_name = "TOL", conflicts_with_all = ["refine", "receding"])]
    certify: Option<f64>,
    /// Solver threads; 1 (the default) is deterministic.
    #[arg(long, value_name = "N", default_value_t = 1)]
    threads: usize,
    /// Write the JSON report here.
    #[arg(long, value_name = "PATH")]
    json: Option<PathBuf>,
    /// Write the trajectory as CSV here.
    #[arg(long, value_name = "PATH")]
    csv: Option<PathBuf>,
    /// Write the plan for another tool here, the format chosen by the extension: .geojson,
    /// .kml, .plan (QGroundControl), .waypoints (QGC WPL 110), .csv. Repeatable. All but
    /// .csv need the scenario's [geo] table; .plan and .waypoints a verified trajectory.
    #[arg(long, value_name = "PATH")]
    export: Vec<PathBuf>,
    /// Write the MILP in CPLEX LP format here (before solving).
    #[arg(long, value_name = "PATH")]
    write_lp: Option<PathBuf>,
    /// Draw the trajectory here (.svg or .png).
    #[arg(long, value_name = "PATH")]
    plot: Option<PathBuf>,
    /// Print the solver's log on stderr.
    #[arg(long)]
    log: bool,
    /// Print nothing on stdout.
    #[arg(long)]
    quiet: bool,
    /// Plan by receding horizon: H steps per MILP, the first E flown before re-planning
    /// (e.g. 12:4); time.horizon_steps is then the mission's overall step limit. Overrides
    /// the scenario's [receding] table.
    #[arg(long, value_name = "H:E")]
    receding: Option<String>,
    /// With receding-horizon planning: the terminal cost is the straight-line time to the
    /// target only, without the visibility-graph cost-to-go.
    #[arg(long)]
    no_cost_to_go: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
#[value(rename_all = "lower")]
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
        Command::Sweep(args) => sweep(args),
        Command::Front(args) => front(args),
        Command::RiskMap(args) => risk_map(args),
        Command::Bench(args) => bench(args),
    }
}

fn bench(args: BenchArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        args.time_limit.is_finite() && args.time_limit > 0.0,
        "--time-limit {}: expected a positive number of seconds",
        args.time_limit
    );
    let files = if args.scenarios.is_empty() {
        bench::scenario_files(Path::new("benches/scenarios")).context("benches/scenarios")?
    } else {
        args.scenarios.clone()
    };
    let scenarios = files
        .iter()
        .map(|f| Scenario::from_file(f))
        .collect::<Result<Vec<_>, _>>()?;
    let options = bench::BenchOptions {
        formulations: args
            .formulations
            .iter()
            .map(|&f| Formulation::from(f))
            .collect(),
        repeats: args.repeats.max(1),
        time_limit_s: args.time_limit,
    };
    let rows = bench::run(&scenarios, &options, |line| eprintln!("{line}"));
    let table = bench::markdown(&rows, &options);
    print!("{table}");
    if let Some(path) = &args.out {
        output::write_atomic(path, table.as_bytes())?;
    }
    if let Some(path) = &args.json {
        output::write_atomic(path, bench::json(&rows).as_bytes())?;
    }
    let disagreements = bench::check_agreement(&rows);
    for d in &disagreements {
        eprintln!("uavmilp: formulations disagree: {d}");
    }
    Ok(if disagreements.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NO_TRAJECTORY)
    })
}

impl SolverArgs {
    /// The scenario with the command line's overrides of its own fields.
    fn apply(&self, mut s: Scenario) -> Scenario {
        if let Some(fit) = self.fit {
            s.risk.fit = match fit {
                FitArg::LeastSquares => FitKind::LeastSquares,
                FitArg::FivePoint => FitKind::FivePoint,
                FitArg::Conservative => FitKind::Conservative,
                FitArg::Optimistic => FitKind::Optimistic,
            };
        }
        s
    }

    fn options(&self) -> anyhow::Result<PlanOptions> {
        if let Some(g) = self.gap {
            anyhow::ensure!(
                g.is_finite() && (0.0..1.0).contains(&g),
                "--gap {g}: expected a number in [0, 1)"
            );
        }
        if let Some(t) = self.time_limit {
            anyhow::ensure!(
                t.is_finite() && t > 0.0,
                "--time-limit {t}: expected a positive number of seconds"
            );
        }
        Ok(PlanOptions {
            time_limit_s: self.time_limit,
            mip_rel_gap: self.gap,
            formulation: self.formulation.map(Formulation::from),
            without_path_bounds: self.no_path_bounds,
            ..PlanOptions::default()
        })
    }
}

/// A progress bar on stderr, drawn only when stderr is a terminal.
fn progress_bar(len: usize, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(len as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed}")
    {
        bar.set_style(style);
    }
    bar.set_message(what.to_string());
    bar
}

fn sweep(args: SweepArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.solver.apply(load(args.scenario.as_deref())?);
    for &mu in &args.mu_risk {
        anyhow::ensure!(
            mu.is_finite() && mu >= 0.0,
            "--mu-risk {mu}: expected finite weights ≥ 0"
        );
    }
    let options = args.solver.options()?;
    if let Some(path) = &args.plot {
        plot::check_picture_path(path).context("--plot")?;
    }
    let bar = progress_bar(args.mu_risk.len(), "sweep");
    let points = tradeoff::sweep(&scenario, &args.mu_risk, &options, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let rows: Vec<tradeoff::Row> = points
        .iter()
        .map(|p| tradeoff::Row::of(Some(p.parameter), &p.report, None))
        .collect();
    print!("{}", tradeoff::table("μ2", &rows));
    let mut files = Vec::new();
    if let Some(path) = &args.json {
        let entries: Vec<serde_json::Value> = points
            .iter()
            .map(|p| serde_json::json!({"mu_risk": p.parameter, "report": json::JsonReport::of(&p.report)}))
            .collect();
        files.push((
            path.clone(),
            serde_json::to_string_pretty(&entries)?.into_bytes(),
        ));
    }
    if let Some(path) = &args.plot {
        let tracks: Vec<Track> = points
            .iter()
            .map(|p| Track {
                label: format!("μ2 = {}", p.parameter),
                report: &p.report,
            })
            .collect();
        files.push((
            path.clone(),
            plot::render_trajectories(&scenario, &tracks, path)?,
        ));
    }
    output::write_all_atomic(&files)?;
    let all = points.iter().all(|p| p.report.has_verified_trajectory());
    Ok(if all {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NO_TRAJECTORY)
    })
}

fn front(args: FrontArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.solver.apply(load(args.scenario.as_deref())?);
    let options = args.solver.options()?;
    for (flag, path) in [
        ("--plot", &args.plot),
        ("--plot-trajectories", &args.plot_trajectories),
    ] {
        if let Some(path) = path {
            plot::check_picture_path(path).context(flag)?;
        }
    }
    let bar = progress_bar(args.points + 2, "front");
    let points = match tradeoff::front(&scenario, args.points, &options, &|| bar.inc(1)) {
        Ok(points) => points,
        Err(e) => {
            bar.finish_and_clear();
            eprintln!("uavmilp: no front: {e}");
            return Ok(ExitCode::from(EXIT_NO_TRAJECTORY));
        }
    };
    bar.finish_and_clear();
    let rows: Vec<tradeoff::Row> = points
        .iter()
        .map(|p| tradeoff::Row::of(p.budget, &p.report, Some(p.supported)))
        .collect();
    print!("{}", tradeoff::table("budget ε", &rows));
    let mut files = Vec::new();
    if let Some(path) = &args.json {
        let entries: Vec<serde_json::Value> = points
            .iter()
            .map(|p| {
                serde_json::json!({
                    "budget": p.budget,
                    "arrival_time_s": p.arrival_time_s,
                    "exposure_linear": p.exposure_linear,
                    "exposure_true": p.exposure_true,
                    "supported": p.supported,
                    "report": json::JsonReport::of(&p.report),
                })
            })
            .collect();
        files.push((
            path.clone(),
            serde_json::to_string_pretty(&entries)?.into_bytes(),
        ));
    }
    if let Some(path) = &args.plot {
        let marks: Vec<plot::FrontMark> = points
            .iter()
            .map(|p| plot::FrontMark {
                arrival_time_s: p.arrival_time_s,
                exposure_linear: p.exposure_linear,
                exposure_true: p.exposure_true,
                supported: p.supported,
            })
            .collect();
        let title = format!("{}: time vs exposure", scenario.display_name());
        files.push((path.clone(), plot::render_front(&title, &marks, path)?));
    }
    if let Some(path) = &args.plot_trajectories {
        let tracks: Vec<Track> = points
            .iter()
            .map(|p| Track {
                label: format!("t = {} s", p.arrival_time_s),
                report: &p.report,
            })
            .collect();
        files.push((
            path.clone(),
            plot::render_trajectories(&scenario, &tracks, path)?,
        ));
    }
    output::write_all_atomic(&files)?;
    Ok(ExitCode::SUCCESS)
}

fn risk_map(args: RiskMapArgs) -> anyhow::Result<ExitCode> {
    let scenario = load(args.scenario.as_deref())?;
    let written = plot::plot_risk_maps(&scenario, &args.out, &args.format)?;
    let detection = risk::RiskFunction::from_scenario(&scenario);
    let table = risk::RiskTable::from_scenario(&scenario, &detection);
    let fit = table.fit_error(&detection, scenario.vehicle.v_max_kms(), 7, 16);
    println!("{}", fit_grid(&table, &fit.per_cell));
    println!(
        "largest relative error of the {:?} fit: {:.2} % (cell {})",
        scenario.risk.fit,
        100.0 * fit.max_rel_error,
        fit.worst_cell
    );
    for path in written {
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The per-cell largest relative error as a grid, north at the top.
fn fit_grid(table: &risk::RiskTable, per_cell: &[f64]) -> String {
    let mut out = String::from("largest relative error per cell (%), rows from north to south:\n");
    for iy in (0..table.ny()).rev() {
        let row: Vec<String> = (0..table.nx())
            .map(|ix| format!("{:6.2}", 100.0 * per_cell[ix + table.nx() * iy]))
            .collect();
        out.push_str(&row.join(" "));
        out.push('\n');
    }
    out
}

fn load(path: Option<&Path>) -> anyhow::Result<Scenario> {
    Ok(match path {
        Some(p) => Scenario::from_file(p)?,
        None => Scenario::paper_fig6(),
    })
}

fn check(path: &Path) -> anyhow::Result<ExitCode> {
    let s = load(Some(path))?;
    let detection = risk::RiskFunction::from_scenario(&s);
    let table = risk::RiskTable::from_scenario(&s, &detection);
    let built = model::build(&s, &table);
    let size = solution::ModelSize::of(&built);
    let fit = table.fit_error(&detection, s.vehicle.v_max_kms(), 7, 16);
    println!("{}: valid", path.display());
    println!("  {}", solution::scenario_line(&s));
    if s.detection.has_probability() {
        let cap = s
            .objective
            .detection_probability_max
            .map_or(String::new(), |p| {
                format!(
                    "; P_detect ≤ {p} is the budget Σ g_t ≤ {:.6e}",
                    uavmilp::risk::probability::exposure_of_probability(p)
                )
            });
        println!(
            "  risk: every radar has a P_D model; the cells fit g/Δt with g = −ln(1 − p) per step{cap}"
        );
    }
    print!("{}", fit_grid(&table, &fit.per_cell));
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
    let mut scenario = args.solver.apply(load(args.scenario.as_deref())?);
    if let Some(mu) = args.mu_risk {
        anyhow::ensure!(
            mu.is_finite() && mu >= 0.0,
            "--mu-risk {mu}: expected a finite number ≥ 0"
        );
        scenario.objective.mu_risk = mu;
    }
    let base = args.solver.options()?;
    if let Some(path) = &args.plot {
        plot::check_picture_path(path).context("--plot")?;
    }
    let receding = receding_options(&args, &scenario)?;
    let exports = export_formats(&args.export, &scenario)?;
    let others = [&args.json, &args.csv, &args.plot];
    for (k, path) in args.export.iter().enumerate() {
        anyhow::ensure!(
            !args.export[..k].contains(path) && !others.iter().any(|o| o.as_ref() == Some(path)),
            "--export {}: that file is already an output of this run",
            path.display()
        );
    }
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
            let c = certify::certified(&scenario, &options, tol, args.quiet)?;
            let report = c.report.clone();
            certificate = Some(c);
            (scenario, report, None)
        }
        (None, None) => {
            let report = uavmilp::plan(&scenario, &options)?;
            let report = if args.polish {
                let (report, p) = certify::polished(&scenario, report, args.quiet)?;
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
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(limit as u64),
                indicatif::ProgressDrawTarget::stderr(),
            );
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "receding [{bar:30}] {pos}/{len} steps {elapsed} {msg}",
            ) {
                bar.set_style(style);
            }
            let run = uavmilp::receding::plan_receding(&scenario, &r, &options, &|it, flown| {
                bar.set_position(flown as u64);
                bar.set_message(format!(
                    "re-plan {}: {:.1} km to go, last solve {:.2} s",
                    it.index + 1,
                    it.distance_to_go_km,
                    it.solve_time_s
                ));
            })?;
            bar.finish_and_clear();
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
                (None, Some(p)) => certify::polished_json(&report, p),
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
    for (path, format) in &exports {
        match format.render(&scenario, &report) {
            Ok(text) => files.push((path.clone(), text.into_bytes())),
            Err(e) => refused.push(format!("{}: {e}", path.display())),
        }
    }
    if !refused.is_empty() {
        for why in &refused {
            eprintln!("uavmilp: {why}");
        }
        eprintln!("uavmilp: nothing written: a run writes all its outputs or none");
        if !args.quiet {
            print!("{}", summary(&scenario, &report));
        }
        return Ok(ExitCode::from(EXIT_NO_TRAJECTORY));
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
    output::write_all_atomic(&files)?;
    if !args.quiet {
        print!("{}", summary(&scenario, &report));
        if let Some(run) = &receding_run {
            print!("{}", receding_summary(run));
        }
        if let Some(c) = &certificate {
            println!("{:<11} {}", "certificate", c.summary_line());
        }
    }
    Ok(if report.has_verified_trajectory() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NO_TRAJECTORY)
    })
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

/// The receding-horizon lines of the summary: settings, outcome, per-iteration solve times.
fn receding_summary(run: &uavmilp::receding::RecedingReport) -> String {
    let (median, max) = run.solve_time_median_max_s();
    let flown: usize = run.iterations.iter().map(|i| i.steps_flown).sum();
    let dt = run.report.trajectory.as_ref().map_or(0.0, |t| t.dt_s);
    let mut out = format!(
        "{:<11} H = {}, E = {}, {}; {}: {} re-plan(s), {} steps flown; solve per re-plan median {:.3} s, max {:.3} s (Δt = {} s)\n",
        "receding",
        run.options.horizon_steps,
        run.options.execute_steps,
        if run.options.cost_to_go {
            "cost-to-go"
        } else {
            "no cost-to-go"
        },
        run.status.word(),
        run.iterations.len(),
        flown,
        median,
        max,
        dt
    );
    if let Some(m) = &run.message {
        out.push_str(&format!("{:<11} {m}\n", ""));
    }
    out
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
    let probability = criterion == refine::RefineCriterion::Probability;
    let show = |r: &refine::Round| {
        if quiet {
            return;
        }
        let pct = |e: Option<f64>| e.map_or("n/a".into(), |e| format!("{:.2} %", 100.0 * e));
        let num = |e: Option<f64>| e.map_or("n/a".into(), |e| format!("{e:.4e}"));
        let p = match (r.detection_probability, probability) {
            (None, _) => String::new(),
            (Some(p), false) => format!("  P_detect {:.4} %", 100.0 * p),
            (Some(p), true) => format!(
                "  P_detect {:.4} % (linearised {}, off by {})",
                100.0 * p,
                pct(r.detection_probability_linear),
                pct(r.probability_rel_error)
            ),
        };
        println!(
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
    };
    let opts = refine::RefineOptions {
        criterion,
        ..refine::RefineOptions::new(tol)
    };
    let result = refine::refine(scenario, options, &opts, &show)?;
    if !quiet {
        println!("refinement: {}", result.stop);
    }
    Ok(result)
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
        PlanStatus::Receding if r.has_verified_trajectory() => format!(
            "receding horizon — arrived; stitched from {} plan(s), NOT proven optimal for the whole mission",
            r.subproblems.len()
        ),
        PlanStatus::Receding => "receding horizon — did not arrive".into(),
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
        if let Some(p) = e.detection_probability {
            line(
                "detection",
                format!(
                    "P_detect {:.4} % along the trajectory (exact, 1 − Π(1 − p_t)); exposure above is Σ g_t = −ln(1 − P_detect)",
                    100.0 * p
                ),
            );
        }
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
