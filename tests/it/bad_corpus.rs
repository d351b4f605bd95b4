//! The bad-input corpus, `tests/data/bad/`: one malformed or contradictory scenario per file,
//! each run through the real binary as `uavmilp solve FILE --json OUT`.
//!
//! For every file: exit code 2; nothing on stdout; stderr is exactly one line of printable
//! text, `uavmilp: error: FILE: …`, naming the place (a line and column from the parser, the
//! field's dotted name from the validator) and carrying a case-specific substring from the
//! table below; no panic or backtrace text; the JSON report was not written. The library's
//! own error (`Scenario::from_file`) says the same and, for validation errors, names the same
//! field through `ScenarioError::field()`. `check FILE` fails the same way.
//!
//! The first run of this corpus found four inputs that were not rejected (a 3-element
//! `[x, y]`, breakpoints and a radar elevation of 1e300 km, raw control bytes echoed in the
//! message); they are fixed and stay here as regression cases.

use std::path::{Path, PathBuf};
use std::process::Output;

use uavmilp::Scenario;

/// Where the message must locate the problem.
#[derive(Debug, Clone, Copy)]
enum Place {
    /// The TOML parser's "at line L, column C".
    Line(usize, usize),
    /// The validator's dotted field name, as `FIELD = VALUE: expected …`.
    Field(&'static str),
    /// Neither (the file is not text at all); the substring alone must locate it.
    Whole,
}

use Place::{Field, Line, Whole};

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad")
}

/// A fresh path for the JSON report of one case; it must still not exist afterwards.
fn json_out(file: &str, command: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("uavmilp-bad-corpus-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let out = dir.join(format!("{file}.{command}.json"));
    let _ = std::fs::remove_file(&out);
    out
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    crate::common::command()
        .args(args)
        // A panic would print its backtrace; the test looks for that text.
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("the binary runs")
}

/// The one-line error on stderr, checked for the properties every bad input shares.
fn assert_one_clean_error_line(what: &str, out: &Output, path: &str) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{what}: exit code {:?}, expected 2 (bad input)\nstdout: {stdout}\nstderr: {stderr}",
        out.status.code()
    );
    assert!(
        stdout.is_empty(),
        "{what}: expected nothing on stdout, got: {stdout}"
    );
    let lower = stderr.to_lowercase();
    for bad in ["panicked", "backtrace", "rust_backtrace"] {
        assert!(!lower.contains(bad), "{what}: {bad:?} in stderr: {stderr}");
    }
    assert!(
        stderr.ends_with('\n') && stderr.matches('\n').count() == 1,
        "{what}: expected exactly one line on stderr, got: {stderr:?}"
    );
    let line = stderr.trim_end_matches('\n');
    assert!(
        !line.chars().any(char::is_control),
        "{what}: control characters in the message (raw input echoed): {line:?}"
    );
    let prefix = format!("uavmilp: error: {path}: ");
    assert!(
        line.starts_with(&prefix),
        "{what}: expected the message to start with {prefix:?}, got: {line}"
    );
    line.to_string()
}

fn check_case(file: &str, place: Place, needle: &str) {
    let path = corpus_dir().join(file);
    assert!(path.is_file(), "{} is missing", path.display());
    let shown = path.display().to_string();

    let out_path = json_out(file, "solve");
    let out = run(&[
        "solve".as_ref(),
        path.as_os_str(),
        "--json".as_ref(),
        out_path.as_os_str(),
    ]);
    let line = assert_one_clean_error_line(file, &out, &shown);
    assert!(
        !out_path.exists(),
        "{file}: the JSON report {} was written for a bad input",
        out_path.display()
    );
    match place {
        Line(l, c) => {
            let at = format!("at line {l}, column {c}");
            assert!(line.contains(&at), "{file}: expected {at:?} in: {line}");
        }
        Field(field) => {
            let at = format!("{shown}: {field} = ");
            assert!(
                line.contains(&at),
                "{file}: expected the field {field:?} named in: {line}"
            );
            assert!(
                line.contains("expected"),
                "{file}: no expectation in: {line}"
            );
        }
        Whole => {}
    }
    assert!(
        line.contains(needle),
        "{file}: expected {needle:?} in: {line}"
    );

    // The library says the same, and names the field through `field()`.
    let err = Scenario::from_file(&path).expect_err("the library rejects the file too");
    assert_eq!(
        format!("uavmilp: error: {err}"),
        line,
        "{file}: library and binary disagree"
    );
    match place {
        Field(field) => assert_eq!(err.field(), Some(field), "{file}: {err}"),
        _ => assert_eq!(err.field(), None, "{file}: {err}"),
    }

    // `check` rejects it the same way.
    let out = run(&["check".as_ref(), path.as_os_str()]);
    let check_line = assert_one_clean_error_line(&format!("check {file}"), &out, &shown);
    assert_eq!(check_line, line, "{file}: `check` and `solve` disagree");
}

