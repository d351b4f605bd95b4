//! Altitude layers (issue #15, `vehicle.altitude_mode = "layers"`): over the synthetic ridge
//! DEM of `terrain.rs`, a radar west of the ridge sees over it from a high layer but not from
//! a low one; the plan east of the ridge goes low, keeps the clearance at every sample and
//! along every leg, changes one layer at most per step within the rates, and is less exposed
//! in truth than the fixed plan at the high layer. Bad layer fields, a ridge no layer clears,
//! and the verifier's own layer checks.

use uavmilp::risk::{RiskFunction, RiskModel};
use uavmilp::scenario::{Formulation, Scenario};
use uavmilp::verify::{self, ViolationKind};
use uavmilp::{PlanOptions, PlanStatus, Report, plan};

use crate::common::scratch;
use crate::terrain::{LAT0, LON0, read, ridge_dem};

/// Layers of the tests, m above mean sea level: low (masked behind the 400 m ridge), middle
/// (clears the ridge by 300 m), high (the radar sees over the ridge from it).
const LAYERS: [f64; 3] = [150.0, 700.0, 1200.0];

/// East of the ridge (x 4.5–5.5 km, 400 m) from (6, 0.5) to (9.5, 3.5) km, one radar at
/// (1, 2) km west of it; reach L = 1.33 km (v 100 m/s, u 5 m/s², Δt 10 s), clearance 60 m.
fn text(mode: &str, start: [f64; 2], target: [f64; 2], layers: &[f64]) -> String {
    let vehicle = match mode {
        "layers" => format!(
            "altitude_mode = \"layers\"\naltitude_layers_m = {layers:?}\nclimb_rate_ms = 60.0\ndescent_rate_ms = 60.0\n"
        ),
        _ => String::new(),
    };
    format!(
        r#"
name = "layers-test"
[vehicle]
v_max_kmh = 360.0
u_max_ms2 = 5.0
polygon_sides = 8
altitude_km = 1.2
rcs_axis_ratio = 0.5
{vehicle}
[time]
dt_s = 10.0
horizon_steps = 8
[mission]
start_km = {start:?}
target_km = {target:?}
target_tolerance_km = 0.05
[region]
x_km = [0.0, 10.0]
y_km = [0.0, 4.0]
[[radars]]
position_km = [1.0, 2.0]
sigma = 1.0
[risk]
cells = [10, 2]
[objective]
mu_time = 1.0
mu_risk = 20000.0
[geo]
origin_lat_deg = {LAT0}
origin_lon_deg = {LON0}
origin_alt_m = 0.0
[terrain]
dem = "ridge.asc"
clearance_m = 60.0
"#
    )
}

fn solve_as(s: &Scenario, formulation: Formulation) -> Report {
    let options = PlanOptions {
        time_limit_s: Some(120.0),
        formulation: Some(formulation),
        ..PlanOptions::default()
    };
    plan(s, &options).expect("planning runs")
}

/// The exact exposure recomputed here, each step at its own altitude.
fn exposure_at_own_altitudes(s: &Scenario, r: &Report) -> f64 {
    let tr = r.trajectory.as_ref().expect("a plan");
    let alt = tr
        .alt_m
        .as_ref()
        .expect("layers put the altitudes on the trajectory");
    tr.states
        .iter()
        .zip(alt)
        .skip(1)
        .map(|(st, &z)| {
            let f = RiskFunction::from_scenario(&s.at_altitude(z));
            let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
            f.value(x, y, vx, vy) * s.time.dt_s
        })
        .sum()
}

