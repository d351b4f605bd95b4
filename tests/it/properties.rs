//! Property tests over random scenarios and trajectories.
//!
//! - (a) Random small valid scenarios are planned end to end. A trajectory must pass the
//!   independent verifier; the canonical single-MILP encoding must agree with the default
//!   decomposition on status and objective; dropping the obstacles (a relaxation) can only
//!   lower the optimum, and a longer horizon too. An `Infeasible` verdict is cross-examined:
//!   the canonical encoding must agree, and the obstacle-free relaxation's trajectory must not
//!   be a valid trajectory of the original scenario (if it were, "infeasible" would be wrong).
//!   `TimeLimit` is accepted (its trajectory, if any, must still verify).
//! - (b) Random trajectories integrated through the exact dynamics from controls inside the
//!   acceleration polygon pass the verifier, and each injected fault is caught with its kind:
//!   a moved position (Dynamics), an over-limit control (AccelerationLimit), a moved target
//!   (Arrival, alone), a moved last state (Arrival and Dynamics).
//! - (c) The canonical least-squares fit has no velocity terms (c = d = 0) and the five-point
//!   fit passes through D at its five sample points.

use std::collections::BTreeSet;
use std::f64::consts::PI;

use std::sync::atomic::{AtomicUsize, Ordering};

use proptest::prelude::*;
use proptest::test_runner::Config;
use proptest::test_runner::TestRunner;

use uavmilp::model::{self, BuildOptions, Milp};
use uavmilp::risk::fit::{FIVE_POINTS, five_point};
use uavmilp::risk::{DetectionModel, RiskTable};
use uavmilp::scenario::Formulation;
use uavmilp::verify::{ViolationKind, verify};
use uavmilp::{PlanOptions, PlanStatus, Report, Scenario, State, Trajectory, plan};

// ---------------------------------------------------------------------------------------
// (a) Planning random small scenarios.
// ---------------------------------------------------------------------------------------

/// A small planning problem in a 4 × 4 km region; start and target lie in opposite corners,
/// obstacles in the middle [-1.1, 1.1]², so neither is ever inside one.
#[derive(Debug, Clone)]
struct Small {
    horizon: u32,
    dt_s: f64,
    v_max_kmh: f64,
    u_max_ms2: f64,
    sides: u32,
    start: [f64; 2],
    target: [f64; 2],
    tolerance_km: f64,
    obstacles: Vec<([f64; 2], [f64; 2])>,
    radar: Option<([f64; 2], f64)>,
    altitude_km: f64,
    cells: [u32; 2],
    mu_risk: f64,
}

fn obstacle() -> impl Strategy<Value = ([f64; 2], [f64; 2])> {
    (-1.1..0.9f64, 0.2..2.0f64, -1.1..0.9f64, 0.2..2.0f64).prop_map(|(x, w, y, h)| {
        (
            [x, (x + w).min(1.1).max(x + 0.1)],
            [y, (y + h).min(1.1).max(y + 0.1)],
        )
    })
}

fn small() -> impl Strategy<Value = Small> {
    let vehicle = (
        4u32..=10,
        12.0..25.0f64,
        108.0..180.0f64,
        1.0..3.0f64,
        prop::sample::select(vec![8u32, 12, 16]),
    );
    let mission = (
        prop::array::uniform2(-1.8..-1.2f64),
        prop::array::uniform2(1.2..1.8f64),
        prop_oneof![Just(0.0), 0.0..0.2f64],
    );
    let world = (
        prop::collection::vec(obstacle(), 0..=2),
        prop::option::of((prop::array::uniform2(-2.0..2.0f64), 0.0..0.5f64)),
        1.0..3.0f64,
        prop::array::uniform2(1u32..=2),
        prop_oneof![Just(0.0), 0.01..1.0f64],
    );
    (vehicle, mission, world).prop_map(
        |(
            (horizon, dt_s, v_max_kmh, u_max_ms2, sides),
            (start, target, tolerance_km),
            (obstacles, radar, altitude_km, cells, mu_risk),
        )| Small {
            horizon,
            dt_s,
            v_max_kmh,
            u_max_ms2,
            sides,
            start,
            target,
            tolerance_km,
            obstacles,
            radar,
            altitude_km,
            cells,
            mu_risk,
        },
    )
}

