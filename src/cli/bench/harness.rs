//! The benchmark: every formulation on every scenario of a suite (`benches/scenarios/`), in
//! one process, and the figures that compare them.
//!
//! [`run`] plans each scenario with each formulation, interleaved (repeat r: formulation A, B,
//! C, then repeat r + 1), one solver thread each unless `threads` says otherwise, so that
//! machine noise hits the formulations alike. [`check_agreement`] is the correctness half: the exact formulations must agree on the
//! optimum. [`markdown`] and [`json`] are the reports.
//!
//! Times: the *solve time* is the time in HiGHS (summed over the MILPs the decomposition
//! solves one after the other; wall-clock where it solves two at once), the *build time* is fitting the risk planes and building the model(s); they are
//! kept apart. A run stopped by the time limit counts at the limit.
//!
//! It is part of the `uavmilp` command rather than of the library (it reads `/proc/cpuinfo`
//! and formats dates for its tables, which a library user does not need), and uses only the
//! library's public planning API: [`uavmilp::plan_with`] with a recording solver.
//!
//! Longer than 700 lines on purpose: one job (measure, check agreement, tabulate) whose
//! parts share the row type and its formatting; its tests are the last 230 lines.

use std::cell::RefCell;
use std::fmt::Write as _;
use std::rc::Rc;
use std::time::Instant;

use serde::Serialize;

use uavmilp::model::Milp;
use uavmilp::observe::Observer;
use uavmilp::scenario::{Formulation, Scenario};
use uavmilp::solution::ModelSize;
use uavmilp::solver::highs::Highs;
use uavmilp::solver::{MilpSolver, SolveOptions, SolveResult, SolverError};
use uavmilp::{PlanOptions, PlanStatus, Report, plan_with};

/// Relative tolerance within which two optimal objectives agree (the default MIP gap).
pub const AGREEMENT_REL_TOL: f64 = 1e-6;

/// Absolute slack added to [`AGREEMENT_REL_TOL`] (objectives are seconds plus weighted
/// exposure, so this is far below anything that matters).
pub const AGREEMENT_ABS_TOL: f64 = 1e-6;

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchOptions {
    /// The formulations to compare, in the order they run within a repeat.
    pub formulations: Vec<Formulation>,
    /// Runs of each formulation on each scenario (at least one); times are medians.
    pub repeats: usize,
    /// Wall-clock limit of each run's solve, seconds.
    pub time_limit_s: f64,
    /// Solver threads of each run (with 2 the decomposed search solves two arrival steps
    /// at once).
    pub threads: usize,
}

impl Default for BenchOptions {
    /// All three formulations, one repeat, 60 s.
    fn default() -> Self {
        BenchOptions {
            formulations: vec![
                Formulation::Decomposed,
                Formulation::Canonical,
                Formulation::Paper,
            ],
            repeats: 1,
            time_limit_s: 60.0,
            threads: 1,
        }
    }
}

/// What one formulation did on one scenario (the median run of its repeats).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchRow {
    /// The scenario's name.
    pub scenario: String,
    /// The formulation.
    pub formulation: Formulation,
    /// How the median run ended.
    pub status: PlanStatus,
    /// Why, where the status needs words (solver errors, infeasibility causes).
    pub message: Option<String>,
    /// Objective J of the trajectory found, if any.
    pub objective: Option<f64>,
    /// Best proven lower bound on J.
    pub best_bound: Option<f64>,
    /// Relative gap between the two.
    pub mip_gap: Option<f64>,
    /// Arrival step of the trajectory found.
    pub arrival_step: Option<usize>,
    /// Rows of the model that gave the answer (or of the last one solved).
    pub rows: usize,
    /// Columns of that model.
    pub columns: usize,
    /// Binary (integer) columns of that model.
    pub binaries: usize,
    /// MILPs handed to the solver (the decomposition solves one per arrival step it does not
    /// prune; the single-MILP formulations one).
    pub milps_solved: usize,
    /// Arrival steps the decomposition settled by bounds alone, without a solve.
    pub milps_pruned: usize,
    /// Rows of that model after HiGHS's presolve (`None` where HiGHS kept no presolved model).
    pub presolved_rows: Option<usize>,
    /// Columns of that model after HiGHS's presolve.
    pub presolved_columns: Option<usize>,
    /// Fitting the risk and building the model(s), seconds (median over repeats).
    pub build_time_s: f64,
    /// Time in the solver, seconds (median over repeats).
    pub solve_time_s: f64,
    /// Wall-clock time of the whole planning run, seconds (median over repeats).
    pub wall_time_s: f64,
    /// The solve time of every repeat, in the order they ran.
    pub solve_times_s: Vec<f64>,
    /// Branch-and-bound nodes.
    pub nodes: u64,
    /// (J − root bound) / |J| of the MILP that holds the trajectory found (for the
    /// decomposition, the one of its arrival step): the share of the answer the formulation and
    /// the solver's root cuts left to the tree. `None` without a trajectory or a root bound.
    pub root_gap: Option<f64>,
    /// True when there is a trajectory and the independent verifier passed it.
    pub verified: bool,
    /// The time limit the run had, seconds.
    pub time_limit_s: f64,
}

