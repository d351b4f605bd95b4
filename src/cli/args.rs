//! The command line as clap reads it, and the checks of its values that need no I/O
//! (each names the flag, the value and what was expected).

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};

use uavmilp::scenario::{FitKind, Formulation};
use uavmilp::{PlanOptions, Scenario, refine};

#[derive(Parser)]
#[command(
    name = "uavmilp",
    version,
    about = "UAV trajectory planning with MILP under radar detection risk"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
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
pub(crate) struct BenchArgs {
    /// Scenario files; without any, every file in benches/scenarios/.
    pub(crate) scenarios: Vec<PathBuf>,
    /// Formulations to compare, comma-separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "decomposed,canonical,paper"
    )]
    pub(crate) formulations: Vec<FormulationArg>,
    /// Runs of each formulation on each scenario (times are medians), at least 1.
    #[arg(long, default_value_t = 1)]
    pub(crate) repeats: usize,
    /// Wall-clock limit of each solve in seconds.
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    pub(crate) time_limit: f64,
    /// Solver threads of each run (2: the decomposed search solves two arrival steps at once).
    #[arg(long, default_value_t = 1)]
    pub(crate) threads: usize,
    /// Write the Markdown table here.
    #[arg(long, value_name = "PATH")]
    pub(crate) out: Option<PathBuf>,
    /// Write the rows as JSON here.
    #[arg(long, value_name = "PATH")]
    pub(crate) json: Option<PathBuf>,
    /// Certify each named scenario to the relative gap TOL instead (`solve --certify TOL`,
    /// one after the other): a table of LB, UB, gap, rounds and time. --time-limit is each
    /// certificate's; --formulations and --repeats do not apply.
    #[arg(
        long,
        value_name = "TOL",
        allow_negative_numbers = true,
        conflicts_with_all = ["formulations", "repeats"]
    )]
    pub(crate) certify: Option<f64>,
}

