//! Cheap checks that explain infeasibility before (or after) a solve: the target or a
//! waypoint out of reach within the horizon (in a straight line, or around the obstacles),
//! the start or the target walled in by obstacles, and a budget below the least exposure any
//! trajectory can have. Each check is a proof: when it fires, the model is infeasible. The
//! facts they read come from one [`Analysis`]; this file turns them into words.

use super::Analysis;
use super::free_space::Walled;
use super::reach::Reach;
use crate::scenario::Scenario;

/// The earliest step t ≥ 1 at which the reachable box from the start meets the box
/// |r − p|∞ ≤ tol, or `None` within the reach's steps.
fn earliest_step(p: [f64; 2], tol: f64, reach: &Reach) -> Option<usize> {
    (1..reach.x.len()).find(|&t| {
        let (x, y) = (reach.x[t], reach.y[t]);
        x.lo <= p[0] + tol && x.hi >= p[0] - tol && y.lo <= p[1] + tol && y.hi >= p[1] - tol
    })
}

/// Steps needed between two boxes at full speed: each axis moves at most v̄·Δt per step.
fn leg_steps(s: &Scenario, from: ([f64; 2], f64), to: ([f64; 2], f64)) -> usize {
    let step_km = s.vehicle.v_component_bound_kms() * s.time.dt_s;
    let gap = (0..2)
        .map(|a| ((from.0[a] - to.0[a]).abs() - from.1 - to.1).max(0.0))
        .fold(0.0, f64::max);
    (gap / step_km - 1e-9).ceil().max(0.0) as usize
}

/// A lower bound on the arrival step from reachability and the waypoint chain, with the
/// reachable intervals extended past the horizon so that the shortfall can be stated.
pub(super) fn arrival_lower_bound(s: &Scenario) -> (usize, String) {
    let mut long = s.clone();
    // Long enough to reach any point of a validated scenario from rest.
    long.time.horizon_steps = s.time.horizon_steps.max(1) * 4 + 1000;
    let reach = Reach::of(&long);
    let m = &s.mission;
    let mut stops: Vec<([f64; 2], f64, String)> = m
        .waypoints
        .iter()
        .enumerate()
        .map(|(w, wp)| {
            (
                wp.position_km,
                wp.tolerance_km,
                format!("mission.waypoints[{w}]"),
            )
        })
        .collect();
    stops.push((
        m.target_km,
        m.target_tolerance_km,
        "mission.target_km".to_string(),
    ));
    let first = &stops[0];
    let mut steps = earliest_step(first.0, first.1, &reach).unwrap_or(usize::MAX / 2);
    let mut why = format!("{} needs at least {steps} step(s) from the start", first.2);
    for pair in stops.windows(2) {
        let leg = leg_steps(s, (pair[0].0, pair[0].1), (pair[1].0, pair[1].1));
        steps = steps.saturating_add(leg);
        why.push_str(&format!(", then {} at least {leg} more", pair[1].2));
    }
    (steps, why)
}

fn walled_in(s: &Scenario, w: &Walled) -> String {
    let names: Vec<String> = w
        .obstacles
        .iter()
        .map(|k| format!("obstacles[{k}]"))
        .collect();
    let by = match names.len() {
        0 => "the obstacles".to_string(),
        _ => names.join(", "),
    };
    let step = s.time.dt_s * s.vehicle.v_component_bound_kms();
    let what = if w.start_side_enclosed {
        "cannot get out of"
    } else {
        "cannot get into"
    };
    format!(
        "{} is walled in by {by}: the vehicle {what} the space they enclose, since no chain of \
         positions outside the obstacles with steps of at most {step:.3} km (one step at full \
         speed) crosses them; move it, or open a gap in the wall",
        w.field
    )
}