impl Small {
    fn toml(&self) -> String {
        let mut t = format!(
            "name = \"property\"\n\
             [vehicle]\nv_max_kmh = {:?}\nu_max_ms2 = {:?}\npolygon_sides = {}\naltitude_km = {:?}\nrcs_axis_ratio = 0.5\n\
             [time]\ndt_s = {:?}\nhorizon_steps = {}\n\
             [mission]\nstart_km = {:?}\ntarget_km = {:?}\ntarget_tolerance_km = {:?}\n\
             [region]\nx_km = [-2.0, 2.0]\ny_km = [-2.0, 2.0]\n\
             [risk]\ncells = {:?}\n\
             [objective]\nmu_time = 1.0\nmu_risk = {:?}\n\
             [solver]\ntime_limit_s = 20.0\nmip_rel_gap = 1e-6\n",
            self.v_max_kmh,
            self.u_max_ms2,
            self.sides,
            self.altitude_km,
            self.dt_s,
            self.horizon,
            self.start,
            self.target,
            self.tolerance_km,
            self.cells,
            self.mu_risk,
        );
        for (x, y) in &self.obstacles {
            t.push_str(&format!("[[obstacles]]\nx_km = {x:?}\ny_km = {y:?}\n"));
        }
        if let Some((p, elevation)) = self.radar {
            t.push_str(&format!(
                "[[radars]]\nposition_km = {p:?}\nsigma = 1.0\nelevation_km = {elevation:?}\n"
            ));
        }
        t
    }

    fn scenario(&self) -> Scenario {
        let text = self.toml();
        Scenario::from_toml_str(&text, "property.toml")
            .unwrap_or_else(|e| panic!("generated scenario is invalid: {e}\n{text}"))
    }
}

fn run(s: &Scenario, formulation: Option<Formulation>) -> Report {
    let options = PlanOptions {
        time_limit_s: Some(20.0),
        formulation,
        ..PlanOptions::default()
    };
    plan(s, &options).expect("planning runs")
}

/// Objective a is no worse than b, up to the gap.
fn no_worse(a: f64, b: f64) -> bool {
    a <= b + 1e-4 * b.abs() + 1e-6
}

/// What a report must satisfy on its own; its objective when it is proven optimal.
fn check_report(s: &Scenario, r: &Report, what: &str) -> Result<Option<f64>, TestCaseError> {
    match (&r.trajectory, &r.verification) {
        (Some(tr), Some(v)) => {
            prop_assert!(
                v.passed,
                "{}: the verifier rejected the trajectory: {:?}",
                what,
                v.violations
            );
            // Checked again here, from the trajectory alone.
            let again = verify(s, tr);
            prop_assert!(again.passed, "{}: {:?}", what, again.violations);
            prop_assert!(tr.arrival_step() >= 1);
            prop_assert!(tr.arrival_step() <= s.time.horizon_steps as usize);
            let j = r.objective.expect("a trajectory has an objective");
            prop_assert!(
                j >= s.objective.mu_time * tr.arrival_time_s() - 1e-6,
                "{}: objective {} below the time term",
                what,
                j
            );
        }
        (None, None) => {}
        _ => prop_assert!(false, "{}: trajectory and verification disagree", what),
    }
    match r.status {
        PlanStatus::Optimal => {
            prop_assert!(
                r.trajectory.is_some(),
                "{}: optimal without a trajectory",
                what
            );
            Ok(r.objective)
        }
        PlanStatus::Infeasible => {
            prop_assert!(
                r.trajectory.is_none(),
                "{}: infeasible with a trajectory",
                what
            );
            prop_assert!(r.message.is_some(), "{}: infeasible without a reason", what);
            Ok(None)
        }
        PlanStatus::TimeLimit => Ok(None),
        other => {
            prop_assert!(
                false,
                "{}: unexpected status {:?}: {:?}",
                what,
                other,
                r.message
            );
            Ok(None)
        }
    }
}

fn with_horizon(s: &Scenario, horizon: u32) -> Scenario {
    let mut s = s.clone();
    s.time.horizon_steps = horizon;
    s
}

