//! Hand-built trajectories, integrated exactly from the dynamics, one per violation kind.

use super::*;
use crate::scenario::Waypoint;
use crate::trajectory::State;

const DT: f64 = 20.0;
/// u_max = 1 m/s² in km/s².
const U: f64 = 1e-3;
/// v_max = 144 km/h in km/s.
const V: f64 = 0.04;

const BASE: &str = r#"
name = "verify-test"
[vehicle]
v_max_kmh = 144.0
u_max_ms2 = 1.0
polygon_sides = 16
altitude_km = 10.0
rcs_axis_ratio = 0.5
[time]
dt_s = 20.0
horizon_steps = 10
[mission]
start_km = [0.0, 0.0]
target_km = [2.4, 0.0]
[region]
x_km = [-1.0, 5.0]
y_km = [-2.0, 2.0]
[[obstacles]]
x_km = [1.0, 2.0]
y_km = [0.5, 1.5]
[[radars]]
position_km = [0.0, 0.0]
"#;

fn scenario() -> Scenario {
    Scenario::from_toml_str(BASE, "verify-test").expect("the test scenario is valid")
}

/// States from r0, v0 under the controls, by the zero-order-hold double integrator.
fn integrate(r0: [f64; 2], v0: [f64; 2], controls: &[[f64; 2]]) -> Trajectory {
    let mut states = vec![State {
        position_km: r0,
        velocity_kms: v0,
    }];
    for u in controls {
        let State {
            position_km: [x, y],
            velocity_kms: [vx, vy],
        } = states[states.len() - 1];
        states.push(State {
            position_km: [
                x + vx * DT + 0.5 * u[0] * DT * DT,
                y + vy * DT + 0.5 * u[1] * DT * DT,
            ],
            velocity_kms: [vx + u[0] * DT, vy + u[1] * DT],
        });
    }
    Trajectory {
        dt_s: DT,
        states,
        controls_kms2: controls.to_vec(),
        alt_m: None,
    }
}

/// Accelerate at u_max along +x for two steps (to v_max), coast two: x = 0, 0.2, 0.8, 1.6, 2.4 km.
fn straight() -> Trajectory {
    integrate(
        [0.0; 2],
        [0.0; 2],
        &[[U, 0.0], [U, 0.0], [0.0; 2], [0.0; 2]],
    )
}

/// The same profile along 45° (a side of the 16-gon): positions s·(1, 1)/√2, s = 0, 0.2, …, 2.4.
fn diagonal() -> Trajectory {
    let c = std::f64::consts::FRAC_1_SQRT_2;
    integrate(
        [0.0; 2],
        [0.0; 2],
        &[[U * c, U * c], [U * c, U * c], [0.0; 2], [0.0; 2]],
    )
}

fn last(tr: &Trajectory) -> [f64; 2] {
    tr.states[tr.states.len() - 1].position_km
}

/// The violations' steps, after asserting they are all of `kind`.
fn only(v: &Verification, kind: ViolationKind) -> Vec<Option<usize>> {
    assert!(!v.passed, "expected a {kind:?} violation");
    for x in &v.violations {
        assert_eq!(x.kind, kind, "unexpected violation: {}", x.message);
    }
    v.violations.iter().map(|x| x.step).collect()
}

fn assert_passes(v: &Verification) {
    let messages: Vec<&str> = v.violations.iter().map(|x| x.message.as_str()).collect();
    assert!(v.passed && v.violations.is_empty(), "{messages:#?}");
}

#[test]
fn a_correct_trajectory_passes() {
    let tr = straight();
    let v = verify(&scenario(), &tr);
    assert_passes(&v);
    assert!(v.segment_crossings.is_empty());
    assert!(
        (v.max_speed_kmh - 144.0).abs() < 1e-9,
        "{}",
        v.max_speed_kmh
    );
    assert!((v.max_accel_ms2 - 1.0).abs() < 1e-12, "{}", v.max_accel_ms2);
    assert!(v.exposure_true > 0.0);
    assert!((v.exposure_true - true_exposure(&scenario(), &tr)).abs() < 1e-18);
}

#[test]
fn a_correct_diagonal_trajectory_passes() {
    let tr = diagonal();
    let mut s = scenario();
    s.mission.target_km = last(&tr);
    // Out of the way of the diagonal.
    s.obstacles[0].x_km = [1.0, 2.0];
    s.obstacles[0].y_km = [-1.5, -0.5];
    assert_passes(&verify(&s, &tr));
}

