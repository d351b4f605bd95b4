//! A solver-independent MILP: named columns with bounds, cost and integrality, and named
//! rows `lower ≤ Σ a_j x_j ≤ upper`. Minimisation.

use std::fmt::Write as _;

/// Index of a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Var(pub usize);

/// One variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Name for dumps and reports, e.g. `x[t=3]`.
    pub name: String,
    /// Lower bound (may be −∞).
    pub lower: f64,
    /// Upper bound (may be +∞).
    pub upper: f64,
    /// Objective coefficient.
    pub cost: f64,
    /// Integer (binary when the bounds are 0 and 1).
    pub integer: bool,
}

/// One constraint `lower ≤ Σ coef·var ≤ upper`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Name for dumps and infeasibility reports, e.g. `avoid[obstacle=0][t=17][side=left]`.
    pub name: String,
    /// Lower bound (may be −∞).
    pub lower: f64,
    /// Upper bound (may be +∞).
    pub upper: f64,
    /// Sparse coefficients; a variable appears at most once.
    pub terms: Vec<(Var, f64)>,
}

/// A minimisation MILP.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Milp {
    /// The variables.
    pub columns: Vec<Column>,
    /// The constraints.
    pub rows: Vec<Row>,
}

impl Milp {
    /// Adds a continuous variable.
    pub fn continuous(&mut self, name: String, lower: f64, upper: f64) -> Var {
        self.push(name, lower, upper, false)
    }

    /// Adds a binary variable.
    pub fn binary(&mut self, name: String) -> Var {
        self.push(name, 0.0, 1.0, true)
    }

    /// Adds a general integer variable.
    pub fn integer(&mut self, name: String, lower: f64, upper: f64) -> Var {
        self.push(name, lower, upper, true)
    }

    fn push(&mut self, name: String, lower: f64, upper: f64, integer: bool) -> Var {
        debug_assert!(lower <= upper, "{name}: empty bounds [{lower}, {upper}]");
        self.columns.push(Column {
            name,
            lower,
            upper,
            cost: 0.0,
            integer,
        });
        Var(self.columns.len() - 1)
    }

    /// Adds `coef` to a variable's objective coefficient.
    pub fn add_cost(&mut self, var: Var, coef: f64) {
        self.columns[var.0].cost += coef;
    }

    /// Adds a row; repeated variables are merged and zero coefficients dropped.
    pub fn row(&mut self, name: String, lower: f64, terms: Vec<(Var, f64)>, upper: f64) {
        let mut merged: Vec<(Var, f64)> = Vec::with_capacity(terms.len());
        let mut sorted = terms;
        sorted.sort_by_key(|(v, _)| *v);
        for (v, c) in sorted {
            match merged.last_mut() {
                Some((last, acc)) if *last == v => *acc += c,
                _ => merged.push((v, c)),
            }
        }
        merged.retain(|(_, c)| *c != 0.0);
        self.rows.push(Row {
            name,
            lower,
            upper,
            terms: merged,
        });
    }

    /// Number of integer columns.
    pub fn num_integers(&self) -> usize {
        self.columns.iter().filter(|c| c.integer).count()
    }

    /// Objective value of a point.
    pub fn objective(&self, values: &[f64]) -> f64 {
        self.columns
            .iter()
            .zip(values)
            .map(|(c, v)| c.cost * v)
            .sum()
    }

    /// The rows a point violates by more than `tol` (absolute), with the excess.
    pub fn violated_rows(&self, values: &[f64], tol: f64) -> Vec<(usize, f64)> {
        self.rows
            .iter()
            .enumerate()
            .filter_map(|(i, r)| {
                let activity: f64 = r.terms.iter().map(|(v, c)| c * values[v.0]).sum();
                let excess = (r.lower - activity).max(activity - r.upper);
                (excess > tol).then_some((i, excess))
            })
            .collect()
    }