/// A proof of infeasibility found without solving, in words; `None` when none is found.
pub(super) fn obvious_infeasibility(a: &Analysis) -> Option<String> {
    let s = a.scenario();
    let horizon = s.time.horizon_steps as usize;
    let (steps, why) = a.straight().clone();
    let around = match a.around() {
        Ok(around) => *around,
        Err(walled) => return Some(walled_in(s, walled)),
    };
    if around > horizon && around > steps {
        return Some(format!(
            "target out of reach within the horizon around the obstacles: going around them, \
             from the start through the waypoints to the target takes at least {around} steps \
             of at most {:.3} km, but time.horizon_steps = {horizon}; raise it to at least {around}",
            s.time.dt_s * s.vehicle.v_component_bound_kms()
        ));
    }
    if let Some(walled) = super::layer_reach::walled_by_layers(s) {
        return Some(walled);
    }
    let steps = steps.max(around);
    if steps > horizon {
        let speed = s.vehicle.v_max_kmh;
        return Some(format!(
            "target out of reach within the horizon: {why} (at most {:.3} km per axis per step at v_max = {speed} km/h, u_max = {} m/s²), \
             but time.horizon_steps = {horizon}; raise it to at least {steps}",
            s.vehicle.v_component_bound_kms() * s.time.dt_s,
            s.vehicle.u_max_ms2
        ));
    }
    if let Some(budget) = s.objective.exposure_budget {
        let first = steps.max(1);
        // The budget row's planes: the guaranteed ones by default (Analysis::least_cap_exposure).
        let least = (first..=horizon)
            .filter_map(|t| a.least_cap_exposure(t, true))
            .fold(f64::INFINITY, f64::min);
        if least.is_finite() && budget < least {
            // The grid's routes visit the waypoints (analysis/path_bounds.rs).
            let via = if s.mission.waypoints.is_empty() {
                ""
            } else {
                " through the waypoints in order"
            };
            if !a.cap_on_own_planes() {
                return Some(format!(
                    "budget too tight: {}, but every trajectory that reaches the target \
                     within the horizon has a linearised exposure of at least {least:e} (the cheapest route over a grid of \
                     the free space{via}, with the least plane value of every cell it passes)",
                    budget_words(s, budget)
                ));
            }
            // Tell "not under the guaranteed planes" from "not under the fit either".
            let paths = a.path_bounds().map(|p| p.by_arrival());
            let fit_least = (first..=horizon)
                .filter_map(|t| {
                    let path = paths.as_ref().map_or(Some(0.0), |p| p[t])?;
                    Some(a.least_exposure(t)?.max(path))
                })
                .fold(f64::INFINITY, f64::min);
            let fit = if budget < fit_least {
                format!(
                    "under the scenario's own fit no route keeps it either (least {fit_least:e}), \
                     so objective.cap_on = \"fit\" would not help"
                )
            } else {
                format!(
                    "under the scenario's own fit a route might keep it (least {fit_least:e}), but that \
                     fit may under-rate the risk: objective.cap_on = \"fit\" would accept a plan that may \
                     break the cap in truth"
                )
            };
            return Some(format!(
                "budget too tight under the guaranteed planes: {}, but every trajectory that \
                 reaches the target within the horizon has a guaranteed exposure (on conservative \
                 planes, never below the exact risk) of at least {least:e} (the cheapest route over \
                 a grid of the free space{via}, with the least plane value of every cell it passes); {fit}",
                budget_words(s, budget)
            ));
        }
    }
    None
}

/// The budget as the user gave it: `objective.exposure_budget = B`, or, where it comes from a
/// detection probability, `objective.detection_probability_max = p` with the budget it means.
pub(crate) fn budget_words(s: &Scenario, budget: f64) -> String {
    match s.objective.detection_probability_max {
        Some(p) => format!(
            "objective.detection_probability_max = {p} (a budget of −ln(1 − p) = {budget:e} on the linearised Σ g_t)"
        ),
        None => format!("objective.exposure_budget = {budget:e}"),
    }
}