#[test]
fn a_polygon_vertex_allows_more_than_v_max() {
    // The 16-gon circumscribes the circle: at its vertex (11.25°) v_max / cos(π/16) is allowed.
    let mut s = scenario();
    let (phi, k) = (
        std::f64::consts::PI / 16.0,
        (std::f64::consts::PI / 16.0).cos(),
    );
    let v0 = [V / k * phi.cos(), V / k * phi.sin()];
    s.mission.start_velocity_kmh = [v0[0] * 3600.0, v0[1] * 3600.0];
    let tr = integrate([0.0; 2], v0, &[[0.0; 2], [0.0; 2]]);
    s.mission.target_km = last(&tr);
    let v = verify(&s, &tr);
    assert_passes(&v);
    assert!(
        (v.max_speed_kmh - 144.0 / k).abs() < 1e-9,
        "{}",
        v.max_speed_kmh
    );
    // A little faster along the same heading is over.
    let v0 = [v0[0] * 1.001, v0[1] * 1.001];
    s.mission.start_velocity_kmh = [v0[0] * 3600.0, v0[1] * 3600.0];
    let tr = integrate([0.0; 2], v0, &[[0.0; 2], [0.0; 2]]);
    s.mission.target_km = last(&tr);
    assert_eq!(
        only(&verify(&s, &tr), ViolationKind::SpeedLimit),
        [Some(1), Some(2)]
    );
}

#[test]
fn a_perturbed_position_breaks_the_dynamics_into_and_out_of_it() {
    let mut tr = straight();
    tr.states[2].position_km[1] += 0.01;
    let v = verify(&scenario(), &tr);
    assert_eq!(only(&v, ViolationKind::Dynamics), [Some(2), Some(3)]);
    assert!(
        v.violations[0].message.contains("0.01 km"),
        "{}",
        v.violations[0]
    );
}

#[test]
fn a_perturbed_velocity_breaks_the_dynamics() {
    let mut tr = straight();
    // Slower, so that only the dynamics break, not the speed limit.
    tr.states[3].velocity_kms[0] -= 1e-6;
    let v = verify(&scenario(), &tr);
    // Step 3 itself, then step 4's position and velocity both follow from the wrong v_3.
    assert_eq!(only(&v, ViolationKind::Dynamics), [Some(3), Some(4)]);
}

#[test]
fn round_off_is_within_the_tolerances() {
    let mut tr = straight();
    tr.states[2].position_km[0] += 5e-7;
    tr.states[2].velocity_kms[1] += 5e-9;
    assert_passes(&verify(&scenario(), &tr));
}

#[test]
fn speed_over_the_limit() {
    // Three steps at u_max reach 0.06 km/s = 216 km/h at step 3 and keep it at step 4.
    let tr = integrate(
        [0.0; 2],
        [0.0; 2],
        &[[U, 0.0], [U, 0.0], [U, 0.0], [0.0; 2]],
    );
    let mut s = scenario();
    s.mission.target_km = last(&tr);
    let v = verify(&s, &tr);
    assert_eq!(only(&v, ViolationKind::SpeedLimit), [Some(3), Some(4)]);
    assert!(
        v.violations[0].message.contains("by 72 km/h"),
        "{}",
        v.violations[0]
    );
    assert!((v.max_speed_kmh - 216.0).abs() < 1e-9);
}

#[test]
fn acceleration_over_the_limit() {
    let tr = integrate([0.0; 2], [0.0; 2], &[[0.0, 1.5 * U], [0.0; 2]]);
    let mut s = scenario();
    s.mission.target_km = last(&tr);
    let v = verify(&s, &tr);
    assert_eq!(only(&v, ViolationKind::AccelerationLimit), [Some(0)]);
    assert!(
        v.violations[0].message.contains("by 0.5 m/s²"),
        "{}",
        v.violations[0]
    );
    assert!((v.max_accel_ms2 - 1.5).abs() < 1e-12);
}

#[test]
fn a_sample_inside_an_obstacle() {
    let mut s = scenario();
    s.obstacles[0].x_km = [1.5, 1.7];
    s.obstacles[0].y_km = [-0.1, 0.1];
    let v = verify(&s, &straight());
    assert_eq!(only(&v, ViolationKind::Obstacle), [Some(3)]);
    let m = &v.violations[0].message;
    assert!(
        m.contains("step 3") && m.contains("0.1 km inside obstacles[0]"),
        "{m}"
    );
    // Both segments into and out of the sample cross it; reported, but not failures here.
    let crossing: Vec<_> = v.segment_crossings.iter().map(|c| c.step).collect();
    assert_eq!(crossing, [Some(3), Some(4)]);
}

