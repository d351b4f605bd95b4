//! Split binaries on the cell choice: per step t and grid axis, up to [`SPLITS_PER_AXIS`]
//! binaries
//!
//!   z_{t,s} = Σ_{i : lo_i ≥ s} δ_{i,t}   (lo_i the lower edge of cell i along the axis),
//!
//! one row each, at the quartiles of the lower edges of the step's live candidate cells.
//!
//! Why: a step's cell binaries form one choice, Σ_i δ_{i,t} = 1, over up to dozens of cells.
//! HiGHS branches on one binary at a time, and δ_{i,t} = 0 takes away one cell of dozens
//! while δ_{i,t} = 1 fixes the step's cell: an unbalanced tree. Branching on z_{t,s} instead
//! puts the step on one side of a grid line, taking away about half the cells in each child
//! (branching on a special ordered set, which HiGHS does not offer, written as binaries).
//! Exact: z is the sum of binaries of which exactly one is 1, so it is 0 or 1 at every
//! feasible point and determined by the δ's; the optimum is unchanged. On by default
//! (`PlanOptions::without_cell_splits` leaves them out). Measured (docs/results.md): on
//! certificate-sized grids (32–56 cells a side) the trees are 2.4–4.2 times smaller and the
//! solves 1.7–2.5 times faster, at 1.5 km, μ2 = 100 on 8 × 8 cells 1.4–1.5 times; models solved
//! in a few nodes lose 0.1–1 s at the root.
//!
//! The heading sectors' choice is the same kind of choice (Σ_k σ_{k,t} = 1), but binaries on
//! its two half-planes of headings did not pay (measured over four seeds, docs/results.md).
//!
//! More splits per axis (every grid line) made the nodes dearer for fewer of them and were
//! slower than the quartiles; one split (the median) was about as fast on small grids and
//! slower on large ones.

use super::Built;
use crate::risk::RiskTable;

/// How many split binaries one step gets per axis at most (the quartiles).
const SPLITS_PER_AXIS: usize = 3;

/// Adds the split binaries to a model whose cell choices sum to 1 over each step's
/// candidates, before and after arrival (every encoding: `cells.rs`, `layers.rs`,
/// `paper.rs`), for the steps with at least three live candidates (binaries not fixed to
/// 0). Returns the number of binaries added.
pub(crate) fn add_cell_splits(built: &mut Built, table: &RiskTable) -> usize {
    let Some(risk) = &built.layout.risk else {
        return 0;
    };
    let mut added = 0;
    for (t, candidates) in risk.cell.iter().enumerate() {
        let live: Vec<_> = candidates
            .iter()
            .filter(|(_, delta)| built.milp.columns[delta.0].upper > 0.0)
            .copied()
            .collect();
        if live.len() < 3 {
            continue;
        }
        for (axis, label) in [(0, "x"), (1, "y")] {
            let lower_edge = |i: usize| {
                let c = &table.cells[i];
                if axis == 0 { c.x_km[0] } else { c.y_km[0] }
            };
            for s in split_edges(live.iter().map(|&(i, _)| lower_edge(i)).collect()) {
                let z = built
                    .milp
                    .binary(format!("cell_split[t={t}][axis={label}][at={s}]"));
                let mut terms = vec![(z, 1.0)];
                terms.extend(
                    live.iter()
                        .filter(|&&(i, _)| lower_edge(i) >= s)
                        .map(|&(_, delta)| (delta, -1.0)),
                );
                built.milp.row(
                    format!("cell_split_sum[t={t}][axis={label}][at={s}]"),
                    0.0,
                    terms,
                    0.0,
                );
                added += 1;
            }
        }
    }
    added
}

/// Where to split cells whose lower edges are `edges` (km, any order, repeats allowed): at
/// every distinct edge but the least when there are at most [`SPLITS_PER_AXIS`] + 1 of
/// them, else at the quartiles of the distinct edges. Each split has cells on both sides.
fn split_edges(mut edges: Vec<f64>) -> Vec<f64> {
    edges.sort_by(f64::total_cmp);
    edges.dedup();
    let n = edges.len();
    if n <= SPLITS_PER_AXIS + 1 {
        return edges.into_iter().skip(1).collect();
    }
    (1..=SPLITS_PER_AXIS)
        .map(|k| edges[k * n / (SPLITS_PER_AXIS + 1)])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{BuildOptions, build_with};
    use crate::risk::{DetectionModel, RiskTable};
    use crate::scenario::Scenario;
    use crate::solver::highs::Highs;
    use crate::solver::{MilpSolver, Outcome, SolveOptions};

    #[test]
    fn splits_lie_between_distinct_edges() {
        assert_eq!(split_edges(vec![2.0, 0.0, 1.0, 1.0]), vec![1.0, 2.0]);
        assert_eq!(split_edges(vec![0.0, 0.0]), Vec::<f64>::new());
        let edges: Vec<f64> = (0..8).map(f64::from).rev().collect();
        assert_eq!(split_edges(edges), vec![2.0, 4.0, 6.0]);
        let five: Vec<f64> = (0..5).map(f64::from).collect();
        assert_eq!(split_edges(five), vec![1.0, 2.0, 3.0]);
    }

    /// The splits keep the optimum of a fixed-arrival model with many cells per step, and of
    /// one with heading sectors (whose offsets ride on the same cell binaries), and each split
    /// binary is 0 or 1 and equals the sum of the chosen cells beyond its line.
    #[test]
    fn the_splits_keep_the_optimum() {
        let mut fine = Scenario::paper_fig6();
        fine.risk.cells = [10, 10];
        let mut sectors = Scenario::paper_fig6();
        sectors.risk.heading_sectors = Some(4);
        for (s, arrival, least) in [(fine, 12, 2 * 12), (sectors, 11, 2 * 10)] {
            splits_keep_the_optimum(&s, arrival, least);
        }
    }

    fn splits_keep_the_optimum(s: &Scenario, arrival: usize, least_added: usize) {
        let table = RiskTable::from_scenario(s, &DetectionModel::from_scenario(s));
        let plain = build_with(s, &table, BuildOptions::strengthened(Some(arrival))).unwrap();
        let mut split = plain.clone();
        let added = add_cell_splits(&mut split, &table);
        assert!(added >= least_added, "{added} split binaries");
        assert_eq!(
            split.milp.columns.len(),
            plain.milp.columns.len() + added,
            "one column per split"
        );
        let solve = |b: &Built| match Highs
            .solve(&b.milp, &SolveOptions::default())
            .unwrap()
            .outcome
        {
            Outcome::Optimal(i) => i,
            other => panic!("{other:?}"),
        };
        let (a, b) = (solve(&plain), solve(&split));
        assert!(
            (a.objective - b.objective).abs() <= 1e-6 * a.objective.abs(),
            "{} vs {}",
            a.objective,
            b.objective
        );
        for row in split
            .milp
            .rows
            .iter()
            .filter(|r| r.name.contains("split_sum"))
        {
            let value: f64 = row.terms.iter().map(|&(v, c)| c * b.values[v.0]).sum();
            assert!(value.abs() < 1e-6, "{}: {value}", row.name);
            let z = row.terms.iter().find(|(_, c)| *c > 0.0).unwrap().0;
            let zv = b.values[z.0];
            assert!(zv.min((zv - 1.0).abs()) < 1e-6, "{}: z = {zv}", row.name);
        }
    }
}