fn without_obstacles(s: &Scenario) -> Scenario {
    let mut s = s.clone();
    s.obstacles.clear();
    s
}

/// Cases of the planning property; at least `MIN_DECIDED_PERCENT` of them must end decided
/// (optimal or infeasible) for the cross-checks to have tested anything: one that stops at
/// the time limit is accepted but checks little.
const PLANNING_CASES: u32 = 24;
const MIN_DECIDED_PERCENT: usize = 75;

#[test]
fn planned_trajectories_verify_or_infeasibility_holds_up() {
    // Counted over the cases that passed; a failing case fails the test anyway.
    let cases = AtomicUsize::new(0);
    let decided_cases = AtomicUsize::new(0);
    let mut runner = TestRunner::new(Config {
        cases: PLANNING_CASES,
        source_file: Some(file!()),
        ..Config::default()
    });
    let outcome = runner.run(&small(), |p| {
        let s = p.scenario();
        let r = run(&s, None);
        let objective = check_report(&s, &r, "decomposed")?;

        // The canonical encoding is exact too: same verdict, same optimum.
        let canonical = run(&s, Some(Formulation::Canonical));
        let canonical_objective = check_report(&s, &canonical, "canonical")?;
        let decided = |st| matches!(st, PlanStatus::Optimal | PlanStatus::Infeasible);
        if decided(r.status) && decided(canonical.status) {
            prop_assert_eq!(
                r.status,
                canonical.status,
                "decomposed and canonical disagree"
            );
        }
        if let (Some(a), Some(b)) = (objective, canonical_objective) {
            prop_assert!(
                no_worse(a, b) && no_worse(b, a),
                "optimum: decomposed {} vs canonical {}",
                a,
                b
            );
        }

        // Without the obstacles the problem is a relaxation.
        let relaxed_s = without_obstacles(&s);
        let relaxed = if s.obstacles.is_empty() {
            r.clone()
        } else {
            run(&relaxed_s, None)
        };
        let relaxed_objective = check_report(&relaxed_s, &relaxed, "obstacle-free")?;
        if decided(r.status) {
            decided_cases.fetch_add(1, Ordering::Relaxed);
        }
        match r.status {
            PlanStatus::Optimal => {
                prop_assert!(
                    relaxed.status != PlanStatus::Infeasible,
                    "the obstacle-free relaxation is infeasible but the scenario is not"
                );
                if let (Some(j), Some(jr)) = (objective, relaxed_objective) {
                    prop_assert!(no_worse(jr, j), "relaxation {} worse than {}", jr, j);
                }
                // A longer horizon only adds choices.
                let longer_s = with_horizon(&s, s.time.horizon_steps + 3);
                let longer = run(&longer_s, None);
                if let (Some(j), Some(jl)) =
                    (objective, check_report(&longer_s, &longer, "longer")?)
                {
                    prop_assert!(no_worse(jl, j), "horizon +3: {} worse than {}", jl, j);
                }
                prop_assert!(
                    longer.status != PlanStatus::Infeasible,
                    "longer horizon infeasible"
                );
            }
            PlanStatus::Infeasible => {
                // The relaxation's optimum, where it exists, must break the original scenario.
                if let Some(tr) = &relaxed.trajectory {
                    let v = verify(&s, tr);
                    prop_assert!(
                        !v.passed,
                        "reported infeasible, yet the obstacle-free optimum is a valid trajectory"
                    );
                }
                // And a shorter horizon stays infeasible.
                if s.time.horizon_steps > 1 {
                    let shorter = run(&with_horizon(&s, s.time.horizon_steps - 1), None);
                    prop_assert!(
                        shorter.status != PlanStatus::Optimal,
                        "infeasible at T = {} but optimal at T − 1",
                        s.time.horizon_steps
                    );
                }
            }
            _ => {}
        }
        cases.fetch_add(1, Ordering::Relaxed);
        Ok(())
    });
    if let Err(e) = outcome {
        panic!("{e}");
    }
    let (cases, decided) = (cases.into_inner(), decided_cases.into_inner());
    eprintln!("planning property: {decided} of {cases} cases decided (optimal or infeasible)");
    assert!(
        100 * decided >= MIN_DECIDED_PERCENT * cases,
        "only {decided} of {cases} cases were decided within the time limit: the property \
         checked too little (at least {MIN_DECIDED_PERCENT} % must be)"
    );
}

