//! The optimistic fit with terrain masking (issue #15): the planes, fitted to each cell's
//! lower proxy, never exceed the masked exact risk; a cell straddling a shadow gets the floor
//! for that radar; the certificate's lower bound stays below the exact masked J of plans of
//! the other fits.

use std::path::Path;

use uavmilp::certify::{CertifyOptions, certify};
use uavmilp::polish::exact_objective;
use uavmilp::risk::masked::Term;
use uavmilp::risk::{RiskFunction, RiskModel, RiskTable};
use uavmilp::scenario::{FitKind, Scenario};
use uavmilp::verify;
use uavmilp::{PlanOptions, plan};

use crate::common::scratch;
use crate::terrain::{agl, hills_dem, read, ridge_dem, scenario_text, smooth_dem};

/// A bowl around (5, 2) km: 0 m at its bottom, 25 m per km² of squared distance.
fn bowl_dem(dir: &Path) {
    smooth_dem(&dir.join("bowl.asc"), |x, y| {
        25.0 * ((x - 5.0).powi(2) + (y - 2.0).powi(2))
    });
}

/// Terrain following at 60 m over the rolling hills (the radar 0.45 km below the route), in
/// scratch folder `name` (kept while the folder lives: the scenario reads its DEM there).
fn hills_at_60_m_agl(name: &str) -> (crate::common::Scratch, Scenario) {
    let dir = scratch(name);
    hills_dem(&dir);
    let s = read(
        &dir,
        &agl(&scenario_text("hills.asc", "clearance_m = 60.0")),
    )
    .expect("valid");
    (dir, s)
}

fn optimistic(text: String) -> String {
    text.replace("cells = [10, 4]", "cells = [10, 4]\nfit = \"optimistic\"")
}

/// The same with the radar equation (Swerling I, P_FA 1e-6) instead of the ellipsoid's D.
fn with_pd(text: String) -> String {
    text.replace(
        "[risk]",
        "[detection]\nrcs_broadside_m2 = 1.0\n[[detection.radars]]\nmodel = \"radar-equation\"\n\
         snr_ref_db = 13.0\nrange_ref_km = 10.0\nrcs_ref_m2 = 1.0\np_fa = 1e-6\n[risk]",
    )
}

