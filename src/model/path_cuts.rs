//! The grid-path inequalities of a model with a fixed arrival step, from the bounds of
//! [`PathBounds`] (their derivation is in `analysis/path_bounds.rs`):
//!
//!   Σ_t e_t ≥ Σ_i LB_{k,i}·δ_{k,i} at every step k, and Σ_t e_t ≥ max_k min_i LB_{k,i} (i over
//!   the step's candidate cells),
//!
//! valid for every feasible point, so the optimum is unchanged; a cell with LB = ∞ (no path)
//! or, with a cutoff, LB at or above it gets its binary fixed to 0.
//!
//! With floors on the exact risk ([`PathBounds::above_planes`], the certificate's rounds)
//! the rows bound the exact exposure instead, which may lie above the planes: the optimum
//! can then rise above the planes' (that is the point), every exact-feasible trajectory
//! stays feasible with e_t its exact exposure, and the exposure columns lose the planes'
//! upper bound so that it does.

use super::{Built, Var};
use crate::analysis::path_bounds::PathBounds;

/// Adds the path inequalities to a model built with its arrival fixed at `arrival`
/// (`BuildOptions::arrival_step`), and fixes to 0 the cell binaries no path can use.
/// With `exposure_cutoff` (D·s), a search that only wants points whose exposure is
/// below it (the incumbent's objective less the time term, over μ2) also fixes to 0 the
/// cells whose every route exposes more. Returns the number of rows added.
pub(crate) fn add_path_cuts(
    built: &mut Built,
    bounds: &PathBounds,
    arrival: usize,
    exposure_cutoff: Option<f64>,
) -> usize {
    let Some(risk) = built.layout.risk.clone() else {
        return 0;
    };
    let unit = risk.exposure_unit;
    let exposure: Vec<(Var, f64)> = risk.exposure.iter().flatten().map(|&e| (e, 1.0)).collect();
    if exposure.is_empty() || unit.is_nan() || unit <= 0.0 {
        return 0;
    }
    if bounds.above_planes() {
        // The planes' largest value bounds a step's column (cells.rs); the exact exposure the
        // floors bound may be more, and a relaxation of the exact problem must hold it.
        for &(e, _) in &exposure {
            built.milp.columns[e.0].upper = f64::INFINITY;
        }
    }
    let mut added = 0;
    let mut floor = 0.0f64;
    for k in 1..arrival.min(risk.cell.len()) {
        if let Some(i) = risk.fixed_cell.get(k).copied().flatten() {
            let lb = bounds.through_cell(i, k, arrival);
            if lb.is_finite() {
                floor = floor.max(lb);
            }
            continue;
        }
        let mut terms = exposure.clone();
        let mut least = f64::INFINITY;
        for &(i, delta) in &risk.cell[k] {
            let lb = bounds.through_cell(i, k, arrival);
            let useless = exposure_cutoff.is_some_and(|cut| lb >= cut);
            if lb.is_finite() && !useless {
                least = least.min(lb);
                terms.push((delta, -lb / unit));
            } else {
                built.milp.columns[delta.0].upper = 0.0;
            }
        }
        if least.is_finite() {
            floor = floor.max(least);
        }
        if terms.len() > exposure.len() && terms[exposure.len()..].iter().any(|(_, c)| *c != 0.0) {
            built
                .milp
                .row(format!("path_bound[t={k}]"), 0.0, terms, f64::INFINITY);
            added += 1;
        }
    }
    if floor > 0.0 {
        built
            .milp
            .row("path_bound".into(), floor / unit, exposure, f64::INFINITY);
        added += 1;
    }
    added
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{BuildOptions, build_with};
    use crate::risk::{DetectionModel, RiskTable};
    use crate::scenario::Scenario;
    use crate::solver::highs::Highs;
    use crate::solver::{MilpSolver, Outcome, SolveOptions};

    fn table(s: &Scenario) -> RiskTable {
        RiskTable::from_scenario(s, &DetectionModel::from_scenario(s))
    }

    /// With the cuts, the fixed-arrival model keeps its optimum and its root bound rises.
    #[test]
    fn the_cuts_keep_the_optimum() {
        let s = Scenario::paper_fig6();
        let t = table(&s);
        let paths = PathBounds::of(
            &s,
            &t,
            &crate::analysis::reach::Reach::of(&s),
            crate::analysis::path_bounds::GridLimits::QUICK,
        )
        .expect("a small grid");
        // The optimum's own arrival step: its model is solved in about a second.
        let arrival = crate::plan(&s, &crate::PlanOptions::default())
            .expect("plans")
            .arrival_step()
            .unwrap();
        let plain = build_with(&s, &t, BuildOptions::strengthened(Some(arrival))).unwrap();
        let mut cut = plain.clone();
        let rows = add_path_cuts(&mut cut, &paths, arrival, None);
        assert!(rows > 5, "{rows} rows");
        let optimum = |b: &Built| match Highs
            .solve(&b.milp, &SolveOptions::default())
            .unwrap()
            .outcome
        {
            Outcome::Optimal(i) => i.objective,
            other => panic!("{other:?}"),
        };
        let (a, b) = (optimum(&plain), optimum(&cut));
        assert!((a - b).abs() <= 1e-6 * a.abs(), "{a} vs {b}");
        let relaxed = |b: &Built| {
            let mut lp = b.milp.clone();
            for c in &mut lp.columns {
                c.integer = false;
            }
            optimum(&Built {
                milp: lp,
                ..b.clone()
            })
        };
        assert!(
            relaxed(&cut) > relaxed(&plain) + 1e-6,
            "the LP bound did not rise"
        );
    }
}
