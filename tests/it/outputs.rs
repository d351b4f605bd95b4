//! Outputs are never half-written (issue #5, item 6), checked through the real binary: a run
//! that fails while writing leaves no partial file, no temporary, and every output that
//! existed before untouched; a bad output name is refused before any solving. And (issues
//! #20 and #16) two outputs on one file, `-` where it cannot go and a missing folder are
//! refused before any work, writes go through symbolic links, a closed pipe ends a run
//! quietly, and the exit code follows the kind of failure.

use std::process::Stdio;

use crate::common::{command, names_in, scratch, uavmilp};

/// The built-in scenario at μ2 = 0 solves in well under a second.
fn solve_args<'a>(extra: &'a [&'a std::ffi::OsStr]) -> Vec<&'a std::ffi::OsStr> {
    let mut args: Vec<&std::ffi::OsStr> = vec!["solve".as_ref(), "--quiet".as_ref()];
    args.extend_from_slice(extra);
    args
}

#[test]
fn a_missing_folder_is_refused_before_solving_and_keeps_the_old_outputs() {
    let dir = scratch("fail-writing");
    let json = dir.join("report.json");
    let csv = dir.join("trajectory.csv");
    std::fs::write(&json, "old report").unwrap();
    let plot = dir.join("missing").join("plot.svg");
    let out = uavmilp(&[
        "solve".as_ref(),
        "--json".as_ref(),
        json.as_os_str(),
        "--csv".as_ref(),
        csv.as_os_str(),
        "--plot".as_ref(),
        plot.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--plot") && stderr.contains("missing") && stderr.contains("plot.svg"),
        "{stderr}"
    );
    // No summary: nothing was solved.
    assert!(out.stdout.is_empty(), "{out:?}");
    assert_eq!(std::fs::read_to_string(&json).unwrap(), "old report");
    assert_eq!(names_in(&dir), vec!["report.json".to_string()]);
}

#[test]
fn a_missing_folder_is_refused_before_a_long_solve() {
    // This scenario solves for seconds; the refusal must come at once, naming option and path.
    let started = std::time::Instant::now();
    let out = uavmilp(&[
        "solve",
        "scenarios/paper-low-altitude.toml",
        "--plot",
        "/nonexistent/dir/a.png",
    ]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--plot /nonexistent/dir/a.png") && stderr.contains("/nonexistent/dir"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty(), "{out:?}");
    assert!(
        started.elapsed().as_secs_f64() < 1.0,
        "{:?}",
        started.elapsed()
    );
    for args in [
        vec!["sweep", "--json", "/nonexistent/dir/a.json"],
        vec!["front", "--plot-trajectories", "/nonexistent/dir/a.svg"],
        vec!["bench", "--out", "/nonexistent/dir/a.md"],
    ] {
        let out = uavmilp(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains(args[1]) && stderr.contains(args[2]),
            "{stderr}"
        );
    }
}

#[test]
fn two_outputs_on_one_file_are_refused_before_solving() {
    let dir = scratch("same-file");
    std::fs::write(dir.join("real.json"), "old").unwrap();
    std::os::unix::fs::symlink("real.json", dir.join("link.json")).unwrap();
    let cases: Vec<Vec<&str>> = vec![
        vec!["solve", "--json", "y.out", "--csv", "y.out"],
        vec!["solve", "--json", "./a.json", "--csv", "a.json"],
        vec!["solve", "--csv", "t.csv", "--export", "./t.csv"],
        vec!["solve", "--json", "link.json", "--csv", "real.json"],
        vec![
            "solve",
            "--plot",
            "p.svg",
            "--export",
            "m.csv",
            "--csv",
            "sub/../p.svg",
        ],
        vec!["sweep", "--plot", "s.svg", "--json", "./s.svg"],
        vec!["front", "--plot", "f.svg", "--plot-trajectories", "./f.svg"],
        vec!["front", "--json", "f.svg", "--plot", "f.svg"],
        vec!["bench", "--out", "b.md", "--json", "./b.md"],
    ];
    std::fs::create_dir(dir.join("sub")).unwrap();
    for args in cases {
        let out = command().args(&args).current_dir(&*dir).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("already an output of this run"),
            "{args:?}: {stderr}"
        );
        assert!(out.stdout.is_empty(), "{args:?}: {out:?}");
        assert_eq!(
            names_in(&dir),
            vec!["link.json", "real.json", "sub"],
            "{args:?}"
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("real.json")).unwrap(),
            "old"
        );
    }
}

#[test]
fn writes_go_through_a_symbolic_link() {
    let dir = scratch("through-link");
    std::fs::create_dir(dir.join("real")).unwrap();
    std::fs::write(dir.join("real/report.json"), "stale").unwrap();
    std::os::unix::fs::symlink("real/report.json", dir.join("link.json")).unwrap();
    let out = command()
        .args(["solve", "--quiet", "--json", "link.json"])
        .current_dir(&*dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let link = std::fs::symlink_metadata(dir.join("link.json")).unwrap();
    assert!(link.file_type().is_symlink(), "the link became a file");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("real/report.json")).unwrap())
            .expect("the link's target holds the new report");
    assert_eq!(report["status"], "optimal");
    assert_eq!(names_in(&dir.join("real")), vec!["report.json"]);
}

