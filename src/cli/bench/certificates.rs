//! `uavmilp bench --certify TOL`: the certificate of every scenario (`solve --certify`), one
//! after the other, as a Markdown table and JSON rows: the bracket on the exact-risk optimum,
//! how it ended, its rounds and its time, and its first round apart (the same cells in every
//! run, so the figure to compare builds by; later rounds follow their predecessors' cuts and
//! splits, which move with each round's bound).

use std::fmt::Write as _;
use std::time::Instant;

use serde::Serialize;
use uavmilp::certify::{CertifyOptions, certify};
use uavmilp::{PlanOptions, Scenario};

/// What one certificate found.
#[derive(Debug, Clone, Serialize)]
pub struct CertificateRow {
    pub scenario: String,
    pub mu_risk: f64,
    pub tolerance: f64,
    pub lower_bound: Option<f64>,
    pub upper_bound: Option<f64>,
    pub gap: Option<f64>,
    pub converged: bool,
    /// Why it stopped, in words.
    pub stop: String,
    pub rounds: usize,
    /// Cells and binaries of the last round.
    pub last_cells: Option<[usize; 2]>,
    pub last_binaries: Option<usize>,
    /// Round 0's lower bound and solver time, s.
    pub first_lower_bound: Option<f64>,
    pub first_solve_s: Option<f64>,
    /// Wall-clock time of the whole certificate, s.
    pub time_s: f64,
    /// Set when the certificate could not run (the error's words).
    pub error: Option<String>,
}

/// Certifies every scenario to `tolerance`, each within `time_limit_s` on `threads` solver
/// threads, telling each one's end through `tell`.
pub fn run(
    scenarios: &[Scenario],
    tolerance: f64,
    time_limit_s: f64,
    threads: usize,
    tell: &dyn Fn(&CertificateRow),
) -> Vec<CertificateRow> {
    let plan_options = PlanOptions {
        threads,
        ..PlanOptions::default()
    };
    let options = CertifyOptions {
        time_limit_s,
        ..CertifyOptions::new(tolerance)
    };
    scenarios
        .iter()
        .map(|s| {
            let name = s.name.clone().unwrap_or_else(|| "unnamed".into());
            let clock = Instant::now();
            let result = certify(s, &plan_options, &options, &|_| {});
            let time_s = clock.elapsed().as_secs_f64();
            // The scenario's own fields; a certificate that could not run reports only these
            // and its error.
            let base = CertificateRow {
                scenario: name,
                mu_risk: s.objective.mu_risk,
                tolerance,
                lower_bound: None,
                upper_bound: None,
                gap: None,
                converged: false,
                stop: "error".into(),
                rounds: 0,
                last_cells: None,
                last_binaries: None,
                first_lower_bound: None,
                first_solve_s: None,
                time_s,
                error: None,
            };
            let row = match result {
                Ok(c) => CertificateRow {
                    lower_bound: c.lower_bound,
                    upper_bound: c.upper_bound,
                    gap: c.gap,
                    converged: c.converged,
                    stop: c.stop_words.clone(),
                    rounds: c.rounds.len(),
                    last_cells: c.rounds.last().map(|r| r.cells),
                    last_binaries: c.rounds.last().map(|r| r.binaries),
                    first_lower_bound: c.rounds.first().and_then(|r| r.lower_bound),
                    first_solve_s: c.rounds.first().map(|r| r.solve_time_s),
                    ..base
                },
                Err(e) => CertificateRow {
                    error: Some(e.to_string()),
                    ..base
                },
            };
            tell(&row);
            row
        })
        .collect()
}

fn fmt_value(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |x| format!("{x:.3}"))
}

/// The rows as Markdown, with the command's settings, the machine and the date.
pub fn markdown(rows: &[CertificateRow], time_limit_s: f64, threads: usize) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Benchmark: certificates\n");
    let _ = writeln!(
        out,
        "{} scenario(s), one certificate each (`solve --certify TOL`), one after the other; \
         time limit {time_limit_s} s per certificate (fits, rounds and polishes); {threads} \
         solver thread(s). LB: the best bound of the optimistic MILPs, UB: the exact J of the \
         best polished trajectory, gap (UB − LB)/UB. Round 0 has the same cells in every run \
         and its bound moves at most within the rounds' gap (it was the same in every run \
         measured): its bound and solve time are the figures to compare builds by; the later \
         rounds follow the earlier ones' cuts and splits, which move with each round's bound \
         (1 % at TOL = 5 %).\n",
        rows.len()
    );
    let _ = writeln!(
        out,
        "| scenario | μ2 | TOL | LB | UB | gap | stop | rounds (last cells, binaries) | round 0 LB | round 0 solve (s) | time (s) |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---|---|---:|---:|---:|");
    for r in rows {
        let gap = r
            .gap
            .map_or_else(|| "—".into(), |g| format!("{:.3} %", 100.0 * g));
        let gap = if r.converged {
            format!("**{gap}**")
        } else {
            gap
        };
        let last = match (r.last_cells, r.last_binaries) {
            (Some([nx, ny]), Some(b)) => format!("{} ({nx} × {ny}, {b})", r.rounds),
            _ => r.rounds.to_string(),
        };
        let stop = r.error.as_deref().unwrap_or(&r.stop).replace('|', "/");
        let _ = writeln!(
            out,
            "| {} | {} | {} % | {} | {} | {gap} | {stop} | {last} | {} | {} | {:.1} |",
            r.scenario,
            r.mu_risk,
            100.0 * r.tolerance,
            fmt_value(r.lower_bound),
            fmt_value(r.upper_bound),
            fmt_value(r.first_lower_bound),
            r.first_solve_s
                .map_or_else(|| "—".into(), |t| format!("{t:.2}")),
            r.time_s
        );
    }
    let converged = rows.iter().filter(|r| r.converged).count();
    let _ = writeln!(
        out,
        "\nConverged within the limit: {converged} / {}.",
        rows.len()
    );
    let _ = writeln!(
        out,
        "\nMachine: {}; run on {} (UTC).",
        super::harness::machine(),
        super::harness::today()
    );
    out
}

/// The rows as pretty-printed JSON (an array of objects with the fields of
/// [`CertificateRow`]).
pub fn json(rows: &[CertificateRow]) -> String {
    serde_json::to_string_pretty(rows).expect("certificate rows serialise")
}
