//! The human summaries printed on stdout: what a plan achieved, its receding-horizon run and
//! the fit's error per cell.

use uavmilp::certify::Certificate;
use uavmilp::output::plot::plain_number;
use uavmilp::{PlanStatus, Report, Scenario, receding, risk, solution};

/// The status of a plan in words, keeping "not proven optimal" apart from "optimal".
fn status_line(r: &Report) -> String {
    let gap = r
        .mip_gap
        .map_or(String::new(), |g| format!(", gap {:.2} %", 100.0 * g));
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

/// The short human summary printed on stdout; with a certificate, its status.
pub(crate) fn summary(s: &Scenario, r: &Report, certificate: Option<&Certificate>) -> String {
    let mut out = String::new();
    let mut line = |k: &str, v: String| out.push_str(&format!("{k:<11} {v}\n"));
    line("scenario", solution::scenario_line(s));
    line(
        "status",
        certificate.map_or_else(|| status_line(r), Certificate::status_line),
    );
    if let Some(m) = &r.message {
        line("why", m.clone());
    }
    match (r.arrival_step(), r.arrival_time_s(), &r.trajectory) {
        (Some(step), Some(t), _) => line("arrival", format!("step {step}, {t} s")),
        (_, _, Some(tr)) => line(
            "arrival",
            format!(
                "did not arrive: the trajectory stops at step {}, {} s, short of the target",
                tr.arrival_step(),
                tr.arrival_time_s()
            ),
        ),
        _ => {}
    }
    if let Some(tr) = &r.trajectory {
        let v = tr
            .states
            .iter()
            .map(|x| x.velocity_kms[0].hypot(x.velocity_kms[1]))
            .fold(0.0, f64::max);
        let u = tr
            .controls_kms2
            .iter()
            .map(|c| c[0].hypot(c[1]))
            .fold(0.0, f64::max);
        let polygon = match s.vehicle.limit_polygon {
            uavmilp::scenario::LimitPolygon::Circumscribed => {
                "circumscribed polygon: corners up to 1/cos(π/N) above the limits"
            }
            uavmilp::scenario::LimitPolygon::Inscribed => "inscribed polygon",
        };
        line(
            "limits",
            format!(
                "largest speed {:.2} km/h (v_max {} km/h), largest acceleration {:.3} m/s² (u_max {} m/s²); {polygon}",
                v * 3600.0,
                s.vehicle.v_max_kmh,
                u * 1000.0,
                s.vehicle.u_max_ms2
            ),
        );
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
                "linearised {}, true {}{}; largest linearisation error along the trajectory {err}",
                plain_number(e.exposure_linear, 7),
                plain_number(e.exposure_true, 7),
                risk::RiskQuantity::of(s).exposure_unit
            ),
        );
        if let Some(p) = e.detection_probability {
            let cap = s
                .objective
                .detection_probability_max
                .map_or(String::new(), |p_max| {
                    format!(" (cap {} %, {})", 100.0 * p_max, s.objective.cap_on.word())
                });
            line(
                "detection",
                format!(
                    "P_detect {:.4} %{cap} along the trajectory (exact, 1 − Π(1 − p_t)); exposure above is Σ g_t = −ln(1 − P_detect)",
                    100.0 * p
                ),
            );
        }
        if let Some(b) = s.objective.exposure_budget {
            line(
                "cap",
                format!(
                    "true exposure {:.6e} (cap {b:e}, {})",
                    e.exposure_true,
                    s.objective.cap_on.word()
                ),
            );
        }
    }
    if let Some(excess) = r.verification.as_ref().and_then(|v| v.cap_excess.as_ref())
        && s.objective.cap_on == uavmilp::scenario::CapOn::Fit
    {
        line(
            "WARNING",
            format!("the plan breaks the cap in truth — {}", excess.message),
        );
    }
    let solved = r
        .subproblems
        .iter()
        .filter(|p| p.status != uavmilp::SubproblemStatus::Pruned)
        .count();
    line(
        "model",
        format!(
            "{} rows, {} columns, {} binaries ({} formulation, {} MILP(s) solved); risk fit error up to {:.2} % over the grid",
            r.model.rows,
            r.model.columns,
            r.model.binaries,
            match r.formulation {
                uavmilp::scenario::Formulation::Decomposed => "decomposed",
                uavmilp::scenario::Formulation::Canonical => "canonical",
                uavmilp::scenario::Formulation::Paper => "paper",
            },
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
                    "; note: {} segment(s) between samples cut an obstacle or leave the region (set model.interstep_avoidance = true to forbid)",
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
    if let Some(t) = r.verification.as_ref().and_then(|v| v.terrain.as_ref()) {
        line("terrain", terrain_line(t));
        if !t.layers.is_empty() {
            line("layers", layers_line(t));
        }
    }
    out
}

/// The terrain check's figures in one line: least clearance and masked share per radar.
fn terrain_line(t: &uavmilp::verify::terrain::TerrainCheck) -> String {
    let masked = t
        .masked_share
        .iter()
        .enumerate()
        .map(|(i, m)| format!("radar {i} {:.0} %", 100.0 * m))
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "least clearance {:.1} m (step {}, asked {} m); steps masked: {}",
        t.least_clearance_m,
        t.least_clearance_step,
        t.clearance_m,
        if masked.is_empty() {
            "no radars".into()
        } else {
            masked
        }
    )
}

/// With altitude layers: the layers the plan flies at, per step and how many steps each.
fn layers_line(t: &uavmilp::verify::terrain::TerrainCheck) -> String {
    let per_step: Vec<String> = t
        .layers
        .iter()
        .map(|k| k.map_or("?".into(), |k| k.to_string()))
        .collect();
    let mut used: Vec<(usize, f64, usize)> = Vec::new();
    for (k, z) in t.layers.iter().zip(&t.alt_m) {
        if let Some(k) = *k {
            match used.iter_mut().find(|u| u.0 == k) {
                Some(u) => u.2 += 1,
                None => used.push((k, *z, 1)),
            }
        }
    }
    used.sort_by_key(|u| u.0);
    let counts: Vec<String> = used
        .iter()
        .map(|(k, z, n)| format!("{k} ({z} m) × {n}"))
        .collect();
    format!(
        "used {}; per step 0…: {}",
        counts.join(", "),
        per_step.join(" ")
    )
}

/// Cells of the error grid per printed line: 14 × 7 characters keep a line within 100
/// columns; a wider grid is printed in blocks of columns, west to east.
const GRID_CELLS_PER_LINE: usize = 14;

/// The per-cell largest relative error as a grid, north at the top.
pub(crate) fn fit_grid(table: &risk::RiskTable, per_cell: &[f64]) -> String {
    let mut out = String::from("largest relative error per cell (%), rows from north to south:\n");
    let nx = table.nx();
    let blocks = nx.div_ceil(GRID_CELLS_PER_LINE);
    for b in 0..blocks {
        let (from, to) = (
            b * GRID_CELLS_PER_LINE,
            ((b + 1) * GRID_CELLS_PER_LINE).min(nx),
        );
        if blocks > 1 {
            out.push_str(&format!("columns {from} to {} of {nx}:\n", to - 1));
        }
        for iy in (0..table.ny()).rev() {
            let row: Vec<String> = (from..to)
                .map(|ix| format!("{:6.2}", 100.0 * per_cell[ix + nx * iy]))
                .collect();
            out.push_str(&row.join(" "));
            out.push('\n');
        }
    }
    out
}

/// The receding-horizon lines of the summary: settings, outcome, per-iteration solve times.
pub(crate) fn receding(run: &receding::RecedingReport) -> String {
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