#[test]
fn touching_an_obstacle_is_allowed() {
    // The path runs along the bottom edge y = 0, with samples on it and one on a corner.
    let mut s = scenario();
    s.obstacles[0].x_km = [0.8, 2.0];
    s.obstacles[0].y_km = [0.0, 1.0];
    let v = verify(&s, &straight());
    assert_passes(&v);
    assert!(v.segment_crossings.is_empty());
}

#[test]
fn a_segment_cutting_a_corner_is_a_crossing_only() {
    // Samples 2 and 3 at s = 0.8 and 1.6 km along 45°, (0.566, 0.566) and (1.131, 1.131) km,
    // are outside; the chord between them cuts the corner (0.7, 0.75).
    let tr = diagonal();
    let mut s = scenario();
    s.mission.target_km = last(&tr);
    s.obstacles[0].x_km = [0.7, 2.0];
    s.obstacles[0].y_km = [-1.0, 0.75];
    let v = verify(&s, &tr);
    assert_passes(&v);
    assert_eq!(v.segment_crossings.len(), 1);
    assert_eq!(v.segment_crossings[0].kind, ViolationKind::ObstacleSegment);
    assert_eq!(v.segment_crossings[0].step, Some(3));
    assert!(
        v.segment_crossings[0].message.contains("obstacles[0]"),
        "{}",
        v.segment_crossings[0]
    );

    s.model.interstep_avoidance = true;
    let v = verify(&s, &tr);
    assert_eq!(only(&v, ViolationKind::ObstacleSegment), [Some(3)]);
    assert_eq!(v.segment_crossings.len(), 1);
}

#[test]
fn clipping_counts_the_open_interior_only() {
    let o = Obstacle {
        x_km: [0.2, 1.0],
        y_km: [0.2, 1.0],
    };
    // x + y = 0.5 cuts the corner from (0.2, 0.3) to (0.3, 0.2).
    let (s0, s1) = clip_open(&o, [0.0, 0.5], [0.5, 0.0], 0.0).expect("cuts the corner");
    assert!(
        (s0 - 0.4).abs() < 1e-12 && (s1 - 0.6).abs() < 1e-12,
        "{s0} {s1}"
    );
    // x + y = 0.4 only touches the corner (0.2, 0.2).
    assert_eq!(clip_open(&o, [0.0, 0.4], [0.4, 0.0], 0.0), None);
    // Along an edge, and along it within the margin.
    assert_eq!(clip_open(&o, [0.0, 0.2], [2.0, 0.2], 0.0), None);
    assert_eq!(
        clip_open(&o, [0.0, 0.2000005], [2.0, 0.2000005], 1e-6),
        None
    );
    assert!(clip_open(&o, [0.0, 0.200002], [2.0, 0.200002], 1e-6).is_some());
    // Wholly inside (a crossing too), wholly outside, and a point.
    assert_eq!(clip_open(&o, [0.5, 0.5], [0.6, 0.6], 0.0), Some((0.0, 1.0)));
    assert_eq!(clip_open(&o, [1.5, 0.0], [1.5, 2.0], 0.0), None);
    assert_eq!(clip_open(&o, [0.5, 0.5], [0.5, 0.5], 0.0), Some((0.0, 1.0)));
    assert_eq!(clip_open(&o, [0.2, 0.5], [0.2, 0.5], 0.0), None);
}

#[test]
fn leaving_the_region() {
    let mut s = scenario();
    s.region.x_km = [-1.0, 2.0];
    let v = verify(&s, &straight());
    assert_eq!(only(&v, ViolationKind::Region), [Some(4)]);
    assert!(
        v.violations[0].message.contains("0.4 km outside"),
        "{}",
        v.violations[0]
    );
}

#[test]
fn missing_the_target() {
    let mut s = scenario();
    s.mission.target_km = [2.5, 0.0];
    let v = verify(&s, &straight());
    assert_eq!(only(&v, ViolationKind::Arrival), [Some(4)]);
    assert!(
        v.violations[0].message.contains("0.1 km"),
        "{}",
        v.violations[0]
    );
    // Within the arrival tolerance it is fine.
    s.mission.target_tolerance_km = 0.1;
    assert_passes(&verify(&s, &straight()));
}

