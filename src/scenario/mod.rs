//! Scenario files: what the user writes, in the paper's units (km, km/h, m/s², s).
//!
//! Reading is two stages: [`Scenario::from_toml_str`] parses the TOML (unknown fields are
//! errors, with the nearest known name suggested) and then [`validate()`] checks every
//! invariant before any model is built. Accessors such as [`Vehicle::v_max_kms`] convert
//! to the internal units, km and s. With a [`Geo`] table, points may also be given in
//! latitude and longitude (`start_latlon_deg` for `start_km` and so on, see `latlon.rs`);
//! they are converted to km before the scenario is read.

mod detection;
mod latlon;
mod parse;
mod polygon;
mod terrain;
mod validate;
mod zone_files;
mod zone_input;

pub use crate::geo::Geo;
pub use detection::{Detection, LoadedTables, RadarModel, RadarModelKind};
pub use parse::ScenarioError;
pub use polygon::{ConvexPiece, HalfPlane, PIECE_OVERLAP_KM, PolygonZone, REGION_OUTSIDE_PAD_KM};
pub use terrain::{AltitudeMode, DEFAULT_MAST_M, TerrainSettings, step_reach_km};
pub(crate) use validate::receding as validate_receding;
pub use validate::{MAX_CELLS_PER_AXIS, MAX_HORIZON_STEPS};

use serde::{Deserialize, Serialize};

/// Checks every invariant of a parsed scenario, its radars' detection models last; the first
/// failure is returned.
pub fn validate(s: &Scenario) -> Result<(), validate::Issue> {
    validate::checks(s)?;
    polygon::checks(s)?;
    terrain::checks(s)?;
    detection::validate(s)
}

/// The built-in scenario of the paper's Figure 6, as reconstructed in docs/model.md.
pub const PAPER_FIG6_TOML: &str = include_str!("../../scenarios/paper-fig6.toml");

/// A whole planning problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free-form name shown in reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Vehicle limits and radar cross-section shape.
    pub vehicle: Vehicle,
    /// Time discretisation.
    pub time: Time,
    /// Start, target and waypoints.
    pub mission: Mission,
    /// The planning region every position stays in before arrival.
    pub region: Region,
    /// Rectangular obstacles (open rectangles: touching the boundary is allowed).
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Polygonal no-fly zones (open: touching the boundary is allowed), written in a file as
    /// `[[obstacles]]` entries with `polygon_km` or `polygon_latlon_deg` (`polygon.rs`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub polygons: Vec<PolygonZone>,
    /// Ground radars; their detection risks add.
    #[serde(default)]
    pub radars: Vec<Radar>,
    /// The vehicle's radar signature and each radar's detection model (default: the
    /// paper's ellipsoid D for every radar).
    #[serde(default)]
    pub detection: Detection,
    /// How the detection risk is linearised.
    #[serde(default)]
    pub risk: Risk,
    /// Objective weights and optional exposure budget.
    #[serde(default)]
    pub objective: Objective,
    /// Solver settings.
    #[serde(default)]
    pub solver: SolverSettings,
    /// Formulation options.
    #[serde(default)]
    pub model: ModelOptions,
    /// Where the local frame sits on the Earth (needed by the map and autopilot exports).
    #[serde(default)]
    pub geo: Option<Geo>,
    /// Plan by receding horizon instead of one MILP (`crate::receding`); `time.horizon_steps`
    /// is then the mission's overall step limit.
    #[serde(default)]
    pub receding: Option<RecedingSettings>,
    /// Terrain: a DEM, line-of-sight masking and terrain following (`terrain.rs`,
    /// docs/terrain.md); flat ground without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terrain: Option<TerrainSettings>,
}

/// The `[receding]` table: receding-horizon planning (`crate::receding`, issue #6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecedingSettings {
    /// Steps H of each MILP.
    pub horizon_steps: u32,
    /// Steps E of each plan flown before re-planning (1 ≤ E ≤ H).
    pub execute_steps: u32,
    /// Terminal cost from the visibility-graph cost-to-go (true, the default) or the
    /// straight-line time to the target only (false).
    #[serde(default = "yes")]
    pub cost_to_go: bool,
}