/// The scenario files (`*.toml`) of a directory, in natural order (digit runs compare as
/// numbers, so `cells-4x4` comes before `cells-12x12`): the default suite is
/// `scenario_files("benches/scenarios")`.
pub fn scenario_files(dir: &std::path::Path) -> std::io::Result<Vec<std::path::PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_file() && path.extension().is_some_and(|e| e == "toml") {
            files.push(path);
        }
    }
    files.sort_by_key(|p| natural_key(&p.file_name().unwrap_or_default().to_string_lossy()));
    Ok(files)
}

/// A sort key in which runs of digits compare as numbers.
fn natural_key(name: &str) -> Vec<(String, u64)> {
    let mut key = Vec::new();
    let mut text = String::new();
    let mut chars = name.chars().peekable();
    while let Some(&c) = chars.peek() {
        if c.is_ascii_digit() {
            let mut number = 0u64;
            while let Some(&d) = chars.peek().filter(|d| d.is_ascii_digit()) {
                number = number
                    .saturating_mul(10)
                    .saturating_add(u64::from(d as u8 - b'0'));
                chars.next();
            }
            key.push((std::mem::take(&mut text), number));
        } else {
            text.push(c);
            chars.next();
        }
    }
    key.push((text, 0));
    key
}

/// A model solved during a planning run, kept to presolve it once the run is over.
type Solved = (ModelSize, Rc<(Milp, SolveOptions)>);

/// The solver as the benchmark uses it: HiGHS, remembering the last model that produced a
/// point and the last model solved, so that their presolved sizes can be found after the
/// run (presolving during it would take time from the run's time limit).
struct Recorder {
    /// The last model with an incumbent.
    answer: RefCell<Option<Solved>>,
    /// The last model solved.
    last: RefCell<Option<Solved>>,
}

impl MilpSolver for Recorder {
    /// The second worker's solves go unrecorded: a run whose answer came from it has no
    /// presolved figures (they are kept only for the model the report describes).
    fn fork(&self) -> Option<Box<dyn MilpSolver + Send>> {
        Some(Box::new(Highs))
    }

    fn solve(&self, milp: &Milp, options: &SolveOptions) -> Result<SolveResult, SolverError> {
        let result = Highs.solve(milp, options)?;
        let size = ModelSize {
            rows: milp.rows.len(),
            columns: milp.columns.len(),
            binaries: milp.num_integers(),
        };
        let kept = (size, Rc::new((milp.clone(), options.clone())));
        // The search passes its incumbent's objective as the cutoff and keeps a new point
        // only below it: the last model with such a point is the one that gave the answer.
        let kept_by_search = result.outcome.incumbent().is_some_and(|point| {
            options
                .objective_cutoff
                .is_none_or(|cutoff| point.objective < cutoff)
        });
        if kept_by_search {
            *self.answer.borrow_mut() = Some(kept.clone());
        }
        *self.last.borrow_mut() = Some(kept);
        Ok(result)
    }
}

/// One planning run and what the benchmark keeps of it.
struct Measured {
    report: Result<Report, String>,
    wall_time_s: f64,
    presolved: Option<(usize, usize)>,
}

fn measure(scenario: &Scenario, formulation: Formulation, options: &BenchOptions) -> Measured {
    let recorder = Recorder {
        answer: RefCell::new(None),
        last: RefCell::new(None),
    };
    let options = PlanOptions {
        time_limit_s: Some(options.time_limit_s),
        threads: options.threads,
        formulation: Some(formulation),
        ..PlanOptions::default()
    };
    let start = Instant::now();
    let report = plan_with(scenario, &options, &recorder).map_err(|e| e.to_string());
    let wall_time_s = start.elapsed().as_secs_f64();
    let presolved = report.as_ref().ok().and_then(|r| {
        let kept = if r.objective.is_some() {
            recorder.answer.take()
        } else {
            recorder.last.take()
        };
        // Only figures of the very model the report describes.
        let (_, model) = kept.filter(|(size, _)| *size == r.model)?;
        Highs.presolved_size(&model.0, &model.1).ok().flatten()
    });
    Measured {
        report,
        wall_time_s,
        presolved,
    }
}

/// Median of a non-empty list (mean of the two middle values for an even count).
fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn solve_time(m: &Measured) -> f64 {
    m.report.as_ref().map_or(0.0, |r| r.solve_time_s)
}

