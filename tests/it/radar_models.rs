//! Radar models beyond the paper (issue #7): the shipped tables, the radar equation, the
//! detection probability and its budget, bad tables and bad `[detection]` fields, the
//! conservative fit's guarantee, and the refinement.

use std::path::{Path, PathBuf};

use uavmilp::observe::Quiet;
use uavmilp::refine::{RefineOptions, refine};
use uavmilp::risk::conservative::{Sampling, conservative};
use uavmilp::risk::radar_equation::RadarEquation;
use uavmilp::risk::table::{PdTable, RcsTable};
use uavmilp::risk::{RiskFunction, RiskModel, RiskTable};
use uavmilp::scenario::FitKind;
use uavmilp::{PlanOptions, PlanStatus, Scenario, ScenarioError, plan};

fn file(path: &str) -> Scenario {
    Scenario::from_file(Path::new(path)).expect("valid scenario")
}

fn options() -> PlanOptions {
    PlanOptions {
        time_limit_s: Some(120.0),
        ..PlanOptions::default()
    }
}

/// Plans with one formulation and expects a verified optimum (`what` names the case).
fn optimal_with(
    s: &Scenario,
    formulation: uavmilp::scenario::Formulation,
    what: &str,
) -> uavmilp::Report {
    let r = plan(
        s,
        &PlanOptions {
            formulation: Some(formulation),
            ..options()
        },
    )
    .unwrap();
    assert_eq!(r.status, PlanStatus::Optimal, "{what}");
    assert!(r.has_verified_trajectory(), "{what}");
    r
}

fn read(path: &str) -> String {
    std::fs::read_to_string(path).expect("shipped table")
}

// --- The shipped tables -------------------------------------------------------------------

#[test]
fn shipped_pd_table_is_the_swerling_radar_equation_it_claims() {
    let t = PdTable::parse(&read("scenarios/tables/pd-swerling1.csv")).unwrap();
    let eq = RadarEquation::from_db(13.0, 10.0, 1.0, 1e-6);
    for (i, &rcs) in t.grid.rows.iter().enumerate() {
        for (j, &r) in t.grid.cols.iter().enumerate() {
            let node = t.grid.values[i * t.grid.cols.len() + j];
            assert!(
                (node - eq.pd(rcs, r)).abs() <= 1e-9 * eq.pd(rcs, r).max(1e-6),
                "({rcs} m², {r} km): table {node} vs formula {}",
                eq.pd(rcs, r)
            );
            assert!(
                (t.pd(rcs, r) - node).abs() < 1e-15,
                "interpolation reproduces nodes"
            );
        }
    }
    // Between nodes bilinear interpolation stays between the corners' values; P_D falls with
    // range and rises with RCS, so the midpoint lies between the neighbouring nodes.
    let mid = t.pd(0.75, 7.5);
    let corners = [
        eq.pd(0.5, 7.0),
        eq.pd(0.5, 8.0),
        eq.pd(1.0, 7.0),
        eq.pd(1.0, 8.0),
    ];
    let lo = corners.iter().copied().fold(1.0, f64::min);
    let hi = corners.iter().copied().fold(0.0, f64::max);
    assert!(lo <= mid && mid <= hi, "{mid} not in [{lo}, {hi}]");
    assert!((mid - corners.iter().sum::<f64>() / 4.0).abs() < 1e-9);
}

#[test]
fn shipped_rcs_table_has_its_documented_values() {
    let t = RcsTable::parse(&read("scenarios/tables/rcs-example.csv")).unwrap();
    // Level flight: nose 0.05, left and right broadside 1.0, tail 0.2 m²; belly 2.0 m².
    for (az, want) in [(0.0, 0.05), (90.0, 1.0), (180.0, 0.2), (270.0, 1.0)] {
        assert!((t.rcs_m2(az, 0.0) - want).abs() < 1e-6, "azimuth {az}");
    }
    for az in [0.0, 45.0, 200.0] {
        assert!((t.rcs_m2(az, -90.0) - 2.0).abs() < 1e-12);
    }
    // Across the wrap, 352.5° is halfway between the 345° and 0° columns.
    let (a, b) = (t.rcs_m2(345.0, 0.0), t.rcs_m2(0.0, 0.0));
    assert!((t.rcs_m2(352.5, 0.0) - (a + b) / 2.0).abs() < 1e-12);
    assert!((t.rcs_m2(-7.5, -30.0) - t.rcs_m2(352.5, -30.0)).abs() < 1e-12);
}

