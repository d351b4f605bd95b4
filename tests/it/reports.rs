//! What the reports, the pictures and the options say (issues #20 and #16): `check` on a
//! scenario it proves infeasible, overrides validated with the scenario, options a command
//! cannot honour refused rather than ignored.

use crate::common::{scratch, straight_line, uavmilp};

#[test]
fn check_of_a_scenario_proven_infeasible_says_so_first_and_exits_1() {
    let dir = scratch("check-infeasible");
    let path = dir.join("far.toml");
    // 2 steps of 5 s at 20 m/s cover 0.2 km; the target is 2.9 km away.
    std::fs::write(&path, straight_line(2.9, 2)).unwrap();
    let out = uavmilp(&["check".as_ref(), path.as_os_str()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    let first = stdout.lines().next().unwrap();
    assert!(first.contains("infeasible:"), "{stdout}");
    assert!(!stdout.contains("valid"), "{stdout}");
}

#[test]
fn check_prints_the_size_of_what_solve_builds_within_100_columns() {
    let out = uavmilp(&["check", "scenarios/paper-fig6.toml"]);
    assert_eq!(out.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.lines().next().unwrap().ends_with(": valid"),
        "{stdout}"
    );
    let model = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("model:"))
        .unwrap();
    assert!(model.contains("decomposed formulation"), "{model}");
    let binaries = |line: &str| -> usize {
        let words: Vec<&str> = line.split_whitespace().collect();
        let k = words
            .iter()
            .position(|w| w.starts_with("binaries"))
            .unwrap();
        words[k - 1].parse().unwrap()
    };
    // The canonical model of this scenario has 1 656 binaries; the first decomposed MILP
    // has far fewer.
    assert!(binaries(model) < 1000, "{model}");
    for wide in ["scenarios/long-corridor.toml", "scenarios/paper-fig6.toml"] {
        let out = uavmilp(&["check", wide]);
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            if !line.trim_start().starts_with("model:") && !line.trim_start().starts_with("risk:") {
                assert!(line.chars().count() <= 100, "{wide}: {line}");
            }
        }
    }
}

/// Issue #20 (sweep of the subcommands): `check` on a scenario with a `[receding]` table
/// printed the size of a whole-horizon decomposed MILP (3 198 binaries for long-corridor)
/// that `solve` never builds; it names the receding horizon `solve` plans with instead.
#[test]
fn check_of_a_receding_scenario_names_the_receding_horizon() {
    let out = uavmilp(&["check", "scenarios/long-corridor.toml"]);
    assert_eq!(out.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let model = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("model:"))
        .unwrap();
    assert!(
        model.contains("receding horizon") && model.contains("10 steps per re-plan"),
        "{model}"
    );
    assert!(model.contains("3 step(s) flown"), "{model}");
    assert!(!model.contains("decomposed"), "{model}");
}

