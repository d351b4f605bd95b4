//! The optimistic fit's lower bound, the exact-risk polish and the certificate (issue #12):
//! the bound must lie below the exact J of every trajectory any fit or the polish produces,
//! the polish must keep every constraint and never raise J, and risk functions with no
//! proven bound must be refused.

use std::path::Path;

use uavmilp::certify::{CertifyOptions, Stop, certify, lower_bound_of};
use uavmilp::polish::{PolishOptions, exact_objective, polish};
use uavmilp::scenario::FitKind;
use uavmilp::{PlanOptions, Report, Scenario, plan, verify};

/// The paper's geometry shrunk to solve in a second: 1.5 km altitude, 4 × 4 cells.
fn small(altitude_km: f64, mu_risk: f64) -> Scenario {
    Scenario::from_toml_str(&small_text(altitude_km, mu_risk), "small").expect("valid scenario")
}

fn small_text(altitude_km: f64, mu_risk: f64) -> String {
    format!(
        r#"
name = "small-low-altitude"
[vehicle]
v_max_kmh = 144.0
u_max_ms2 = 1.0
polygon_sides = 16
altitude_km = {altitude_km}
rcs_axis_ratio = 0.5
[time]
dt_s = 20.0
horizon_steps = 12
[mission]
start_km = [-2.5, -2.5]
target_km = [1.0, 1.0]
[region]
x_km = [-3.0, 3.0]
y_km = [-3.0, 3.0]
[[obstacles]]
x_km = [-1.0, 2.0]
y_km = [-2.8, -1.6]
[[radars]]
position_km = [0.2, -0.3]
[risk]
cells = [4, 4]
[objective]
mu_time = 1.0
mu_risk = {mu_risk}
"#
    )
}

fn options() -> PlanOptions {
    PlanOptions {
        time_limit_s: Some(60.0),
        ..PlanOptions::default()
    }
}

fn with_fit(s: &Scenario, fit: FitKind) -> Scenario {
    let mut s = s.clone();
    s.risk.fit = fit;
    s
}

/// The plan of `s` and the lower bound it proves (`certify::lower_bound_of` at the scenario's
/// gap).
fn planned_bound(s: &Scenario) -> (Report, f64) {
    let report = plan(s, &options()).unwrap();
    let lb = lower_bound_of(&report, s.solver.mip_rel_gap).expect("a bound");
    (report, lb)
}

fn verified(r: &Report, what: &str) -> uavmilp::Trajectory {
    assert!(r.has_verified_trajectory(), "{what}: {:?}", r.status);
    r.trajectory.clone().expect("a trajectory")
}

#[test]
fn the_lower_bound_is_below_every_fit_and_every_polish() {
    for (h, mu) in [(1.5, 20.0), (1.0, 5.0)] {
        let s = small(h, mu);
        let lb_report = plan(&with_fit(&s, FitKind::Optimistic), &options()).unwrap();
        let lb = lower_bound_of(&lb_report, s.solver.mip_rel_gap).expect("a bound");
        let lb_traj = verified(&lb_report, "optimistic");
        let mut trajectories = vec![("optimistic", lb_traj)];
        for fit in [
            FitKind::LeastSquares,
            FitKind::FivePoint,
            FitKind::Conservative,
        ] {
            let r = plan(&with_fit(&s, fit), &options()).unwrap();
            trajectories.push(("other fit", verified(&r, "fit")));
        }
        for (what, tr) in trajectories {
            let before = exact_objective(&s, &tr);
            assert!(lb <= before, "h {h}: LB {lb} > J_exact {before} ({what})");
            let p = polish(&s, &tr, &PolishOptions::default()).unwrap();
            assert!(p.feasible && verify::verify(&s, &p.trajectory).passed);
            assert!(p.objective_after <= p.objective_before);
            assert!(
                (p.objective_before - before).abs() < 1e-9 * before,
                "the polish starts from the exact J"
            );
            let after = exact_objective(&s, &p.trajectory);
            assert!((after - p.objective_after).abs() < 1e-9 * after);
            assert!(
                lb <= after,
                "h {h}: LB {lb} > polished J_exact {after} ({what})"
            );
            assert_eq!(p.trajectory.arrival_step(), tr.arrival_step());
        }
    }
}

