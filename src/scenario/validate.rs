//! One check per invariant, run before any model is built. The first failing check is
//! reported with the field's dotted path, the value as given and what was expected.

use super::Scenario;

/// Largest coordinate magnitude accepted, km: beyond it the MILP's numbers lose meaning.
pub const MAX_COORDINATE_KM: f64 = 1.0e5;

/// Highest flight altitude accepted, km: above every aircraft's ceiling (high-altitude UAVs
/// fly near 20 km).
pub const MAX_ALTITUDE_KM: f64 = 30.0;
/// Largest speed accepted, km/h.
pub const MAX_SPEED_KMH: f64 = 1.0e5;
/// Largest acceleration accepted, m/s².
pub const MAX_ACCELERATION_MS2: f64 = 1.0e4;
/// Largest horizon accepted, steps: the model grows linearly in it and becomes unsolvable long before.
pub const MAX_HORIZON_STEPS: u32 = 2000;
/// Largest number of risk cells per axis.
pub const MAX_CELLS_PER_AXIS: u32 = 200;
/// Largest polygon side count.
pub const MAX_POLYGON_SIDES: u32 = 360;

/// One failed check.
#[derive(Debug, Clone, PartialEq)]
pub struct Issue {
    /// Dotted path of the field.
    pub field: String,
    /// The value as given.
    pub value: String,
    /// What would have been accepted.
    pub expected: String,
}

type Check = Result<(), Issue>;

fn issue(field: impl Into<String>, value: impl std::fmt::Debug, expected: &str) -> Issue {
    Issue {
        field: field.into(),
        value: format!("{value:?}"),
        expected: expected.to_string(),
    }
}

fn positive(field: &str, v: f64, max: f64) -> Check {
    if !v.is_finite() {
        return Err(issue(field, v, "a finite number"));
    }
    if v <= 0.0 {
        return Err(issue(field, v, "a positive number"));
    }
    if v > max {
        return Err(issue(field, v, &format!("at most {max:e}")));
    }
    Ok(())
}

fn non_negative(field: &str, v: f64, max: f64) -> Check {
    if !v.is_finite() {
        return Err(issue(field, v, "a finite number"));
    }
    if v < 0.0 {
        return Err(issue(field, v, "a number ≥ 0"));
    }
    if v > max {
        return Err(issue(field, v, &format!("at most {max:e}")));
    }
    Ok(())
}

fn point(field: &str, p: [f64; 2]) -> Check {
    if p.iter().any(|c| !c.is_finite()) {
        return Err(issue(field, p, "finite coordinates [x, y] in km"));
    }
    if p.iter().any(|c| c.abs() > MAX_COORDINATE_KM) {
        return Err(issue(
            field,
            p,
            &format!("coordinates within ±{MAX_COORDINATE_KM:e} km"),
        ));
    }
    Ok(())
}

/// Narrowest obstacle the model resolves, km (1 cm): a hundred times the solver's row
/// tolerance (1e-7 km) and ten times the verifier's position tolerance (1e-6 km), so that
/// neither can let a sample through a thinner one.
pub const MIN_FEATURE_KM: f64 = 1.0e-5;

fn wide_enough(field: &str, r: [f64; 2]) -> Check {
    let width = r[1] - r[0];
    if width < MIN_FEATURE_KM {
        return Err(issue(
            field,
            r,
            &format!(
                "an obstacle at least {MIN_FEATURE_KM:e} km (1 cm) wide, the finest the solver's \
                 tolerances resolve; this one is {width:e} km wide"
            ),
        ));
    }
    Ok(())
}

fn range(field: &str, r: [f64; 2]) -> Check {
    if r.iter().any(|c| !c.is_finite()) {
        return Err(issue(field, r, "a finite range [min, max] in km"));
    }
    if r.iter().any(|c| c.abs() > MAX_COORDINATE_KM) {
        return Err(issue(
            field,
            r,
            &format!("a range within ±{MAX_COORDINATE_KM:e} km"),
        ));
    }
    if r[0] >= r[1] {
        return Err(issue(
            field,
            r,
            "a non-empty range [min, max] with min < max",
        ));
    }
    Ok(())
}