/// The row of one formulation on one scenario from its repeats (all of them, at least one).
fn row_from(
    scenario: &Scenario,
    formulation: Formulation,
    runs: &[Measured],
    time_limit_s: f64,
) -> BenchRow {
    let solve_times_s: Vec<f64> = runs.iter().map(solve_time).collect();
    // The median run (the lower one for an even count) gives everything but the times.
    let mut order: Vec<usize> = (0..runs.len()).collect();
    order.sort_by(|&a, &b| solve_times_s[a].total_cmp(&solve_times_s[b]));
    let pick = &runs[order[(runs.len() - 1) / 2]];
    let build_times: Vec<f64> = runs
        .iter()
        .map(|m| m.report.as_ref().map_or(0.0, |r| r.build_time_s))
        .collect();
    let walls: Vec<f64> = runs.iter().map(|m| m.wall_time_s).collect();
    let mut row = BenchRow {
        scenario: scenario.display_name().to_string(),
        formulation,
        status: PlanStatus::Error,
        message: None,
        objective: None,
        best_bound: None,
        mip_gap: None,
        arrival_step: None,
        rows: 0,
        columns: 0,
        binaries: 0,
        milps_solved: 0,
        milps_pruned: 0,
        presolved_rows: pick.presolved.map(|p| p.0),
        presolved_columns: pick.presolved.map(|p| p.1),
        build_time_s: median(&build_times),
        solve_time_s: median(&solve_times_s),
        wall_time_s: median(&walls),
        solve_times_s,
        nodes: 0,
        root_gap: None,
        verified: false,
        time_limit_s,
    };
    match &pick.report {
        Err(why) => row.message = Some(why.clone()),
        Ok(r) => {
            row.status = r.status;
            row.message = r.message.clone();
            row.objective = r.objective;
            row.best_bound = r.best_bound;
            row.mip_gap = r.mip_gap;
            row.arrival_step = r.arrival_step();
            row.rows = r.model.rows;
            row.columns = r.model.columns;
            row.binaries = r.model.binaries;
            row.milps_pruned = r
                .subproblems
                .iter()
                .filter(|s| s.status == uavmilp::SubproblemStatus::Pruned)
                .count();
            row.milps_solved = r.subproblems.len() - row.milps_pruned;
            row.nodes = r.nodes;
            row.root_gap = root_gap(r);
            row.verified = r.has_verified_trajectory();
        }
    }
    row
}

/// The root gap of the MILP that holds the report's trajectory ([`BenchRow::root_gap`]).
fn root_gap(r: &Report) -> Option<f64> {
    let j = r.objective?;
    let arrival = r.arrival_step();
    let holder = r
        .subproblems
        .iter()
        .rev()
        .find(|p| p.arrival_step.is_none() || p.arrival_step == arrival)?;
    let bound = holder.root_bound?;
    Some(((j - bound) / j.abs().max(1e-12)).max(0.0))
}

fn describe(m: &Measured) -> String {
    match &m.report {
        Err(why) => format!("error: {why}"),
        Ok(r) => {
            let objective = r.objective.map_or("-".to_string(), |j| format!("{j:.6}"));
            format!(
                "{} J = {objective}, solve {:.2} s, build {:.3} s",
                r.status.word(),
                r.solve_time_s,
                r.build_time_s
            )
        }
    }
}

/// Runs every formulation on every scenario, interleaved within each scenario, one thread
/// each. Each run is an iteration of `observer`, numbered in the order they run, and
/// finishes with a line that says what it gave. Rows come per scenario, in the order of
/// `options.formulations`.
pub fn run(
    scenarios: &[Scenario],
    options: &BenchOptions,
    observer: &dyn Observer<str>,
) -> Vec<BenchRow> {
    let repeats = options.repeats.max(1);
    let mut rows = Vec::new();
    let mut index = 0;
    for (i, scenario) in scenarios.iter().enumerate() {
        let mut runs: Vec<Vec<Measured>> =
            options.formulations.iter().map(|_| Vec::new()).collect();
        for r in 0..repeats {
            for (k, &formulation) in options.formulations.iter().enumerate() {
                observer.started(index);
                let m = measure(scenario, formulation, options);
                let line = format!(
                    "[{}/{}] {} {} (repeat {}/{}): {}",
                    i + 1,
                    scenarios.len(),
                    scenario.display_name(),
                    formulation_name(formulation),
                    r + 1,
                    repeats,
                    describe(&m)
                );
                observer.finished(index, &line);
                index += 1;
                runs[k].push(m);
            }
        }
        for (k, &formulation) in options.formulations.iter().enumerate() {
            rows.push(row_from(
                scenario,
                formulation,
                &runs[k],
                options.time_limit_s,
            ));
        }
    }
    rows
}

/// The scenarios of `rows`, in first-seen order.
fn scenarios_of(rows: &[BenchRow]) -> Vec<&str> {
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        if !names.contains(&r.scenario.as_str()) {
            names.push(&r.scenario);
        }
    }
    names
}

/// True when `a` is worse than `b` by more than the agreement tolerance.
fn above(a: f64, b: f64) -> bool {
    a - b > AGREEMENT_REL_TOL * a.abs().max(b.abs()) + AGREEMENT_ABS_TOL
}