#[test]
fn ending_at_the_start_is_no_arrival() {
    let mut s = scenario();
    s.mission.target_km = [0.0, 0.0];
    let tr = integrate([0.0; 2], [0.0; 2], &[]);
    assert_eq!(only(&verify(&s, &tr), ViolationKind::Arrival), [Some(0)]);
}

fn waypoint(x: f64, y: f64, tol: f64) -> Waypoint {
    Waypoint {
        position_km: [x, y],
        tolerance_km: tol,
    }
}

#[test]
fn waypoints_in_order_pass_and_may_share_a_step() {
    let mut s = scenario();
    s.mission.waypoints = vec![
        waypoint(0.8, 0.0, 0.0),
        waypoint(0.8, 0.05, 0.1),
        waypoint(2.4, 0.0, 0.0),
    ];
    assert_passes(&verify(&s, &straight()));
}

#[test]
fn skipping_a_waypoint() {
    let mut s = scenario();
    s.mission.waypoints = vec![waypoint(0.8, 0.0, 0.0), waypoint(1.0, 1.0, 0.1)];
    let v = verify(&s, &straight());
    assert_eq!(only(&v, ViolationKind::Waypoint), [None]);
    let m = &v.violations[0].message;
    assert!(m.contains("waypoints[1]") && m.contains("2..=4"), "{m}");
}

#[test]
fn waypoints_out_of_order_are_missed() {
    let mut s = scenario();
    s.mission.waypoints = vec![waypoint(1.6, 0.0, 0.0), waypoint(0.2, 0.0, 0.0)];
    let v = verify(&s, &straight());
    assert_eq!(only(&v, ViolationKind::Waypoint), [None]);
    assert!(v.violations[0].message.contains("waypoints[1]"));
}

#[test]
fn the_start_does_not_visit_a_waypoint() {
    let mut s = scenario();
    s.mission.waypoints = vec![waypoint(0.0, 0.0, 0.1)];
    let v = verify(&s, &straight());
    assert_eq!(only(&v, ViolationKind::Waypoint), [None]);
    assert!(v.violations[0].message.contains("waypoints[0]"));
}

#[test]
fn wrong_start_position_and_velocity() {
    let mut s = scenario();
    s.mission.start_km = [0.1, 0.0];
    let v = verify(&s, &straight());
    assert_eq!(only(&v, ViolationKind::Start), [Some(0)]);
    assert!(
        v.violations[0].message.contains("0.1 km"),
        "{}",
        v.violations[0]
    );

    let mut s = scenario();
    s.mission.start_velocity_kmh = [36.0, 0.0];
    let v = verify(&s, &straight());
    assert_eq!(only(&v, ViolationKind::Start), [Some(0)]);
    assert!(
        v.violations[0].message.contains("36 km/h"),
        "{}",
        v.violations[0]
    );
}

#[test]
fn wrong_number_of_controls() {
    let mut tr = straight();
    tr.controls_kms2.pop();
    assert_eq!(
        only(&verify(&scenario(), &tr), ViolationKind::Shape),
        [None]
    );
    let mut tr = straight();
    tr.controls_kms2.push([0.0; 2]);
    assert_eq!(
        only(&verify(&scenario(), &tr), ViolationKind::Shape),
        [None]
    );
}

#[test]
fn other_shape_faults() {
    let mut tr = straight();
    tr.dt_s = 10.0;
    assert_eq!(
        only(&verify(&scenario(), &tr), ViolationKind::Shape),
        [None]
    );

    let mut s = scenario();
    s.time.horizon_steps = 3;
    assert_eq!(
        only(&verify(&s, &straight()), ViolationKind::Shape),
        [Some(4)]
    );

    let mut tr = straight();
    tr.controls_kms2[3][1] = f64::NAN;
    tr.states[4].velocity_kms[1] = f64::NAN;
    tr.states[4].position_km[1] = f64::NAN;
    let v = verify(&scenario(), &tr);
    assert_eq!(only(&v, ViolationKind::Shape), [Some(4), Some(3)]);

    let tr = Trajectory {
        dt_s: DT,
        states: vec![],
        controls_kms2: vec![],
        alt_m: None,
    };
    let v = verify(&scenario(), &tr);
    assert_eq!(only(&v, ViolationKind::Shape), [None]);
    assert!(v.exposure_true.abs() < f64::MIN_POSITIVE);
}