fn breakpoints(field: &str, breaks: &[f64], covers: [f64; 2]) -> Check {
    if breaks.len() < 2 {
        return Err(issue(field, breaks, "at least two breakpoints"));
    }
    if breaks.iter().any(|b| !b.is_finite()) {
        return Err(issue(field, breaks, "finite breakpoints in km"));
    }
    if breaks.iter().any(|b| b.abs() > MAX_COORDINATE_KM) {
        return Err(issue(
            field,
            breaks,
            &format!("breakpoints within ±{MAX_COORDINATE_KM:e} km"),
        ));
    }
    if breaks.windows(2).any(|w| w[0] >= w[1]) {
        return Err(issue(field, breaks, "strictly increasing breakpoints"));
    }
    if breaks.len() as u32 > MAX_CELLS_PER_AXIS + 1 {
        return Err(issue(
            field,
            breaks.len(),
            &format!("at most {} breakpoints", MAX_CELLS_PER_AXIS + 1),
        ));
    }
    let (first, last) = (breaks[0], breaks[breaks.len() - 1]);
    if first > covers[0] || last < covers[1] {
        return Err(issue(
            field,
            breaks,
            &format!(
                "breakpoints covering the region [{}, {}] (first ≤ {}, last ≥ {})",
                covers[0], covers[1], covers[0], covers[1]
            ),
        ));
    }
    Ok(())
}

fn in_region(s: &Scenario, field: &str, p: [f64; 2]) -> Check {
    let r = &s.region;
    if p[0] < r.x_km[0] || p[0] > r.x_km[1] || p[1] < r.y_km[0] || p[1] > r.y_km[1] {
        return Err(issue(
            field,
            p,
            &format!(
                "a point inside the region x ∈ [{}, {}], y ∈ [{}, {}] km",
                r.x_km[0], r.x_km[1], r.y_km[0], r.y_km[1]
            ),
        ));
    }
    for (k, o) in s.obstacles.iter().enumerate() {
        if o.contains_strictly(p[0], p[1], 0.0) {
            return Err(issue(
                field,
                p,
                &format!(
                    "a point outside obstacles[{k}] (x ∈ [{}, {}], y ∈ [{}, {}] km); its boundary is allowed",
                    o.x_km[0], o.x_km[1], o.y_km[0], o.y_km[1]
                ),
            ));
        }
    }
    Ok(())
}