/// Options shared by every command that solves.
#[derive(Args, Clone)]
pub(crate) struct SolverArgs {
    /// Relative MIP gap (overrides solver.mip_rel_gap).
    #[arg(long, value_name = "G", allow_negative_numbers = true)]
    pub(crate) gap: Option<f64>,
    /// Wall-clock limit of each solve in seconds (overrides solver.time_limit_s).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub(crate) time_limit: Option<f64>,
    /// Model encoding (overrides model.formulation); all are exact.
    #[arg(long, value_enum, value_name = "NAME")]
    pub(crate) formulation: Option<FormulationArg>,
    /// Plane fit of the risk per cell (overrides risk.fit).
    #[arg(long, value_enum, value_name = "FIT")]
    pub(crate) fit: Option<FitArg>,
    /// Decomposed search without the grid-path exposure bounds and cuts (exact either way;
    /// for measuring what they bring).
    #[arg(long)]
    pub(crate) no_path_bounds: bool,
    /// Decomposed search without the split binaries on each step's cell choice (exact either
    /// way; for measuring what they bring, see docs/results.md).
    #[arg(long)]
    pub(crate) no_cell_splits: bool,
    /// The solver's random seed (another seed, another search tree to the same optimum; for
    /// measuring a change over several trees).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub(crate) seed: i32,
    /// Plans that follow another (refinement and certificate rounds, the front's second
    /// solves and inner budgets) start without the previous trajectory as MIP start (the
    /// optimum is the same; for measuring what the warm starts bring).
    #[arg(long)]
    pub(crate) no_warm_start: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum RefineOnArg {
    Error,
    Probability,
    Exposure,
}

impl From<RefineOnArg> for refine::RefineCriterion {
    fn from(a: RefineOnArg) -> Self {
        match a {
            RefineOnArg::Error => refine::RefineCriterion::Error,
            RefineOnArg::Probability => refine::RefineCriterion::Probability,
            RefineOnArg::Exposure => refine::RefineCriterion::Exposure,
        }
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum FitArg {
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
pub(crate) struct SweepArgs {
    /// Scenario file (TOML); without it, the built-in paper-fig6 scenario.
    pub(crate) scenario: Option<PathBuf>,
    /// Risk weights μ2, comma-separated.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        default_value = "0,2.7e4,2.8e4",
        allow_negative_numbers = true
    )]
    pub(crate) mu_risk: Vec<f64>,
    #[command(flatten)]
    pub(crate) solver: SolverArgs,
    /// Draw the trajectories here (.svg or .png).
    #[arg(long, value_name = "PATH")]
    pub(crate) plot: Option<PathBuf>,
    /// Write every report here as JSON.
    #[arg(long, value_name = "PATH")]
    pub(crate) json: Option<PathBuf>,
}

#[derive(Args)]
pub(crate) struct FrontArgs {
    /// Scenario file (TOML); without it, the built-in paper-fig6 scenario.
    pub(crate) scenario: Option<PathBuf>,
    /// Budgets between the two extremes (each gives one Pareto point at most), at most
    /// 100 (each costs two solves).
    #[arg(long, value_name = "N", default_value_t = 6)]
    pub(crate) points: usize,
    #[command(flatten)]
    pub(crate) solver: SolverArgs,
    /// Draw the front here (.svg or .png).
    #[arg(long, value_name = "PATH")]
    pub(crate) plot: Option<PathBuf>,
    /// Draw the front's trajectories here (.svg or .png).
    #[arg(long, value_name = "PATH")]
    pub(crate) plot_trajectories: Option<PathBuf>,
    /// Write the front here as JSON.
    #[arg(long, value_name = "PATH")]
    pub(crate) json: Option<PathBuf>,
}

#[derive(Args)]
pub(crate) struct RiskMapArgs {
    /// Scenario file (TOML); without it, the built-in paper-fig6 scenario.
    pub(crate) scenario: Option<PathBuf>,
    /// Folder for detection, linearised and relative-error maps.
    #[arg(long, value_name = "DIR")]
    pub(crate) out: PathBuf,
    /// Picture format: svg or png.
    #[arg(long, default_value = "svg")]
    pub(crate) format: String,
}

#[derive(Args)]
pub(crate) struct SolveArgs {
    /// Scenario file (TOML); without it, the built-in paper-fig6 scenario.
    pub(crate) scenario: Option<PathBuf>,
    /// Risk weight μ2 (overrides objective.mu_risk).
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub(crate) mu_risk: Option<f64>,
    #[command(flatten)]
    pub(crate) solver: SolverArgs,
    /// Re-fit finer cells along the trajectory and re-solve until the largest relative
    /// error of D_L along it is at most TOL (e.g. 0.1), reporting each round.
    #[arg(long, value_name = "TOL", allow_negative_numbers = true)]
    pub(crate) refine: Option<f64>,
    /// What --refine drives below TOL: `error`, the largest relative error of D_L along the
    /// trajectory, `probability`, the relative error |P_true − P_lin| / P_true of the
    /// mission's detection probability (radars with P_D models only), or `exposure`, the
    /// relative error |E_true − E_lin| / E_true of the whole exposure (for terrain masking:
    /// the cells follow the shadows' edges where the plan flies).
    #[arg(
        long,
        value_name = "WHAT",
        requires = "refine",
        default_value = "error"
    )]
    pub(crate) refine_on: RefineOnArg,
    /// Polish the plan's trajectory on the exact risk (same arrival step, obstacle sides and
    /// waypoint steps; sequential LP with a trust region) and report its exact J before and
    /// after.
    #[arg(long, conflicts_with_all = ["refine", "certify", "receding"])]
    pub(crate) polish: bool,
    /// Certify the gap to the exact-risk optimum: lower bound from the optimistic fit's MILP,
    /// upper bound from polished trajectories, cells refined until (UB − LB)/UB ≤ TOL (e.g.
    /// 0.01) or a limit; --time-limit is the whole certificate's.
    #[arg(long, value_name = "TOL", conflicts_with_all = ["refine", "receding"])]
    pub(crate) certify: Option<f64>,
    /// Certificate without heading cuts (the lower bound is valid either way; for measuring
    /// what they bring).
    #[arg(long, requires = "certify")]
    pub(crate) no_heading_cuts: bool,
    /// Certificate lower bounds with the radial bound on K wedges of bearing round the
    /// scenario's one radar (`risk.radial_wedges`; one radar, no terrain, no altitude layers).
    #[arg(long, value_name = "K", requires = "certify")]
    pub(crate) radial_wedges: Option<usize>,
    /// Solver threads; 1 (the default) is deterministic. With 2 or more the decomposed
    /// search solves two arrival steps at once, one thread each.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub(crate) threads: usize,
    /// Write the JSON report here (`-`: standard output; the summary then goes to stderr).
    #[arg(long, value_name = "PATH")]
    pub(crate) json: Option<PathBuf>,
    /// Write the trajectory as CSV here (`-`: standard output).
    #[arg(long, value_name = "PATH")]
    pub(crate) csv: Option<PathBuf>,
    /// Write the plan for another tool here, the format chosen by the extension: .geojson,
    /// .kml, .plan (QGroundControl), .waypoints (QGC WPL 110), .csv. Repeatable. All but
    /// .csv need the scenario's [geo] table; .plan and .waypoints a verified trajectory.
    #[arg(long, value_name = "PATH")]
    pub(crate) export: Vec<PathBuf>,
    /// Write .plan and .waypoints exports even when straight legs between the samples cut
    /// an obstacle (model.interstep_avoidance = false): the vehicle would fly through it.
    #[arg(long)]
    pub(crate) allow_cut_corners: bool,
    /// Write the MILP in CPLEX LP format here (before solving; the name must end in .lp).
    #[arg(long, value_name = "PATH")]
    pub(crate) write_lp: Option<PathBuf>,
    /// Draw the trajectory here (.svg or .png).
    #[arg(long, value_name = "PATH")]
    pub(crate) plot: Option<PathBuf>,
    /// Print the solver's log on stderr.
    #[arg(long)]
    pub(crate) log: bool,
    /// Print nothing on stdout.
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Plan by receding horizon: H steps per MILP, the first E flown before re-planning
    /// (e.g. 12:4); time.horizon_steps is then the mission's overall step limit. Overrides
    /// the scenario's [receding] table.
    #[arg(long, value_name = "H:E")]
    pub(crate) receding: Option<String>,
    /// With receding-horizon planning: the terminal cost is the straight-line time to the
    /// target only, without the visibility-graph cost-to-go.
    #[arg(long)]
    pub(crate) no_cost_to_go: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
#[value(rename_all = "lower")]
pub(crate) enum FormulationArg {
    /// One strengthened MILP per arrival step, stopped by a bound (default).
    Decomposed,
    /// The canonical model of docs/model.md as one MILP.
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
impl SolverArgs {
    /// The scenario with the command line's overrides of its own fields, validated again
    /// (an override may break an invariant the file alone kept, e.g. `--fit five-point` with
    /// `risk.heading_sectors`). `extra` names further overrides the caller made (`--mu-risk`).
    pub(crate) fn apply(
        &self,
        mut s: Scenario,
        source: Option<&Path>,
        extra: &[String],
    ) -> anyhow::Result<Scenario> {
        let mut given: Vec<String> = Vec::new();
        if let Some(fit) = self.fit {
            s.risk.fit = match fit {
                FitArg::LeastSquares => FitKind::LeastSquares,
                FitArg::FivePoint => FitKind::FivePoint,
                FitArg::Conservative => FitKind::Conservative,
                FitArg::Optimistic => FitKind::Optimistic,
            };
            let word = clap::ValueEnum::to_possible_value(&fit).map(|v| v.get_name().to_string());
            given.push(format!("--fit {}", word.unwrap_or_default()));
        }
        given.extend(extra.iter().cloned());
        if !given.is_empty() {
            let name = source.map_or("the built-in scenario".to_string(), |p| {
                p.display().to_string()
            });
            s.revalidate(&format!("{name} with {}", given.join(" ")))?;
        }
        Ok(s)
    }