fn yes() -> bool {
    true
}

/// Vehicle limits (Eqn 2) and the ellipsoid's axis ratio (Eqn 9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Largest speed |v_max| in km/h.
    pub v_max_kmh: f64,
    /// Largest acceleration |u_max| in m/s².
    pub u_max_ms2: f64,
    /// Sides N of the polygon that approximates the speed and acceleration circles.
    pub polygon_sides: u32,
    /// Flight altitude in km above the radars' ground level (0 km elevation).
    pub altitude_km: f64,
    /// Ellipsoid axis ratio b/a: nose-on cross-section over broadside cross-section.
    pub rcs_axis_ratio: f64,
    /// Which N-gon stands for the speed and acceleration circles: circumscribed (the paper's,
    /// the default; a plan may exceed v_max and u_max by up to 1/cos(π/N) − 1 at a corner)
    /// or inscribed (corners on the circle: a plan never exceeds them).
    #[serde(default)]
    pub limit_polygon: LimitPolygon,
    /// How the altitude is set: `"fixed"` (`altitude_km`, the default), `"agl"` (terrain
    /// following at `terrain.clearance_m`, needs `[terrain]`) or `"layers"` (one of
    /// `altitude_layers_m` per step, chosen by the MILP, needs `[terrain]`).
    #[serde(default, skip_serializing_if = "is_fixed")]
    pub altitude_mode: AltitudeMode,
    /// With `altitude_mode = "layers"`: the altitudes the vehicle may fly at, m above mean
    /// sea level, strictly increasing (`terrain.rs`, docs/terrain.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub altitude_layers_m: Option<Vec<f64>>,
    /// With `"layers"`: the largest climb rate, m/s (one layer up per step must fit in it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub climb_rate_ms: Option<f64>,
    /// With `"layers"`: the largest descent rate, m/s (one layer down per step must fit in it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub descent_rate_ms: Option<f64>,
}

fn is_fixed(m: &AltitudeMode) -> bool {
    *m == AltitudeMode::Fixed
}

/// The N-gon of the speed and acceleration limits (docs/model.md, "Limits").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LimitPolygon {
    /// Sides tangent to the circle (apothem v_max), as the paper: corners reach
    /// v_max / cos(π/N).
    #[default]
    Circumscribed,
    /// Corners on the circle (apothem v_max·cos(π/N)): every point within v_max; for a
    /// plan meant to be flown.
    Inscribed,
}

/// Time discretisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// Step length Δt in seconds.
    pub dt_s: f64,
    /// Number of steps T.
    pub horizon_steps: u32,
}

/// Start, target and ordered waypoints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mission {
    /// Start position (x, y) in km.
    #[serde(deserialize_with = "pair")]
    pub start_km: [f64; 2],
    /// Start velocity (vx, vy) in km/h.
    #[serde(default)]
    #[serde(deserialize_with = "pair")]
    pub start_velocity_kmh: [f64; 2],
    /// Target position (x, y) in km.
    #[serde(deserialize_with = "pair")]
    pub target_km: [f64; 2],
    /// Arrival tolerance in km, per axis (|x − x_f| ≤ tol and |y − y_f| ≤ tol).
    #[serde(default)]
    pub target_tolerance_km: f64,
    /// Waypoints to visit in order before arrival.
    #[serde(default)]
    pub waypoints: Vec<Waypoint>,
}

/// One waypoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Position (x, y) in km.
    #[serde(deserialize_with = "pair")]
    pub position_km: [f64; 2],
    /// Visit tolerance in km, per axis.
    #[serde(default)]
    pub tolerance_km: f64,
}

/// Planning region: a box, or a simple polygon (convex or not) whose bounding box `x_km` × `y_km` is
/// (`polygon.rs`; a file gives `polygon_km` or `polygon_latlon_deg` instead of the box).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// [x_min, x_max] in km.
    #[serde(deserialize_with = "pair")]
    pub x_km: [f64; 2],
    /// [y_min, y_max] in km.
    #[serde(deserialize_with = "pair")]
    pub y_km: [f64; 2],
    /// A simple polygon (x, y) in km, convex or not, the positions stay in, either
    /// orientation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polygon_km: Option<Vec<[f64; 2]>>,
}