/// The formulations must be exact reformulations of one another. For each scenario this
/// returns, in words, every breach of that:
/// - two formulations that ended optimal with objectives more than the relative gap
///   ([`AGREEMENT_REL_TOL`], plus [`AGREEMENT_ABS_TOL`]) apart;
/// - a trajectory (of any run) better than a proven optimum, or a proven bound above it;
/// - one formulation proving the scenario infeasible while another found a trajectory;
/// - a trajectory the independent verifier rejected.
///
/// An empty list means that they agree.
pub fn check_agreement(rows: &[BenchRow]) -> Vec<String> {
    let mut out = Vec::new();
    for name in scenarios_of(rows) {
        let group: Vec<&BenchRow> = rows.iter().filter(|r| r.scenario == name).collect();
        let optimal: Vec<(&BenchRow, f64)> = group
            .iter()
            .filter(|r| r.status == PlanStatus::Optimal)
            .filter_map(|r| r.objective.map(|j| (*r, j)))
            .collect();
        for (i, (a, ja)) in optimal.iter().enumerate() {
            for (b, jb) in &optimal[i + 1..] {
                if above(*ja, *jb) || above(*jb, *ja) {
                    out.push(format!(
                        "{name}: {} and {} are both optimal but disagree: J = {ja} vs {jb} \
                         (relative difference {:.3e})",
                        formulation_name(a.formulation),
                        formulation_name(b.formulation),
                        (ja - jb).abs() / ja.abs().max(jb.abs()).max(1e-300)
                    ));
                }
            }
        }
        for (a, ja) in &optimal {
            for b in &group {
                if b.formulation == a.formulation || b.status == PlanStatus::Optimal {
                    continue;
                }
                if let Some(jb) = b.objective
                    && above(*ja, jb)
                {
                    out.push(format!(
                        "{name}: {} ({}) found J = {jb}, better than the optimum J = {ja} of {}",
                        formulation_name(b.formulation),
                        b.status.word(),
                        formulation_name(a.formulation)
                    ));
                }
                if let Some(bound) = b.best_bound
                    && above(bound, *ja)
                {
                    out.push(format!(
                        "{name}: {} ({}) proved the bound {bound}, above the optimum J = {ja} of {}",
                        formulation_name(b.formulation),
                        b.status.word(),
                        formulation_name(a.formulation)
                    ));
                }
            }
        }
        let infeasible: Vec<&&BenchRow> = group
            .iter()
            .filter(|r| r.status == PlanStatus::Infeasible)
            .collect();
        for i in &infeasible {
            for b in &group {
                if b.objective.is_some() {
                    out.push(format!(
                        "{name}: {} proved it infeasible but {} found a trajectory (J = {})",
                        formulation_name(i.formulation),
                        formulation_name(b.formulation),
                        b.objective.unwrap_or(f64::NAN)
                    ));
                }
            }
        }
        for r in &group {
            if r.objective.is_some() && !r.verified {
                out.push(format!(
                    "{name}: the trajectory of {} failed the independent verification",
                    formulation_name(r.formulation)
                ));
            }
        }
    }
    out
}

/// The name of a formulation as the command line spells it.
pub fn formulation_name(f: Formulation) -> &'static str {
    match f {
        Formulation::Decomposed => "decomposed",
        Formulation::Canonical => "canonical",
        Formulation::Paper => "paper",
    }
}

/// How a figure relates to the truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Known {
    /// It is the figure.
    Exact,
    /// The figure is at least this.
    AtLeast,
    /// The figure is at most this.
    AtMost,
    /// Both sides censored: no information.
    Unknown,
}

impl Known {
    fn mark(self) -> &'static str {
        match self {
            Known::Exact => "",
            Known::AtLeast => "≥ ",
            Known::AtMost => "≤ ",
            Known::Unknown => "? ",
        }
    }
}

/// The solve time a row counts with: its own when it finished, the limit when it stopped
/// there; `None` when it has no meaningful time (an error).
fn counted_time(row: &BenchRow) -> Option<(f64, Known)> {
    match row.status {
        PlanStatus::Optimal | PlanStatus::Infeasible => Some((row.solve_time_s, Known::Exact)),
        PlanStatus::TimeLimit | PlanStatus::Interrupted => {
            Some((row.time_limit_s.max(0.0), Known::AtLeast))
        }
        PlanStatus::Unbounded | PlanStatus::Error | PlanStatus::Receding => None,
    }
}

/// Time of `slow` over time of `fast`, with how well it is known; `None` when it tells nothing
/// (both stopped at the limit, or an error).
fn ratio(slow: &BenchRow, fast: &BenchRow) -> Option<(f64, Known)> {
    let (ts, ks) = counted_time(slow)?;
    let (tf, kf) = counted_time(fast)?;
    let known = match (ks, kf) {
        (Known::Exact, Known::Exact) => Known::Exact,
        (Known::AtLeast, Known::Exact) => Known::AtLeast,
        (Known::Exact, Known::AtLeast) => Known::AtMost,
        _ => return None,
    };
    // A solve can take no measurable time; 0.1 ms is below anything HiGHS reports.
    Some((ts.max(1e-4) / tf.max(1e-4), known))
}