/// Issue #20: the summary's numbers read as numbers (the gap in %, exposures in decimals),
/// not `gap 0.00e0` or `1.777885e-2`.
#[test]
fn the_summary_writes_plain_numbers() {
    let out = uavmilp(&["solve", "--mu-risk", "0"]);
    assert_eq!(out.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let status = stdout.lines().find(|l| l.starts_with("status")).unwrap();
    assert!(status.contains(" %"), "{status}");
    let exposure = stdout.lines().find(|l| l.starts_with("exposure")).unwrap();
    assert!(exposure.contains("linearised 0.0186"), "{exposure}");
    for line in [status, exposure] {
        assert!(!line.contains("e-") && !line.contains("e0"), "{line}");
    }
}

#[test]
fn a_fit_override_is_validated_with_the_scenario_before_any_work() {
    for fit in ["five-point", "conservative"] {
        for command in ["solve", "sweep", "front"] {
            let out = uavmilp(&[command, "scenarios/heading-low-altitude.toml", "--fit", fit]);
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{command} --fit {fit}: {err}");
            assert!(err.contains("risk.heading_sectors"), "{err}");
            assert!(err.contains(&format!("with --fit {fit}")), "{err}");
            assert!(out.stdout.is_empty(), "nothing solved");
        }
    }
    // The least-squares fit the sectors need is accepted (checked without solving long).
    let out = uavmilp(&[
        "solve",
        "scenarios/heading-low-altitude.toml",
        "--fit",
        "least-squares",
        "--time-limit",
        "0.5",
    ]);
    assert_ne!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn sweep_and_front_refuse_a_receding_scenario_with_a_message() {
    for command in ["sweep", "front"] {
        let out = uavmilp(&[command, "scenarios/long-corridor.toml", "--time-limit", "1"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{command}: {err}");
        assert!(err.contains("[receding]"), "{err}");
    }
}

#[test]
fn a_receding_solve_refuses_another_formulation() {
    for f in ["paper", "canonical"] {
        let out = uavmilp(&[
            "solve",
            "benches/scenarios/richards-how-3.toml",
            "--receding",
            "8:2",
            "--formulation",
            f,
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{f}: {err}");
        assert!(err.contains(&format!("--formulation {f}")), "{err}");
    }
}

/// Largest speed (km/h) and acceleration (m/s²) of a report's trajectory.
fn largest_speed_accel(r: &uavmilp::Report) -> (f64, f64) {
    let tr = r.trajectory.as_ref().expect("a trajectory");
    let v = tr
        .states
        .iter()
        .map(|x| x.velocity_kms[0].hypot(x.velocity_kms[1]) * 3600.0)
        .fold(0.0, f64::max);
    let u = tr
        .controls_kms2
        .iter()
        .map(|c| c[0].hypot(c[1]) * 1000.0)
        .fold(0.0, f64::max);
    (v, u)
}

#[test]
fn with_the_inscribed_polygon_a_plan_never_exceeds_its_limits() {
    // Heading 21.8° to the target, near a corner of the octagon (at 22.5°): the
    // circumscribed polygon lets the plan fly faster than v_max there.
    let text = straight_line(2.5, 40).replace("target_km = [2.5, 0.0]", "target_km = [2.5, 1.0]");
    let circumscribed = crate::common::scenario(&text);
    let inscribed = crate::common::scenario(&text.replace(
        "rcs_axis_ratio = 0.5",
        "rcs_axis_ratio = 0.5\nlimit_polygon = \"inscribed\"",
    ));
    assert_eq!(
        inscribed.vehicle.limit_polygon,
        uavmilp::scenario::LimitPolygon::Inscribed
    );
    let (v_max, u_max) = (72.0, 2.0);
    let loose = crate::common::solve(&circumscribed);
    assert!(loose.has_verified_trajectory());
    let (v, _) = largest_speed_accel(&loose);
    assert!(
        v > v_max * (1.0 + 1e-3),
        "the paper's polygon exceeds v_max here: {v}"
    );
    let tight = crate::common::solve(&inscribed);
    assert!(tight.has_verified_trajectory(), "{:?}", tight.verification);
    let (v, u) = largest_speed_accel(&tight);
    assert!(v <= v_max * (1.0 + 1e-6), "{v} km/h");
    assert!(u <= u_max * (1.0 + 1e-6), "{u} m/s²");
    // Slower, as the polygon is smaller.
    assert!(tight.arrival_step().unwrap() >= loose.arrival_step().unwrap());

    // The summary prints the largest speed against the limit; a bad value names the field.
    let dir = scratch("inscribed");
    let path = dir.join("s.toml");
    std::fs::write(
        &path,
        text.replace(
            "rcs_axis_ratio = 0.5",
            "rcs_axis_ratio = 0.5\nlimit_polygon = \"inscribed\"",
        ),
    )
    .unwrap();
    let out = uavmilp(&["solve".as_ref(), path.as_os_str()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let limits = stdout
        .lines()
        .find(|l| l.starts_with("limits"))
        .expect("a limits line");
    assert!(
        limits.contains("(v_max 72 km/h)") && limits.contains("inscribed"),
        "{limits}"
    );
    std::fs::write(
        &path,
        text.replace(
            "rcs_axis_ratio = 0.5",
            "rcs_axis_ratio = 0.5\nlimit_polygon = \"inside\"",
        ),
    )
    .unwrap();
    let out = uavmilp(&["check".as_ref(), path.as_os_str()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("limit_polygon") || err.contains("inscribed"),
        "{err}"
    );
}

/// SVG `<text>` contents of a file.
fn svg_texts(path: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

#[test]
fn with_p_d_models_labels_and_units_are_those_of_the_rate_g() {
    let s = uavmilp::Scenario::from_file(std::path::Path::new("scenarios/radar-probability.toml"))
        .unwrap();
    assert!(s.detection.has_probability());
    let dir = scratch("pd-labels");
    let paths = uavmilp::output::plot::plot_risk_maps(&s, &dir.join("out"), "svg").unwrap();
    for path in &paths {
        let texts = svg_texts(path);
        let all = texts.join("\n");
        assert!(!all.contains("exact D"), "{path:?}: {all}");
        assert!(!all.contains("D (log scale)"), "{path:?}: {all}");
        assert!(!all.contains("D(x, y)"), "{path:?}: {all}");
        assert!(all.contains("g/Δt"), "{path:?}: {all}");
        if path.ends_with("relative-error.svg") {
            assert!(all.contains("(%"), "the error scale says %: {all}");
        }
    }
    let plot = dir.join("plan.svg");
    let out = uavmilp(&[
        "solve".as_ref(),
        "scenarios/radar-probability.toml".as_ref(),
        "--time-limit".as_ref(),
        "20".as_ref(),
        "--plot".as_ref(),
        plot.as_os_str(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let exposure = stdout
        .lines()
        .find(|l| l.starts_with("exposure"))
        .expect("an exposure line");
    assert!(
        !exposure.contains("D·s"),
        "dimensionless with P_D models: {exposure}"
    );
    let all = svg_texts(&plot).join("\n");
    assert!(!all.contains("exact D") && all.contains("g/Δt"), "{all}");
    // The ellipsoid's D keeps its unit.
    let out = uavmilp(&["solve", "--time-limit", "20"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("exposure") && l.contains("D·s")),
        "{stdout}"
    );
}

#[test]
fn toml_errors_are_one_clean_line_with_the_place_and_plain_types() {
    let dir = scratch("toml-errors");
    let path = dir.join("bad.toml");
    std::fs::write(&path, "name = \"x\"\n[vehicle]\nv_max_kmh = \"fast\"\n").unwrap();
    let out = uavmilp(&["check".as_ref(), path.as_os_str()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains(
            "at line 3, column 13 (`v_max_kmh = \"fast\"`): invalid type: string \"fast\", \
             expected a number"
        ),
        "{err}"
    );
    assert!(!err.contains(" | ") && !err.contains("f64"), "{err}");
    std::fs::write(&path, "name = \"x\"\n[vehicle]\nvmax_kmh = 144.0\n").unwrap();
    let out = uavmilp(&["check".as_ref(), path.as_os_str()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("at line 3, column 1 (`vmax_kmh = 144.0`): unknown field `vmax_kmh`")
            && err.contains("(did you mean `v_max_kmh`, in km/h?)"),
        "{err}"
    );
    assert!(!err.contains("^^^"), "{err}");
}

#[test]
fn a_front_that_finds_no_point_says_what_each_solve_ended_with_in_words() {
    let s = uavmilp::Scenario::from_file(std::path::Path::new("scenarios/paper-low-altitude.toml"))
        .expect("valid");
    let tight = uavmilp::PlanOptions {
        time_limit_s: Some(1e-3),
        ..uavmilp::PlanOptions::default()
    };
    match uavmilp::tradeoff::front(&s, 1, &tight, &uavmilp::observe::Quiet) {
        Err(e @ uavmilp::tradeoff::FrontError::NoPoint { .. }) => {
            let text = e.to_string();
            assert!(text.contains("ended time limit"), "{text}");
            assert!(
                !text.contains("TimeLimit") && !text.ends_with(": "),
                "{text}"
            );
        }
        Ok(front) => assert!(!front.is_complete(), "1 ms cannot prove a front"),
        Err(e) => panic!("{e}"),
    }
}

/// Issue #20 (friction): `bench` outside the checkout said only `benches/scenarios: No such
/// file or directory`; it says what it looked for, where, and how to name the files instead.
#[test]
fn bench_outside_the_checkout_says_where_it_looked() {
    let dir = scratch("bench-elsewhere");
    let out = crate::common::command()
        .arg("bench")
        .current_dir(&*dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("benches/scenarios"), "{err}");
    assert!(err.contains(&dir.display().to_string()), "{err}");
    assert!(err.contains("uavmilp bench path/to/*.toml"), "{err}");
}