/// Checks every invariant of a parsed scenario but its radars' detection models
/// (`detection.rs`, checked after these by [`super::validate()`]); the first failure is returned.
pub(super) fn checks(s: &Scenario) -> Result<(), Issue> {
    let v = &s.vehicle;
    positive("vehicle.v_max_kmh", v.v_max_kmh, MAX_SPEED_KMH)?;
    positive("vehicle.u_max_ms2", v.u_max_ms2, MAX_ACCELERATION_MS2)?;
    if v.polygon_sides < 3 || v.polygon_sides > MAX_POLYGON_SIDES {
        return Err(issue(
            "vehicle.polygon_sides",
            v.polygon_sides,
            &format!("an integer from 3 to {MAX_POLYGON_SIDES}"),
        ));
    }
    positive("vehicle.altitude_km", v.altitude_km, MAX_COORDINATE_KM)?;
    if v.altitude_km > MAX_ALTITUDE_KM {
        // Accepted before, it planned as if no radar were there (exposure ~1e-14 at 10 000 km).
        return Err(issue(
            "vehicle.altitude_km",
            v.altitude_km,
            &format!(
                "an altitude of at most {MAX_ALTITUDE_KM} km above the radars' ground (an \
                 aircraft in the atmosphere; is it in metres?)"
            ),
        ));
    }
    positive("vehicle.rcs_axis_ratio", v.rcs_axis_ratio, 1.0e3)?;

    positive("time.dt_s", s.time.dt_s, 1.0e6)?;
    if s.time.horizon_steps < 1 || s.time.horizon_steps > MAX_HORIZON_STEPS {
        return Err(issue(
            "time.horizon_steps",
            s.time.horizon_steps,
            &format!("an integer from 1 to {MAX_HORIZON_STEPS}"),
        ));
    }

    if let Some(r) = &s.receding {
        receding(r, s.mission.waypoints.len())?;
    }

    range("region.x_km", s.region.x_km)?;
    range("region.y_km", s.region.y_km)?;
    for (k, o) in s.obstacles.iter().enumerate() {
        range(&format!("obstacles[{k}].x_km"), o.x_km)?;
        range(&format!("obstacles[{k}].y_km"), o.y_km)?;
        wide_enough(&format!("obstacles[{k}].x_km"), o.x_km)?;
        wide_enough(&format!("obstacles[{k}].y_km"), o.y_km)?;
    }

    let m = &s.mission;
    point("mission.start_km", m.start_km)?;
    if m.start_velocity_kmh.iter().any(|c| !c.is_finite()) {
        return Err(issue(
            "mission.start_velocity_kmh",
            m.start_velocity_kmh,
            "finite components [vx, vy] in km/h",
        ));
    }
    point("mission.target_km", m.target_km)?;
    non_negative(
        "mission.target_tolerance_km",
        m.target_tolerance_km,
        MAX_COORDINATE_KM,
    )?;
    for (w, wp) in m.waypoints.iter().enumerate() {
        point(
            &format!("mission.waypoints[{w}].position_km"),
            wp.position_km,
        )?;
        non_negative(
            &format!("mission.waypoints[{w}].tolerance_km"),
            wp.tolerance_km,
            MAX_COORDINATE_KM,
        )?;
    }
    in_region(s, "mission.start_km", m.start_km)?;
    in_region(s, "mission.target_km", m.target_km)?;
    for (w, wp) in m.waypoints.iter().enumerate() {
        in_region(
            s,
            &format!("mission.waypoints[{w}].position_km"),
            wp.position_km,
        )?;
    }
    let [vx, vy] = m.start_velocity_kmh;
    // A relative slack of 1e-9 so that a start velocity exactly on the polygon is accepted.
    let slack = 1e-9 * v.v_max_kmh;
    if v.polygon_directions()
        .iter()
        .any(|(c, sn)| vx * c + vy * sn > v.speed_apothem_kms() * 3600.0 + slack)
    {
        return Err(issue(
            "mission.start_velocity_kmh",
            m.start_velocity_kmh,
            &format!(
                "a velocity inside the {}-gon ({}) of speed limit vehicle.v_max_kmh = {}",
                v.polygon_sides,
                match v.limit_polygon {
                    super::LimitPolygon::Circumscribed => "circumscribed",
                    super::LimitPolygon::Inscribed => "inscribed",
                },
                v.v_max_kmh
            ),
        ));
    }

    for (r, radar) in s.radars.iter().enumerate() {
        point(&format!("radars[{r}].position_km"), radar.position_km)?;
        positive(&format!("radars[{r}].sigma"), radar.sigma, 1.0e30)?;
        if !radar.elevation_km.is_finite() || radar.elevation_km.abs() > MAX_COORDINATE_KM {
            return Err(issue(
                format!("radars[{r}].elevation_km"),
                radar.elevation_km,
                &format!("a finite elevation within ±{MAX_COORDINATE_KM:e} km"),
            ));
        }
        let h = v.altitude_km - radar.elevation_km;
        if h <= 0.0 {
            return Err(issue(
                format!("radars[{r}].elevation_km"),
                radar.elevation_km,
                &format!(
                    "an elevation below vehicle.altitude_km = {} (the vehicle must fly above every radar)",
                    v.altitude_km
                ),
            ));
        }
    }

    let risk = &s.risk;
    for (axis, n) in ["x", "y"].iter().zip(risk.cells) {
        if !(1..=MAX_CELLS_PER_AXIS).contains(&n) {
            return Err(issue(
                "risk.cells",
                risk.cells,
                &format!("[nx, ny] with each from 1 to {MAX_CELLS_PER_AXIS} ({axis} is {n})"),
            ));
        }
    }
    if let Some(b) = &risk.x_breaks_km {
        breakpoints("risk.x_breaks_km", b, s.region.x_km)?;
    }
    if let Some(b) = &risk.y_breaks_km {
        breakpoints("risk.y_breaks_km", b, s.region.y_km)?;
    }
    if let Some(speed) = risk.five_point_speed_kmh {
        positive("risk.five_point_speed_kmh", speed, MAX_SPEED_KMH)?;
    }
    if let Some(points) = &risk.five_points {
        let inside = |p: &[f64; 3]| {
            p.iter().all(|v| v.is_finite())
                && (0.0..=1.0).contains(&p[0])
                && (0.0..=1.0).contains(&p[1])
        };
        if !points.iter().all(inside) {
            return Err(issue(
                "risk.five_points",
                points,
                "five [x, y, heading_deg] with finite values and x, y in [0, 1] (the cell's unit square)",
            ));
        }
        if !crate::risk::fit::five_points_are_independent(points) {
            return Err(issue(
                "risk.five_points",
                points,
                "five affinely independent points in (x, y, vx, vy): these leave the plane undetermined",
            ));
        }
    }

    let o = &s.objective;
    non_negative("objective.mu_time", o.mu_time, 1.0e12)?;
    non_negative("objective.mu_risk", o.mu_risk, 1.0e15)?;
    if let Some(b) = o.exposure_budget {
        non_negative("objective.exposure_budget", b, 1.0e12)?;
    }

    positive("solver.time_limit_s", s.solver.time_limit_s, 1.0e7)?;
    let gap = s.solver.mip_rel_gap;
    if !gap.is_finite() || !(0.0..1.0).contains(&gap) {
        return Err(issue("solver.mip_rel_gap", gap, "a number in [0, 1)"));
    }
    if let Some(g) = &s.geo {
        geo(s, g)?;
    }
    Ok(())
}