#[test]
fn a_layers_plan_goes_low_behind_the_ridge_and_beats_the_fixed_high_plan() {
    let dir = scratch("layers-ridge");
    ridge_dem(&dir);
    let s = read(&dir, &text("layers", [6.0, 0.5], [9.5, 3.5], &LAYERS)).expect("valid");
    let terrain = s.terrain.as_ref().unwrap().loaded.clone().unwrap();
    // The premise: at (8, 2) the radar sees the high layer over the ridge, not the low one.
    assert!(terrain.visible(0, 8.0, 2.0, LAYERS[2]));
    assert!(!terrain.visible(0, 8.0, 2.0, LAYERS[0]));

    let r = solve_as(&s, Formulation::Decomposed);
    assert_eq!(r.status, PlanStatus::Optimal, "{:?}", r.message);
    let tr = r.trajectory.as_ref().unwrap();
    let v = verify::verify(&s, tr);
    assert!(v.passed, "{:?}", v.violations);
    let check = v.terrain.as_ref().expect("terrain figures");
    assert!(
        check.least_clearance_m >= 60.0 - 1e-3,
        "{}",
        check.least_clearance_m
    );
    let alt = tr.alt_m.as_ref().unwrap();
    assert_eq!(alt.len(), tr.states.len());
    assert_eq!(
        check.alt_m, *alt,
        "the verifier flies the trajectory's own altitudes"
    );
    // Every altitude a layer, one layer at most per step, within the rates.
    let idx: Vec<usize> = alt
        .iter()
        .map(|z| {
            LAYERS
                .iter()
                .position(|l| (l - z).abs() < 1e-9)
                .expect("a layer")
        })
        .collect();
    for k in 1..alt.len() {
        assert!(idx[k].abs_diff(idx[k - 1]) <= 1, "{idx:?}");
        assert!(
            (alt[k] - alt[k - 1]).abs() / s.time.dt_s <= 60.0 + 1e-9,
            "{alt:?}"
        );
    }
    // Behind the ridge, where the low layer clears, the plan flies low.
    let low_behind = tr
        .states
        .iter()
        .zip(&idx)
        .filter(|(st, k)| st.position_km[0] >= 7.5 && **k == 0)
        .count();
    assert!(low_behind >= 1, "{idx:?} at {:?}", tr.states);
    // Clearance along every leg, checked here too on a dense sample of the bilinear ground.
    for k in 1..tr.states.len() {
        let (a, b) = (tr.states[k - 1].position_km, tr.states[k].position_km);
        for i in 0..=400 {
            let f = i as f64 / 400.0;
            let z = alt[k - 1] + f * (alt[k] - alt[k - 1]);
            let g = terrain.ground_m(a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]));
            assert!(z - g >= 60.0 - 1e-6, "leg {k} at {f}: {z} over {g}");
        }
    }
    // The exact exposure, each step at its own altitude, as the verifier and the report say.
    let exact = exposure_at_own_altitudes(&s, &r);
    assert!(
        (exact - v.exposure_true).abs() <= 1e-12 * exact.max(1e-300),
        "{exact} vs {}",
        v.exposure_true
    );
    let reported = r.exposure.unwrap().exposure_true;
    assert!(
        (exact - reported).abs() <= 1e-12 * exact.max(1e-300),
        "{exact} vs {reported}"
    );

    // The fixed plan at the high layer (1200 m) flown over the same terrain is more exposed.
    let fixed = read(&dir, &text("fixed", [6.0, 0.5], [9.5, 3.5], &LAYERS)).expect("valid");
    let rf = solve_as(&fixed, Formulation::Decomposed);
    assert_eq!(rf.status, PlanStatus::Optimal, "{:?}", rf.message);
    let vf = verify::verify(&fixed, rf.trajectory.as_ref().unwrap());
    assert!(vf.passed, "{:?}", vf.violations);
    assert!(
        v.exposure_true < 0.5 * vf.exposure_true,
        "layers {} vs fixed {}",
        v.exposure_true,
        vf.exposure_true
    );
    eprintln!(
        "layers {idx:?}: exact {} (objective {:?}, {} binaries); fixed 1200 m: exact {} (objective {:?})",
        v.exposure_true, r.objective, r.model.binaries, vf.exposure_true, rf.objective
    );
    // And so is the layers plan as the objective counts it.
    assert!(r.objective.unwrap() < rf.objective.unwrap() + 1e-9);

    // The canonical formulation finds the same optimum (one MILP over the horizon).
    let rc = solve_as(&s, Formulation::Canonical);
    assert_eq!(rc.status, PlanStatus::Optimal, "{:?}", rc.message);
    let (a, b) = (r.objective.unwrap(), rc.objective.unwrap());
    assert!(
        (a - b).abs() <= 1e-3 * a.abs(),
        "decomposed {a} vs canonical {b}"
    );
    let vc = verify::verify(&s, rc.trajectory.as_ref().unwrap());
    assert!(vc.passed, "{:?}", vc.violations);

    // The paper's encoding has no layers: refused, not silently replaced.
    let e = plan(
        &s,
        &PlanOptions {
            formulation: Some(Formulation::Paper),
            ..PlanOptions::default()
        },
    )
    .expect_err("no paper encoding with layers")
    .to_string();
    assert!(e.contains("model.formulation = \"paper\""), "{e}");

    // The verifier catches a jump of two layers, an altitude that is no layer, and none at all.
    let mut jump = tr.clone();
    let alts = jump.alt_m.as_mut().unwrap();
    let k = alts.len() - 1;
    (alts[k - 1], alts[k]) = (LAYERS[0], LAYERS[2]);
    let vj = verify::verify(&s, &jump);
    for want in [
        format!("the leg to step {k} changes from layer 0 to layer 2, more than one layer"),
        format!("the leg to step {k} climbs at 105.000 m/s, above vehicle.climb_rate_ms = 60"),
    ] {
        assert!(
            vj.violations
                .iter()
                .any(|x| x.kind == ViolationKind::Altitude && x.message.contains(&want)),
            "{want}: {:?}",
            vj.violations
        );
    }
    let mut off = tr.clone();
    off.alt_m.as_mut().unwrap()[1] = 999.0;
    let vo = verify::verify(&s, &off);
    assert!(
        vo.violations
            .iter()
            .any(|x| x.kind == ViolationKind::Altitude
                && x.message.contains("999 m, which is none of")),
        "{:?}",
        vo.violations
    );
    let mut none = tr.clone();
    none.alt_m = None;
    assert!(
        verify::verify(&s, &none)
            .violations
            .iter()
            .any(|x| x.kind == ViolationKind::Altitude),
    );
    // The JSON points carry each step's layer altitude.
    let json: serde_json::Value =
        serde_json::from_str(&uavmilp::output::json::to_json(&r)).unwrap();
    for (k, z) in alt.iter().enumerate() {
        let p = &json["trajectory"][k];
        assert!((p["alt_m"].as_f64().unwrap() - z).abs() < 1e-9, "{p}");
    }
    // So do the CSV rows and the QGroundControl items (relative to home at 0 m).
    let csv = uavmilp::output::csv::to_csv_for(&s, &r);
    let row = csv.lines().nth(2).unwrap();
    let last: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
    assert!((last - alt[1]).abs() < 1e-3, "{row}");
    let qgc: serde_json::Value =
        serde_json::from_str(&uavmilp::output::qgc_plan::to_qgc_plan(&s, &r).unwrap()).unwrap();
    let items = qgc["mission"]["items"].as_array().unwrap();
    assert!(
        items
            .iter()
            .filter_map(|i| i["Altitude"].as_f64())
            .all(|z| LAYERS.iter().any(|l| (l - z).abs() < 1e-3)),
        "{items:?}"
    );
}