    /// The model in CPLEX LP format, readable by HiGHS, CPLEX, Gurobi, GLPK and CBC.
    pub fn to_lp_string(&self) -> String {
        let name = |i: usize| lp_name(&self.columns[i].name, 'c', i);
        let mut out = String::from("\\ uavmilp model\nMinimize\n obj:");
        let mut any = false;
        for (i, c) in self.columns.iter().enumerate() {
            if c.cost != 0.0 {
                let _ = write!(out, " {:+} {}", c.cost, name(i));
                any = true;
            }
        }
        if !any {
            out.push_str(" 0");
        }
        out.push_str("\nSubject To\n");
        for (k, r) in self.rows.iter().enumerate() {
            let mut lhs = String::new();
            for (v, c) in &r.terms {
                let _ = write!(lhs, " {:+} {}", c, name(v.0));
            }
            if lhs.is_empty() {
                lhs.push_str(" 0");
            }
            let rn = lp_name(&r.name, 'r', k);
            // An equality row is stored with the same value on both sides.
            #[allow(clippy::float_cmp)]
            let equality = r.lower == r.upper;
            if equality {
                let _ = writeln!(out, " {rn}:{lhs} = {}", r.upper);
            } else {
                if r.lower.is_finite() {
                    let _ = writeln!(out, " {rn}_lo:{lhs} >= {}", r.lower);
                }
                if r.upper.is_finite() {
                    let _ = writeln!(out, " {rn}_up:{lhs} <= {}", r.upper);
                }
            }
        }
        out.push_str("Bounds\n");
        for (i, c) in self.columns.iter().enumerate() {
            let lo = if c.lower.is_finite() {
                c.lower.to_string()
            } else {
                "-inf".into()
            };
            let up = if c.upper.is_finite() {
                c.upper.to_string()
            } else {
                "+inf".into()
            };
            let _ = writeln!(out, " {lo} <= {} <= {up}", name(i));
        }
        let integers: Vec<String> = (0..self.columns.len())
            .filter(|&i| self.columns[i].integer)
            .map(name)
            .collect();
        if !integers.is_empty() {
            out.push_str("General\n");
            for chunk in integers.chunks(8) {
                let _ = writeln!(out, " {}", chunk.join(" "));
            }
        }
        out.push_str("End\n");
        out
    }
}

/// An LP-format-safe name: brackets, '=' and ',' become '_' (LP names may not hold them);
/// the index keeps names unique.
fn lp_name(name: &str, prefix: char, index: usize) -> String {
    let cleaned: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{prefix}{index}_{}", cleaned.trim_end_matches('_'))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_merge_repeated_variables_and_drop_zeros() {
        let mut m = Milp::default();
        let a = m.continuous("a".into(), 0.0, 1.0);
        let b = m.binary("b".into());
        m.row(
            "r".into(),
            0.0,
            vec![(a, 1.0), (b, 2.0), (a, 0.5), (b, -2.0)],
            1.0,
        );
        assert_eq!(m.rows[0].terms, vec![(a, 1.5)]);
        assert_eq!(m.num_integers(), 1);
    }

    #[test]
    fn violated_rows_reports_the_excess() {
        let mut m = Milp::default();
        let a = m.continuous("a".into(), 0.0, 10.0);
        m.row("r".into(), f64::NEG_INFINITY, vec![(a, 2.0)], 4.0);
        assert!(m.violated_rows(&[2.0], 1e-9).is_empty());
        let v = m.violated_rows(&[3.0], 1e-9);
        assert_eq!(v.len(), 1);
        assert!((v[0].1 - 2.0).abs() < 1e-12);
    }

    #[test]
    fn lp_format_has_all_sections() {
        let mut m = Milp::default();
        let a = m.continuous("x[t=1]".into(), -1.0, 1.0);
        let b = m.binary("lambda[t=1]".into());
        m.add_cost(b, 20.0);
        m.row(
            "arrival[t=1]".into(),
            f64::NEG_INFINITY,
            vec![(a, 1.0), (b, 3.0)],
            2.0,
        );
        let lp = m.to_lp_string();
        for part in [
            "Minimize",
            "Subject To",
            "Bounds",
            "General",
            "End",
            "c1_lambda_t_1",
            "r0_arrival_t_1_up",
        ] {
            assert!(lp.contains(part), "{part} missing in\n{lp}");
        }
    }
}