#[test]
fn the_table_scenario_reads_its_tables_relative_to_its_file() {
    let s = file("scenarios/radar-tables.toml");
    let loaded = s.detection.loaded.as_ref().expect("tables loaded");
    assert!(loaded.rcs.is_some() && loaded.pd[0].is_some() && loaded.pd[1].is_none());
    let f = RiskFunction::from_scenario(&s);
    // Straight above radar 0 (h = 1 km, elevation −90°: belly, 2 m²), P_D from the table at
    // 1 km and 2 m²; radar 1 (10, 20) on its hill with the radar equation.
    let (x, y, vx, vy) = (0.0, -10.0, 0.1, 0.0);
    let t = loaded.pd[0].as_ref().unwrap();
    let p0 = t.pd(2.0, 1.0);
    let r1 = ((10.0f64).powi(2) + 30.0f64.powi(2) + 0.25).sqrt();
    let rcs = loaded.rcs.as_ref().unwrap();
    let el = -(0.5f64).atan2((10.0f64).hypot(30.0)).to_degrees();
    // Flying east (+x), radar 1 at bearing atan2(30, 10) from the vehicle: azimuth of it.
    let az = 30.0f64.atan2(10.0).to_degrees();
    let p1 = RadarEquation::from_db(10.0, 8.0, 1.0, 1e-6).pd(rcs.rcs_m2(az, el), r1);
    let p = f.step_probability(x, y, vx, vy).unwrap();
    assert!((p - (1.0 - (1.0 - p0) * (1.0 - p1))).abs() < 1e-12, "{p}");
    let g = f.value(x, y, vx, vy) * s.time.dt_s;
    assert!((g + ((1.0 - p0.min(1.0 - 1e-9)) * (1.0 - p1)).ln()).abs() < 1e-9);
}

#[test]
fn table_model_agrees_with_the_radar_equation_it_tabulates() {
    // The same radar once as the radar equation, once as its Swerling table: the step
    // probabilities agree within the table's interpolation error.
    let eq = file("scenarios/radar-probability.toml");
    let text = std::fs::read_to_string("scenarios/radar-probability.toml")
        .unwrap()
        .replace(
            "model = \"radar-equation\"\nsnr_ref_db = 13.0          # SNR 20 at 10 km for 1 m²: P_D 0.52 per look there, 0.002 at 20 km\nrange_ref_km = 10.0\nrcs_ref_m2 = 1.0\np_fa = 1e-6",
            "model = \"table\"\npd_table = \"tables/pd-swerling1.csv\"",
        );
    let tab = Scenario::from_toml_str_in(&text, "tab", Path::new("scenarios")).unwrap();
    assert!(tab.detection.radars[0].pd_table.is_some(), "replaced");
    let (fe, ft) = (
        RiskFunction::from_scenario(&eq),
        RiskFunction::from_scenario(&tab),
    );
    let mut worst: f64 = 0.0;
    for i in 0..=20 {
        for j in 0..=20 {
            let (x, y) = (-27.0 + 2.7 * f64::from(i), -12.0 + 1.8 * f64::from(j));
            let (pe, pt) = (
                fe.step_probability(x, y, 0.05, 0.08).unwrap(),
                ft.step_probability(x, y, 0.05, 0.08).unwrap(),
            );
            worst = worst.max((pe - pt).abs());
        }
    }
    assert!(worst < 0.03, "largest difference in P_D per look {worst}");
}

// --- Bad tables and bad fields --------------------------------------------------------------

