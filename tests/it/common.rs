//! What the integration tests share: small scenarios written out in full so that each case
//! can be solved by hand, running the `uavmilp` binary, and scratch folders.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use uavmilp::{PlanOptions, Report, Scenario, plan};

/// The `uavmilp` binary of this build, ready for arguments.
pub fn command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_uavmilp"))
}

/// Runs the `uavmilp` binary with `args` and waits for it.
pub fn uavmilp<S: AsRef<OsStr>>(args: &[S]) -> Output {
    command().args(args).output().expect("the binary runs")
}

/// A fresh empty folder for one test, removed when the value is dropped (test passed or not).
pub struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

/// A fresh scratch folder named after `name`; a counter keeps folders of the tests of this
/// binary apart (they run in parallel in one process).
pub fn scratch(name: &str) -> Scratch {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("uavmilp-{}-{n}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch folder can be made");
    Scratch(dir)
}

/// The names of the entries of `dir`, sorted.
pub fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("readable")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A scenario with no obstacle and no radar: start (0, 0) at rest, target (`target_x`, 0),
/// v_max = 72 km/h (20 m/s), u_max = 2 m/s², Δt = 5 s, N = 8, region x ∈ [−1, 3], y ∈ [−2, 2].
pub fn straight_line(target_x_km: f64, horizon: u32) -> String {
    format!(
        r#"
name = "straight-line"
[vehicle]
v_max_kmh = 72.0
u_max_ms2 = 2.0
polygon_sides = 8
altitude_km = 1.0
rcs_axis_ratio = 0.5
[time]
dt_s = 5.0
horizon_steps = {horizon}
[mission]
start_km = [0.0, 0.0]
target_km = [{target_x_km}, 0.0]
[region]
x_km = [-1.0, 3.0]
y_km = [-2.0, 2.0]
[risk]
cells = [1, 1]
"#
    )
}

/// Start (0, 0), target (4, 0), a wall x ∈ [1.5, 2.5], y ∈ [−2, 2] in between, region
/// y ∈ [−3, 3]: the route must go round an end of the wall.
pub fn wall(horizon: u32, interstep: bool) -> String {
    format!(
        r#"
name = "wall"
[vehicle]
v_max_kmh = 144.0
u_max_ms2 = 2.0
polygon_sides = 8
altitude_km = 1.0
rcs_axis_ratio = 0.5
[time]
dt_s = 10.0
horizon_steps = {horizon}
[mission]
start_km = [0.0, 0.0]
target_km = [4.0, 0.0]
[region]
x_km = [-0.5, 4.5]
y_km = [-3.0, 3.0]
[[obstacles]]
x_km = [1.5, 2.5]
y_km = [-2.0, 2.0]
[risk]
cells = [1, 1]
[model]
interstep_avoidance = {interstep}
"#
    )
}

/// One radar at (1, 0) under a 1 km flight, a small grid of cells, a waypoint.
pub fn radar_with_waypoint(mu_risk: f64, budget: Option<f64>) -> String {
    let budget = budget.map_or(String::new(), |b| format!("exposure_budget = {b:e}"));
    format!(
        r#"
name = "radar-waypoint"
[vehicle]
v_max_kmh = 144.0
u_max_ms2 = 2.0
polygon_sides = 8
altitude_km = 1.0
rcs_axis_ratio = 0.5
[time]
dt_s = 10.0
horizon_steps = 12
[mission]
start_km = [0.0, 0.0]
target_km = [2.0, 0.0]
[[mission.waypoints]]
position_km = [1.0, 1.0]
tolerance_km = 0.05
[region]
x_km = [-0.5, 2.5]
y_km = [-1.5, 1.5]
[[radars]]
position_km = [1.0, -0.5]
[risk]
cells = [3, 3]
[objective]
mu_time = 1.0
mu_risk = {mu_risk}
{budget}
"#
    )
}

/// Parses a scenario that must be valid.
pub fn scenario(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "test").expect("test scenario is valid")
}

/// Plans with one thread and a generous limit.
pub fn solve(s: &Scenario) -> Report {
    let options = PlanOptions {
        time_limit_s: Some(120.0),
        ..PlanOptions::default()
    };
    plan(s, &options).expect("planning runs")
}