/// A statistic of censored values: the order statistic(s) at sorted ranks `lo..=hi`, their
/// mean, marked by whether censored values could move it.
fn order_statistic(sorted: &[(f64, Known)], lo: usize, hi: usize) -> (f64, Known) {
    let value = 0.5 * (sorted[lo].0 + sorted[hi].0);
    let could_rise = sorted[..=hi].iter().any(|v| v.1 == Known::AtLeast);
    let could_fall = sorted[lo..].iter().any(|v| v.1 == Known::AtMost);
    let known = match (could_rise, could_fall) {
        (false, false) => Known::Exact,
        (true, false) => Known::AtLeast,
        (false, true) => Known::AtMost,
        (true, true) => Known::Unknown,
    };
    (value, known)
}

/// Min, median and max of censored values (none when there are no values).
fn spread(values: &[(f64, Known)]) -> Option<[(f64, Known); 3]> {
    if values.is_empty() {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let n = sorted.len();
    let (lo, hi) = if n % 2 == 1 {
        (n / 2, n / 2)
    } else {
        (n / 2 - 1, n / 2)
    };
    Some([
        order_statistic(&sorted, 0, 0),
        order_statistic(&sorted, lo, hi),
        order_statistic(&sorted, n - 1, n - 1),
    ])
}

fn fmt_time(t: f64) -> String {
    if t < 0.1 {
        format!("{t:.3}")
    } else if t < 10.0 {
        format!("{t:.2}")
    } else {
        format!("{t:.1}")
    }
}

fn fmt_ratio((value, known): (f64, Known)) -> String {
    let number = if value >= 100.0 {
        format!("{value:.0}")
    } else if value >= 10.0 {
        format!("{value:.1}")
    } else {
        format!("{value:.2}")
    };
    format!("{}{number}×", known.mark())
}

/// The cell of a row's time: "≥ limit" when it stopped there.
fn fmt_row_time(row: &BenchRow) -> String {
    match counted_time(row) {
        Some((t, Known::AtLeast)) => format!("≥ {}", fmt_time(t)),
        Some((t, _)) => fmt_time(t),
        None => "—".into(),
    }
}

fn fmt_binaries(row: &BenchRow) -> String {
    if row.formulation == Formulation::Decomposed && row.milps_solved > 0 {
        format!("{} ({} MILPs)", row.binaries, row.milps_solved)
    } else if row.milps_solved == 0 && row.binaries == 0 {
        "—".into()
    } else {
        row.binaries.to_string()
    }
}

/// The machine: logical CPUs (as `nproc` counts them) and the CPU model.
pub(super) fn machine() -> String {
    let cpus = std::thread::available_parallelism().map_or(0, std::num::NonZero::get);
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, m)| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!("{cpus} logical CPUs (nproc), {model}")
}