/// Axis-aligned rectangular obstacle (Eqn 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// [x_min, x_max] in km.
    #[serde(deserialize_with = "pair")]
    pub x_km: [f64; 2],
    /// [y_min, y_max] in km.
    #[serde(deserialize_with = "pair")]
    pub y_km: [f64; 2],
}

impl Obstacle {
    /// True when (x, y) lies in the open rectangle, by more than `margin_km` on every side.
    pub fn contains_strictly(&self, x: f64, y: f64, margin_km: f64) -> bool {
        x > self.x_km[0] + margin_km
            && x < self.x_km[1] - margin_km
            && y > self.y_km[0] + margin_km
            && y < self.y_km[1] - margin_km
    }
}

/// A ground radar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Radar {
    /// Ground position (x, y) in km.
    #[serde(deserialize_with = "pair")]
    pub position_km: [f64; 2],
    /// Scale σ of D (π·a folded in).
    #[serde(default = "one")]
    pub sigma: f64,
    /// Ground elevation of the radar in km; the vehicle flies `altitude_km − elevation_km` above it.
    #[serde(default)]
    pub elevation_km: f64,
    /// With `[terrain]`: antenna height above the DEM at the radar, m (default
    /// [`DEFAULT_MAST_M`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mast_m: Option<f64>,
}

fn one() -> f64 {
    1.0
}

/// Exactly five `[x, y, heading_deg]` triples, rejecting any other shape.
fn five_points<'de, D>(deserializer: D) -> Result<Option<[[f64; 3]; 5]>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    let rows: Vec<Vec<f64>> = Vec::deserialize(deserializer)?;
    let wrong = |n: usize, what: &str| serde::de::Error::invalid_length(n, &what);
    let n = rows.len();
    let triples = rows
        .into_iter()
        .map(|r| {
            let k = r.len();
            <[f64; 3]>::try_from(r).map_err(|_| wrong(k, "[x, y, heading_deg]"))
        })
        .collect::<Result<Vec<_>, D::Error>>()?;
    <[[f64; 3]; 5]>::try_from(triples)
        .map(Some)
        .map_err(|_| wrong(n, "five [x, y, heading_deg] points"))
}

/// A two-element array such as `[x, y]`, rejecting any other length (serde's fixed-size
/// arrays would silently drop extra elements in TOML).
fn pair<'de, D, T>(deserializer: D) -> Result<[T; 2], D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    let items: Vec<T> = Vec::deserialize(deserializer)?;
    let n = items.len();
    <[T; 2]>::try_from(items)
        .map_err(|_| serde::de::Error::invalid_length(n, &"an array of exactly 2 numbers"))
}

/// Which plane fit per cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FitKind {
    /// Canonical: least squares over 3×3 positions × 8 headings at v_max.
    #[default]
    LeastSquares,
    /// The paper's five-point interpolation.
    FivePoint,
    /// Least squares on the worst heading, shifted up by its worst under-estimate over a
    /// dense sample plus a bound between samples: never below the exact function on the
    /// cell, at any feasible velocity (`risk::conservative`). Changes the problem on purpose.
    Conservative,
    /// The plane below the best heading's envelope with the largest mean, lowered by a proven
    /// lower bound of the exact function minus the plane over the cell: never above the exact function, so the MILP is
    /// a relaxation and its bound a lower bound on the exact-risk optimum
    /// (`risk::optimistic`). Not with tabulated RCS or P_D.
    Optimistic,
}

impl std::fmt::Display for FitKind {
    /// The name a scenario file writes (`fit = "least-squares"`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FitKind::LeastSquares => "least-squares",
            FitKind::FivePoint => "five-point",
            FitKind::Conservative => "conservative",
            FitKind::Optimistic => "optimistic",
        })
    }
}

