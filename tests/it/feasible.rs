//! Feasible cases with answers worked out by hand; every trajectory must pass the verifier.

use crate::common::{radar_with_waypoint, scenario, solve, straight_line, wall};
use uavmilp::PlanStatus;

/// From rest with u = 2 m/s², Δt = 5 s, v_max = 20 m/s: the speed is 10 m/s after one step and
/// 20 m/s after two, so the distance flown is 25 m, 100 m, then +100 m per step:
/// 100·(t − 1) m for t ≥ 2. A target 1.05 km away needs 100·(t − 1) ≥ 1050, t = 12 (60 s);
/// 1.00 km is exactly reachable at t = 11.
#[test]
fn straight_transfer_arrives_at_the_hand_computed_step() {
    for (target, expected) in [(1.05, 12), (1.0, 11), (0.1, 2), (0.025, 1)] {
        let s = scenario(&straight_line(target, 20));
        let r = solve(&s);
        assert_eq!(r.status, PlanStatus::Optimal, "target {target}");
        assert_eq!(r.arrival_step(), Some(expected), "target {target}");
        let v = r.verification.as_ref().unwrap();
        assert!(v.passed, "{:?}", v.violations);
        let j = r.objective.unwrap();
        assert!((j - 5.0 * expected as f64).abs() < 1e-6, "J = {j}");
        // No radar: no exposure, no relative error to speak of.
        let e = r.exposure.unwrap();
        assert!(e.exposure_true.abs() < 1e-15 && e.max_rel_linearization_error.is_none());
    }
}

#[test]
fn a_wall_forces_a_detour_round_its_end() {
    let straight = solve(&scenario(&straight_line(1.0, 20)));
    assert!(straight.has_verified_trajectory());
    let s = scenario(&wall(20, true));
    let r = solve(&s);
    assert_eq!(r.status, PlanStatus::Optimal);
    let v = r.verification.as_ref().unwrap();
    assert!(v.passed, "{:?}", v.violations);
    assert!(
        v.segment_crossings.is_empty(),
        "inter-step avoidance keeps segments out"
    );
    let tr = r.trajectory.as_ref().unwrap();
    // Going round means |y| ≥ 2 km while abreast of the wall.
    let widest = tr
        .states
        .iter()
        .map(|st| st.position_km[1].abs())
        .fold(0.0, f64::max);
    assert!(widest >= 2.0 - 1e-6, "widest |y| = {widest}");
    for st in &tr.states {
        let [x, y] = st.position_km;
        assert!(
            !(x > 1.5 + 1e-6 && x < 2.5 - 1e-6 && y.abs() < 2.0 - 1e-6),
            "inside the wall at {x}, {y}"
        );
    }
    // Straight at 40 m/s, 4 km takes ≥ 100 s plus the acceleration; the detour is longer still.
    assert!(r.arrival_time_s().unwrap() > 110.0);
}

#[test]
fn sample_avoidance_alone_may_cut_corners_and_says_so() {
    // Without inter-step avoidance the samples stay out but segments may cross the wall;
    // the optimum can only be as fast or faster than with it.
    let loose = solve(&scenario(&wall(20, false)));
    let strict = solve(&scenario(&wall(20, true)));
    assert!(loose.has_verified_trajectory() && strict.has_verified_trajectory());
    assert!(loose.arrival_step().unwrap() <= strict.arrival_step().unwrap());
}

#[test]
fn the_waypoint_is_visited_before_arrival() {
    let s = scenario(&radar_with_waypoint(0.0, None));
    let r = solve(&s);
    assert_eq!(r.status, PlanStatus::Optimal);
    let v = r.verification.as_ref().unwrap();
    assert!(v.passed, "{:?}", v.violations);
    let tr = r.trajectory.as_ref().unwrap();
    let visited = tr.states.iter().any(|st| {
        (st.position_km[0] - 1.0).abs() <= 0.05 + 1e-6
            && (st.position_km[1] - 1.0).abs() <= 0.05 + 1e-6
    });
    assert!(visited);
}

#[test]
fn a_risk_weight_never_arrives_earlier_and_never_raises_the_linear_exposure() {
    let fast = solve(&scenario(&radar_with_waypoint(0.0, None)));
    let careful = solve(&scenario(&radar_with_waypoint(10.0, None)));
    assert!(fast.has_verified_trajectory() && careful.has_verified_trajectory());
    assert!(fast.arrival_step() <= careful.arrival_step());
    let (ef, ec) = (fast.exposure.unwrap(), careful.exposure.unwrap());
    assert!(ec.exposure_linear <= ef.exposure_linear + 1e-12);
    // With μ2 > 0 the objective is μ1·t + μ2·Σe and Σe equals the linearised exposure.
    let j = careful.objective.unwrap();
    let expected = careful.arrival_time_s().unwrap() + 10.0 * ec.exposure_linear;
    assert!(
        (j - expected).abs() < 1e-6 * j,
        "J = {j}, expected {expected}"
    );
}

#[test]
fn a_loose_budget_changes_nothing_and_a_binding_one_is_met() {
    let free = solve(&scenario(&radar_with_waypoint(0.0, None)));
    let e = free.exposure.unwrap().exposure_linear;
    let loose = solve(&scenario(&radar_with_waypoint(0.0, Some(10.0 * e))));
    assert_eq!(loose.arrival_step(), free.arrival_step());
    let tight = solve(&scenario(&radar_with_waypoint(0.0, Some(0.9 * e))));
    if tight.status == PlanStatus::Optimal {
        assert!(tight.exposure.unwrap().exposure_linear <= 0.9 * e * (1.0 + 1e-6));
        assert!(tight.arrival_step() >= free.arrival_step());
        assert!(tight.has_verified_trajectory());
    } else {
        assert_eq!(tight.status, PlanStatus::Infeasible);
    }
}