fn uniform(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn optimistic_planes_never_exceed_the_masked_risk_in_any_cell() {
    let dir = scratch("terrain-optimistic");
    ridge_dem(&dir);
    bowl_dem(&dir);
    hills_dem(&dir);
    let cases = [
        ("ridge, fixed", optimistic(scenario_text("ridge.asc", ""))),
        (
            "ridge, agl",
            optimistic(agl(&scenario_text("ridge.asc", "clearance_m = 60.0"))),
        ),
        (
            "bowl, agl",
            optimistic(agl(&scenario_text("bowl.asc", "clearance_m = 60.0"))),
        ),
        (
            "hills, agl",
            optimistic(agl(&scenario_text("hills.asc", "clearance_m = 60.0"))),
        ),
        (
            "hills, agl, P_D",
            with_pd(optimistic(agl(&scenario_text(
                "hills.asc",
                "clearance_m = 60.0",
            )))),
        ),
    ];
    for (name, text) in cases {
        let s = read(&dir, &text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let f = RiskFunction::from_scenario(&s);
        let table = RiskTable::from_scenario(&s, &f);
        let mut state = 11_u64;
        let (mut seen_cells, mut positive) = (0, 0);
        for (i, cell) in table.cells.iter().enumerate() {
            let proxy = f.lower_proxy(cell.x_km, cell.y_km).expect("terrain");
            seen_cells += usize::from(proxy.seen() > 0);
            for n in 0..300 {
                let x = cell.x_km[0] + (cell.x_km[1] - cell.x_km[0]) * uniform(&mut state);
                let y = cell.y_km[0] + (cell.y_km[1] - cell.y_km[0]) * uniform(&mut state);
                let th = std::f64::consts::TAU * uniform(&mut state);
                // Every tenth sample at rest, the others at a random speed.
                let speed = if n % 10 == 0 {
                    0.0
                } else {
                    0.1 * uniform(&mut state)
                };
                let (vx, vy) = (speed * th.cos(), speed * th.sin());
                let exact = f.value(x, y, vx, vy);
                let plane = table.value(i, x, y, vx, vy);
                let under = proxy.value(x, y, vx, vy);
                assert!(
                    plane <= exact * (1.0 + 1e-9) + 1e-300,
                    "{name}: cell {i} at ({x}, {y}, θ {th}, |v| {speed}): plane {plane} > exact {exact}"
                );
                assert!(
                    under <= exact * (1.0 + 1e-9) + 1e-300,
                    "{name}: cell {i}: proxy {under} > exact {exact}"
                );
                positive += usize::from(exact > 0.0 && plane > 0.0);
            }
        }
        // The bound is not empty: some cells keep the radar, and some planes are positive.
        assert!(seen_cells > 0, "{name}: no cell proven visible");
        assert!(positive > 100, "{name}: {positive} positive planes");
    }
}

#[test]
fn a_cell_straddling_a_shadow_gets_the_floor_for_that_radar() {
    let dir = scratch("terrain-straddle");
    ridge_dem(&dir);
    // The radar at (1, 2) km, 10 m over flat ground, the vehicle at 450 m: the 400 m ridge
    // from x ≈ 4.5 to 5.5 km hides everything behind it.
    let s = read(&dir, &optimistic(scenario_text("ridge.asc", ""))).expect("valid");
    let f = RiskFunction::from_scenario(&s);
    let term = |x: [f64; 2], y: [f64; 2]| f.lower_proxy(x, y).expect("terrain").terms[0];
    // In front of the ridge: proven visible, at the one height of a fixed level.
    match term([2.0, 3.0], [1.0, 2.0]) {
        Term::Seen { h_km } => {
            assert!((h_km[0] - 0.44).abs() < 1e-9 && (h_km[1] - 0.44).abs() < 1e-9);
        }
        Term::Floor => panic!("the cell before the ridge is visible"),
    }
    // Straddling the ridge's near edge and behind it: the floor.
    assert_eq!(term([4.0, 5.0], [1.0, 2.0]), Term::Floor);
    assert_eq!(term([7.0, 8.0], [1.0, 2.0]), Term::Floor);
    // The straddling cell's plane is at most the floor (0) where the radar is masked.
    let table = RiskTable::from_scenario(&s, &f);
    let i = table.cell_at(4.9, 1.5).unwrap();
    assert!(table.value(i, 4.9, 1.5, 0.1, 0.0) <= 1e-300);
    assert!(f.value(4.2, 1.5, 0.1, 0.0) > 0.0, "visible before the edge");
    assert!(
        f.value(5.4, 1.5, 0.1, 0.0) <= 0.0,
        "masked on the ridge's far side"
    );
}

#[test]
fn a_terrain_certificate_stays_below_the_exact_masked_j_of_other_fits() {
    let (_dir, s) = hills_at_60_m_agl("terrain-certify");
    let options = PlanOptions {
        time_limit_s: Some(30.0),
        ..PlanOptions::default()
    };
    let opts = CertifyOptions {
        max_rounds: 2,
        time_limit_s: 45.0,
        ..CertifyOptions::new(0.0)
    };
    let c = certify(&s, &options, &opts, &|_| {}).expect("certifies");
    let (lb, ub) = (
        c.lower_bound.expect("a bound"),
        c.upper_bound.expect("a UB"),
    );
    assert!(lb <= ub, "{lb} > {ub}");
    // The UB is the exact masked J of a MILP trajectory, unpolished.
    let tr = c.report.trajectory.as_ref().unwrap();
    assert!(verify::verify(&s, tr).passed);
    assert!((exact_objective(&s, tr) - ub).abs() < 1e-9 * ub.abs());
    let p = c.polished.as_ref().unwrap();
    assert_eq!(p.accepted, 0);
    assert!(p.stop.contains("[terrain]"), "{}", p.stop);
    // The LB is below the exact masked J of the plans of every other fit.
    for fit in [
        FitKind::LeastSquares,
        FitKind::FivePoint,
        FitKind::Conservative,
    ] {
        let mut q: Scenario = s.clone();
        q.risk.fit = fit;
        let r = plan(&q, &options).expect("plans");
        let t = r.trajectory.as_ref().expect("a trajectory");
        assert!(verify::verify(&s, t).passed, "{fit:?}");
        let j = exact_objective(&s, t);
        assert!(lb <= j * (1.0 + 1e-9), "{fit:?}: LB {lb} > exact J {j}");
    }
}

#[test]
fn refining_on_the_exposure_splits_where_the_masked_plan_flies() {
    use uavmilp::observe::Quiet;
    use uavmilp::refine::{RefineCriterion, RefineOptions, refine};
    let dir = scratch("terrain-refine");
    hills_dem(&dir);
    // Coarse cells over rolling hills: the least-squares planes straddle the shadows.
    let text = agl(&scenario_text("hills.asc", "clearance_m = 60.0"))
        .replace("cells = [10, 4]", "cells = [5, 2]");
    let s = read(&dir, &text).expect("valid");
    let options = PlanOptions {
        time_limit_s: Some(30.0),
        ..PlanOptions::default()
    };
    let opts = RefineOptions {
        criterion: RefineCriterion::Exposure,
        max_rounds: 4,
        ..RefineOptions::new(0.05)
    };
    let r = refine(&s, &options, &opts, &Quiet).expect("refines");
    let first = &r.rounds[0];
    let e0 = first.exposure_rel_error().expect("the route is seen");
    // The figure is the relative error of the whole exposure, as the round reports it.
    let (t, l) = (first.exposure_true.unwrap(), first.exposure_linear.unwrap());
    assert!((e0 - (t - l).abs() / t).abs() < 1e-12);
    if e0 > 0.05 {
        // Not converged at once: the grid was split (more cells in the next round).
        assert!(r.rounds.len() >= 2, "{}", r.stop);
        assert!(
            r.rounds[1].cells[0] * r.rounds[1].cells[1] > 10,
            "{:?}",
            r.rounds[1].cells
        );
    }
    if r.converged {
        let last = r.rounds.last().unwrap().exposure_rel_error().unwrap();
        assert!(last <= 0.05, "{last}");
    }
    // Every round's plan passes the verifier with its masked exposure.
    let tr = r.report.trajectory.as_ref().expect("a plan");
    assert!(verify::verify(&r.scenario, tr).passed);
}

#[test]
fn optimistic_planes_stay_below_the_masked_risk_over_the_jacksboro_dem() {
    // At one fixed level, and following the ground at 60 m.
    for (name, min_seen) in [
        ("terrain-jacksboro-optimistic", 50),
        ("terrain-jacksboro", 10),
    ] {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("benches/scenarios/{name}.toml"));
        let mut s = Scenario::from_file(&path).expect("the bench scenario reads");
        s.risk.fit = FitKind::Optimistic;
        jacksboro_planes_below(&s, min_seen);
    }
}

fn jacksboro_planes_below(s: &Scenario, min_seen: usize) {
    let f = RiskFunction::from_scenario(s);
    let table = RiskTable::from_scenario(s, &f);
    let mut state = 5_u64;
    let (mut seen, mut positive) = (0, 0);
    for (i, cell) in table.cells.iter().enumerate() {
        seen += f.lower_proxy(cell.x_km, cell.y_km).unwrap().seen();
        for n in 0..150 {
            let x = cell.x_km[0] + (cell.x_km[1] - cell.x_km[0]) * uniform(&mut state);
            let y = cell.y_km[0] + (cell.y_km[1] - cell.y_km[0]) * uniform(&mut state);
            let th = std::f64::consts::TAU * uniform(&mut state);
            let speed = if n % 10 == 0 { 0.0 } else { 0.08 };
            let (vx, vy) = (speed * th.cos(), speed * th.sin());
            let exact = f.value(x, y, vx, vy);
            let plane = table.value(i, x, y, vx, vy);
            assert!(
                plane <= exact * (1.0 + 1e-9) + 1e-300,
                "cell {i} at ({x}, {y}, θ {th}, |v| {speed}): plane {plane} > exact {exact}"
            );
            positive += usize::from(plane > 0.0);
        }
    }
    assert!(
        seen >= min_seen,
        "{}: {seen} (cell, radar) pairs proven visible",
        s.display_name()
    );
    assert!(
        positive > 100,
        "{}: {positive} positive planes",
        s.display_name()
    );
}

#[test]
fn a_terrain_certificate_with_heading_sectors_is_refused_before_any_solve() {
    let dir = scratch("terrain-certify-sectors");
    ridge_dem(&dir);
    let text = scenario_text("ridge.asc", "")
        .replace("cells = [10, 4]", "cells = [10, 4]\nheading_sectors = 4");
    let s = read(&dir, &text).expect("least squares with sectors is valid");
    let e = certify(
        &s,
        &PlanOptions::default(),
        &CertifyOptions::new(0.01),
        &|_| {},
    )
    .expect_err("refused")
    .to_string();
    assert!(e.contains("risk.heading_sectors with [terrain]"), "{e}");
}

/// The reported optimum is the model's value of the reported trajectory, J = μ1·t + μ2·E on
/// the fitted planes, with and without the split binaries. Over rolling hills beside the radar
/// the cells' exposures span seven orders; in units of the largest, HiGHS dropped the far
/// cells' coefficients and returned J 2.6 % below its own trajectory's value (conservative
/// fit: 23806.4 against 24430.8), and with the splits called the model infeasible.
#[test]
fn the_optimum_over_terrain_shadows_is_the_value_of_its_own_trajectory() {
    let (_dir, s) = hills_at_60_m_agl("terrain-scale");
    for fit in [
        FitKind::Conservative,
        FitKind::LeastSquares,
        FitKind::Optimistic,
    ] {
        let mut q = s.clone();
        q.risk.fit = fit;
        let mut optima = Vec::new();
        for without_cell_splits in [false, true] {
            let options = PlanOptions {
                time_limit_s: Some(60.0),
                without_cell_splits,
                ..PlanOptions::default()
            };
            let r = plan(&q, &options).expect("plans");
            let case = format!("{fit:?}, without splits: {without_cell_splits}");
            assert_eq!(r.status, uavmilp::PlanStatus::Optimal, "{case}");
            let j = r.objective.unwrap();
            let e = r.exposure.as_ref().unwrap().exposure_linear;
            let value = q.objective.mu_time * r.arrival_time_s().unwrap() + q.objective.mu_risk * e;
            assert!(
                (j - value).abs() <= 1e-6 * j.abs(),
                "{case}: J {j}, its trajectory's {value}"
            );
            assert!(
                verify::verify(&q, r.trajectory.as_ref().unwrap()).passed,
                "{case}"
            );
            optima.push(j);
        }
        assert!(
            (optima[0] - optima[1]).abs() <= 1e-6 * optima[0].abs(),
            "{fit:?}: {optima:?}"
        );
    }
}