// ---------------------------------------------------------------------------------------
// (b) Random trajectories through the exact dynamics, and injected faults.
// ---------------------------------------------------------------------------------------

#[derive(Debug, Clone)]
struct Flight {
    sides: u32,
    v_max_kmh: f64,
    u_max_ms2: f64,
    dt_s: f64,
    start: [f64; 2],
    /// Start speed as a fraction of the inscribed speed circle, and its heading.
    start_velocity: (f64, f64),
    /// Per step: fraction of the inscribed acceleration circle and heading.
    controls: Vec<(f64, f64)>,
    /// A waypoint at this fraction of the way through the states.
    waypoint_at: Option<f64>,
}

fn flight() -> impl Strategy<Value = Flight> {
    (
        3u32..=32,
        50.0..600.0f64,
        0.2..10.0f64,
        1.0..30.0f64,
        prop::array::uniform2(-50.0..50.0f64),
        (0.0..1.0f64, 0.0..2.0 * PI),
        prop::collection::vec((0.0..1.0f64, 0.0..2.0 * PI), 1..=25),
        prop::option::of(0.0..1.0f64),
    )
        .prop_map(
            |(sides, v_max_kmh, u_max_ms2, dt_s, start, start_velocity, controls, waypoint_at)| {
                Flight {
                    sides,
                    v_max_kmh,
                    u_max_ms2,
                    dt_s,
                    start,
                    start_velocity,
                    controls,
                    waypoint_at,
                }
            },
        )
}

/// Radius of the circle inscribed in the N-gon of apothem `apothem`, with a margin.
fn inner(apothem: f64) -> f64 {
    0.999 * apothem
}

impl Flight {
    fn start_velocity_kmh(&self) -> [f64; 2] {
        let (f, th) = self.start_velocity;
        let speed = f * inner(self.v_max_kmh);
        [speed * th.cos(), speed * th.sin()]
    }

    /// The states and controls from the scenario's own start (as parsed, to the last bit).
    fn integrate(&self, start: [f64; 2], v0: [f64; 2]) -> Trajectory {
        let (v_in, u_in) = (
            inner(self.v_max_kmh / 3600.0),
            inner(self.u_max_ms2 / 1000.0),
        );
        let dt = self.dt_s;
        let mut states = vec![State {
            position_km: start,
            velocity_kms: v0,
        }];
        let mut controls = Vec::new();
        for &(f, th) in &self.controls {
            let cur = *states.last().expect("a state");
            let [vx, vy] = cur.velocity_kms;
            let mut u = [f * u_in * th.cos(), f * u_in * th.sin()];
            let next_speed = |u: [f64; 2]| (vx + u[0] * dt).hypot(vy + u[1] * dt);
            if next_speed(u) > v_in {
                // Brake instead, along −v, by at most u_in and at most down to rest.
                let speed = vx.hypot(vy);
                let k = (u_in / speed).min(1.0 / dt);
                u = [-vx * k, -vy * k];
            }
            let [x, y] = cur.position_km;
            states.push(State {
                position_km: [
                    x + vx * dt + 0.5 * u[0] * dt * dt,
                    y + vy * dt + 0.5 * u[1] * dt * dt,
                ],
                velocity_kms: [vx + u[0] * dt, vy + u[1] * dt],
            });
            controls.push(u);
        }
        Trajectory {
            dt_s: dt,
            states,
            controls_kms2: controls,
            alt_m: None,
        }
    }