/// Largest |origin_alt_m| accepted, m.
pub const MAX_GEO_ALTITUDE_M: f64 = 1.0e5;

/// The `[geo]` origin and the extent it must place on the Earth (see [`crate::geo`]).
fn geo(s: &Scenario, g: &super::Geo) -> Check {
    geo_origin(g)?;
    geo_extent(s, g)
}

/// The `[geo]` origin's own fields.
pub(crate) fn geo_origin(g: &super::Geo) -> Check {
    if !g.origin_lat_deg.is_finite() {
        return Err(issue(
            "geo.origin_lat_deg",
            g.origin_lat_deg,
            "a finite latitude in degrees",
        ));
    }
    if !(-90.0..=90.0).contains(&g.origin_lat_deg) {
        return Err(issue(
            "geo.origin_lat_deg",
            g.origin_lat_deg,
            "a latitude in [-90, 90] degrees north",
        ));
    }
    if !g.origin_lon_deg.is_finite() {
        return Err(issue(
            "geo.origin_lon_deg",
            g.origin_lon_deg,
            "a finite longitude in degrees",
        ));
    }
    if !(-180.0..=180.0).contains(&g.origin_lon_deg) {
        return Err(issue(
            "geo.origin_lon_deg",
            g.origin_lon_deg,
            "a longitude in [-180, 180] degrees east",
        ));
    }
    if !g.origin_alt_m.is_finite() {
        return Err(issue(
            "geo.origin_alt_m",
            g.origin_alt_m,
            "a finite altitude in m above mean sea level",
        ));
    }
    if g.origin_alt_m.abs() > MAX_GEO_ALTITUDE_M {
        return Err(issue(
            "geo.origin_alt_m",
            g.origin_alt_m,
            &format!("an altitude within ±{MAX_GEO_ALTITUDE_M:e} m"),
        ));
    }
    Ok(())
}