#[test]
fn true_exposure_is_the_sum_of_d_over_steps_one_to_arrival() {
    let mut s = scenario();
    // Radar 0 at the origin (h = 10 km, σ = 1); radar 1 at (0.5, 1.0) on a 1 km hill, σ = 2.
    s.radars.push(crate::scenario::Radar {
        position_km: [0.5, 1.0],
        sigma: 2.0,
        elevation_km: 1.0,
        mast_m: None,
    });
    let tr = integrate([0.0; 2], [0.0; 2], &[[U, 0.0], [0.0, U]]);
    let k: f64 = 0.5;
    let d = |radar: [f64; 2], h: f64, sigma: f64, r: [f64; 2], v: [f64; 2]| {
        let rho = [r[0] - radar[0], r[1] - radar[1]];
        let range_sq = rho[0] * rho[0] + rho[1] * rho[1] + h * h;
        let dot = rho[0] * v[0] + rho[1] * v[1];
        let cos_sq = dot * dot / (range_sq * (v[0] * v[0] + v[1] * v[1]));
        sigma * ((1.0 - cos_sq) + k * k * cos_sq).sqrt() / (range_sq * range_sq)
    };
    let mut expected = 0.0;
    // Step 1: r = (0.2, 0), v = (0.02, 0); step 2: r = (0.6, 0.2), v = (0.02, 0.02).
    for (r, v) in [([0.2, 0.0], [0.02, 0.0]), ([0.6, 0.2], [0.02, 0.02])] {
        expected += (d([0.0, 0.0], 10.0, 1.0, r, v) + d([0.5, 1.0], 9.0, 2.0, r, v)) * DT;
    }
    let got = true_exposure(&s, &tr);
    assert!(
        (got - expected).abs() < 1e-12 * expected,
        "{got} vs {expected}"
    );
    // The order of magnitude: about 3 × 1e-4 per step (σ = 1 at 10 km, σ = 2 at ~9 km).
    assert!(got > 2.0 * DT * 2.5e-4 && got < 2.0 * DT * 5e-4, "{got}");
}

#[test]
fn kinds_serialize_in_snake_case() {
    let v = verify(&scenario(), &straight());
    let json = serde_json::to_value(&v).expect("serializable");
    assert_eq!(json["passed"], serde_json::Value::Bool(true));
    assert_eq!(
        serde_json::to_value(ViolationKind::ObstacleSegment).expect("serializable"),
        serde_json::Value::String("obstacle_segment".into())
    );
    assert_eq!(
        serde_json::to_value(ViolationKind::AccelerationLimit).expect("serializable"),
        serde_json::Value::String("acceleration_limit".into())
    );
}

#[test]
fn numbers_in_messages_are_short() {
    assert_eq!(num(0.4), "0.4");
    assert_eq!(num(0.39999999999999997), "0.4");
    assert_eq!(num(-3.1), "-3.1");
    assert_eq!(num(144.0), "144");
    assert_eq!(num(0.0), "0");
    assert_eq!(num(2e-6), "2.000e-6");
}

#[test]
fn an_exact_exposure_above_the_cap_fails_unless_the_cap_is_on_the_fit() {
    let tr = straight();
    let exact = true_exposure(&scenario(), &tr);
    assert!(exact > 0.0);
    // At the cap (within its slack) passes, with no excess either way.
    let mut s = scenario();
    s.objective.exposure_budget = Some(exact);
    let v = verify(&s, &tr);
    assert_passes(&v);
    assert!(v.cap_excess.is_none());
    // Below the true figure: a violation of kind cap naming both figures.
    s.objective.exposure_budget = Some(0.9 * exact);
    let v = verify(&s, &tr);
    assert!(!v.passed);
    assert_eq!(only(&v, ViolationKind::Cap), vec![None]);
    let message = &v.violations[0].message;
    assert!(
        message.contains(&format!("{exact:.6e}"))
            && message.contains(&format!("{:e}", 0.9 * exact)),
        "{message}"
    );
    // cap_on = "fit" accepts the risk: passed, the excess kept as a warning.
    s.objective.cap_on = CapOn::Fit;
    let v = verify(&s, &tr);
    assert_passes(&v);
    let warning = v.cap_excess.expect("the excess is reported");
    assert_eq!(warning.kind, ViolationKind::Cap);
    assert!(
        warning.message.contains("cap_on = \"fit\""),
        "{}",
        warning.message
    );
}