#[test]
fn the_polish_lowers_the_exact_j_of_a_least_squares_plan_at_low_altitude() {
    let s = small(1.5, 20.0);
    let r = plan(&s, &options()).unwrap();
    let p = polish(
        &s,
        &verified(&r, "least squares"),
        &PolishOptions::default(),
    )
    .unwrap();
    assert!(p.accepted > 0, "{}", p.stop);
    assert!(
        p.objective_after < p.objective_before * (1.0 - 1e-4),
        "{} → {}",
        p.objective_before,
        p.objective_after
    );
}

/// A round whose optimum lies just above the bound the tolerance needs is proven to it in the
/// round itself: its arrival steps are settled at the target, not within the round's own gap
/// (1 %), so its bound is the target to round-off, (1 − 0.999·TOL)·UB. On this case (measured)
/// that certifies in round 2; before the levels followed the incumbent it took two more
/// rounds and two re-solves of a model to tighter gaps. A round that lowers the UB below its
/// own target may still be re-solved as it is ("proof only"), never twice in a row.
#[test]
fn a_round_just_above_the_target_is_proven_to_it_in_the_round() {
    let s = small(1.0, 5.0);
    let tol = 0.05;
    let opts = CertifyOptions {
        time_limit_s: 60.0,
        ..CertifyOptions::new(tol)
    };
    let c = certify(&s, &options(), &opts, &|_| {}).unwrap();
    let (lb, ub) = (c.lower_bound.unwrap(), c.upper_bound.unwrap());
    assert!(lb <= ub, "{lb} > {ub}");
    assert!(c.converged, "{}", c.stop_words);
    let last = c.rounds.last().unwrap();
    let target = (1.0 - 0.999 * tol) * ub;
    let last_lb = last.lower_bound.unwrap();
    assert!(
        (last_lb - target).abs() <= 1e-6 * target,
        "round {}: LB {last_lb}, target {target}",
        last.round
    );
    assert!(c.rounds.len() <= 3, "{} rounds", c.rounds.len());
    for pair in c.rounds.windows(2) {
        let (before, this) = (&pair[0], &pair[1]);
        if this.proof_only {
            assert!(!before.proof_only, "two rounds in a row on one model");
            assert_eq!(this.cells, before.cells);
            assert_eq!(this.heading_cuts, before.heading_cuts);
        }
    }
    let json: serde_json::Value = serde_json::from_str(&c.to_json()).unwrap();
    assert_eq!(
        json["certificate"]["rounds"][last.round]["proof_only"],
        serde_json::Value::Bool(last.proof_only)
    );
}

#[test]
fn a_certificate_brackets_the_exact_optimum_and_reports_its_rounds() {
    let s = small(1.5, 20.0);
    let opts = CertifyOptions {
        max_rounds: 2,
        time_limit_s: 60.0,
        ..CertifyOptions::new(0.0)
    };
    let c = certify(&s, &options(), &opts, &|_| {}).unwrap();
    let (lb, ub) = (c.lower_bound.unwrap(), c.upper_bound.unwrap());
    assert!(lb <= ub, "{lb} > {ub}");
    assert!(
        !c.converged && c.stop == Stop::Rounds,
        "{:?}: {}",
        c.stop,
        c.stop_words
    );
    assert_eq!(c.rounds.len(), 2);
    // The finer round's bound is no worse, and every round's bound is below the UB.
    for r in &c.rounds {
        assert!(r.lower_bound.unwrap() <= ub);
        assert!(r.trajectory_exact.unwrap() >= r.lower_bound.unwrap());
    }
    assert!(c.rounds[1].cells[0] * c.rounds[1].cells[1] > 16);
    // The reported trajectory is the UB one, verified, with J = UB.
    let tr = c.report.trajectory.as_ref().unwrap();
    assert!(verify::verify(&s, tr).passed);
    assert!((exact_objective(&s, tr) - ub).abs() < 1e-9 * ub);
    let json: serde_json::Value = serde_json::from_str(&c.to_json()).unwrap();
    let cert = &json["certificate"];
    for key in [
        "lower_bound",
        "upper_bound",
        "gap",
        "converged",
        "stop",
        "rounds",
    ] {
        assert!(!cert[key].is_null(), "{key}");
    }
    assert_eq!(cert["stop"], "rounds");
    assert_eq!(cert["rounds"].as_array().unwrap().len(), 2);
    for key in [
        "cells",
        "binaries",
        "lower_bound",
        "upper_bound",
        "solve_time_s",
    ] {
        assert!(!cert["rounds"][0][key].is_null(), "rounds[0].{key}");
    }
}