    /// A scenario this flight fits exactly: big region, no obstacles, target at the last state.
    fn scenario_and_trajectory(&self) -> (Scenario, Trajectory) {
        // First pass from the unparsed start, only to size the region.
        let sketch = self.integrate(self.start, {
            let v = self.start_velocity_kmh();
            [v[0] / 3600.0, v[1] / 3600.0]
        });
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for st in &sketch.states {
            for a in 0..2 {
                lo[a] = lo[a].min(st.position_km[a]);
                hi[a] = hi[a].max(st.position_km[a]);
            }
        }
        let region = |a: usize| [(lo[a] - 5.0).floor(), (hi[a] + 5.0).ceil()];
        let base = |target: [f64; 2], waypoint: String| {
            format!(
                "[vehicle]\nv_max_kmh = {:?}\nu_max_ms2 = {:?}\npolygon_sides = {}\naltitude_km = 1.0\nrcs_axis_ratio = 0.5\n\
                 [time]\ndt_s = {:?}\nhorizon_steps = {}\n\
                 [mission]\nstart_km = {:?}\nstart_velocity_kmh = {:?}\ntarget_km = {:?}\n{waypoint}\
                 [region]\nx_km = {:?}\ny_km = {:?}\n[risk]\ncells = [1, 1]\n",
                self.v_max_kmh,
                self.u_max_ms2,
                self.sides,
                self.dt_s,
                self.controls.len(),
                self.start,
                self.start_velocity_kmh(),
                target,
                region(0),
                region(1),
            )
        };
        let draft = Scenario::from_toml_str(
            &base([self.start[0], self.start[1]], String::new()),
            "flight.toml",
        )
        .expect("the flight's scenario is valid");
        let tr = self.integrate(draft.mission.start_km, draft.mission.start_velocity_kms());
        let last = tr.states.last().expect("a state").position_km;
        let waypoint = self.waypoint_at.map_or(String::new(), |f| {
            let k = ((tr.states.len() - 1) as f64 * f).round() as usize;
            let p = tr.states[k.max(1)].position_km;
            format!("[[mission.waypoints]]\nposition_km = {p:?}\ntolerance_km = 1e-5\n")
        });
        let text = base(last, waypoint);
        let s = Scenario::from_toml_str(&text, "flight.toml")
            .unwrap_or_else(|e| panic!("the flight's scenario is invalid: {e}\n{text}"));
        (s, tr)
    }
}

fn kinds(s: &Scenario, tr: &Trajectory) -> BTreeSet<String> {
    verify(s, tr)
        .violations
        .iter()
        .map(|v| format!("{:?}", v.kind))
        .collect()
}

fn set(kinds: &[ViolationKind]) -> BTreeSet<String> {
    kinds.iter().map(|k| format!("{k:?}")).collect()
}