/// Today's date (UTC) as YYYY-MM-DD.
pub(super) fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The proleptic Gregorian date of a day count since 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// The report as Markdown: the main table (a row per scenario; status, solve time and binaries
/// per formulation; the speed-ups of the decomposed formulation), the distribution of the
/// speed-ups over the suite, the count of scenarios each formulation proved optimal within the
/// limit, the build times apart, and the machine and date.
pub fn markdown(rows: &[BenchRow], options: &BenchOptions) -> String {
    let mut out = String::new();
    let names = scenarios_of(rows);
    let formulations: Vec<Formulation> = options
        .formulations
        .iter()
        .copied()
        .filter(|f| rows.iter().any(|r| r.formulation == *f))
        .collect();
    let find = |name: &str, f: Formulation| {
        rows.iter()
            .find(|r| r.scenario == name && r.formulation == f)
    };
    let baseline = Formulation::Decomposed;
    let has_baseline = formulations.contains(&baseline);
    // Speed-ups: paper first, then canonical (then anything else), over the decomposed one.
    let mut compared: Vec<Formulation> = Vec::new();
    if has_baseline {
        for f in [Formulation::Paper, Formulation::Canonical] {
            if formulations.contains(&f) {
                compared.push(f);
            }
        }
    }
    let repeats = options.repeats.max(1);
    let _ = writeln!(
        out,
        "# Benchmark: {}\n",
        formulations
            .iter()
            .map(|f| formulation_name(*f))
            .collect::<Vec<_>>()
            .join(" vs ")
    );
    let _ = writeln!(
        out,
        "{} scenarios; time limit {} s per run; {repeats} repeat(s), interleaved; {}. Times \
         are seconds in the solver, wall-clock (median over repeats); a run stopped at the \
         limit counts at the limit and is marked ≥. Model building is listed apart below. \
         Binaries are those of the model that gave the answer; for the decomposed formulation \
         the number of MILPs it solved follows in brackets.\n",
        names.len(),
        options.time_limit_s,
        if options.threads >= 2 {
            format!(
                "{} solver threads (the decomposed search solves two arrival steps at once, \
                 one thread each)",
                options.threads
            )
        } else {
            "one solver thread".to_string()
        }
    );
    // Main table.
    let mut header = String::from("| scenario |");
    let mut rule = String::from("|---|");
    for f in &formulations {
        let n = formulation_name(*f);
        let _ = write!(header, " {n} status | {n} time (s) | {n} binaries |");
        rule.push_str("---|---:|---:|");
    }
    for f in &compared {
        let _ = write!(header, " {} / decomposed |", formulation_name(*f));
        rule.push_str("---:|");
    }
    let _ = writeln!(out, "{header}\n{rule}");
    for name in &names {
        let mut line = format!("| {name} |");
        for f in &formulations {
            match find(name, *f) {
                Some(r) => {
                    let _ = write!(
                        line,
                        " {} | {} | {} |",
                        r.status.word(),
                        fmt_row_time(r),
                        fmt_binaries(r)
                    );
                }
                None => line.push_str(" — | — | — |"),
            }
        }
        for f in &compared {
            let cell = match (find(name, *f), find(name, baseline)) {
                (Some(slow), Some(fast)) => ratio(slow, fast).map_or("—".into(), fmt_ratio),
                _ => "—".into(),
            };
            let _ = write!(line, " {cell} |");
        }
        let _ = writeln!(out, "{line}");
    }
    // Distribution of the speed-ups.
    if !compared.is_empty() {
        let _ = writeln!(
            out,
            "\n## Speed-up of the decomposed formulation over the suite\n\n\
             Solve time of the other formulation over that of the decomposed one. ≥: at least \
             this (runs stopped at the limit counted at the limit); scenarios where both \
             stopped at the limit tell nothing and are left out.\n\n\
             | ratio | scenarios | min | median | max |\n|---|---:|---:|---:|---:|"
        );
        for f in &compared {
            let values: Vec<(f64, Known)> = names
                .iter()
                .filter_map(|name| match (find(name, *f), find(name, baseline)) {
                    (Some(slow), Some(fast)) => ratio(slow, fast),
                    _ => None,
                })
                .collect();
            let cells = spread(&values)
                .map_or(["—".to_string(), "—".into(), "—".into()], |s| {
                    s.map(fmt_ratio)
                });
            let _ = writeln!(
                out,
                "| {} / decomposed | {} | {} | {} | {} |",
                formulation_name(*f),
                values.len(),
                cells[0],
                cells[1],
                cells[2]
            );
        }
    }
    // Root gaps.
    let _ = writeln!(
        out,
        "\n## Root gap and nodes\n\nRoot gap: (J − the solver's bound when the root node \
         was done) / J, for the MILP that holds the answer (for the decomposed formulation, the \
         one of its arrival step); nodes: branch-and-bound nodes of the whole run. A small root \
         gap with many nodes points at the tree, a large one at the formulation.\n"
    );
    let mut header = String::from("| scenario |");
    let mut rule = String::from("|---|");
    for f in &formulations {
        let _ = write!(header, " {} root gap | nodes |", formulation_name(*f));
        rule.push_str("---:|---:|");
    }
    let _ = writeln!(out, "{header}\n{rule}");
    for name in &names {
        let mut line = format!("| {name} |");
        for f in &formulations {
            match find(name, *f) {
                Some(r) => {
                    let gap = r
                        .root_gap
                        .map_or("—".to_string(), |g| format!("{:.1} %", 100.0 * g));
                    let _ = write!(line, " {gap} | {} |", r.nodes);
                }
                None => line.push_str(" — | — |"),
            }
        }
        let _ = writeln!(out, "{line}");
    }
    // Proven optimal.
    let _ = writeln!(
        out,
        "\n## Proved optimal within {} s\n\n| formulation | scenarios |\n|---|---:|",
        options.time_limit_s
    );
    for f in &formulations {
        let total = names.iter().filter(|n| find(n, *f).is_some()).count();
        let optimal = rows
            .iter()
            .filter(|r| r.formulation == *f && r.status == PlanStatus::Optimal)
            .count();
        let _ = writeln!(out, "| {} | {optimal} / {total} |", formulation_name(*f));
    }
    // Build time apart.
    let _ = writeln!(
        out,
        "\n## Model building\n\nSeconds to fit the risk planes and build the model(s) (all \
         the MILPs of the decomposition), and that as a share of build + solve.\n"
    );
    let mut header = String::from("| scenario |");
    let mut rule = String::from("|---|");
    for f in &formulations {
        let _ = write!(header, " {} build (s) | share |", formulation_name(*f));
        rule.push_str("---:|---:|");
    }
    let _ = writeln!(out, "{header}\n{rule}");
    let mut largest: Vec<f64> = vec![0.0; formulations.len()];
    for name in &names {
        let mut line = format!("| {name} |");
        for (k, f) in formulations.iter().enumerate() {
            match find(name, *f) {
                Some(r) => {
                    let total = r.build_time_s + r.solve_time_s;
                    let share = if total > 0.0 {
                        r.build_time_s / total
                    } else {
                        0.0
                    };
                    largest[k] = largest[k].max(share);
                    let _ = write!(
                        line,
                        " {} | {:.1} % |",
                        fmt_time(r.build_time_s),
                        100.0 * share
                    );
                }
                None => line.push_str(" — | — |"),
            }
        }
        let _ = writeln!(out, "{line}");
    }
    let _ = writeln!(
        out,
        "\nLargest build share: {}.",
        formulations
            .iter()
            .zip(&largest)
            .map(|(f, s)| format!("{} {:.1} %", formulation_name(*f), 100.0 * s))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(out, "\nMachine: {}; run on {} (UTC).", machine(), today());
    out
}

/// The rows as pretty-printed JSON (an array of objects with the fields of [`BenchRow`]).
pub fn json(rows: &[BenchRow]) -> String {
    serde_json::to_string_pretty(rows).expect("bench rows serialise")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(scenario: &str, f: Formulation, status: PlanStatus, j: Option<f64>, t: f64) -> BenchRow {
        BenchRow {
            scenario: scenario.into(),
            formulation: f,
            status,
            message: None,
            objective: j,
            best_bound: if status == PlanStatus::Optimal {
                j
            } else {
                None
            },
            mip_gap: None,
            arrival_step: j.map(|_| 10),
            rows: 100,
            columns: 80,
            binaries: 40,
            milps_solved: 1,
            milps_pruned: 0,
            presolved_rows: Some(60),
            presolved_columns: Some(50),
            build_time_s: 0.01,
            solve_time_s: t,
            wall_time_s: t + 0.01,
            solve_times_s: vec![t],
            nodes: 1,
            root_gap: None,
            verified: j.is_some(),
            time_limit_s: 60.0,
        }
    }

    use Formulation::{Canonical, Decomposed, Paper};
    use PlanStatus::{Optimal, TimeLimit};

    #[test]
    fn agreeing_optima_pass_and_a_disagreement_is_caught() {
        let rows = vec![
            row("a", Decomposed, Optimal, Some(400.0), 0.1),
            row("a", Canonical, Optimal, Some(400.0 * (1.0 + 1e-7)), 2.0),
            row("a", Paper, TimeLimit, None, 60.0),
            row("b", Decomposed, Optimal, Some(300.0), 0.1),
            row("b", Paper, Optimal, Some(300.5), 5.0),
        ];
        let issues = check_agreement(&rows);
        assert_eq!(issues.len(), 1, "{issues:?}");
        assert!(
            issues[0].starts_with("b: decomposed and paper"),
            "{issues:?}"
        );
    }

    #[test]
    fn an_incumbent_below_an_optimum_and_a_bound_above_it_are_caught() {
        let mut paper = row("a", Paper, TimeLimit, Some(390.0), 60.0);
        paper.best_bound = Some(380.0);
        let mut canonical = row("a", Canonical, TimeLimit, Some(450.0), 60.0);
        canonical.best_bound = Some(420.0);
        let rows = vec![
            row("a", Decomposed, Optimal, Some(400.0), 0.1),
            paper,
            canonical,
        ];
        let issues = check_agreement(&rows);
        assert_eq!(issues.len(), 2, "{issues:?}");
        assert!(
            issues[0].contains("paper (time limit) found J = 390"),
            "{issues:?}"
        );
        assert!(
            issues[1].contains("canonical (time limit) proved the bound 420"),
            "{issues:?}"
        );
    }

    #[test]
    fn infeasible_against_a_trajectory_and_an_unverified_trajectory_are_caught() {
        let mut bad = row("a", Canonical, Optimal, Some(400.0), 1.0);
        bad.verified = false;
        let rows = vec![
            row("a", Decomposed, Optimal, Some(400.0), 0.1),
            bad,
            row("a", Paper, PlanStatus::Infeasible, None, 1.0),
        ];
        let issues = check_agreement(&rows);
        assert_eq!(issues.len(), 3, "{issues:?}");
        assert!(
            issues
                .iter()
                .any(|i| i.contains("failed the independent verification"))
        );
        assert_eq!(
            issues.iter().filter(|i| i.contains("infeasible")).count(),
            2
        );
    }

    #[test]
    fn markdown_marks_a_time_limited_run_and_its_ratio() {
        let rows = vec![
            row("a", Decomposed, Optimal, Some(400.0), 0.5),
            row("a", Canonical, Optimal, Some(400.0), 5.0),
            row("a", Paper, TimeLimit, Some(410.0), 60.3),
            row("b", Decomposed, Optimal, Some(300.0), 1.0),
            row("b", Canonical, TimeLimit, None, 60.0),
            row("b", Paper, TimeLimit, None, 60.0),
        ];
        let md = markdown(&rows, &BenchOptions::default());
        let line_a = md.lines().find(|l| l.starts_with("| a |")).unwrap();
        // The paper run counts at the limit, and so its ratio is a lower bound.
        assert!(line_a.contains("| time limit | ≥ 60.0 |"), "{line_a}");
        assert!(line_a.ends_with("| ≥ 120× | 10.0× |"), "{line_a}");
        let line_b = md.lines().find(|l| l.starts_with("| b |")).unwrap();
        assert!(line_b.ends_with("| ≥ 60.0× | ≥ 60.0× |"), "{line_b}");
        // Speed-ups over the suite: paper ≥ 60 and ≥ 120, canonical 10 and ≥ 60.
        assert!(
            md.contains("| paper / decomposed | 2 | ≥ 60.0× | ≥ 90.0× | ≥ 120× |"),
            "{md}"
        );
        assert!(
            md.contains("| canonical / decomposed | 2 | 10.0× | ≥ 35.0× | ≥ 60.0× |"),
            "{md}"
        );
        assert!(md.contains("| decomposed | 2 / 2 |"), "{md}");
        assert!(md.contains("| paper | 0 / 2 |"), "{md}");
        assert!(md.contains("Machine: "), "{md}");
        assert!(md.contains("## Model building"), "{md}");
    }

    #[test]
    fn both_stopped_at_the_limit_tells_nothing_and_a_slow_baseline_gives_an_upper_bound() {
        let rows = vec![
            row("a", Decomposed, TimeLimit, None, 60.0),
            row("a", Paper, TimeLimit, None, 60.0),
            row("b", Decomposed, TimeLimit, Some(5.0), 60.0),
            row("b", Paper, Optimal, Some(5.0), 30.0),
        ];
        let options = BenchOptions {
            formulations: vec![Decomposed, Paper],
            ..BenchOptions::default()
        };
        let md = markdown(&rows, &options);
        let line_a = md.lines().find(|l| l.starts_with("| a |")).unwrap();
        assert!(line_a.ends_with("| — |"), "{line_a}");
        let line_b = md.lines().find(|l| l.starts_with("| b |")).unwrap();
        assert!(line_b.ends_with("| ≤ 0.50× |"), "{line_b}");
        assert!(md.contains("| paper / decomposed | 1 | ≤ 0.50× | ≤ 0.50× | ≤ 0.50× |"));
    }

    #[test]
    fn json_holds_every_row() {
        let rows = vec![row("a", Decomposed, Optimal, Some(400.0), 0.5)];
        let value: serde_json::Value = serde_json::from_str(&json(&rows)).unwrap();
        assert_eq!(value[0]["formulation"], "decomposed");
        assert_eq!(value[0]["status"], "optimal");
        assert_eq!(value[0]["presolved_rows"], 60);
    }

    #[test]
    fn the_suite_lists_in_natural_order() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenarios");
        let names: Vec<String> = scenario_files(&dir)
            .unwrap()
            .iter()
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        let at = |n: &str| names.iter().position(|x| x == n).unwrap();
        assert!(at("cells-4x4") < at("cells-8x8") && at("cells-8x8") < at("cells-12x12"));
        assert!(at("paper-mu0") < at("paper-mu27000"));
        assert!(at("horizon-20") < at("horizon-60"));
    }

    #[test]
    fn dates_are_civil() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_782), (2024, 2, 29));
        assert_eq!(civil_from_days(20_000), (2024, 10, 4));
    }

    /// The three formulations on the paper's example agree, and each finds it optimal.
    #[test]
    fn the_formulations_agree_on_the_paper_example() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("benches/scenarios/paper-mu0.toml");
        let scenario = Scenario::from_file(&path).unwrap();
        let options = BenchOptions::default();
        /// Every event, in order.
        #[derive(Default)]
        struct Events(std::sync::Mutex<Vec<String>>);
        impl Observer<str> for Events {
            fn started(&self, index: usize) {
                self.0.lock().unwrap().push(format!("started {index}"));
            }
            fn finished(&self, index: usize, line: &str) {
                self.0
                    .lock()
                    .unwrap()
                    .push(format!("finished {index}: {line}"));
            }
        }
        let events = Events::default();
        let rows = run(&[scenario], &options, &events);
        assert_eq!(rows.len(), 3);
        let lines = events.0.into_inner().unwrap();
        assert_eq!(lines.len(), 6, "{lines:?}");
        for (k, pair) in lines.chunks(2).enumerate() {
            assert_eq!(pair[0], format!("started {k}"));
            assert!(
                pair[1].starts_with(&format!("finished {k}: [1/1] ")),
                "{pair:?}"
            );
        }
        let issues = check_agreement(&rows);
        assert!(issues.is_empty(), "{issues:?}");
        let decomposed = &rows[0];
        assert_eq!(decomposed.status, PlanStatus::Optimal, "{lines:?}");
        assert!(decomposed.verified);
        assert!(decomposed.milps_solved >= 1);
        assert!(decomposed.presolved_rows.is_some(), "{decomposed:?}");
        assert!(decomposed.presolved_rows.unwrap() <= decomposed.rows);
        for r in &rows {
            assert!(r.objective.is_some(), "{lines:?}");
        }
    }
}
