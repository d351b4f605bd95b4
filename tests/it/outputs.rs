//! Outputs are never half-written (issue #5, item 6), checked through the real binary: a run
//! that fails while writing leaves no partial file, no temporary, and every output that
//! existed before untouched; a bad output name is refused before any solving.

use crate::common::{names_in, scratch, uavmilp};

/// The built-in scenario at μ2 = 0 solves in well under a second.
fn solve_args<'a>(extra: &'a [&'a std::ffi::OsStr]) -> Vec<&'a std::ffi::OsStr> {
    let mut args: Vec<&std::ffi::OsStr> = vec!["solve".as_ref(), "--quiet".as_ref()];
    args.extend_from_slice(extra);
    args
}

#[test]
fn a_run_that_fails_while_writing_keeps_the_old_outputs_and_leaves_no_temporary() {
    let dir = scratch("fail-writing");
    let json = dir.join("report.json");
    let csv = dir.join("trajectory.csv");
    std::fs::write(&json, "old report").unwrap();
    // The picture's folder does not exist: its write fails after the solve.
    let plot = dir.join("missing").join("plot.svg");
    let out = uavmilp(&solve_args(&[
        "--json".as_ref(),
        json.as_os_str(),
        "--csv".as_ref(),
        csv.as_os_str(),
        "--plot".as_ref(),
        plot.as_os_str(),
    ]));
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("plot.svg") && stderr.contains("cannot write"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(&json).unwrap(), "old report");
    assert_eq!(names_in(&dir), vec!["report.json".to_string()]);
}

#[test]
fn a_bad_picture_name_is_refused_before_solving_and_writes_nothing() {
    let dir = scratch("bad-name");
    let json = dir.join("report.json");
    let plot = dir.join("plot.txt");
    let out = uavmilp(&solve_args(&[
        "--json".as_ref(),
        json.as_os_str(),
        "--plot".as_ref(),
        plot.as_os_str(),
    ]));
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--plot") && stderr.contains("plot.txt") && stderr.contains(".svg"),
        "{stderr}"
    );
    assert!(names_in(&dir).is_empty());
}

#[test]
fn a_successful_run_writes_every_output_whole() {
    let dir = scratch("success");
    let json = dir.join("report.json");
    let csv = dir.join("trajectory.csv");
    let plot = dir.join("plot.svg");
    std::fs::write(&json, "old report").unwrap();
    let out = uavmilp(&solve_args(&[
        "--json".as_ref(),
        json.as_os_str(),
        "--csv".as_ref(),
        csv.as_os_str(),
        "--plot".as_ref(),
        plot.as_os_str(),
    ]));
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).expect("JSON");
    assert_eq!(report["status"], "optimal");
    let csv_text = std::fs::read_to_string(&csv).unwrap();
    let steps = report["arrival_step"].as_u64().expect("arrival step") as usize;
    assert_eq!(
        csv_text.lines().count(),
        steps + 2,
        "header + one row per state"
    );
    let svg = std::fs::read_to_string(&plot).unwrap();
    roxmltree::Document::parse(&svg).expect("well-formed SVG");
    assert_eq!(
        names_in(&dir),
        vec!["plot.svg", "report.json", "trajectory.csv"]
    );
}