/// What can be said after the solver proved infeasibility and the quick checks found nothing.
pub(crate) fn after_infeasible_solve(a: &Analysis) -> String {
    let s = a.scenario();
    let steps = a.straight().0;
    let mut causes = Vec::new();
    if s.objective.exposure_budget.is_some() {
        let planes = if a.cap_on_own_planes() {
            " on the guaranteed planes (objective.cap_on = \"guaranteed\"; \"fit\" sums the \
             scenario's fit instead, at the risk of a plan that breaks the cap in truth)"
        } else {
            ""
        };
        causes.push(format!(
            "{} is below the least exposure of any route{planes}",
            budget_words(s, s.objective.exposure_budget.unwrap_or(0.0))
        ));
    }
    causes.push(format!(
        "the obstacles leave no route to the target (and waypoints) within time.horizon_steps = {} \
         (a straight flight would need at least {steps})",
        s.time.horizon_steps
    ));
    if s.layer_count().is_some() {
        causes.push(
            "the altitude layers clear too little of the ground on the way (a step needs a layer \
             at least terrain.clearance_m over the highest ground within one step's reach, and one \
             layer up or down per step)"
                .to_string(),
        );
    }
    if s.model.interstep_avoidance {
        causes.push(
            "model.interstep_avoidance requires whole segments to clear the obstacles".to_string(),
        );
    }
    format!(
        "the solver proved that no trajectory meets every constraint; the quick checks (reach, waypoint chain, budget bound) \
         found no single cause. Likely: {}",
        causes.join("; or ")
    )
}

/// One family of named rows or columns: its name without the step index, and the steps.
struct Family {
    key: String,
    steps: Vec<usize>,
}

/// Splits `avoid[obstacle=2][t=17][side=3]` into the family `avoid[obstacle=2][side=3]` and
/// the step 17 (names without a step keep the whole name).
fn split_step(name: &str) -> (String, Option<usize>) {
    let Some(at) = name.find("[t=") else {
        return (name.to_string(), None);
    };
    let rest = &name[at + 3..];
    let end = rest.find(']').unwrap_or(rest.len());
    let step = rest[..end].parse().ok();
    let tail = rest.get(end + 1..).unwrap_or("");
    (format!("{}{}", &name[..at], tail), step)
}

fn steps_text(steps: &[usize]) -> String {
    match steps {
        [] => String::new(),
        [one] => format!(" at step {one}"),
        _ => {
            let (lo, hi) = (steps[0], steps[steps.len() - 1]);
            if hi - lo + 1 == steps.len() {
                format!(" at steps {lo}–{hi}")
            } else {
                let list: Vec<String> = steps.iter().map(|t| t.to_string()).collect();
                format!(" at steps {}", list.join(", "))
            }
        }
    }
}

/// What a family of rows means, in words.
fn family_words(key: &str) -> String {
    let field = |what: &str| -> Option<String> {
        let at = key.find(&format!("[{what}="))?;
        let rest = &key[at + what.len() + 2..];
        Some(rest[..rest.find(']')?].to_string())
    };
    let head = key.split('[').next().unwrap_or(key);
    match head {
        "arrival" | "arrive" | "arrive_once" => {
            "arriving at the target within the horizon".to_string()
        }
        "avoid" | "avoid_one_side" | "avoid_prev" | "side" => match field("obstacle") {
            Some(k) => format!("staying out of obstacles[{k}]"),
            None => "staying out of the obstacles".to_string(),
        },
        "speed" => "the speed limit v_max".to_string(),
        "accel" => "the acceleration limit u_max".to_string(),
        "dynamics_r" | "dynamics_v" => "the vehicle dynamics".to_string(),
        "region" => "staying inside the region".to_string(),
        "visit" | "visit_once" | "visit_order" | "visit_before_arrival" | "waypoint" => {
            match field("waypoint") {
                Some(w) => format!("visiting mission.waypoints[{w}]"),
                None => "visiting the waypoints in order".to_string(),
            }
        }
        "exposure_budget" => "objective.exposure_budget".to_string(),
        "exposure" | "cell" | "cell_once" | "cell_tie" | "cell_select" => {
            "the linearised risk of the cell flown through".to_string()
        }
        "x" | "y" => "the position bounds reachable from the start".to_string(),
        "vx" | "vy" => "the velocity bounds reachable from the start".to_string(),
        "ux" | "uy" => "the control bounds".to_string(),
        _ => key.to_string(),
    }
}