#[test]
fn a_layers_plan_climbs_over_the_ridge_it_must_cross() {
    let dir = scratch("layers-cross");
    ridge_dem(&dir);
    // West to east across the ridge, two layers: only 700 m clears it (400 m + 60 m).
    let text = text("layers", [0.5, 2.0], [9.5, 2.0], &[150.0, 700.0])
        .replace("horizon_steps = 8", "horizon_steps = 12");
    let s = read(&dir, &text).expect("valid");
    let r = solve_as(&s, Formulation::Decomposed);
    assert_eq!(r.status, PlanStatus::Optimal, "{:?}", r.message);
    let tr = r.trajectory.as_ref().unwrap();
    let v = verify::verify(&s, tr);
    assert!(v.passed, "{:?}", v.violations);
    assert!(v.terrain.as_ref().unwrap().least_clearance_m >= 60.0 - 1e-3);
    let alt = tr.alt_m.as_ref().unwrap();
    for (st, z) in tr.states.iter().zip(alt) {
        // Within a step's reach (1.33 km) of the ridge only the high layer clears.
        if (st.position_km[0] - 5.0).abs() <= 0.5 + 1.33 {
            assert!((z - 700.0).abs() < 1e-9, "{z} m at {:?}", st.position_km);
        }
    }
    assert!(alt.iter().any(|z| (z - 150.0).abs() < 1e-9), "{alt:?}");
    // The summary says which layers the plan used (`read` wrote scenario.toml).
    let file = dir.join("scenario.toml");
    let out = crate::common::uavmilp(&["solve".as_ref(), file.as_os_str()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("layers "))
        .unwrap_or_else(|| panic!("a layers line in:\n{stdout}"));
    assert!(
        line.contains("used 0 (150 m) × ") && line.contains(", 1 (700 m) × "),
        "{line}"
    );
}

#[test]
fn a_ridge_no_layer_clears_walls_the_target_off() {
    let dir = scratch("layers-walled");
    ridge_dem(&dir);
    // Layers below the ridge's 400 m + 60 m: from the west side to the east side no route.
    let s = read(
        &dir,
        &text("layers", [0.5, 2.0], [9.5, 2.0], &[150.0, 300.0]),
    )
    .expect("valid");
    let r = solve_as(&s, Formulation::Decomposed);
    assert_eq!(r.status, PlanStatus::Infeasible);
    let m = r.message.unwrap_or_default();
    assert!(
        m.contains("no altitude layer clears the ground on any route to the target")
            && m.contains("ground above 240.0 m is closed"),
        "{m}"
    );
    // The start itself must clear at some layer.
    let e = read(
        &dir,
        &text("layers", [5.0, 2.0], [9.5, 2.0], &[150.0, 300.0]),
    )
    .expect_err("no layer clears the start")
    .to_string();
    assert!(
        e.contains(
            "vehicle.altitude_layers_m = [150.0, 300.0]: expected a layer of at least 460.0 m"
        ),
        "{e}"
    );
}

#[test]
fn bad_layer_fields_are_refused_with_the_field_and_value() {
    let dir = scratch("layers-bad");
    ridge_dem(&dir);
    let base = text("layers", [6.0, 0.5], [9.5, 3.5], &LAYERS);
    let cases: [(String, &str); 7] = [
        (
            base.replace("[150.0, 700.0, 1200.0]", "[700.0, 150.0]"),
            "vehicle.altitude_layers_m = [700.0, 150.0]: expected strictly increasing altitudes (layer 1 at 150 m is not above layer 0 at 700 m)",
        ),
        (
            base.replace("[150.0, 700.0, 1200.0]", "[]"),
            "vehicle.altitude_layers_m = []: expected from 1 to 16 altitudes",
        ),
        (
            base.replace("climb_rate_ms = 60.0", "climb_rate_ms = 50.0"),
            "vehicle.climb_rate_ms = 50: expected a rate of at least 55.0000 m/s: the climb from layer 0 (150 m) to layer 1 (700 m) is 550 m in one step of time.dt_s = 10 s",
        ),
        (
            base.replace("descent_rate_ms = 60.0", "descent_rate_ms = 0.0"),
            "vehicle.descent_rate_ms = 0: expected a rate in m/s, above 0 and at most 1000",
        ),
        (
            base.replace("climb_rate_ms = 60.0\n", ""),
            "vehicle.climb_rate_ms = missing: expected a rate in m/s with altitude_mode = \"layers\"",
        ),
        (
            base.replace("altitude_mode = \"layers\"\n", ""),
            "vehicle.altitude_layers_m = given: expected no vehicle.altitude_layers_m with altitude_mode = \"fixed\"",
        ),
        (
            base.replace("[risk]\n", "[risk]\nheading_sectors = 4\n"),
            "risk.heading_sectors = 4: expected no heading sectors with altitude_mode = \"layers\"",
        ),
    ];
    for (t, want) in &cases {
        let e = read(&dir, t).expect_err(want).to_string();
        assert!(e.contains(want), "{e}\nwanted: {want}");
    }
    // Layers need a DEM.
    let flat = base.replace("[terrain]\ndem = \"ridge.asc\"\nclearance_m = 60.0\n", "");
    let e = read(&dir, &flat).expect_err("no terrain").to_string();
    assert!(
        e.contains(
            "vehicle.altitude_mode = \"layers\": expected \"fixed\" without a [terrain] table"
        ),
        "{e}"
    );
}

#[test]
fn the_jacksboro_layers_scenarios_read_and_are_not_walled_off() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for file in [
        "scenarios/terrain/jacksboro-layers.toml",
        "benches/scenarios/terrain-jacksboro-layers.toml",
    ] {
        let s = Scenario::from_file(&root.join(file)).expect(file);
        assert_eq!(s.layer_count(), Some(3), "{file}");
        let t = s.terrain.as_ref().unwrap().loaded.clone().unwrap();
        let layers = t.layers_m();
        assert!(
            layers.len() == 3
                && layers
                    .iter()
                    .zip([550.0, 850.0, 1150.0])
                    .all(|(a, b)| (a - b).abs() < 1e-12),
            "{file}: {layers:?}"
        );
        // The highest layer clears the whole region, so no route is walled off: the table of
        // the lowest layer is enough for the pre-checks' other bounds.
        let highest = t.grid.node_range(s.region.x_km, s.region.y_km)[1];
        assert!(1150.0 >= highest + t.clearance_m, "{file}: {highest}");
        let flat = uavmilp::risk::RiskTable::build(s.x_breaks_km(), s.y_breaks_km(), |_, _| {
            uavmilp::risk::Plane::default()
        });
        assert_eq!(
            uavmilp::analysis::Analysis::of(&s, &flat).obvious_infeasibility(),
            None,
            "{file}"
        );
    }
}