    pub(crate) fn options(&self) -> anyhow::Result<PlanOptions> {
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
            without_cell_splits: self.no_cell_splits,
            random_seed: self.seed,
            without_warm_starts: self.no_warm_start,
            ..PlanOptions::default()
        })
    }
}

/// The scenario at `path`, or the built-in paper-fig6 scenario without one.
pub(crate) fn load(path: Option<&Path>) -> anyhow::Result<Scenario> {
    Ok(match path {
        Some(p) => Scenario::from_file(p)?,
        None => Scenario::paper_fig6(),
    })
}

/// Refuses a scenario with a `[receding]` table for `command` (sweep, front): their solves
/// plan the whole mission at once, which a scenario long enough to need a receding horizon
/// would not finish; better said than every weight hitting the limit.
pub(crate) fn refuse_receding(s: &Scenario, command: &str) -> anyhow::Result<()> {
    match s.receding {
        Some(r) => anyhow::bail!(
            "{command}: the scenario has a [receding] table (horizon_steps = {}, execute_steps = {}), \
             but {command} plans the whole mission in one MILP per point and does not do \
             receding-horizon planning yet; use `uavmilp solve --mu-risk W` per weight, or \
             remove the [receding] table to plan the whole mission at once",
            r.horizon_steps,
            r.execute_steps
        ),
        None => Ok(()),
    }
}