/// Writes `table` next to a copy of radar-probability.toml that uses it as radar 0's P_D
/// table (or, with `rcs`, as the vehicle's RCS table) and reads the scenario.
fn with_table(name: &str, table: &str, rcs: bool) -> ScenarioError {
    let dir = std::env::temp_dir().join(format!("uavmilp-radar-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("t.csv"), table).unwrap();
    let pd = std::fs::canonicalize("scenarios/tables/pd-swerling1.csv").unwrap();
    let (pd_line, rcs_line) = if rcs {
        (
            format!("pd_table = {:?}", pd.display().to_string()),
            "rcs_table = \"t.csv\"",
        )
    } else {
        ("pd_table = \"t.csv\"".to_string(), "")
    };
    let text = format!(
        "{}\n",
        std::fs::read_to_string("scenarios/radar-probability.toml")
            .unwrap()
            .replace("rcs_broadside_m2 = 1.0", rcs_line)
            .replace(
                "model = \"radar-equation\"\nsnr_ref_db = 13.0          # SNR 20 at 10 km for 1 m²: P_D 0.52 per look there, 0.002 at 20 km\nrange_ref_km = 10.0\nrcs_ref_m2 = 1.0\np_fa = 1e-6",
                &format!("model = \"table\"\n{pd_line}"),
            )
    );
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    let err = Scenario::from_file(&path).expect_err("must be rejected");
    std::fs::remove_dir_all(&dir).ok();
    err
}

fn assert_says(err: &ScenarioError, field: &str, parts: &[&str]) {
    let msg = err.to_string();
    assert_eq!(err.field(), Some(field), "{msg}");
    for p in parts {
        assert!(msg.contains(p), "{p:?} not in: {msg}");
    }
    assert!(msg.contains("expected"), "{msg}");
}

#[test]
fn a_missing_table_file_is_named() {
    let err = with_table("missing", "", false);
    // The scenario's own t.csv exists but is empty: no header.
    assert_says(
        &err,
        "detection.radars[0].pd_table",
        &["t.csv", "no header line"],
    );
    let text = std::fs::read_to_string("scenarios/radar-probability.toml")
        .unwrap()
        .replace(
            "model = \"radar-equation\"\nsnr_ref_db = 13.0          # SNR 20 at 10 km for 1 m²: P_D 0.52 per look there, 0.002 at 20 km\nrange_ref_km = 10.0\nrcs_ref_m2 = 1.0\np_fa = 1e-6",
            "model = \"table\"\npd_table = \"tables/nope.csv\"",
        );
    let err = Scenario::from_toml_str_in(&text, "s.toml", Path::new("scenarios")).unwrap_err();
    assert_says(
        &err,
        "detection.radars[0].pd_table",
        &["s.toml", "tables/nope.csv", "readable CSV file"],
    );
}

#[test]
fn bad_csv_rows_and_columns_are_located_by_line() {
    let head = "rcs_m2\\range_km,0.5,10,60\n";
    let err = with_table(
        "row",
        &format!("{head}0,0.1,0.1,0.1\n1,0.2,oops,0.1\n"),
        false,
    );
    assert_says(
        &err,
        "detection.radars[0].pd_table",
        &["line 3, column 3", "\"oops\"", "a finite number"],
    );
    let err = with_table("short", &format!("{head}0,0.1,0.1\n1,0.2,0.2,0.1\n"), false);
    assert_says(
        &err,
        "detection.radars[0].pd_table",
        &["line 2: 3 field(s)", "4 fields"],
    );
}

#[test]
fn non_monotone_axes_are_rejected() {
    let err = with_table(
        "axis",
        "rcs_m2\\range_km,0.5,60,10\n0,0.1,0.1,0.1\n2,0.2,0.2,0.1\n",
        false,
    );
    assert_says(
        &err,
        "detection.radars[0].pd_table",
        &["range_km 60 then 10", "strictly increasing"],
    );
    let err = with_table(
        "rows",
        "rcs_m2\\range_km,0.5,60\n2,0.1,0.1\n0,0.2,0.2\n",
        false,
    );
    assert_says(&err, "detection.radars[0].pd_table", &["rcs_m2 2 then 0"]);
}

#[test]
fn probabilities_outside_zero_one_are_rejected() {
    let err = with_table(
        "prob",
        "rcs_m2\\range_km,0.5,60\n0,0.1,1.2\n2,0.2,0.2\n",
        false,
    );
    assert_says(
        &err,
        "detection.radars[0].pd_table",
        &["line 2, column 3: 1.2", "a probability in [0, 1]"],
    );
    let err = with_table(
        "neg",
        "rcs_m2\\range_km,0.5,60\n0,-0.1,0\n2,0.2,0.2\n",
        false,
    );
    assert_says(&err, "detection.radars[0].pd_table", &["-0.1"]);
}

#[test]
fn a_table_that_misses_the_ranges_or_rcs_of_the_mission_is_rejected() {
    // The region reaches 43.4 km from the radar; this table stops at 20 km.
    let err = with_table(
        "short-range",
        "rcs_m2\\range_km,0.5,20\n0,0.1,0.1\n2,0.2,0.2\n",
        false,
    );
    assert_says(
        &err,
        "detection.radars[0].pd_table",
        &[
            "ranges 0.5 to 20 km",
            "covering the slant ranges",
            "1.0000 to 43.4281",
        ],
    );
    // The ellipsoid shows 0.5 to 1 m²; this table starts at 0.6 m².
    let err = with_table(
        "rcs",
        "rcs_m2\\range_km,0.5,60\n0.6,0.1,0.1\n2,0.2,0.2\n",
        false,
    );
    assert_says(
        &err,
        "detection.radars[0].pd_table",
        &["RCS 0.6 to 2 m²", "0.5 to 1 m²"],
    );
    // An RCS table must cover elevations from −90° (straight below) to 0°.
    let err = with_table("rcs-el", "el\\az,0,180\n-45,1,1\n0,1,1\n", true);
    assert_says(&err, "detection.rcs_table", &["elevations -45 to 0", "−90"]);
}

fn base() -> String {
    std::fs::read_to_string("scenarios/radar-probability.toml").unwrap()
}

fn bad(text: &str) -> ScenarioError {
    Scenario::from_toml_str_in(text, "bad.toml", Path::new("scenarios")).unwrap_err()
}

#[test]
fn detection_fields_are_checked_with_the_field_named() {
    let b = base();
    assert_says(
        &bad(&b.replace("p_fa = 1e-6", "p_fa = 1.5")),
        "detection.radars[0].p_fa",
        &["1.5", "strictly between 0 and 1"],
    );
    assert_says(
        &bad(&b.replace("p_fa = 1e-6", "")),
        "detection.radars[0].p_fa",
        &["missing", "required with model = \"radar-equation\""],
    );
    assert_says(
        &bad(&b.replace("range_ref_km = 10.0", "range_ref_km = -1.0")),
        "detection.radars[0].range_ref_km",
        &["-1.0", "positive"],
    );
    assert_says(
        &bad(&b.replace("p_fa = 1e-6", "p_fa = 1e-6\npd_table = \"x.csv\"")),
        "detection.radars[0].pd_table",
        &["no pd_table with model = \"radar-equation\""],
    );
    assert_says(
        &bad(&b.replace(
            "detection_probability_max = 0.05",
            "detection_probability_max = 1.0",
        )),
        "objective.detection_probability_max",
        &["strictly between 0 and 1"],
    );
    assert_says(
        &bad(&b.replace("rcs_broadside_m2 = 1.0", "rcs_broadside_m2 = 0.0")),
        "detection.rcs_broadside_m2",
        &["positive"],
    );
    // Two radars, one model: counts must match.
    let two = b.replace(
        "[[radars]]\nposition_km = [0.0, -10.0]",
        "[[radars]]\nposition_km = [0.0, -10.0]\n[[radars]]\nposition_km = [5.0, 5.0]",
    );
    assert_says(
        &bad(&two),
        "detection.radars",
        &["1 entries", "one entry per [[radars]] entry"],
    );
    // D and probabilities do not mix.
    let mixed = format!("{two}\n[[detection.radars]]\nmodel = \"ellipsoid\"\n");
    assert_says(
        &bad(&mixed),
        "detection.radars[1].model",
        &["ellipsoid", "do not add"],
    );
}

#[test]
fn a_probability_budget_needs_probability_models() {
    let text = include_str!("../../scenarios/paper-fig6.toml").replace(
        "mu_risk = 2.7e4",
        "mu_risk = 2.7e4\ndetection_probability_max = 0.05",
    );
    assert_says(
        &bad(&text),
        "objective.detection_probability_max",
        &["P_D models", "not a probability"],
    );
    let text = include_str!("../../scenarios/paper-fig6.toml").replace(
        "[risk]",
        "[detection]\nrcs_table = \"tables/rcs-example.csv\"\n[risk]",
    );
    assert_says(
        &bad(&text),
        "detection.rcs_table",
        &["only together with P_D models"],
    );
}

// --- Detection probability end to end ------------------------------------------------------

#[test]
fn the_probability_budget_binds_the_linearised_g_and_p_detect_is_exact() {
    let s = file("scenarios/radar-probability.toml");
    let r = plan(&s, &options()).unwrap();
    assert_eq!(r.status, PlanStatus::Optimal);
    assert!(r.has_verified_trajectory());
    let e = r.exposure.unwrap();
    let budget = -(0.95f64).ln();
    assert!(
        e.exposure_linear <= budget * (1.0 + 1e-6),
        "{} > {budget}",
        e.exposure_linear
    );
    let p = e.detection_probability.expect("P_D models");
    // The true exposure is Σ g_t = −ln(1 − P_detect); the verifier computes it independently.
    assert!((e.exposure_true + (1.0 - p).ln()).abs() < 1e-9);
    let v = r.verification.as_ref().unwrap();
    assert!((v.detection_probability.unwrap() - p).abs() < 1e-12);
    assert!((v.exposure_true - e.exposure_true).abs() < 1e-12);
    // Without the budget the vehicle flies straight past the radar and is nearly sure to be seen.
    let mut free = s.clone();
    free.objective.detection_probability_max = None;
    let f = plan(&free, &options()).unwrap();
    let pf = f.exposure.unwrap().detection_probability.unwrap();
    assert!(pf > 0.9, "{pf}");
    assert!(f.arrival_step() < r.arrival_step());
    // The budget is on the linearised g: with the least-squares fit the true P_detect can
    // exceed it (the reason for the conservative fit below).
    assert!(p > 0.0);
}

#[test]
fn two_radars_with_tables_combine_per_step_and_the_verifier_agrees() {
    // The combination per step is under test, on the fit's plan: on this 6 × 4 grid no route
    // keeps the 5 % cap under the guaranteed planes (tests/it/caps.rs, docs/radar-models.md).
    let mut s = file("scenarios/radar-tables.toml");
    s.objective.cap_on = uavmilp::scenario::CapOn::Fit;
    let r = plan(&s, &options()).unwrap();
    assert_eq!(r.status, PlanStatus::Optimal);
    assert!(r.has_verified_trajectory());
    let e = r.exposure.unwrap();
    let p = e.detection_probability.unwrap();
    assert!((e.exposure_true + (1.0 - p).ln()).abs() < 1e-9);
    let v = r.verification.as_ref().unwrap();
    assert!((v.detection_probability.unwrap() - p).abs() < 1e-12);
    // By hand: 1 − Π over steps and radars of (1 − P_D).
    let f = RiskFunction::from_scenario(&s);
    let tr = r.trajectory.as_ref().unwrap();
    let escape: f64 = tr.states[1..]
        .iter()
        .map(|st| {
            let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
            1.0 - f.step_probability(x, y, vx, vy).unwrap()
        })
        .product();
    assert!((1.0 - escape - p).abs() < 1e-12);
    assert!(e.exposure_linear <= -(0.95f64).ln() * (1.0 + 1e-6));
}

#[test]
fn the_conservative_fit_makes_the_probability_budget_a_guarantee() {
    let mut s = file("scenarios/radar-probability.toml");
    s.risk.fit = FitKind::Conservative;
    let r = plan(&s, &options()).unwrap();
    assert_eq!(r.status, PlanStatus::Optimal);
    assert!(r.has_verified_trajectory());
    let e = r.exposure.unwrap();
    assert!(
        e.exposure_linear >= e.exposure_true,
        "linear {} < true {}",
        e.exposure_linear,
        e.exposure_true
    );
    let p = e.detection_probability.unwrap();
    assert!(p <= 0.05, "P_detect {p} above the 5 % cap");
}

#[test]
fn json_carries_detection_probability_or_null() {
    let dir = std::env::temp_dir().join(format!("uavmilp-radar-json-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |args: &[&str], out: &PathBuf| {
        let status = crate::common::command()
            .args(args)
            .arg("--json")
            .arg(out)
            .arg("--quiet")
            .status()
            .unwrap();
        assert!(status.success(), "{args:?}");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
        v
    };
    let out = dir.join("p.json");
    let v = run(&["solve", "scenarios/radar-probability.toml"], &out);
    let p = v["detection_probability"].as_f64().expect("a number");
    assert!(p > 0.0 && p < 1.0);
    let v = run(
        &[
            "solve",
            "scenarios/radar-probability.toml",
            "--fit",
            "conservative",
        ],
        &out,
    );
    assert!(v["detection_probability"].as_f64().unwrap() <= 0.05);
    let out = dir.join("d.json");
    let v = run(&["solve", "--mu-risk", "0"], &out);
    assert!(
        v["detection_probability"].is_null(),
        "{}",
        v["detection_probability"]
    );
    std::fs::remove_dir_all(&dir).ok();
}

// --- The conservative fit ---------------------------------------------------------------------

fn xorshift(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

/// Every plane of the table at or above f on a dense random sample of each cell's positions
/// and of velocities in the speed polygon.
fn assert_never_below<M: RiskModel + Sync>(s: &Scenario, f: &M, samples_per_cell: usize) {
    let table = RiskTable::from_scenario(s, f);
    let v = s.vehicle.v_component_bound_kms();
    let mut state = 0x2545_f491_4f6c_dd1d;
    for (i, c) in table.cells.iter().enumerate() {
        for _ in 0..samples_per_cell {
            let x = c.x_km[0] + (c.x_km[1] - c.x_km[0]) * xorshift(&mut state);
            let y = c.y_km[0] + (c.y_km[1] - c.y_km[0]) * xorshift(&mut state);
            let th = std::f64::consts::TAU * xorshift(&mut state);
            let speed = v * xorshift(&mut state);
            let (vx, vy) = (speed * th.cos(), speed * th.sin());
            let exact = f.value(x, y, vx, vy);
            let plane = c.plane.eval(x, y, vx, vy);
            assert!(
                plane >= exact,
                "{}: cell {i}: plane {plane:e} < f {exact:e} at ({x}, {y}) heading {th}",
                s.display_name()
            );
        }
    }
}

#[test]
fn conservative_planes_never_under_estimate_on_a_dense_random_sample() {
    // The ellipsoid D at 10 km and 2 km, the radar equation, and the tables.
    for path in [
        "scenarios/paper-fig6.toml",
        "scenarios/paper-low-altitude.toml",
        "scenarios/radar-probability.toml",
        "scenarios/radar-tables.toml",
    ] {
        let mut s = file(path);
        s.risk.fit = FitKind::Conservative;
        let f = RiskFunction::from_scenario(&s);
        assert_never_below(&s, &f, 4000);
    }
}

#[test]
fn conservative_fit_with_a_coarse_sample_still_holds_by_its_bound() {
    // With 5 × 5 positions and 16 headings the sample alone would miss the peaks; the bound
    // between samples must cover them.
    let s = file("scenarios/paper-low-altitude.toml");
    let f = RiskFunction::from_scenario(&s);
    let coarse = Sampling {
        per_axis: 5,
        headings: 16,
        safety: 2.0,
    };
    let mut state = 7u64;
    for cell in [([-1.5, 0.0], [-1.5, 0.0]), ([1.5, 3.0], [-3.0, -1.5])] {
        let p = conservative(&f, cell.0, cell.1, &coarse);
        for _ in 0..20_000 {
            let x = cell.0[0] + 1.5 * xorshift(&mut state);
            let y = cell.1[0] + 1.5 * xorshift(&mut state);
            let th = std::f64::consts::TAU * xorshift(&mut state);
            let (vx, vy) = (th.cos(), th.sin());
            assert!(p.eval(x, y, 0.0, 0.0) >= f.value(x, y, vx, vy));
        }
    }
}

// --- Refinement -------------------------------------------------------------------------------

fn low_altitude_fig6(mu_risk: f64) -> Scenario {
    let mut s = Scenario::paper_fig6();
    s.vehicle.altitude_km = 2.0;
    s.objective.mu_risk = mu_risk;
    s.name = Some("paper-fig6 at 2 km".into());
    s
}

#[test]
fn refinement_converges_on_the_built_in_scenario_at_low_altitude() {
    let s = low_altitude_fig6(25.0);
    let r = refine(&s, &options(), &RefineOptions::new(0.25), &Quiet).unwrap();
    assert!(r.converged, "{}", r.stop);
    let first = r.rounds[0].max_rel_error.unwrap();
    let last = r.rounds.last().unwrap().max_rel_error.unwrap();
    assert!(first > 0.25, "the unrefined grid is off by {first}");
    assert!(last <= 0.25, "{last}");
    assert!(r.rounds.len() >= 2);
    assert!(r.report.has_verified_trajectory());
    let cells = r.rounds.last().unwrap().cells;
    assert!(cells[0] * cells[1] > 64, "{cells:?}");
    // The final scenario carries its breakpoints and gives the final report again.
    assert!(r.scenario.risk.x_breaks_km.is_some());
}

#[test]
fn refinement_says_why_it_cannot_reach_a_tolerance_below_the_heading_error() {
    let s = low_altitude_fig6(0.0);
    let r = refine(&s, &options(), &RefineOptions::new(0.05), &Quiet).unwrap();
    assert!(!r.converged);
    assert!(r.stop.contains("cannot reach 5.00 %"), "{}", r.stop);
    assert!(r.stop.contains("shrunk to a point"), "{}", r.stop);
    // It still improved what cells can improve.
    let first = r.rounds[0].max_rel_error.unwrap();
    let last = r.rounds.last().unwrap().max_rel_error.unwrap();
    assert!(last < first, "{first} → {last}");
    // A round cap stops it too, and says so.
    let capped = RefineOptions {
        max_rounds: 1,
        ..RefineOptions::new(0.05)
    };
    let r = refine(&s, &options(), &capped, &Quiet).unwrap();
    assert_eq!(r.rounds.len(), 1);
    assert!(r.stop.contains("cap of 1 rounds"), "{}", r.stop);
}

// --- Heading sectors ------------------------------------------------------------------------

fn with_sectors(mut s: Scenario, k: u32) -> Scenario {
    s.risk.heading_sectors = Some(k);
    s
}

#[test]
fn heading_sectors_are_encoded_alike_by_every_formulation() {
    use uavmilp::scenario::Formulation;
    // One radar under a 1 km flight past a waypoint (the radar-waypoint case of tests/it/common.rs).
    let mut s = crate::common::scenario(&crate::common::radar_with_waypoint(10.0, None));
    s.risk.heading_sectors = Some(4);
    let solve = |f: Formulation| {
        let r = optimal_with(&s, f, &format!("{f:?}"));
        // The reported linearised exposure is the model's Σ e_t: J − μ1·t_arrival.
        let e = r.exposure.unwrap();
        let j = r.objective.unwrap();
        assert!(
            (j - r.arrival_time_s().unwrap() - 10.0 * e.exposure_linear).abs() < 1e-6 * j,
            "{f:?}: J {j} vs exposure {}",
            e.exposure_linear
        );
        (j, r.model.binaries)
    };
    let (jd, bd) = solve(Formulation::Decomposed);
    let (jc, bc) = solve(Formulation::Canonical);
    let (jp, _) = solve(Formulation::Paper);
    assert!(
        (jd - jc).abs() < 1e-6 * jd && (jd - jp).abs() < 1e-6 * jd,
        "{jd} {jc} {jp}"
    );
    assert!(bc > bd);
    // Without sectors the model is the canonical one and its optimum differs.
    let mut plain = s.clone();
    plain.risk.heading_sectors = None;
    let r = plan(&plain, &options()).unwrap();
    assert!((r.objective.unwrap() - jd).abs() > 1e-9);
}

#[test]
fn heading_sectors_let_refinement_past_the_heading_floor() {
    let s = low_altitude_fig6(0.0);
    let tol = RefineOptions::new(0.1);
    let blind = refine(&s, &options(), &tol, &Quiet).unwrap();
    assert!(!blind.converged, "{}", blind.stop);
    assert!(blind.stop.contains("shrunk to a point"), "{}", blind.stop);
    let aware = refine(&with_sectors(s, 8), &options(), &tol, &Quiet).unwrap();
    assert!(aware.converged, "{}", aware.stop);
    assert!(aware.rounds.last().unwrap().max_rel_error.unwrap() <= 0.1);
}

#[test]
fn heading_sector_fields_are_checked() {
    let b = include_str!("../../scenarios/paper-fig6.toml");
    assert_says(
        &bad(&b.replace(
            "fit = \"least-squares\"",
            "fit = \"least-squares\"\nheading_sectors = 1",
        )),
        "risk.heading_sectors",
        &["1", "from 2 to 36"],
    );
    assert_says(
        &bad(&b.replace(
            "fit = \"least-squares\"",
            "fit = \"conservative\"\nheading_sectors = 8",
        )),
        "risk.heading_sectors",
        &["only with risk.fit = \"least-squares\""],
    );
}

/// One step from rest at r0 to the target r1 = r0 + ½·v1·Δt: the only trajectory has
/// velocity v1 at step 1, so J = μ1·Δt + μ2·Δt·max(0, D_L(r1, v1)) exactly.
fn probe(k: u32, r1: [f64; 2], v1_kms: [f64; 2]) -> Scenario {
    let dt = 30.0;
    let r0 = [r1[0] - 0.5 * v1_kms[0] * dt, r1[1] - 0.5 * v1_kms[1] * dt];
    crate::common::scenario(&format!(
        r#"
name = "sector-probe"
[vehicle]
v_max_kmh = 360.0
u_max_ms2 = 5.0
polygon_sides = 16
altitude_km = 1.0
rcs_axis_ratio = 0.5
[time]
dt_s = {dt}
horizon_steps = 1
[mission]
start_km = [{}, {}]
target_km = [{}, {}]
[region]
x_km = [-4.0, 4.0]
y_km = [2.0, 10.0]
[[radars]]
position_km = [0.0, 0.0]
[risk]
cells = [3, 3]
heading_sectors = {k}
[objective]
mu_time = 1.0
mu_risk = 1.0e4
"#,
        r0[0], r0[1], r1[0], r1[1]
    ))
}

#[test]
fn heading_sector_encoding_is_exact_for_every_velocity_probed() {
    use uavmilp::scenario::Formulation;
    let r1 = [0.7, 5.9];
    let v_max = 0.1;
    let rho = uavmilp::risk::heading::REST_FRACTION * v_max;
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut checked = 0;
    for k in [2u32, 4, 8] {
        let width = std::f64::consts::TAU / f64::from(k);
        // Sector centres and edges exactly, then random directions; fast, slow and at-rest speeds.
        let mut angles: Vec<f64> = (0..k).map(|j| width * f64::from(j)).collect();
        angles.extend((0..k).map(|j| width * (f64::from(j) + 0.5)));
        angles.extend((0..6).map(|_| std::f64::consts::TAU * xorshift(&mut state)));
        for (n, &th) in angles.iter().enumerate() {
            let speed = [v_max, 0.55 * v_max, 1.25 * rho, 0.6 * rho][n % 4];
            let v = [speed * th.cos(), speed * th.sin()];
            let s = probe(k, r1, v);
            let f = RiskFunction::from_scenario(&s);
            let table = RiskTable::from_scenario(&s, &f);
            let h = table.heading.as_ref().unwrap();
            // Keep clear of the ρ threshold, where the solver's tolerance could pick either side.
            let nearest = (0..k as usize)
                .map(|j| {
                    let (cx, cy) = uavmilp::risk::heading::sector_centre(j, k as usize);
                    cx * v[0] + cy * v[1]
                })
                .fold(f64::NEG_INFINITY, f64::max);
            if h.has_rest() && (nearest - rho).abs() < 1e-3 * rho {
                continue;
            }
            let cell = table.cell_at(r1[0], r1[1]).unwrap();
            let d_l = table.value(cell, r1[0], r1[1], v[0], v[1]);
            let want = 30.0 + 1.0e4 * 30.0 * d_l.max(0.0);
            for formulation in [
                Formulation::Decomposed,
                Formulation::Canonical,
                Formulation::Paper,
            ] {
                let r = optimal_with(&s, formulation, &format!("K {k} θ {th} |v| {speed}"));
                let j = r.objective.unwrap();
                assert!(
                    (j - want).abs() <= 1e-6 * want,
                    "K {k}, θ = {th:.4} rad, |v| = {speed} km/s, {formulation:?}: J = {j}, table says {want}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 80, "{checked}");
}

/// |cos β| of a state against the radar at (0, 0) seen from 1 km up.
fn cos_beta(st: &uavmilp::State) -> f64 {
    let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
    let r = (x * x + y * y + 1.0).sqrt();
    let v = vx.hypot(vy);
    if v == 0.0 {
        0.0
    } else {
        (x * vx + y * vy).abs() / (r * v)
    }
}

#[test]
#[ignore = "about 55 s in release: two proven optima of scenarios/heading-low-altitude.toml; run with --ignored"]
fn heading_sectors_turn_the_tail_to_the_radar_and_lower_the_true_exposure() {
    let aware = file("scenarios/heading-low-altitude.toml");
    let mut blind = aware.clone();
    blind.risk.heading_sectors = None;
    let solve = |s: &Scenario| {
        let r = plan(
            s,
            &PlanOptions {
                time_limit_s: Some(600.0),
                ..PlanOptions::default()
            },
        )
        .unwrap();
        assert_eq!(r.status, PlanStatus::Optimal);
        assert!(r.has_verified_trajectory());
        r
    };
    let (ra, rb) = (solve(&aware), solve(&blind));
    let truth = |r: &uavmilp::Report| r.exposure.unwrap().exposure_true;
    assert!(
        truth(&ra) < 0.85 * truth(&rb),
        "true exposure with sectors {} against {} without",
        truth(&ra),
        truth(&rb)
    );
    // At the waypoint (5 km from the radar, the step that carries most of the exposure) the
    // heading-blind plan is broadside, the sector plan nose- or tail-on.
    let at_waypoint = |r: &uavmilp::Report| {
        let tr = r.trajectory.as_ref().unwrap();
        tr.states
            .iter()
            .find(|st| st.position_km[0].hypot(st.position_km[1] - 5.0) < 1e-3)
            .map(cos_beta)
            .expect("the waypoint is visited")
    };
    assert!(at_waypoint(&ra) > 0.8, "{}", at_waypoint(&ra));
    assert!(at_waypoint(&rb) < 0.3, "{}", at_waypoint(&rb));
    // And within 10 km of the radar it flies more radially on the whole.
    let near = |r: &uavmilp::Report| {
        let c: Vec<f64> = r.trajectory.as_ref().unwrap().states[1..]
            .iter()
            .filter(|st| st.position_km[0].hypot(st.position_km[1]) <= 10.0)
            .map(cos_beta)
            .collect();
        c.iter().sum::<f64>() / c.len() as f64
    };
    assert!(near(&ra) > near(&rb), "{} vs {}", near(&ra), near(&rb));
}

// --- Refinement on the detection probability --------------------------------------------------

#[test]
fn refinement_on_the_detection_probability_converges_where_the_error_does_not() {
    use uavmilp::refine::RefineCriterion;
    // Refinement of the fit's plan (the cap on the fit, whose error refinement shrinks; the
    // guaranteed cap's plan flies far from the radars, where P_lin is already close).
    let mut s = file("scenarios/radar-probability.toml");
    s.objective.cap_on = uavmilp::scenario::CapOn::Fit;
    // μ2 = 0: which plan of the earliest arrival the solver returns moves with the model; at
    // 4 % (the file has 5 %) the first round's is far off in truth (caps.rs says why).
    s.objective.detection_probability_max = Some(0.04);
    let opts = RefineOptions {
        criterion: RefineCriterion::Probability,
        ..RefineOptions::new(0.5)
    };
    let r = refine(&s, &options(), &opts, &Quiet).unwrap();
    assert!(r.converged, "{}", r.stop);
    assert!(r.stop.contains("detection probability"), "{}", r.stop);
    assert!(r.report.has_verified_trajectory());
    let first = &r.rounds[0];
    let last = r.rounds.last().unwrap();
    assert!(first.probability_rel_error.unwrap() > 0.5, "{first:?}");
    assert!(last.probability_rel_error.unwrap() <= 0.5, "{last:?}");
    // The figure is what it says: P_lin = 1 − exp(−Σ g_L) against the exact P_detect.
    for round in &r.rounds {
        let (p, lin) = (
            round.detection_probability.unwrap(),
            round.detection_probability_linear.unwrap(),
        );
        assert!((lin - (1.0 - (-round.exposure_linear.unwrap()).exp())).abs() < 1e-12);
        assert!((round.probability_rel_error.unwrap() - (p - lin).abs() / p).abs() < 1e-12);
    }
    // The largest relative error along the path is still far above 50 %: far from the
    // radar g is tiny and its relative error harmless, so the error criterion would go on.
    assert!(last.max_rel_error.unwrap() > 0.5, "{last:?}");
    // The JSON carries the same rounds in its refinement section.
    let out = std::env::temp_dir().join(format!("uavmilp-refine-p-{}.json", std::process::id()));
    // The same scenario with the cap on the fit, as above (it names no file of its own).
    let on_fit = std::env::temp_dir().join(format!("uavmilp-refine-p-{}.toml", std::process::id()));
    std::fs::write(
        &on_fit,
        std::fs::read_to_string("scenarios/radar-probability.toml")
            .unwrap()
            .replace("[objective]", "[objective]\ncap_on = \"fit\"")
            .replace(
                "detection_probability_max = 0.05",
                "detection_probability_max = 0.04",
            ),
    )
    .unwrap();
    let status = crate::common::command()
        .args(["solve"])
        .arg(&on_fit)
        .args(["--refine", "0.5"])
        .args(["--refine-on", "probability", "--quiet", "--json"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    std::fs::remove_file(&out).ok();
    std::fs::remove_file(&on_fit).ok();
    let section = &v["refinement"];
    assert_eq!(section["criterion"], "probability");
    assert_eq!(section["converged"], true);
    let rounds = section["rounds"].as_array().unwrap();
    assert_eq!(rounds.len(), r.rounds.len());
    let json_last = rounds.last().unwrap();
    assert!(
        (json_last["probability_rel_error"].as_f64().unwrap()
            - last.probability_rel_error.unwrap())
        .abs()
            < 1e-12
    );
    assert!(
        (v["detection_probability"].as_f64().unwrap() - last.detection_probability.unwrap()).abs()
            < 1e-12
    );
}

#[test]
fn refinement_on_the_detection_probability_needs_p_d_models() {
    use uavmilp::refine::RefineCriterion;
    let opts = RefineOptions {
        criterion: RefineCriterion::Probability,
        ..RefineOptions::new(0.1)
    };
    let err = refine(&Scenario::paper_fig6(), &options(), &opts, &Quiet).expect_err("no P_D model");
    let text = err.to_string();
    assert!(text.contains("--refine-on probability"), "{text}");
    assert!(text.contains("no P_D model"), "{text}");
    // The command line says the same, with exit code 2, before solving.
    let out = crate::common::command()
        .args(["solve", "--refine", "0.1", "--refine-on", "probability"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--refine-on probability"), "{stderr}");
    // And --refine-on needs --refine.
    let out = crate::common::command()
        .args(["solve", "--refine-on", "probability"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