#[test]
fn a_certificate_with_a_probability_budget_keeps_the_budget_exactly() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/radar-probability.toml");
    let mut s = Scenario::from_file(&path).unwrap();
    s.risk.cells = [3, 2];
    s.objective.mu_risk = 50.0;
    let opts = CertifyOptions {
        max_rounds: 1,
        time_limit_s: 60.0,
        ..CertifyOptions::new(0.0)
    };
    let c = certify(&s, &options(), &opts, &|_| {}).unwrap();
    let tr = c.report.trajectory.as_ref().unwrap();
    let p = verify::detection_probability(&s, tr).unwrap();
    assert!(p <= 0.05 * (1.0 + 1e-12), "P_detect {p}");
    assert!(c.lower_bound.unwrap() <= c.upper_bound.unwrap());
}

#[test]
fn tabulated_risk_is_refused_by_the_optimistic_fit() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/radar-tables.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("[risk]", "[risk]\nfit = \"optimistic\"");
    let e = Scenario::from_toml_str_in(&text, "tables", path.parent().unwrap())
        .expect_err("refused")
        .to_string();
    assert!(
        e.contains("risk.fit") && e.contains("proven lower bound"),
        "{e}"
    );
    // Set after reading (in code or by --fit), the planner and the certificate refuse too.
    let mut s = Scenario::from_file(&path).unwrap();
    let opts = CertifyOptions::new(0.01);
    let e = certify(&s, &options(), &opts, &|_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("no lower bound can be proven"), "{e}");
    s.risk.fit = FitKind::Optimistic;
    let e = plan(&s, &options()).unwrap_err().to_string();
    assert!(e.contains("no lower bound can be proven"), "{e}");
}