/// Piecewise-linear approximation of D (Eqn 11).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Risk {
    /// Uniform cells [nx, ny] over the region (ignored where breakpoints are given).
    #[serde(default = "default_cells")]
    #[serde(deserialize_with = "pair")]
    pub cells: [u32; 2],
    /// Explicit x breakpoints in km, strictly increasing, covering the region.
    #[serde(default)]
    pub x_breaks_km: Option<Vec<f64>>,
    /// Explicit y breakpoints in km, strictly increasing, covering the region.
    #[serde(default)]
    pub y_breaks_km: Option<Vec<f64>>,
    /// Plane fit per cell.
    #[serde(default)]
    pub fit: FitKind,
    /// Speed of the five-point fit's sample points in km/h (default: v_max).
    #[serde(default)]
    pub five_point_speed_kmh: Option<f64>,
    /// The five-point fit's sample points as [x, y, heading_deg], x and y in the cell's unit
    /// square (default: `risk::fit::FIVE_POINTS`).
    #[serde(default, deserialize_with = "five_points")]
    pub five_points: Option<[[f64; 3]; 5]>,
    /// Heading-aware option: K heading sectors chosen by binaries, one plane per (cell,
    /// sector) (`model/heading.rs`); with the least-squares fit only. Changes the problem on
    /// purpose: D_L can then follow the aspect angle.
    #[serde(default)]
    pub heading_sectors: Option<u32>,
    /// The optimistic fit's radial bound (`risk/radial.rs`): K wedges of bearing round the
    /// scenario's one radar, chosen by binaries per step, on which the exposure follows the
    /// best-heading risk across the radial direction. With `risk.fit = "optimistic"` (and so
    /// in every certificate round); one radar, no terrain, no altitude layers.
    #[serde(default)]
    pub radial_wedges: Option<u32>,
}

fn default_cells() -> [u32; 2] {
    [8, 8]
}

impl Default for Risk {
    fn default() -> Self {
        Risk {
            cells: default_cells(),
            x_breaks_km: None,
            y_breaks_km: None,
            fit: FitKind::default(),
            five_point_speed_kmh: None,
            five_points: None,
            heading_sectors: None,
            radial_wedges: None,
        }
    }
}

/// Objective weights (Eqn 6) and the optional exposure budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// μ1, per second of flight.
    #[serde(default = "one")]
    pub mu_time: f64,
    /// μ2, per unit of exposure (D × seconds).
    #[serde(default)]
    pub mu_risk: f64,
    /// Hard cap on the linearised exposure Σ e_t (D × seconds).
    #[serde(default)]
    pub exposure_budget: Option<f64>,
    /// Largest accepted probability of being detected on the mission, in (0, 1); needs P_D
    /// models. Becomes the budget Σ_t g_t ≤ −ln(1 − p) on the linearised g = −ln(1 − p_t).
    #[serde(default)]
    pub detection_probability_max: Option<f64>,
    /// Which planes the cap (`exposure_budget`, `detection_probability_max`) is enforced on.
    #[serde(default)]
    pub cap_on: CapOn,
}

/// Which planes a stated cap is enforced on (`objective.cap_on`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CapOn {
    /// The budget row sums a second exposure per step from the conservative planes
    /// (`risk::conservative`, never below the exact risk at any heading and speed), while the
    /// objective keeps the scenario's fit: the linearised cap implies the true cap, and the
    /// verifier fails a plan whose exact figure is above it.
    #[default]
    Guaranteed,
    /// The budget row sums the scenario's fit, which may under-rate the risk: the plan may
    /// break the cap in truth (the verifier then warns instead of failing).
    Fit,
}

impl CapOn {
    /// The word used in summaries and JSON.
    pub fn word(self) -> &'static str {
        match self {
            CapOn::Guaranteed => "guaranteed",
            CapOn::Fit => "fit",
        }
    }
}