/// An irreducible infeasible subset, given by the names of its rows and of the columns whose
/// bounds take part, in plain words: each family of constraints once with the steps it
/// holds at, then the row names themselves (the first few of each family).
pub(crate) fn explain_conflict(row_names: &[&str], column_names: &[&str]) -> String {
    let mut families: Vec<Family> = Vec::new();
    for name in row_names.iter().chain(column_names) {
        let (key, step) = split_step(name);
        let i = match families.iter().position(|f| f.key == key) {
            Some(i) => i,
            None => {
                families.push(Family {
                    key,
                    steps: Vec::new(),
                });
                families.len() - 1
            }
        };
        if let Some(t) = step {
            families[i].steps.push(t);
        }
    }
    let mut words: Vec<String> = Vec::new();
    for f in &mut families {
        f.steps.sort_unstable();
        f.steps.dedup();
        let w = format!("{}{}", family_words(&f.key), steps_text(&f.steps));
        if !words.contains(&w) {
            words.push(w);
        }
    }
    const SHOWN: usize = 8;
    let mut names: Vec<String> = row_names
        .iter()
        .take(SHOWN)
        .map(|n| n.to_string())
        .collect();
    if row_names.len() > SHOWN {
        names.push(format!("… {} more", row_names.len() - SHOWN));
    }
    let bounds = if column_names.is_empty() {
        String::new()
    } else {
        format!(" and the bounds of {} column(s)", column_names.len())
    };
    format!(
        "{} constraint(s){bounds} conflict and no one of them can be dropped from the conflict: {} \
         (rows {})",
        row_names.len(),
        words.join("; "),
        names.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::risk::DetectionModel;

    use crate::risk::RiskTable;

    fn obvious_infeasibility(s: &Scenario, table: &RiskTable) -> Option<String> {
        Analysis::of(s, table).obvious_infeasibility()
    }

    fn table(s: &Scenario) -> RiskTable {
        RiskTable::from_scenario(s, &DetectionModel::from_scenario(s))
    }

    #[test]
    fn short_horizon_is_explained_with_the_steps_needed() {
        let mut s = Scenario::paper_fig6();
        s.time.horizon_steps = 5;
        let msg = obvious_infeasibility(&s, &table(&s)).expect("5 steps cannot reach the target");
        assert!(msg.contains("target out of reach"), "{msg}");
        assert!(msg.contains("time.horizon_steps = 5"), "{msg}");
    }

    #[test]
    fn feasible_paper_scenario_has_no_obvious_cause() {
        let s = Scenario::paper_fig6();
        assert_eq!(obvious_infeasibility(&s, &table(&s)), None);
    }

    #[test]
    fn a_conflict_is_told_by_family_and_steps() {
        let text = explain_conflict(
            &[
                "arrive_once",
                "avoid[obstacle=2][t=3]",
                "avoid[obstacle=2][t=4]",
                "avoid[obstacle=2][t=5]",
                "speed[t=4][n=1]",
                "exposure_budget",
            ],
            &["x[t=4]"],
        );
        assert!(
            text.starts_with("6 constraint(s) and the bounds of 1 column(s)"),
            "{text}"
        );
        for part in [
            "arriving at the target within the horizon",
            "staying out of obstacles[2] at steps 3–5",
            "the speed limit v_max at step 4",
            "objective.exposure_budget",
            "the position bounds reachable from the start at step 4",
            "rows arrive_once, avoid[obstacle=2][t=3]",
        ] {
            assert!(text.contains(part), "{part:?} missing in {text}");
        }
    }

    #[test]
    fn a_wall_of_obstacles_around_the_start_is_named() {
        let mut s = Scenario::paper_fig6();
        let step = s.time.dt_s * s.vehicle.v_component_bound_kms();
        let [x, y] = s.mission.start_km;
        let (a, b) = (0.5 * step, 3.5 * step);
        let bar = |x_km: [f64; 2], y_km: [f64; 2]| crate::scenario::Obstacle { x_km, y_km };
        s.obstacles = vec![
            bar([x - b, x + b], [y + a, y + b]),
            bar([x - b, x + b], [y - b, y - a]),
            bar([x - b, x - a], [y - b, y + b]),
            bar([x + a, x + b], [y - b, y + b]),
        ];
        let msg = obvious_infeasibility(&s, &table(&s)).expect("walled in");
        assert!(msg.starts_with("mission.start_km is walled in by obstacles[0], obstacles[1], obstacles[2], obstacles[3]"), "{msg}");
    }

    #[test]
    fn a_probability_budget_is_named_as_the_user_gave_it() {
        let mut s = Scenario::paper_fig6();
        s.objective.detection_probability_max = Some(0.05);
        s.objective.exposure_budget = Some(1e-6);
        let msg = obvious_infeasibility(&s, &table(&s)).expect("far too small");
        assert!(
            msg.contains(
                "objective.detection_probability_max = 0.05 (a budget of −ln(1 − p) = 1e-6"
            ),
            "{msg}"
        );
    }

    #[test]
    fn a_budget_below_the_least_exposure_is_caught() {
        let mut s = Scenario::paper_fig6();
        s.objective.exposure_budget = Some(1e-6);
        let msg = obvious_infeasibility(&s, &table(&s)).expect("the budget is far too small");
        assert!(msg.contains("objective.exposure_budget"), "{msg}");
        // Between the per-step box bound (1.29e-2 here) and the grid-path bound (1.35e-2):
        // only the path bound catches it.
        s.objective.exposure_budget = Some(1.32e-2);
        let msg = obvious_infeasibility(&s, &table(&s)).expect("below the path bound");
        assert!(msg.contains("cheapest route"), "{msg}");
        // The guaranteed planes (the cap's) charge more than the fit: the least route on them
        // lies above 1.8e-2 (the path bound says so since the reachable bands), and a plan
        // keeps 1.9e-2 (`uavmilp solve` finds one at arrival step 11).
        s.objective.exposure_budget = Some(1.9e-2);
        assert_eq!(obvious_infeasibility(&s, &table(&s)), None);
    }

    /// The least Σ over arrival steps of the budget row's planes, and of the fit's.
    fn least_cap_and_fit(s: &Scenario, table: &RiskTable) -> (f64, f64) {
        let a = Analysis::of(s, table);
        let h = s.time.horizon_steps as usize;
        let paths = a.path_bounds().map(|p| p.by_arrival()).unwrap();
        let cap = (1..=h)
            .filter_map(|t| a.least_cap_exposure(t, true))
            .fold(f64::INFINITY, f64::min);
        let fit = (1..=h)
            .filter_map(|t| Some(a.least_exposure(t)?.max(paths[t]?)))
            .fold(f64::INFINITY, f64::min);
        (cap, fit)
    }

    #[test]
    fn a_budget_too_tight_on_the_guaranteed_planes_says_whether_the_fit_would_keep_it() {
        let mut s = Scenario::paper_fig6();
        s.objective.exposure_budget = Some(1.0);
        let (cap, fit) = least_cap_and_fit(&s, &table(&s));
        assert!(cap > fit, "guaranteed {cap} vs fit {fit}");
        // Between the two: the fit might keep it, the guaranteed planes cannot.
        s.objective.exposure_budget = Some(0.5 * (cap + fit));
        let msg = obvious_infeasibility(&s, &table(&s)).expect("below the guaranteed bound");
        assert!(
            msg.starts_with("budget too tight under the guaranteed planes")
                && msg.contains("a route might keep it"),
            "{msg}"
        );
        // Below both: the fit would not help either.
        s.objective.exposure_budget = Some(0.5 * fit);
        let msg = obvious_infeasibility(&s, &table(&s)).expect("below both bounds");
        assert!(msg.contains("would not help"), "{msg}");
        // On the fit, the budget between the two is not caught.
        s.objective.exposure_budget = Some(0.5 * (cap + fit));
        s.objective.cap_on = crate::scenario::CapOn::Fit;
        assert_eq!(obvious_infeasibility(&s, &table(&s)), None);
    }

    #[test]
    fn the_guaranteed_bound_is_below_a_real_route_on_those_planes() {
        // The least-risk route under the conservative fit (whose planes are the guaranteed
        // ones) arrives at t* with Σ e_t = E: the bound for arrival at t* is at most E.
        let mut calm = Scenario::paper_fig6();
        calm.risk.fit = crate::scenario::FitKind::Conservative;
        calm.objective.mu_risk = 1e5;
        let r = crate::plan::plan(&calm, &crate::plan::PlanOptions::default()).unwrap();
        let arrival = r.arrival_step().unwrap();
        let e = r.exposure.unwrap().exposure_linear;
        let mut s = Scenario::paper_fig6();
        s.objective.exposure_budget = Some(1.0);
        let t = table(&s);
        let bound = Analysis::of(&s, &t)
            .least_cap_exposure(arrival, true)
            .unwrap();
        assert!(bound <= e * (1.0 + 1e-7), "bound {bound} vs route {e}");
        assert!(bound > 0.0);
    }
}
