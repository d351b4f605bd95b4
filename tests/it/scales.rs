//! Numerical robustness across scales (issue #5, item 8): scenarios far from the paper's
//! kilometre-and-minute scale either solve to a trajectory that the independent verifier
//! accepts, with the figures a closed form predicts, or are rejected with a reason.

use uavmilp::verify::segment_crosses;
use uavmilp::{PlanOptions, PlanStatus, Scenario, plan};

fn scenario(toml: &str) -> Scenario {
    Scenario::from_toml_str(toml, "scales.toml").expect("valid scenario")
}

fn solved(s: &Scenario) -> uavmilp::Report {
    let report = plan(s, &PlanOptions::default()).expect("plans");
    assert_eq!(report.status, PlanStatus::Optimal, "{:?}", report.message);
    assert!(
        report.has_verified_trajectory(),
        "{:?}",
        report.verification
    );
    report
}

/// A 2 km hop inside a 100 km region, 1 s steps, around a 20 m square standing on the
/// straight line: metres-scale geometry at kilometre-scale coordinates.
const METRE_OBSTACLE: &str = r#"
name = "metre obstacle, 100 km region"
[vehicle]
v_max_kmh = 144.0
u_max_ms2 = 5.0
polygon_sides = 16
altitude_km = 10.0
rcs_axis_ratio = 0.5
[time]
dt_s = 1.0
horizon_steps = 70
[mission]
start_km = [50.0, 50.0]
start_velocity_kmh = [144.0, 0.0]
target_km = [52.0, 50.0]
target_tolerance_km = 0.005
[region]
x_km = [0.0, 100.0]
y_km = [0.0, 100.0]
[[obstacles]]
x_km = [50.99, 51.01]
y_km = [49.99, 50.01]
"#;

#[test]
fn a_metre_scale_obstacle_in_a_100_km_region_is_flown_around() {
    let s = scenario(METRE_OBSTACLE);
    let report = solved(&s);
    // At full speed from the start, 1.995 km take ⌈1.995 / 0.04⌉ = 50 steps; the square
    // costs at most a step or two of detour.
    let steps = report.arrival_step().unwrap();
    assert!((50..=52).contains(&steps), "arrival after {steps} steps");
    let tr = report.trajectory.as_ref().unwrap();
    for st in &tr.states {
        let [x, y] = st.position_km;
        assert!(
            !s.obstacles[0].contains_strictly(x, y, 1e-6),
            "sample in the square"
        );
    }
}

#[test]
fn with_interstep_avoidance_no_segment_crosses_the_metre_obstacle() {
    let mut s = scenario(METRE_OBSTACLE);
    s.model.interstep_avoidance = true;
    let report = solved(&s);
    let tr = report.trajectory.as_ref().unwrap();
    for pair in tr.states.windows(2) {
        assert!(
            // With a margin of the verifier's 1 mm position tolerance.
            !segment_crosses(
                &s.obstacles[0],
                pair[0].position_km,
                pair[1].position_km,
                1e-6
            ),
            "segment {:?} → {:?} crosses the square",
            pair[0].position_km,
            pair[1].position_km
        );
    }
}

/// A 100 m courtyard at walking pace: 10 km/h, 1 s steps, a 20 m pillar in the way.
#[test]
fn a_100_m_region_at_walking_pace_solves() {
    let s = scenario(
        r#"
[vehicle]
v_max_kmh = 10.0
u_max_ms2 = 1.0
polygon_sides = 12
altitude_km = 0.05
rcs_axis_ratio = 0.5
[time]
dt_s = 1.0
horizon_steps = 60
[mission]
start_km = [0.01, 0.05]
target_km = [0.09, 0.05]
target_tolerance_km = 0.001
[region]
x_km = [0.0, 0.1]
y_km = [0.0, 0.1]
[[obstacles]]
x_km = [0.04, 0.06]
y_km = [0.04, 0.06]
"#,
    );
    let report = solved(&s);
    // 79 m at 2.78 m/s, from rest at 1 m/s²: at least 30 s.
    let t = report.arrival_time_s().unwrap();
    assert!((30.0..=45.0).contains(&t), "arrival after {t} s");
}

/// Scaling σ by k and μ2 by 1/k leaves the problem the same: the same trajectory, and the
/// exposure scaled by k, from 1e-9 (the coefficients would fall below HiGHS's 1e-9 matrix
/// threshold if the exposure were not rescaled) to 1e6.
#[test]
fn tiny_and_huge_risk_values_give_the_same_trajectory() {
    let base = scenario(include_str!("../data/low-altitude-small.toml"));
    let reference = solved(&base);
    let e_ref = reference.exposure.as_ref().unwrap().exposure_linear;
    for k in [1e-9, 1e6] {
        let mut s = base.clone();
        for r in &mut s.radars {
            r.sigma *= k;
        }
        s.objective.mu_risk /= k;
        let report = solved(&s);
        assert_eq!(report.arrival_step(), reference.arrival_step(), "k = {k}");
        let e = report.exposure.as_ref().unwrap().exposure_linear;
        assert!(
            ((e / k) - e_ref).abs() <= 1e-6 * e_ref,
            "k = {k}: exposure {e:e} / k vs {e_ref:e}"
        );
        let j = report.objective.unwrap();
        assert!(
            (j - reference.objective.unwrap()).abs() <= 1e-6 * j,
            "k = {k}: J = {j} vs {}",
            reference.objective.unwrap()
        );
    }
}

/// A budget expressed at a tiny scale still binds: the ε-constraint at k = 1e-9.
#[test]
fn a_tiny_budget_binds_like_its_unscaled_twin() {
    let mut base = scenario(include_str!("../data/low-altitude-small.toml"));
    base.objective.mu_risk = 0.0;
    let fastest = solved(&base);
    let e_fast = fastest.exposure.as_ref().unwrap().exposure_linear;
    let k = 1e-9;
    let mut s = base.clone();
    for r in &mut s.radars {
        r.sigma *= k;
    }
    // The scaling of the fit's budget row is under test (0.9 of the fit's exposure is below
    // the guaranteed planes' least here); the guaranteed row shares its unit.
    s.objective.exposure_budget = Some(0.9 * e_fast * k);
    s.objective.cap_on = uavmilp::scenario::CapOn::Fit;
    let report = solved(&s);
    let e = report.exposure.as_ref().unwrap().exposure_linear;
    assert!(
        e <= 0.9 * e_fast * k * (1.0 + 1e-6),
        "{e:e} over the budget"
    );
    assert!(
        report.arrival_step().unwrap() >= fastest.arrival_step().unwrap(),
        "a budget cannot make the flight faster"
    );
}

/// Features below the resolution the solver's tolerances give are refused, with the reason.
#[test]
fn an_obstacle_thinner_than_the_tolerances_is_rejected() {
    let err = Scenario::from_toml_str(
        &METRE_OBSTACLE.replace("x_km = [50.99, 51.01]", "x_km = [51.0, 51.0000001]"),
        "thin.toml",
    )
    .expect_err("a 0.1 mm obstacle");
    let text = err.to_string();
    assert!(
        text.contains("obstacles[0].x_km") && text.contains("wide"),
        "{text}"
    );
}