impl Objective {
    /// J = μ1·t_arrival + μ2·exposure (Eqn 6), with the exposure in D·s on whichever risk
    /// the caller measures it (the fitted planes or the exact risk).
    pub fn j(&self, arrival_time_s: f64, exposure_ds: f64) -> f64 {
        self.mu_time * arrival_time_s + self.mu_risk * exposure_ds
    }
}

impl Default for Objective {
    fn default() -> Self {
        Objective {
            mu_time: 1.0,
            mu_risk: 0.0,
            exposure_budget: None,
            detection_probability_max: None,
            cap_on: CapOn::default(),
        }
    }
}

/// Solver settings a scenario may carry; the command line overrides them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSettings {
    /// Wall-clock limit in seconds.
    #[serde(default = "default_time_limit")]
    pub time_limit_s: f64,
    /// Relative MIP gap at which the solve counts as optimal.
    #[serde(default = "default_gap")]
    pub mip_rel_gap: f64,
}

fn default_time_limit() -> f64 {
    120.0
}

fn default_gap() -> f64 {
    1e-6
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            time_limit_s: default_time_limit(),
            mip_rel_gap: default_gap(),
        }
    }
}

/// How the model is encoded; every choice is an exact reformulation of docs/model.md.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Formulation {
    /// One MILP per arrival step in increasing order, each strengthened by reachability
    /// pruning, stopped by a bound: the fastest exact encoding (the default).
    #[default]
    Decomposed,
    /// The canonical model of docs/model.md as one MILP over the whole horizon, literally.
    Canonical,
    /// The canonical model with the cells encoded as the paper writes Eqn 11: variables
    /// scaled to [0, 1] and McCormick products W = V·δ (the baseline for comparisons).
    Paper,
}

/// Formulation options: the encoding (exact) and the options that change the problem on
/// purpose (all off in the canonical model).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelOptions {
    /// The encoding of the model.
    #[serde(default)]
    pub formulation: Formulation,
    /// Consecutive steps share the obstacle side binary, so every segment between samples
    /// stays out of the obstacles, not only the samples (Richards & Turnbull 2013).
    #[serde(default)]
    pub interstep_avoidance: bool,
    /// Every obstacle (rectangle or polygon zone) grown by this much, m (default 0): the
    /// trajectory keeps at least this distance from them (`polygon.rs`).
    #[serde(default)]
    pub obstacle_margin_m: f64,
}

impl Vehicle {
    /// v_max in km/s.
    pub fn v_max_kms(&self) -> f64 {
        self.v_max_kmh / 3600.0
    }

    /// u_max in km/s².
    pub fn u_max_kms2(&self) -> f64 {
        self.u_max_ms2 / 1000.0
    }

    /// The speed polygon's apothem (the limit along each face normal), km/s: v_max, or
    /// v_max·cos(π/N) with the inscribed polygon.
    pub fn speed_apothem_kms(&self) -> f64 {
        self.v_max_kms() * self.apothem_factor()
    }

    /// The acceleration polygon's apothem, km/s²: u_max, or u_max·cos(π/N) inscribed.
    pub fn accel_apothem_kms2(&self) -> f64 {
        self.u_max_kms2() * self.apothem_factor()
    }

    /// Apothem over the limit: 1 circumscribed, cos(π/N) inscribed.
    fn apothem_factor(&self) -> f64 {
        match self.limit_polygon {
            LimitPolygon::Circumscribed => 1.0,
            LimitPolygon::Inscribed => (std::f64::consts::PI / f64::from(self.polygon_sides)).cos(),
        }
    }

    /// The polygon's directions φ_n = 2πn/N, n = 1..N, as (cos φ_n, sin φ_n).
    pub fn polygon_directions(&self) -> Vec<(f64, f64)> {
        let n = self.polygon_sides;
        (1..=n)
            .map(|k| {
                let phi = 2.0 * std::f64::consts::PI * f64::from(k) / f64::from(n);
                (phi.cos(), phi.sin())
            })
            .collect()
    }