/// One test per corpus file, and the list of every file the table covers.
macro_rules! corpus {
    ($($(#[$attr:meta])* $name:ident: $file:literal => $place:expr, $needle:literal;)+) => {
        $(
            $(#[$attr])*
            #[test]
            fn $name() {
                check_case($file, $place, $needle);
            }
        )+
        const FILES: &[&str] = &[$($file),+];
    };
}

corpus! {
    // Syntax.
    syntax_unclosed_array: "syntax-unclosed-array.toml" => Line(17, 1), "missing comma between array elements";
    syntax_missing_equals: "syntax-missing-equals.toml" => Line(12, 6), "expected `=`";
    syntax_unclosed_string: "syntax-unclosed-string.toml" => Line(2, 24), "invalid basic string";
    syntax_bad_table_header: "syntax-bad-table-header.toml" => Line(11, 6), "unclosed table";
    duplicate_key: "duplicate-key.toml" => Line(7, 1), "duplicate key";
    duplicate_table: "duplicate-table.toml" => Line(45, 2), "duplicate key";
    // Wrong types.
    string_for_number: "string-for-number.toml" => Line(12, 8), "dt_s = \"20\"";
    bool_for_number: "bool-for-number.toml" => Line(8, 15), "altitude_km = true";
    float_for_integer: "float-for-integer.toml" => Line(13, 17), "expected a whole number ≥ 0";
    negative_integer: "negative-integer.toml" => Line(7, 17), "polygon_sides = -8";
    integer_overflow: "integer-overflow.toml" => Line(13, 17), "4294967296";
    array_too_long: "array-too-long.toml" => Line(18, 13), "target_km";
    array_too_short: "array-too-short.toml" => Line(34, 9), "invalid length 1, expected an array of exactly 2 numbers";
    number_for_array: "number-for-array.toml" => Line(16, 12), "start_km = -4.0";
    table_for_array_of_tables: "table-for-array-of-tables.toml" => Line(25, 1), "[obstacles]";
    unknown_enum_variant: "unknown-enum-variant.toml" => Line(35, 7), "unknown variant `cubic`";
    unknown_formulation: "unknown-formulation.toml" => Line(46, 15), "unknown variant `fastest`";
    string_for_bool: "string-for-bool.toml" => Line(46, 23), "interstep_avoidance = \"yes\"";
    name_not_string: "name-not-string.toml" => Line(2, 8), "expected a string";
    // Missing tables and fields.
    missing_vehicle_table: "missing-vehicle-table.toml" => Line(1, 1), "missing field `vehicle`";
    missing_region_table: "missing-region-table.toml" => Line(1, 1), "missing field `region`";
    missing_target: "missing-target.toml" => Line(15, 1), "missing field `target_km`";
    missing_dt: "missing-dt.toml" => Line(11, 1), "missing field `dt_s`";
    missing_radar_position: "missing-radar-position.toml" => Line(29, 1), "missing field `position_km`";
    // Unknown fields (typos), with the nearest known name suggested.
    typo_vehicle_field: "typo-vehicle-field.toml" => Line(5, 1), "did you mean `v_max_kmh`, in km/h?";
    typo_table_name: "typo-table-name.toml" => Line(29, 2), "did you mean `radars`?";
    typo_mission_field: "typo-mission-field.toml" => Line(17, 1), "did you mean `start_velocity_kmh`, in km/h?";
    // NaN and infinity.
    nan_speed: "nan-speed.toml" => Field("vehicle.v_max_kmh"), "NaN";
    inf_region: "inf-region.toml" => Field("region.x_km"), "inf";
    nan_start_velocity: "nan-start-velocity.toml" => Field("mission.start_velocity_kmh"), "NaN";
    inf_budget: "inf-budget.toml" => Field("objective.exposure_budget"), "finite";
    nan_breakpoint: "nan-breakpoint.toml" => Field("risk.x_breaks_km"), "finite breakpoints";
    // Zero, negative and out-of-range quantities.
    zero_dt: "zero-dt.toml" => Field("time.dt_s"), "positive";
    negative_accel: "negative-accel.toml" => Field("vehicle.u_max_ms2"), "-1.0";
    zero_horizon: "zero-horizon.toml" => Field("time.horizon_steps"), "from 1 to";
    huge_horizon: "huge-horizon.toml" => Field("time.horizon_steps"), "1000000";
    two_sided_polygon: "two-sided-polygon.toml" => Field("vehicle.polygon_sides"), "from 3 to";
    zero_cells: "zero-cells.toml" => Field("risk.cells"), "[0, 2]";
    negative_tolerance: "negative-tolerance.toml" => Field("mission.target_tolerance_km"), "≥ 0";
    zero_sigma: "zero-sigma.toml" => Field("radars[0].sigma"), "positive";
    gap_one: "gap-one.toml" => Field("solver.mip_rel_gap"), "[0, 1)";
    zero_time_limit: "zero-time-limit.toml" => Field("solver.time_limit_s"), "positive";
    negative_mu_risk: "negative-mu-risk.toml" => Field("objective.mu_risk"), "≥ 0";
    // Absurd magnitudes.
    absurd_start: "absurd-start.toml" => Field("mission.start_km"), "1e300";
    absurd_dt: "absurd-dt.toml" => Field("time.dt_s"), "1e300";
    absurd_region: "absurd-region.toml" => Field("region.y_km"), "1e300";
    absurd_speed: "absurd-speed.toml" => Field("vehicle.v_max_kmh"), "1e300";
    absurd_altitude: "absurd-altitude.toml" => Field("vehicle.altitude_km"), "at most 30 km";
    absurd_start_velocity: "absurd-start-velocity.toml" => Field("mission.start_velocity_kmh"), "1e300";
    absurd_breakpoints: "absurd-breakpoints.toml" => Field("risk.x_breaks_km"), "1e300";
    absurd_radar_elevation: "absurd-radar-elevation.toml" => Field("radars[0].elevation_km"), "1e300";
    // Inverted and empty ranges.
    inverted_region: "inverted-region.toml" => Field("region.x_km"), "min < max";
    empty_obstacle: "empty-obstacle.toml" => Field("obstacles[0].y_km"), "min < max";
    thin_obstacle: "thin-obstacle.toml" => Field("obstacles[0].x_km"), "1 cm";
    inverted_obstacle: "inverted-obstacle.toml" => Field("obstacles[0].x_km"), "[5.0, -1.0]";
    // Contradictions.
    start_in_obstacle: "start-in-obstacle.toml" => Field("mission.start_km"), "outside obstacles[0]";
    target_outside_region: "target-outside-region.toml" => Field("mission.target_km"), "inside the region";
    target_in_obstacle: "target-in-obstacle.toml" => Field("mission.target_km"), "outside obstacles[0]";
    waypoint_in_obstacle: "waypoint-in-obstacle.toml" => Field("mission.waypoints[0].position_km"), "outside obstacles[0]";
    waypoint_outside_region: "waypoint-outside-region.toml" => Field("mission.waypoints[1].position_km"), "inside the region";
    breakpoints_miss_region: "breakpoints-miss-region.toml" => Field("risk.y_breaks_km"), "covering the region";
    breakpoints_not_increasing: "breakpoints-not-increasing.toml" => Field("risk.x_breaks_km"), "strictly increasing";
    breakpoints_single: "breakpoints-single.toml" => Field("risk.x_breaks_km"), "at least two";
    start_velocity_over_limit: "start-velocity-over-limit.toml" => Field("mission.start_velocity_kmh"), "vehicle.v_max_kmh = 144";
    radar_above_vehicle: "radar-above-vehicle.toml" => Field("radars[0].elevation_km"), "below vehicle.altitude_km";
    radar_at_vehicle_height: "radar-at-vehicle-height.toml" => Field("radars[0].elevation_km"), "below vehicle.altitude_km";
    // Whole-file oddities.
    empty_file: "empty.toml" => Line(1, 1), "missing field `vehicle`";
    only_comment: "only-comment.toml" => Line(1, 1), "missing field `vehicle`";
    bom_then_error: "bom-then-error.toml" => Line(12, 8), "dt_s = \"fast\"";
    json_instead: "json-instead.json" => Line(2, 1), "invalid key-value pair";
    binary_garbage: "binary-garbage.bin" => Whole, "not UTF-8 text (invalid byte at offset 40)";
    control_chars: "control-chars.toml" => Line(12, 3), "invalid unquoted key";
}

#[test]
fn table_covers_every_corpus_file() {
    let mut on_disk: Vec<String> = std::fs::read_dir(corpus_dir())
        .expect("tests/data/bad exists")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = FILES.iter().map(|f| f.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "tests/data/bad and the table differ");
    assert!(FILES.len() >= 35, "only {} corpus files", FILES.len());
}

#[test]
fn every_corpus_file_says_what_is_wrong_on_its_first_line() {
    for file in FILES.iter().filter(|f| **f != "empty.toml") {
        let bytes = std::fs::read(corpus_dir().join(file)).expect("readable");
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&bytes);
        let first = bytes.split(|&b| b == b'\n').next().unwrap_or_default();
        let first = String::from_utf8_lossy(first);
        assert!(
            first.starts_with("# ") && first.len() > 10,
            "{file}: the first line must be a comment saying what is wrong, got {first:?}"
        );
    }
    let empty = std::fs::metadata(corpus_dir().join("empty.toml")).expect("empty.toml");
    assert_eq!(empty.len(), 0, "empty.toml must be empty");
}

#[test]
fn missing_file_is_bad_input() {
    let path = corpus_dir().join("no-such-file.toml");
    let shown = path.display().to_string();
    let out_path = json_out("no-such-file.toml", "solve");
    let out = run(&[
        "solve".as_ref(),
        path.as_os_str(),
        "--json".as_ref(),
        out_path.as_os_str(),
    ]);
    let line = assert_one_clean_error_line("missing file", &out, &shown);
    assert!(line.contains("cannot read the file"), "{line}");
    assert!(!out_path.exists());
}

#[test]
fn directory_is_bad_input() {
    let path = corpus_dir();
    let shown = path.display().to_string();
    let out_path = json_out("directory", "solve");
    let out = run(&[
        "solve".as_ref(),
        path.as_os_str(),
        "--json".as_ref(),
        out_path.as_os_str(),
    ]);
    let line = assert_one_clean_error_line("directory", &out, &shown);
    assert!(line.contains("cannot read the file"), "{line}");
    assert!(!out_path.exists());
}

/// Inputs the `parse_scenario` fuzz target found (none so far) and hand-written near misses
/// of the corpus: parsing them returns an error, never panics.
#[test]
fn parser_regressions_do_not_panic() {
    let inputs: &[&str] = &[
        "",
        "\u{feff}",
        "[",
        "[[",
        "a = [",
        "vehicle = 1",
        "[vehicle]\n[vehicle.x]\n",
        "[[mission.waypoints]]\n",
        "[risk]\ncells = [4294967295, 4294967295]\n",
        "[time]\nhorizon_steps = -0\n",
        "x = 1e999999\n",
        "x = \"\\uD800\"\n",
    ];
    for input in inputs {
        let result = std::panic::catch_unwind(|| Scenario::from_toml_str(input, "regression.toml"));
        let parsed = result.unwrap_or_else(|_| panic!("the parser panicked on {input:?}"));
        let err = parsed.expect_err("not a scenario");
        assert!(err.to_string().starts_with("regression.toml: "), "{err}");
    }
}