proptest! {
    #![proptest_config(Config { cases: 256, ..Config::default() })]

    #[test]
    fn integrated_trajectories_pass(f in flight()) {
        let (s, tr) = f.scenario_and_trajectory();
        let v = verify(&s, &tr);
        prop_assert!(v.passed, "{:?}", v.violations);
        prop_assert!(v.max_speed_kmh <= s.vehicle.v_max_kmh);
        prop_assert!(v.max_accel_ms2 <= s.vehicle.u_max_ms2);
    }

    #[test]
    fn a_moved_position_is_a_dynamics_violation(
        f in flight(),
        pick in 0.0..1.0f64,
        delta in (1e-4..1.0f64, 0.0..2.0 * PI),
    ) {
        let (s, mut tr) = f.scenario_and_trajectory();
        let arrival = tr.arrival_step();
        prop_assume!(arrival >= 2);
        // A step strictly between the start and the arrival.
        let k = 1 + ((arrival - 1) as f64 * pick).floor().min((arrival - 2) as f64) as usize;
        let (d, th) = delta;
        tr.states[k].position_km[0] += d * th.cos();
        tr.states[k].position_km[1] += d * th.sin();
        let v = verify(&s, &tr);
        let dynamics: BTreeSet<usize> = v
            .violations
            .iter()
            .filter(|x| x.kind == ViolationKind::Dynamics)
            .filter_map(|x| x.step)
            .collect();
        prop_assert!(!dynamics.is_empty(), "not caught: {:?}", v.violations);
        prop_assert!(dynamics.iter().all(|&t| t == k || t == k + 1), "steps {:?} for k = {}", dynamics, k);
        // Only the waypoint may suffer besides (when it sat on the moved state).
        let mut allowed = set(&[ViolationKind::Dynamics]);
        if f.waypoint_at.is_some() {
            allowed.insert(format!("{:?}", ViolationKind::Waypoint));
        }
        prop_assert!(kinds(&s, &tr).is_subset(&allowed), "{:?}", v.violations);
    }

    #[test]
    fn an_over_limit_control_is_an_acceleration_violation(
        f in flight(),
        pick in 0.0..1.0f64,
        over in 1.01..3.0f64,
        heading in 0.0..2.0 * PI,
    ) {
        let (s, mut tr) = f.scenario_and_trajectory();
        let n = tr.controls_kms2.len();
        let k = ((n as f64 * pick).floor() as usize).min(n - 1);
        // Beyond the polygon's circumscribed circle, whatever the direction.
        let r = over * s.vehicle.u_max_kms2() / (PI / f64::from(s.vehicle.polygon_sides)).cos();
        tr.controls_kms2[k] = [r * heading.cos(), r * heading.sin()];
        let v = verify(&s, &tr);
        prop_assert!(
            v.violations
                .iter()
                .any(|x| x.kind == ViolationKind::AccelerationLimit && x.step == Some(k)),
            "not caught at control {}: {:?}", k, v.violations
        );
    }

    #[test]
    fn a_moved_target_is_an_arrival_violation(
        f in flight(),
        delta in (0.01..2.0f64, 0.0..2.0 * PI),
    ) {
        let (mut s, tr) = f.scenario_and_trajectory();
        let (d, th) = delta;
        s.mission.target_km[0] += d * th.cos();
        s.mission.target_km[1] += d * th.sin();
        prop_assert_eq!(kinds(&s, &tr), set(&[ViolationKind::Arrival]));
    }

    #[test]
    fn a_moved_last_state_is_an_arrival_violation(
        f in flight(),
        delta in (0.01..2.0f64, 0.0..2.0 * PI),
    ) {
        let (s, mut tr) = f.scenario_and_trajectory();
        let (d, th) = delta;
        let last = tr.states.last_mut().expect("a state");
        last.position_km[0] += d * th.cos();
        last.position_km[1] += d * th.sin();
        let v = verify(&s, &tr);
        prop_assert!(
            v.violations.iter().any(|x| x.kind == ViolationKind::Arrival && x.step == Some(tr.arrival_step())),
            "{:?}", v.violations
        );
        let mut allowed = set(&[ViolationKind::Arrival, ViolationKind::Dynamics]);
        if f.waypoint_at.is_some() {
            allowed.insert(format!("{:?}", ViolationKind::Waypoint));
        }
        prop_assert!(kinds(&s, &tr).is_subset(&allowed), "{:?}", v.violations);
    }
}