    /// The largest value of the component along direction `theta` (radians) over the N-gon of
    /// apothem `apothem`: the polygon's support function, reached at a vertex. The vertices
    /// lie between the face normals φ_n, at 2πn/N + π/N, at radius apothem / cos(π/N).
    fn polygon_support(&self, apothem: f64, theta: f64) -> f64 {
        let n = f64::from(self.polygon_sides);
        let radius = apothem / (std::f64::consts::PI / n).cos();
        (0..self.polygon_sides)
            .map(|k| {
                let vertex = std::f64::consts::TAU * (f64::from(k) + 0.5) / n;
                radius * (theta - vertex).cos()
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Per axis, [lo, hi] of a component inside the N-gon of apothem `apothem`.
    fn polygon_box(&self, apothem: f64) -> [[f64; 2]; 2] {
        use std::f64::consts::{FRAC_PI_2, PI};
        let h = |theta: f64| self.polygon_support(apothem, theta);
        [[-h(PI), h(0.0)], [-h(3.0 * FRAC_PI_2), h(FRAC_PI_2)]]
    }

    /// The largest component along direction `theta` (radians) of a velocity inside the
    /// speed polygon, km/s.
    pub fn velocity_support_kms(&self, theta: f64) -> f64 {
        self.polygon_support(self.speed_apothem_kms(), theta)
    }

    /// Per axis, [lo, hi] of a velocity component inside the speed polygon, km/s.
    pub fn velocity_box_kms(&self) -> [[f64; 2]; 2] {
        self.polygon_box(self.speed_apothem_kms())
    }

    /// The largest component along direction `theta` (radians) of an acceleration inside
    /// its polygon, km/s².
    pub fn control_support_kms2(&self, theta: f64) -> f64 {
        self.polygon_support(self.accel_apothem_kms2(), theta)
    }

    /// Per axis, [lo, hi] of an acceleration component inside its polygon, km/s².
    pub fn control_box_kms2(&self) -> [[f64; 2]; 2] {
        self.polygon_box(self.accel_apothem_kms2())
    }

    /// Largest value one velocity component can take inside the speed polygon, km/s:
    /// apothem / cos(π/N) (v_max / cos(π/N) circumscribed), reached at a vertex.
    pub fn v_component_bound_kms(&self) -> f64 {
        self.speed_apothem_kms() / (std::f64::consts::PI / f64::from(self.polygon_sides)).cos()
    }

    /// Largest value one acceleration component can take inside the polygon, km/s².
    pub fn u_component_bound_kms2(&self) -> f64 {
        self.accel_apothem_kms2() / (std::f64::consts::PI / f64::from(self.polygon_sides)).cos()
    }
}

impl Mission {
    /// Start velocity in km/s.
    pub fn start_velocity_kms(&self) -> [f64; 2] {
        [
            self.start_velocity_kmh[0] / 3600.0,
            self.start_velocity_kmh[1] / 3600.0,
        ]
    }
}

impl Scenario {
    /// The built-in `paper-fig6` scenario.
    pub fn paper_fig6() -> Scenario {
        Scenario::from_toml_str(PAPER_FIG6_TOML, "paper-fig6 (built-in)")
            .expect("the built-in scenario is valid")
    }

    /// Name for reports: the `name` field, or "unnamed".
    pub fn display_name(&self) -> &str {
        self.name.as_deref().unwrap_or("unnamed")
    }

    /// The risk cells' x breakpoints in km: explicit, or uniform over the region.
    pub fn x_breaks_km(&self) -> Vec<f64> {
        self.risk
            .x_breaks_km
            .clone()
            .unwrap_or_else(|| uniform_breaks(self.region.x_km, self.risk.cells[0]))
    }

    /// The risk cells' y breakpoints in km: explicit, or uniform over the region.
    pub fn y_breaks_km(&self) -> Vec<f64> {
        self.risk
            .y_breaks_km
            .clone()
            .unwrap_or_else(|| uniform_breaks(self.region.y_km, self.risk.cells[1]))
    }
}

fn uniform_breaks(range: [f64; 2], cells: u32) -> Vec<f64> {
    let n = cells.max(1);
    (0..=n)
        .map(|i| range[0] + (range[1] - range[0]) * f64::from(i) / f64::from(n))
        .collect()
}