/// Everything the exports draw lies near the origin, off the poles and the antimeridian.
fn geo_extent(s: &Scenario, g: &super::Geo) -> Check {
    let max_km = crate::geo::MAX_DISTANCE_KM;
    let near = |field: String, x: [f64; 2], y: [f64; 2]| -> Check {
        let far = corners(x, y)
            .iter()
            .map(|c| c[0].hypot(c[1]))
            .fold(0.0, f64::max);
        if far > max_km {
            return Err(issue(
                field,
                (x, y),
                &format!(
                    "everything within {max_km} km of the [geo] origin, where the tangent plane is accurate to metres (the farthest corner is {far:.1} km away)"
                ),
            ));
        }
        Ok(())
    };
    near("region".into(), s.region.x_km, s.region.y_km)?;
    for (k, o) in s.obstacles.iter().enumerate() {
        near(format!("obstacles[{k}]"), o.x_km, o.y_km)?;
    }
    for (r, radar) in s.radars.iter().enumerate() {
        let [x, y] = radar.position_km;
        near(format!("radars[{r}].position_km"), [x, x], [y, y])?;
    }
    let (bx, by) = (s.x_breaks_km(), s.y_breaks_km());
    let breaks_x = [bx[0], bx[bx.len() - 1]];
    let breaks_y = [by[0], by[by.len() - 1]];
    near("risk (the cells' breakpoints)".into(), breaks_x, breaks_y)?;

    // Everything the exports draw lies in this box; longitude extremes over a convex set
    // that misses the pole are at its corners (longitude is the angle round the pole's image).
    let mut ex = [
        s.region.x_km[0].min(breaks_x[0]),
        s.region.x_km[1].max(breaks_x[1]),
    ];
    let mut ey = [
        s.region.y_km[0].min(breaks_y[0]),
        s.region.y_km[1].max(breaks_y[1]),
    ];
    for (x, y) in s
        .obstacles
        .iter()
        .map(|o| (o.x_km, o.y_km))
        .chain(s.radars.iter().map(|r| {
            let [x, y] = r.position_km;
            ([x, x], [y, y])
        }))
    {
        ex = [ex[0].min(x[0]), ex[1].max(x[1])];
        ey = [ey[0].min(y[0]), ey[1].max(y[1])];
    }
    let frame = crate::geo::LocalFrame::new(g);
    if let Some(p) = frame.pole_km()
        && (ex[0]..=ex[1]).contains(&p[0])
        && (ey[0]..=ey[1]).contains(&p[1])
    {
        return Err(issue(
            "geo.origin_lat_deg",
            g.origin_lat_deg,
            &format!(
                "an origin whose map does not contain a pole (the pole is at ({:.3}, {:.3}) km, inside x ∈ [{}, {}], y ∈ [{}, {}] km)",
                p[0], p[1], ex[0], ex[1], ey[0], ey[1]
            ),
        ));
    }
    for c in corners(ex, ey) {
        let lon = g.origin_lon_deg
            + crate::geo::wrap_lon_deg(frame.to_geodetic(c).lon_deg, g.origin_lon_deg);
        if !(-180.0..=180.0).contains(&lon) {
            return Err(issue(
                "geo.origin_lon_deg",
                g.origin_lon_deg,
                &format!(
                    "an origin whose map does not cross the antimeridian (the corner ({}, {}) km reaches longitude {lon:.6})",
                    c[0], c[1]
                ),
            ));
        }
    }
    Ok(())
}

fn corners(x: [f64; 2], y: [f64; 2]) -> [[f64; 2]; 4] {
    [[x[0], y[0]], [x[1], y[0]], [x[1], y[1]], [x[0], y[1]]]
}

/// The `[receding]` table: 1 ≤ E ≤ H ≤ the horizon limit, and no waypoints (the receding
/// planner does not carry waypoint progress from one plan to the next).
pub fn receding(r: &super::RecedingSettings, waypoints: usize) -> Check {
    if r.horizon_steps < 1 || r.horizon_steps > MAX_HORIZON_STEPS {
        return Err(issue(
            "receding.horizon_steps",
            r.horizon_steps,
            &format!("an integer from 1 to {MAX_HORIZON_STEPS}"),
        ));
    }
    if r.execute_steps < 1 || r.execute_steps > r.horizon_steps {
        return Err(issue(
            "receding.execute_steps",
            r.execute_steps,
            &format!(
                "an integer from 1 to receding.horizon_steps = {}",
                r.horizon_steps
            ),
        ));
    }
    if waypoints > 0 {
        return Err(issue(
            "receding",
            r.horizon_steps,
            "no mission.waypoints: receding-horizon planning does not support waypoints yet",
        ));
    }
    Ok(())
}