// ---------------------------------------------------------------------------------------
// (c) The risk fits.
// ---------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(Config { cases: 64, ..Config::default() })]

    #[test]
    fn canonical_fit_has_no_velocity_terms(
        radars in prop::collection::vec((prop::array::uniform2(-5.0..5.0f64), 0.1..10.0f64), 1..=3),
        altitude in 0.5..5.0f64,
        ratio in 0.1..1.5f64,
        cells in prop::array::uniform2(1u32..=5),
    ) {
        let mut text = format!(
            "[vehicle]\nv_max_kmh = 144.0\nu_max_ms2 = 1.0\npolygon_sides = 8\naltitude_km = {altitude:?}\nrcs_axis_ratio = {ratio:?}\n\
             [time]\ndt_s = 10.0\nhorizon_steps = 5\n\
             [mission]\nstart_km = [-3.0, -3.0]\ntarget_km = [3.0, 3.0]\n\
             [region]\nx_km = [-4.0, 4.0]\ny_km = [-4.0, 4.0]\n[risk]\ncells = {cells:?}\n"
        );
        for (p, sigma) in &radars {
            text.push_str(&format!("[[radars]]\nposition_km = {p:?}\nsigma = {sigma:?}\n"));
        }
        let s = Scenario::from_toml_str(&text, "fit.toml").expect("valid");
        let detection = DetectionModel::from_scenario(&s);
        let table = RiskTable::from_scenario(&s, &detection);
        prop_assert_eq!(table.cells.len(), (cells[0] * cells[1]) as usize);
        for cell in &table.cells {
            let p = cell.plane;
            prop_assert!(p.c == 0.0 && p.d == 0.0, "velocity terms in {:?}", p);
            prop_assert!([p.a, p.b, p.e].iter().all(|x| x.is_finite()), "{:?}", p);
        }
    }

    #[test]
    fn five_point_fit_interpolates_its_samples(
        radar in prop::array::uniform2(-5.0..5.0f64),
        h in 0.5..5.0f64,
        ratio in 0.1..1.5f64,
        corner in prop::array::uniform2(-4.0..4.0f64),
        size in prop::array::uniform2(0.1..3.0f64),
        speed in 0.005..0.2f64,
    ) {
        let detection = DetectionModel {
            radars: vec![uavmilp::risk::RadarSite { x_km: radar[0], y_km: radar[1], h_km: h, sigma: 1.0 }],
            axis_ratio: ratio,
            terrain: None,
        };
        let (x, y) = ([corner[0], corner[0] + size[0]], [corner[1], corner[1] + size[1]]);
        let plane = five_point(&detection, x, y, speed, &FIVE_POINTS);
        for [fx, fy, deg] in FIVE_POINTS {
            let (px, py) = (x[0] + fx * size[0], y[0] + fy * size[1]);
            let th = deg.to_radians();
            let (vx, vy) = (speed * th.cos(), speed * th.sin());
            let want = detection.d(px, py, vx, vy);
            let got = plane.eval(px, py, vx, vy);
            prop_assert!(
                (got - want).abs() <= 1e-8 * want.abs().max(1e-12),
                "at ({}, {}, {}°): plane {} vs D {}", fx, fy, deg, got, want
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Regressions from the `build_model` fuzz target (fuzz/): every model built from a valid
// scenario has sane numbers, and a strengthened build proves infeasibility instead of
// panicking.
// ---------------------------------------------------------------------------------------

/// Every bound, coefficient and cost is a number; lower ≤ upper; no +∞ lower or −∞ upper.
fn assert_sane(milp: &Milp, what: &str) {
    for c in &milp.columns {
        assert!(
            !c.lower.is_nan() && !c.upper.is_nan() && c.lower <= c.upper,
            "{what}: column {} has bounds [{}, {}]",
            c.name,
            c.lower,
            c.upper
        );
        assert!(
            c.lower < f64::INFINITY && c.upper > f64::NEG_INFINITY && c.cost.is_finite(),
            "{what}: column {} [{}, {}] cost {}",
            c.name,
            c.lower,
            c.upper,
            c.cost
        );
    }
    for r in &milp.rows {
        assert!(
            !r.lower.is_nan() && !r.upper.is_nan() && r.lower <= r.upper,
            "{what}: row {} has bounds [{}, {}]",
            r.name,
            r.lower,
            r.upper
        );
        assert!(
            r.lower < f64::INFINITY && r.upper > f64::NEG_INFINITY,
            "{what}: row {} [{}, {}]",
            r.name,
            r.lower,
            r.upper
        );
        for (v, a) in &r.terms {
            assert!(
                a.is_finite() && v.0 < milp.columns.len(),
                "{what}: row {} term {a} on column {}",
                r.name,
                v.0
            );
        }
    }
}

/// Builds every variant of the model; a panic or an insane number fails.
fn build_all(s: &Scenario) {
    let detection = DetectionModel::from_scenario(s);
    let table = RiskTable::from_scenario(s, &detection);
    assert_sane(&model::build(s, &table).milp, "canonical");
    assert_sane(&model::build_paper(s, &table).milp, "paper");
    let arrivals = std::iter::once(None).chain((1..=s.time.horizon_steps as usize).map(Some));
    for t in arrivals {
        let built = std::panic::catch_unwind(|| {
            model::build_with(s, &table, BuildOptions::strengthened(t))
        })
        .unwrap_or_else(|_| panic!("build_with(strengthened({t:?})) panicked"));
        if let Ok(built) = built {
            assert_sane(&built.milp, &format!("strengthened({t:?})"));
        }
    }
}

/// fuzz/artifacts/build_model/crash-1010ebbdb7333999b0f3a72fbe8e284033e9da3f: the start lies
/// on the region's x_min edge with a velocity pointing out of the region, faster than u_max
/// can brake within one step, so no position at step 1 is inside the region.
const FUZZ_START_ON_EDGE_MOVING_OUT: &str = r#"
name = "fuzz"
[vehicle]
v_max_kmh = 266.4969863431754
u_max_ms2 = 13.513291371023119
polygon_sides = 18
altitude_km = 3.2091187914854653
rcs_axis_ratio = 0.7877180132753491
[time]
dt_s = 0.5
horizon_steps = 1
[mission]
start_km = [30.002380407415885, 31.756785159834585]
start_velocity_kmh = [-14.713298166628999, 14.112456923567622]
target_km = [30.314847981426812, 44.24098490647336]
[region]
x_km = [30.002380407415885, 69.99761959258412]
y_km = [30.07617303730831, 69.92382696269169]
[risk]
cells = [1, 1]
x_breaks_km = [30.000991836423285, 69.99761959258412]
y_breaks_km = [29.080033569848172, 69.92387273975739]
fit = "five-point"
[objective]
mu_time = 5.317616540779736
mu_risk = 59.51018539711605
"#;

/// fuzz/artifacts/build_model/crash-5bccb6218b9bdbba3d6492033ab9ab8cc08143b9: the same at a
/// later step, 0.16 km inside the x_max edge with 152 km/h outward and 0.24 m/s² to brake:
/// the vehicle leaves the region at step 8 (column cell_x[t=8][cell=0]).
const FUZZ_LEAVES_REGION_AT_STEP_8: &str = r#"
name = "fuzz"
[vehicle]
v_max_kmh = 1992.2568093385214
u_max_ms2 = 0.24435797665369652
polygon_sides = 6
altitude_km = 17.04604867627985
rcs_axis_ratio = 0.7824811169604029
[time]
dt_s = 0.5
horizon_steps = 8
[mission]
start_km = [69.84382695850061, -63.39772767982556]
start_velocity_kmh = [152.3768661609013, 3.170647802415762]
target_km = [69.9005837639362, -30.06396581979095]
[region]
x_km = [30.002380407415885, 69.99761959258412]
y_km = [-69.91161974517433, -30.06396581979095]
[risk]
cells = [1, 1]
x_breaks_km = [29.496498054474706, 70.50350194552529]
y_breaks_km = [-70.06462195773251, -29.685648889906158]
fit = "five-point"
[objective]
mu_time = 0.4217593652246891
mu_risk = 99613.94674601358
"#;

#[test]
fn fuzz_regression_start_on_edge_moving_out_builds() {
    for text in [FUZZ_START_ON_EDGE_MOVING_OUT, FUZZ_LEAVES_REGION_AT_STEP_8] {
        let s = Scenario::from_toml_str(text, "fuzz.toml").expect("valid");
        build_all(&s);
    }
}

#[test]
fn fuzz_regression_leaving_the_region_plans_as_infeasible() {
    let s = Scenario::from_toml_str(FUZZ_LEAVES_REGION_AT_STEP_8, "fuzz.toml").expect("valid");
    for formulation in [None, Some(Formulation::Canonical), Some(Formulation::Paper)] {
        let r = run(&s, formulation);
        assert_eq!(
            r.status,
            PlanStatus::Infeasible,
            "{formulation:?}: {:?}",
            r.message
        );
    }
}

#[test]
fn fuzz_regression_start_on_edge_moving_out_plans_as_infeasible() {
    // The same start with a reachable target and a long horizon: still infeasible (step 1
    // leaves the region), and planning says so without panicking.
    for (target, horizon) in [
        ("[30.314847981426812, 44.24098490647336]", 1),
        ("[30.2, 31.9]", 40),
    ] {
        let text = FUZZ_START_ON_EDGE_MOVING_OUT
            .replace(
                "target_km = [30.314847981426812, 44.24098490647336]",
                &format!("target_km = {target}"),
            )
            .replace("horizon_steps = 1", &format!("horizon_steps = {horizon}"));
        let s = Scenario::from_toml_str(&text, "fuzz.toml").expect("valid");
        for formulation in [None, Some(Formulation::Canonical), Some(Formulation::Paper)] {
            let r = run(&s, formulation);
            assert_eq!(
                r.status,
                PlanStatus::Infeasible,
                "{formulation:?}: {:?}",
                r.message
            );
        }
    }
}