#[test]
fn a_dash_is_standard_output_for_json_and_csv_only() {
    let dir = scratch("dash");
    let out = command()
        .args(["solve", "--json", "-"])
        .current_dir(&*dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let report: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("stdout holds the JSON report alone");
    assert_eq!(report["status"], "optimal");
    // The summary for people went to stderr.
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("verifier"),
        "{out:?}"
    );
    let out = command()
        .args(["solve", "--quiet", "--csv", "-"])
        .current_dir(&*dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert!(
        String::from_utf8_lossy(&out.stdout).starts_with("t,time_s,"),
        "{out:?}"
    );
    assert!(names_in(&dir).is_empty(), "no file named `-`");
    for (args, words) in [
        (
            vec!["--json", "-", "--csv", "-"],
            "already an output of this run",
        ),
        (
            vec!["--plot", "-"],
            "standard output is only for --json and --csv",
        ),
        (vec!["--export", "-"], "--export -"),
        (vec!["--write-lp", "-"], "--write-lp -"),
    ] {
        let out = command()
            .arg("solve")
            .args(&args)
            .current_dir(&*dir)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(words), "{args:?}: {stderr}");
        assert!(names_in(&dir).is_empty());
    }
}

/// Runs `args` with stdout a pipe whose reader has gone before the program prints.
fn with_closed_stdout(args: &[&str]) -> std::process::Output {
    let mut child = command()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

#[test]
fn a_closed_pipe_ends_the_run_quietly_with_its_own_exit_code() {
    for (args, code) in [
        (vec!["check", "scenarios/paper-fig6.toml"], 0),
        (vec!["solve", "--json", "-"], 0),
        (
            vec![
                "solve",
                "--time-limit",
                "1e-9",
                "--formulation",
                "canonical",
            ],
            1,
        ),
    ] {
        let out = with_closed_stdout(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_eq!(out.status.code(), Some(code), "{args:?}: {stderr}");
    }
}

#[test]
fn a_failed_print_or_write_after_solving_exits_1() {
    // /dev/full takes no byte: the summary or the report cannot be written, after the solve.
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = command().arg("solve").stdout(full).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("cannot print") && !stderr.contains("panicked"),
        "{stderr}"
    );
    let out = uavmilp(&["solve", "--quiet", "--json", "/dev/full"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("/dev/full: cannot write"), "{stderr}");
}

#[test]
fn option_values_out_of_range_are_refused_before_solving() {
    for (args, words) in [
        (
            vec!["solve", "--write-lp", "x.mps"],
            "expected a file name ending in .lp",
        ),
        (
            vec!["solve", "--threads", "0"],
            "--threads 0: expected at least 1",
        ),
        (
            vec!["bench", "--repeats", "0"],
            "--repeats 0: expected at least 1",
        ),
        (
            vec!["front", "--points", "1000000"],
            "--points 1000000: expected at most 100",
        ),
        (
            vec!["solve", "--time-limit", "-1"],
            "--time-limit -1: expected a positive number of seconds",
        ),
        (
            vec!["bench", "--time-limit", "-1"],
            "--time-limit -1: expected a positive number of seconds",
        ),
        (
            vec!["sweep", "--gap", "-0.1"],
            "--gap -0.1: expected a number in [0, 1)",
        ),
        (vec!["solve", "--mu-risk", "-5"], "--mu-risk -5: expected"),
        (
            vec!["risk-map", "--out", "maps", "--format", "jpg"],
            "--format jpg: expected svg or png",
        ),
        (
            vec!["risk-map", "--out", "/dev/null/maps"],
            "/dev/null is not a folder",
        ),
    ] {
        let dir = scratch("ranges");
        let out = command().args(&args).current_dir(&*dir).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(words), "{args:?}: {stderr}");
        assert!(!stderr.contains("'-- -1'"), "{stderr}");
        assert!(
            out.stdout.is_empty() && names_in(&dir).is_empty(),
            "{args:?}: {out:?}"
        );
    }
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