#[test]
fn the_cli_prints_the_certificate_line_and_writes_its_json() {
    let dir = std::env::temp_dir().join(format!("uavmilp-certify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("small.toml");
    std::fs::write(&scenario, small_text(1.5, 20.0)).unwrap();
    let json = dir.join("out.json");
    let out = crate::common::command()
        .args(["solve", scenario.to_str().unwrap(), "--certify", "0.5"])
        .args(["--time-limit", "60", "--json", json.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("certificate LB "), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(v["certificate"]["upper_bound"].as_f64().is_some());
    // The status line is the certificate's, not that of the MILP its trajectory came from.
    let status = if v["certificate"]["converged"].as_bool().unwrap() {
        "status      certified: exact J within "
    } else {
        "status      NOT certified to 50 %: exact J within "
    };
    assert!(stdout.contains(status), "{stdout}");
    let out = crate::common::command()
        .args([
            "solve",
            scenario.to_str().unwrap(),
            "--polish",
            "--time-limit",
            "60",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("polish      exact J"),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `bench --certify TOL FILES`: one certificate per file; the table names each scenario and
/// the JSON rows parse back with a bracket (LB ≤ UB, the gap theirs) that agrees with the
/// `solve --certify` library call; named nothing, it says what to name.
#[test]
fn bench_certify_writes_a_row_per_scenario_that_parses_back() {
    let dir = std::env::temp_dir().join(format!("uavmilp-bench-certify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut files = Vec::new();
    for (h, mu) in [(1.5, 20.0), (1.0, 5.0)] {
        let path = dir.join(format!("small-{h}-{mu}.toml"));
        let text = small_text(h, mu).replace(
            "name = \"small-low-altitude\"",
            &format!("name = \"small-{h}-{mu}\""),
        );
        std::fs::write(&path, text).unwrap();
        files.push(path);
    }
    let (md, json) = (dir.join("c.md"), dir.join("c.json"));
    let out = crate::common::command()
        .args(["bench", "--certify", "0.2", "--time-limit", "60"])
        .args(files.iter().map(|f| f.to_str().unwrap()))
        .args([
            "--out",
            md.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let table = std::fs::read_to_string(&md).unwrap();
    let rows: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(rows.len(), 2);
    for (row, (h, mu)) in rows.iter().zip([(1.5, 20.0), (1.0, 5.0)]) {
        let name = format!("small-{h}-{mu}");
        assert_eq!(row["scenario"], name.as_str());
        assert!(
            table.contains(&format!("| {name} | {mu} | 20 % |")),
            "{table}"
        );
        let (lb, ub) = (
            row["lower_bound"].as_f64().unwrap(),
            row["upper_bound"].as_f64().unwrap(),
        );
        let gap = row["gap"].as_f64().unwrap();
        assert!(lb <= ub && ((ub - lb) / ub - gap).abs() < 1e-9, "{row}");
        assert_eq!(row["converged"].as_bool().unwrap(), gap <= 0.2, "{row}");
        assert!(row["rounds"].as_u64().unwrap() >= 1);
        assert!(row["first_lower_bound"].as_f64().unwrap() <= lb + 1e-9);
        let c = certify(
            &small(h, mu),
            &PlanOptions {
                threads: 1,
                ..PlanOptions::default()
            },
            &CertifyOptions {
                time_limit_s: 60.0,
                ..CertifyOptions::new(0.2)
            },
            &|_| {},
        )
        .unwrap();
        // The first round has the same cells and start in both runs (the small scenario's
        // own plan ends well within its share of the time).
        let first = c.rounds[0].lower_bound.unwrap();
        let bench_first = row["first_lower_bound"].as_f64().unwrap();
        assert!(
            (first - bench_first).abs() <= 1e-6 * first.abs(),
            "{first} against {bench_first}"
        );
    }
    let out = crate::common::command()
        .args(["bench", "--certify", "0.05"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("name the scenario files"));
    std::fs::remove_dir_all(&dir).ok();
}

/// The optimistic model charges each step the largest of its cell's planes (the cell's own
/// and its extra lower planes, `RiskTable::lower_planes`): the MILP's optimum is then exactly
/// μ1·t + μ2·(the linearised exposure the report recomputes from the table) in every
/// formulation. Rows left out of a model would show here as an objective below that sum.
#[test]
fn the_optimistic_objective_counts_every_extra_plane() {
    let s = with_fit(&small(1.0, 20.0), FitKind::Optimistic);
    for formulation in [
        uavmilp::scenario::Formulation::Decomposed,
        uavmilp::scenario::Formulation::Paper,
    ] {
        let r = plan(
            &s,
            &PlanOptions {
                formulation: Some(formulation),
                ..options()
            },
        )
        .unwrap();
        verified(&r, "optimistic");
        let j = r.objective.expect("an objective");
        let e = r
            .exposure
            .as_ref()
            .expect("exposure figures")
            .exposure_linear;
        let t = r.arrival_time_s().expect("arrived");
        let sum = s.objective.mu_time * t + s.objective.mu_risk * e;
        assert!(
            (j - sum).abs() <= 1e-5 * j.abs(),
            "{formulation:?}: J = {j} but μ1·t + μ2·E_L = {sum}"
        );
    }
}

/// A certificate round reuses the previous round's proven planes for the cells it did not
/// split (`RiskTable::from_scenario_reusing`): the table is the one a fresh fit gives, and the
/// kept cells' planes really come from the earlier table.
#[test]
fn a_finer_grid_keeps_the_proven_planes_of_its_unsplit_cells() {
    use uavmilp::risk::{RiskFunction, RiskTable};
    let coarse = with_fit(&small(1.5, 20.0), FitKind::Optimistic);
    let model = RiskFunction::from_scenario(&coarse);
    let mut earlier = RiskTable::from_scenario(&coarse, &model);
    let mut finer = coarse.clone();
    let mut xs = coarse.x_breaks_km();
    xs.insert(1, 0.5 * (xs[0] + xs[1]));
    finer.risk.x_breaks_km = Some(xs);
    let fresh = RiskTable::from_scenario(&finer, &model);
    assert_eq!(
        RiskTable::from_scenario_reusing(&finer, &model, Some(&earlier)),
        fresh,
        "reuse must give the fresh fit"
    );
    // Mark one kept cell's planes in the earlier table: the reusing fit must carry the mark.
    let kept = earlier.cells.len() - 1;
    earlier.cells[kept].plane.e -= 1.0;
    earlier.lower_planes.as_mut().expect("extra planes")[kept][0].e -= 1.0;
    let reused = RiskTable::from_scenario_reusing(&finer, &model, Some(&earlier));
    let same_box = reused
        .cells
        .iter()
        .position(|c| c.x_km == earlier.cells[kept].x_km && c.y_km == earlier.cells[kept].y_km)
        .expect("the last cell is not split");
    assert_eq!(reused.cells[same_box].plane, earlier.cells[kept].plane);
    assert_eq!(
        reused.lower_planes.as_ref().unwrap()[same_box][0],
        earlier.lower_planes.as_ref().unwrap()[kept][0]
    );
    assert_eq!(
        reused.cells[0], fresh.cells[0],
        "a split cell is fitted anew"
    );
}

/// With heading sectors the optimistic cells keep their extra planes (each below the exact
/// risk at every heading), so the bound is never below the heading-blind one, and it stays
/// below the exact J of the least-squares plan, polished or not, and of the blind bound's own
/// trajectory.
#[test]
fn heading_sectors_never_lower_the_optimistic_bound() {
    let s = small(1.5, 20.0);
    let (blind_report, blind) = planned_bound(&with_fit(&s, FitKind::Optimistic));
    let mut sectored = with_fit(&s, FitKind::Optimistic);
    sectored.risk.heading_sectors = Some(4);
    let (_, lb) = planned_bound(&sectored);
    assert!(
        lb >= blind - 2e-6 * blind.abs(),
        "sectors {lb} below heading-blind {blind}"
    );
    let ls = verified(&plan(&s, &options()).unwrap(), "least squares");
    let polished = polish(&s, &ls, &PolishOptions::default())
        .unwrap()
        .trajectory;
    for (what, tr) in [
        ("least squares", ls),
        ("polished", polished),
        ("blind bound's", verified(&blind_report, "optimistic")),
    ] {
        let j = exact_objective(&s, &tr);
        assert!(lb <= j, "LB {lb} > J_exact {j} of the {what} trajectory");
    }
}

#[test]
fn heading_cuts_keep_every_round_below_every_fit_and_every_polish() {
    // The cuts come from the lower-bound trajectory of each round; a cut above the exact risk
    // anywhere a trajectory flies would lift a later round's bound above some J_exact here.
    let s = small(1.5, 20.0);
    let opts = CertifyOptions {
        max_rounds: 2,
        time_limit_s: 90.0,
        ..CertifyOptions::new(0.0)
    };
    let c = certify(&s, &options(), &opts, &|_| {}).unwrap();
    assert!(
        c.rounds.iter().any(|r| r.heading_cuts > 0),
        "no round planned with heading cuts: {:?}",
        c.rounds.iter().map(|r| r.heading_cuts).collect::<Vec<_>>()
    );
    let mut j_exact = Vec::new();
    for fit in [FitKind::LeastSquares, FitKind::Conservative] {
        let tr = verified(&plan(&with_fit(&s, fit), &options()).unwrap(), "fit");
        j_exact.push(exact_objective(&s, &tr));
        let p = polish(&s, &tr, &PolishOptions::default()).unwrap();
        j_exact.push(p.objective_after);
    }
    j_exact.extend(c.upper_bound);
    for r in &c.rounds {
        let lb = r.lower_bound.expect("every round bounds");
        for &j in &j_exact {
            assert!(
                lb <= j,
                "round {} ({} cuts): LB {lb} > J_exact {j}",
                r.round,
                r.heading_cuts
            );
        }
    }
}

/// Floors on the exact risk (`PlanOptions::exact_floors`, the certificate's rounds) make the
/// optimistic MILP a relaxation of the exact problem rather than of its planes: its bound is
/// (with the arrival step's planes on the target box, `optimistic::box_planes`)
/// never below the planes' own, rises above it where the route must pass the radar, and
/// stays below the exact J of every other fit's plan, polished or not, of the planes-only
/// bound's trajectory and of its own. Its objective may exceed the planes' J of its
/// trajectory, never the exact one.
#[test]
fn exact_floors_lift_the_optimistic_bound_and_stay_below_every_exact_j() {
    let mut lifted = 0;
    for (h, mu) in [(1.5, 20.0), (1.0, 5.0), (1.5, 100.0)] {
        let s = small(h, mu);
        let optimistic = with_fit(&s, FitKind::Optimistic);
        let (planes_report, planes_only) = planned_bound(&optimistic);
        let case = format!("h {h}, μ2 {mu}");
        let (own, lb) = floored_bound(&s, &optimistic, &case);
        assert!(
            lb >= planes_only - 1e-6 * planes_only.abs(),
            "{case}: {lb} < {planes_only}"
        );
        if lb > planes_only * (1.0 + 1e-4) {
            lifted += 1;
        }
        below_every_exact_j(
            &s,
            lb,
            &case,
            vec![verified(&planes_report, "planes only"), own],
        );
    }
    assert!(lifted >= 1, "the exact floors lifted no bound");
}

/// A waypoint with no tolerance near the radar: in the certificate's rounds the step that
/// visits it must expose at least planes proven below the exact risk on its box
/// (`RiskTable::waypoint_planes`, relaxed by M(1 − ω) at the steps that may visit it). The
/// bound stays below the exact J of the other fits' plans, polished or not, and of its own
/// trajectory, and at that trajectory the MILP's objective is at most its exact J (checked to
/// fail with the waypoint's planes scaled by 1.3, and with the sign of their M·ω flipped); the
/// floored bound rises above the planes-only one.
#[test]
fn waypoint_planes_keep_the_bound_below_every_exact_j() {
    let mut s = small(1.5, 20.0);
    s.mission.waypoints = vec![uavmilp::scenario::Waypoint {
        position_km: [0.4, 0.0],
        tolerance_km: 0.0,
    }];
    // A round radar cross-section and finer cells: the planes follow f closely away from
    // the waypoint, so the MILP's objective at its own trajectory lies near that trajectory's
    // exact J and a visit row above f would show.
    s.vehicle.rcs_axis_ratio = 1.0;
    s.risk.cells = [8, 8];
    let optimistic = with_fit(&s, FitKind::Optimistic);
    let (planes_report, planes_only) = planned_bound(&optimistic);
    let (own, lb) = floored_bound(&s, &optimistic, "waypoint");
    assert!(lb > planes_only * 1.01, "{lb} against {planes_only}");
    below_every_exact_j(
        &s,
        lb,
        "waypoint",
        vec![verified(&planes_report, "planes only"), own],
    );
}

/// The bound of `optimistic` (the optimistic fit of `s`) planned with the exact floors, and
/// its verified trajectory. Every row the exposure meets (the cells' planes, the floors, the
/// arrival step's and the waypoints' planes on their boxes) lies below the exact risk, so at
/// that trajectory the MILP's objective is asserted to be at most its exact J.
fn floored_bound(s: &Scenario, optimistic: &Scenario, case: &str) -> (uavmilp::Trajectory, f64) {
    let floored = plan(
        optimistic,
        &PlanOptions {
            exact_floors: true,
            ..options()
        },
    )
    .unwrap();
    let lb = lower_bound_of(&floored, s.solver.mip_rel_gap).expect("a bound");
    let own = verified(&floored, "exact floors");
    let own_exact = exact_objective(s, &own);
    let objective = floored.objective.expect("an objective");
    // The exact floors lift the exposure above the planes by design: no doubt about scaling.
    assert!(floored.message.is_none(), "{case}: {:?}", floored.message);
    assert!(
        objective <= own_exact * (1.0 + 1e-6),
        "{case}: MILP objective {objective} > its trajectory's exact J {own_exact}"
    );
    (own, lb)
}

/// Asserts `lb` ≤ the exact J of each trajectory given and of the least-squares and
/// conservative plans of `s`, each before and after its polish.
fn below_every_exact_j(
    s: &Scenario,
    lb: f64,
    case: &str,
    mut trajectories: Vec<uavmilp::Trajectory>,
) {
    for fit in [FitKind::LeastSquares, FitKind::Conservative] {
        trajectories.push(verified(
            &plan(&with_fit(s, fit), &options()).unwrap(),
            "fit",
        ));
    }
    for tr in trajectories {
        let before = exact_objective(s, &tr);
        let after = polish(s, &tr, &PolishOptions::default())
            .unwrap()
            .objective_after;
        for j in [before, after] {
            assert!(lb <= j, "{case}: LB {lb} > J_exact {j}");
        }
    }
}

/// The radial bound (`risk.radial_wedges`) adds rows the exposure must meet besides the
/// cells' planes, each on or below the exact risk: the bound is never below the cells' alone,
/// and stays below the exact J of the least-squares plan, polished or not, of the conservative
/// plan and of the cells-only bound's own trajectory; both the disaggregated and the paper's
/// cell encoding carry it.
#[test]
fn the_radial_bound_lifts_the_optimistic_bound_and_stays_below_every_exact_j() {
    let s = small(1.5, 20.0);
    let (cells_report, cells_only) = planned_bound(&with_fit(&s, FitKind::Optimistic));
    let mut radial = with_fit(&s, FitKind::Optimistic);
    radial.risk.radial_wedges = Some(16);
    let (report, lb) = planned_bound(&radial);
    assert!(
        lb >= cells_only - 2e-6 * cells_only.abs(),
        "radial {lb} below the cells' {cells_only}"
    );
    assert!(
        lb > cells_only * 1.005,
        "the wedges follow the risk across the radial direction: {lb} against {cells_only}"
    );
    let mut paper = radial.clone();
    paper.model.formulation = uavmilp::scenario::Formulation::Paper;
    let (_, paper_lb) = planned_bound(&paper);
    assert!(
        (paper_lb - lb).abs() <= 1e-4 * lb.abs(),
        "paper encoding {paper_lb} against {lb}"
    );
    let ls = verified(&plan(&s, &options()).unwrap(), "least squares");
    let polished = polish(&s, &ls, &PolishOptions::default())
        .unwrap()
        .trajectory;
    let conservative = verified(
        &plan(&with_fit(&s, FitKind::Conservative), &options()).unwrap(),
        "conservative",
    );
    for (what, tr) in [
        ("least squares", ls),
        ("polished", polished),
        ("conservative", conservative),
        ("cells-only bound's", verified(&cells_report, "optimistic")),
        ("radial bound's own", verified(&report, "radial")),
    ] {
        let j = exact_objective(&s, &tr);
        assert!(lb <= j, "LB {lb} > J_exact {j} of the {what} trajectory");
    }
}

#[test]
fn the_radial_bound_is_refused_where_the_risk_is_not_symmetric_about_one_radar() {
    for (extra, words) in [
        (
            "fit = \"least-squares\"\nradial_wedges = 8",
            "risk.fit = \"optimistic\"",
        ),
        (
            "fit = \"optimistic\"\nradial_wedges = 2",
            "an integer from 3 to 128",
        ),
    ] {
        let text =
            small_text(1.5, 20.0).replace("cells = [4, 4]", &format!("cells = [4, 4]\n{extra}"));
        let e = Scenario::from_toml_str(&text, "small")
            .unwrap_err()
            .to_string();
        assert!(e.contains("risk.radial_wedges") && e.contains(words), "{e}");
    }
    let two_radars_text = small_text(1.5, 20.0).replace(
        "[[radars]]",
        "[[radars]]\nposition_km = [2.0, 2.0]\n[[radars]]",
    );
    let two = two_radars_text.replace(
        "cells = [4, 4]",
        "cells = [4, 4]\nfit = \"optimistic\"\nradial_wedges = 8",
    );
    let e = Scenario::from_toml_str(&two, "small")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("risk.radial_wedges") && e.contains("2 radar(s)"),
        "{e}"
    );
    // The certificate's option is checked before any solve.
    let two_radars = Scenario::from_toml_str(&two_radars_text, "small").unwrap();
    for (s, k, words) in [
        (&two_radars, 8, "one radar"),
        (&small(1.5, 20.0), 2, "from 3 to 128"),
    ] {
        let opts = CertifyOptions {
            radial_wedges: Some(k),
            ..CertifyOptions::new(0.05)
        };
        let e = certify(s, &options(), &opts, &|_| {})
            .unwrap_err()
            .to_string();
        assert!(e.contains("radial wedges") && e.contains(words), "{e}");
    }
}
