//! The `[terrain]` table, `[[radars]] mast_m` and `vehicle.altitude_mode` (issue #15): their
//! checks without I/O, then the DEM read and resampled onto the scenario's km frame
//! ([`crate::terrain`]) when the scenario is read.

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::Scenario;
use super::validate::Issue;
use crate::terrain::{Antenna, Dem, Flight, HeightGrid, MAX_GRID_NODES, Missing, Terrain};

/// Default antenna height above the ground at a radar, m.
pub const DEFAULT_MAST_M: f64 = 10.0;

/// The `[terrain]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainSettings {
    /// The DEM file (`.asc` ESRI ASCII grid or `.tif` GeoTIFF, WGS-84 degrees), relative to
    /// the scenario file.
    pub dem: String,
    /// k of the effective Earth radius k·R for line of sight (4/3: standard refraction).
    #[serde(default = "default_k")]
    pub refraction_k: f64,
    /// Clearance over the ground, m: the terrain-following height with
    /// `altitude_mode = "agl"`, the least margin over the region's highest ground with
    /// `"fixed"`.
    #[serde(default)]
    pub clearance_m: f64,
    /// The DEM as read, resampled (set when the scenario is read).
    #[serde(skip)]
    pub loaded: Option<Arc<Terrain>>,
}

fn default_k() -> f64 {
    4.0 / 3.0
}

/// How the vehicle's altitude is set (`vehicle.altitude_mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AltitudeMode {
    /// One flight level, `vehicle.altitude_km` above the scenario's ground level (the
    /// paper's; with `[geo]`, `origin_alt_m + 1000·altitude_km` above mean sea level).
    #[default]
    Fixed,
    /// Terrain following at `terrain.clearance_m` over the ground (needs `[terrain]`).
    Agl,
    /// One of `vehicle.altitude_layers_m` per step, chosen by the MILP: at most one layer up
    /// or down per step, every layer used clearing the ground within a step's reach by
    /// `terrain.clearance_m` (needs `[terrain]`).
    Layers,
}

impl AltitudeMode {
    /// The mode's name in a scenario file.
    pub fn name(self) -> &'static str {
        match self {
            AltitudeMode::Fixed => "fixed",
            AltitudeMode::Agl => "agl",
            AltitudeMode::Layers => "layers",
        }
    }
}

/// Largest number of altitude layers (each multiplies the risk cells' binaries).
pub const MAX_LAYERS: usize = 16;

/// The checks of `altitude_layers_m`, `climb_rate_ms` and `descent_rate_ms`.
fn layer_checks(s: &Scenario) -> Result<(), Issue> {
    let v = &s.vehicle;
    let layers = v.altitude_mode == AltitudeMode::Layers;
    if !layers {
        for (field, set) in [
            ("vehicle.altitude_layers_m", v.altitude_layers_m.is_some()),
            ("vehicle.climb_rate_ms", v.climb_rate_ms.is_some()),
            ("vehicle.descent_rate_ms", v.descent_rate_ms.is_some()),
        ] {
            if set {
                return Err(issue(
                    field,
                    "given",
                    &format!(
                        "no {field} with altitude_mode = \"{}\" (it applies to altitude_mode = \"layers\" only)",
                        v.altitude_mode.name()
                    ),
                ));
            }
        }
        return Ok(());
    }
    let Some(alt) = &v.altitude_layers_m else {
        return Err(issue(
            "vehicle.altitude_layers_m",
            "missing",
            "a list of altitudes in metres above mean sea level with altitude_mode = \"layers\", e.g. [400.0, 600.0]",
        ));
    };
    let shown = format!("{alt:?}");
    if alt.is_empty() || alt.len() > MAX_LAYERS {
        return Err(issue(
            "vehicle.altitude_layers_m",
            &shown,
            &format!("from 1 to {MAX_LAYERS} altitudes"),
        ));
    }
    if let Some(k) = alt
        .iter()
        .position(|z| !(z.is_finite() && (-500.0..=2.0e4).contains(z)))
    {
        return Err(issue(
            format!("vehicle.altitude_layers_m[{k}]"),
            alt[k],
            "an altitude in metres above mean sea level from -500 to 20000",
        ));
    }
    if let Some(k) = (1..alt.len()).find(|&k| alt[k] <= alt[k - 1]) {
        return Err(issue(
            "vehicle.altitude_layers_m",
            &shown,
            &format!(
                "strictly increasing altitudes (layer {k} at {} m is not above layer {} at {} m)",
                alt[k],
                k - 1,
                alt[k - 1]
            ),
        ));
    }
    let dt = s.time.dt_s;
    for (field, rate, up) in [
        ("vehicle.climb_rate_ms", v.climb_rate_ms, true),
        ("vehicle.descent_rate_ms", v.descent_rate_ms, false),
    ] {
        let Some(rate) = rate else {
            return Err(issue(
                field,
                "missing",
                "a rate in m/s with altitude_mode = \"layers\"",
            ));
        };
        if !(rate.is_finite() && rate > 0.0 && rate <= 1.0e3) {
            return Err(issue(
                field,
                rate,
                "a rate in m/s, above 0 and at most 1000",
            ));
        }
        // One layer change per step must be within the rate: the model then needs no rate
        // row (a change of one layer is all it allows).
        if let Some(k) = (1..alt.len()).find(|&k| alt[k] - alt[k - 1] > rate * dt * (1.0 + 1e-12)) {
            let gap = alt[k] - alt[k - 1];
            return Err(issue(
                field,
                rate,
                &format!(
                    "a rate of at least {:.4} m/s: the {} from layer {} ({} m) to layer {} ({} m) \
                     is {gap} m in one step of time.dt_s = {dt} s (add layers between them or \
                     lengthen the step)",
                    gap / dt,
                    if up { "climb" } else { "descent" },
                    if up { k - 1 } else { k },
                    if up { alt[k - 1] } else { alt[k] },
                    if up { k } else { k - 1 },
                    if up { alt[k] } else { alt[k - 1] },
                ),
            ));
        }
    }
    if let Some(k) = s.risk.heading_sectors {
        return Err(issue(
            "risk.heading_sectors",
            k,
            "no heading sectors with altitude_mode = \"layers\" (not implemented for layered cells)",
        ));
    }
    if s.objective.exposure_budget.is_some() || s.objective.detection_probability_max.is_some() {
        return Err(issue(
            "objective",
            "a cap (exposure_budget or detection_probability_max)",
            "no exposure cap with altitude_mode = \"layers\" (the cap's bounds are not implemented for layered cells)",
        ));
    }
    if s.model.formulation == super::Formulation::Paper {
        return Err(issue(
            "model.formulation",
            "\"paper\"",
            "\"decomposed\" or \"canonical\" with altitude_mode = \"layers\" (the paper's cell encoding has no layers)",
        ));
    }
    Ok(())
}

fn issue(field: impl Into<String>, value: impl std::fmt::Display, expected: &str) -> Issue {
    Issue {
        field: field.into(),
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

/// The checks that need no file.
pub(crate) fn checks(s: &Scenario) -> Result<(), Issue> {
    layer_checks(s)?;
    let Some(t) = &s.terrain else {
        if s.vehicle.altitude_mode != AltitudeMode::Fixed {
            return Err(issue(
                "vehicle.altitude_mode",
                format!("\"{}\"", s.vehicle.altitude_mode.name()),
                "\"fixed\" without a [terrain] table (terrain following and altitude layers need a DEM: add [terrain] dem = \"file.asc\")",
            ));
        }
        if let Some(r) = s.radars.iter().position(|r| r.mast_m.is_some()) {
            return Err(issue(
                format!("radars[{r}].mast_m"),
                s.radars[r].mast_m.unwrap_or_default(),
                "no mast height without a [terrain] table (use elevation_km on flat ground)",
            ));
        }
        return Ok(());
    };
    if s.geo.is_none() {
        return Err(issue(
            "terrain",
            format!("dem = {:?}", t.dem),
            "a [geo] table as well: the DEM is in WGS-84 degrees and the scenario in km",
        ));
    }
    if !(t.refraction_k.is_finite() && t.refraction_k > 0.0 && t.refraction_k <= 100.0) {
        return Err(issue(
            "terrain.refraction_k",
            t.refraction_k,
            "a factor of the Earth's radius in (0, 100] (4/3 for standard refraction)",
        ));
    }
    if !(t.clearance_m.is_finite() && t.clearance_m >= 0.0 && t.clearance_m <= 1.0e4) {
        return Err(issue(
            "terrain.clearance_m",
            t.clearance_m,
            "a clearance in metres from 0 to 10000",
        ));
    }
    for (r, radar) in s.radars.iter().enumerate() {
        let mast = radar.mast_m.unwrap_or(DEFAULT_MAST_M);
        if !(mast.is_finite() && (0.0..=1.0e4).contains(&mast)) {
            return Err(issue(
                format!("radars[{r}].mast_m"),
                mast,
                "an antenna height above the ground in metres from 0 to 10000",
            ));
        }
        if radar.elevation_km != 0.0 {
            return Err(issue(
                format!("radars[{r}].elevation_km"),
                radar.elevation_km,
                "no elevation with [terrain]: the radar stands on the DEM, its antenna mast_m above it",
            ));
        }
        if s.vehicle.altitude_mode != AltitudeMode::Fixed && t.clearance_m <= mast {
            return Err(issue(
                "terrain.clearance_m",
                t.clearance_m,
                &format!(
                    "a clearance above radars[{r}].mast_m = {mast} m with altitude_mode = \"{}\" \
                     (the vehicle must fly above every antenna)",
                    s.vehicle.altitude_mode.name()
                ),
            ));
        }
    }
    if s.vehicle.altitude_mode != AltitudeMode::Fixed && t.clearance_m <= 0.0 {
        return Err(issue(
            "terrain.clearance_m",
            t.clearance_m,
            &format!(
                "a positive clearance with altitude_mode = \"{}\"",
                s.vehicle.altitude_mode.name()
            ),
        ));
    }
    if s.risk.fit == super::FitKind::Optimistic
        && let Some(k) = s.risk.heading_sectors
    {
        return Err(issue(
            "risk.heading_sectors",
            k,
            "no heading sectors with risk.fit = \"optimistic\" and [terrain] (the sectors' proven \
             offsets are not built on the cells' lower proxies of the masked risk)",
        ));
    }
    if s.detection.has_probability() {
        if s.detection.rcs_table.is_some() {
            return Err(issue(
                "detection.rcs_table",
                format!("{:?}", s.detection.rcs_table.as_deref().unwrap_or("")),
                "the ellipsoid signature with [terrain] (the conservative bound over a cell's altitudes \
                 needs a risk that falls with range at every aspect)",
            ));
        }
        if let Some(i) = s
            .detection
            .radars
            .iter()
            .position(|r| r.model == super::RadarModelKind::Table)
        {
            return Err(issue(
                format!("detection.radars[{i}].model"),
                "\"table\"",
                "the radar equation with [terrain] (a masked radar's P_D is its false-alarm floor, \
                 which a table does not state)",
            ));
        }
    }
    Ok(())
}

/// The longest leg of one step, km: |v|·Δt + ½|u|·Δt² at the polygons' corners.
pub fn step_reach_km(s: &Scenario) -> f64 {
    let dt = s.time.dt_s;
    let v = &s.vehicle;
    v.v_component_bound_kms() * dt + 0.5 * v.u_component_bound_kms2() * dt * dt
}

/// Reads the DEM, resamples it and stores the terrain in `terrain.loaded`; then the checks
/// that need heights (the flight level over the ground, the antennas below the vehicle).
pub(crate) fn load(s: &mut Scenario, base_dir: &Path) -> Result<(), Issue> {
    let Some(t) = &s.terrain else {
        return Ok(());
    };
    let geo = s.geo.expect("checked: [terrain] needs [geo]");
    let path = base_dir.join(&t.dem);
    let file = path.display().to_string();
    let dem = Dem::read(&path).map_err(|e| {
        issue(
            "terrain.dem",
            format!("{:?} ({}: {} = {})", t.dem, e.file, e.field, e.value),
            &e.expected,
        )
    })?;
    let frame = crate::geo::LocalFrame::new(&geo);
    let agl = s.vehicle.altitude_mode != AltitudeMode::Fixed;
    let reach = if agl { step_reach_km(s) } else { 0.0 };
    // The box the heights are needed on: the region, the radars, and a step's reach.
    let mut xb = s.region.x_km;
    let mut yb = s.region.y_km;
    for r in &s.radars {
        xb = [xb[0].min(r.position_km[0]), xb[1].max(r.position_km[0])];
        yb = [yb[0].min(r.position_km[1]), yb[1].max(r.position_km[1])];
    }
    let rad = std::f64::consts::PI / 180.0;
    let dx_dem = dem.dlon_deg
        * rad
        * crate::terrain::EARTH_RADIUS_KM
        * geo.origin_lat_deg.to_radians().cos();
    let dy_dem = dem.dlat_deg * rad * crate::terrain::EARTH_RADIUS_KM;
    let (dx, dy) = (dx_dem / 2.0, dy_dem / 2.0);
    let pad_x = reach + dx;
    let pad_y = reach + dy;
    let (x0, y0) = (xb[0] - pad_x, yb[0] - pad_y);
    let nx = ((xb[1] + pad_x - x0) / dx).ceil() as usize + 1;
    let ny = ((yb[1] + pad_y - y0) / dy).ceil() as usize + 1;
    if nx.saturating_mul(ny) > MAX_GRID_NODES {
        return Err(issue(
            "terrain.dem",
            format!(
                "{:?} (spacing {:.1} × {:.1} m over {:.1} × {:.1} km: {} nodes)",
                t.dem,
                1000.0 * dx,
                1000.0 * dy,
                nx as f64 * dx,
                ny as f64 * dy,
                nx * ny
            ),
            &format!(
                "at most {MAX_GRID_NODES} nodes of half the DEM's spacing over the region and radars: a coarser DEM or a smaller region"
            ),
        ));
    }
    let (lon_r, lat_r) = dem.extent_deg();
    let mut z_m = Vec::with_capacity(nx * ny);
    let corners = [
        frame.to_geodetic([x0, y0]),
        frame.to_geodetic([x0 + dx * (nx - 1) as f64, y0]),
        frame.to_geodetic([x0, y0 + dy * (ny - 1) as f64]),
        frame.to_geodetic([x0 + dx * (nx - 1) as f64, y0 + dy * (ny - 1) as f64]),
    ];
    let lon_need = corners
        .iter()
        .fold([f64::INFINITY, f64::NEG_INFINITY], |a, c| {
            [a[0].min(c.lon_deg), a[1].max(c.lon_deg)]
        });
    let lat_need = corners
        .iter()
        .fold([f64::INFINITY, f64::NEG_INFINITY], |a, c| {
            [a[0].min(c.lat_deg), a[1].max(c.lat_deg)]
        });
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (x0 + dx * i as f64, y0 + dy * j as f64);
            let ll = frame.to_geodetic([x, y]);
            match dem.height_m(ll.lon_deg, ll.lat_deg) {
                Ok(z) => z_m.push(z),
                Err(Missing::Outside) => {
                    return Err(issue(
                        "terrain.dem",
                        format!(
                            "{:?} ({file}: nodes from lon {:.5} to {:.5}, lat {:.5} to {:.5})",
                            t.dem, lon_r[0], lon_r[1], lat_r[0], lat_r[1]
                        ),
                        &format!(
                            "a DEM covering the region, the radars{} and half a DEM cell around them: lon {:.5} to {:.5}, lat {:.5} to {:.5} (the point ({x:.3}, {y:.3}) km is outside)",
                            if agl { ", one step's reach" } else { "" },
                            lon_need[0],
                            lon_need[1],
                            lat_need[0],
                            lat_need[1]
                        ),
                    ));
                }
                Err(Missing::NoData { lon_deg, lat_deg }) => {
                    return Err(issue(
                        "terrain.dem",
                        format!(
                            "{:?} ({file}: NODATA at lon {lon_deg:.5}, lat {lat_deg:.5})",
                            t.dem
                        ),
                        &format!(
                            "heights at every DEM node around the region and the radars (the point ({x:.3}, {y:.3}) km needs it): fill the gap or move the region"
                        ),
                    ));
                }
            }
        }
    }
    let grid = HeightGrid {
        x0_km: x0,
        y0_km: y0,
        dx_km: dx,
        dy_km: dy,
        nx,
        ny,
        z_m,
    };
    // How far the km grid lies from the DEM's bilinear surface, at a sample of cell centres.
    let stride = ((nx * ny) / 20_000).max(1);
    let mut resample_error_m: f64 = 0.0;
    for c in (0..(nx - 1) * (ny - 1)).step_by(stride) {
        let (i, j) = (c % (nx - 1), c / (nx - 1));
        let (x, y) = (x0 + dx * (i as f64 + 0.5), y0 + dy * (j as f64 + 0.5));
        let ll = frame.to_geodetic([x, y]);
        if let Ok(z) = dem.height_m(ll.lon_deg, ll.lat_deg) {
            resample_error_m = resample_error_m.max((z - grid.at(x, y)).abs());
        }
    }
    let antennas: Vec<Antenna> = s
        .radars
        .iter()
        .map(|r| {
            let ground_m = grid.at(r.position_km[0], r.position_km[1]);
            Antenna {
                x_km: r.position_km[0],
                y_km: r.position_km[1],
                ground_m,
                msl_m: ground_m + r.mast_m.unwrap_or(DEFAULT_MAST_M),
            }
        })
        .collect();
    let flight = if s.vehicle.altitude_mode == AltitudeMode::Layers {
        let alt_m = s.vehicle.altitude_layers_m.clone().expect("checked");
        Flight::Layers {
            alt_m,
            reach_km: reach * (1.0 + 1e-9) + 1e-9,
        }
    } else if agl {
        Flight::Agl {
            clearance_m: t.clearance_m,
            reach_km: reach * (1.0 + 1e-9) + 1e-9,
            block_max_m: Vec::new(),
            window: (0, 0),
        }
    } else {
        let msl_m = frame.altitude_m(s.vehicle.altitude_km);
        let highest = grid.node_range(s.region.x_km, s.region.y_km)[1];
        if msl_m < highest + t.clearance_m {
            return Err(issue(
                "vehicle.altitude_km",
                s.vehicle.altitude_km,
                &format!(
                    "a flight level of at least {:.1} m above mean sea level with altitude_mode = \"fixed\": \
                     the region's highest ground is {highest:.1} m and terrain.clearance_m = {} \
                     (now {msl_m:.1} m = geo.origin_alt_m + 1000·altitude_km); or altitude_mode = \"agl\"",
                    highest + t.clearance_m,
                    t.clearance_m
                ),
            ));
        }
        for (r, a) in antennas.iter().enumerate() {
            if msl_m <= a.msl_m {
                return Err(issue(
                    "vehicle.altitude_km",
                    s.vehicle.altitude_km,
                    &format!(
                        "a flight level above radars[{r}]'s antenna at {:.1} m above mean sea level (now {msl_m:.1} m)",
                        a.msl_m
                    ),
                ));
            }
        }
        Flight::Fixed { msl_m }
    };
    let terrain = Terrain::new(
        grid,
        t.refraction_k,
        antennas,
        flight,
        t.clearance_m,
        file,
        resample_error_m,
    );
    // With layers the start must clear at some layer (the step and the legs from it: module
    // docs of crate::terrain), so that the model has a layer to begin with.
    let [x0, y0] = s.mission.start_km;
    if let Some(floor) = terrain.layer_floor_m([x0, x0], [y0, y0]) {
        let alt = terrain.layers_m();
        if alt[alt.len() - 1] < floor {
            return Err(issue(
                "vehicle.altitude_layers_m",
                format!("{alt:?}"),
                &format!(
                    "a layer of at least {floor:.1} m above mean sea level: the highest ground within one \
                     step's reach ({reach:.3} km) of the start is {:.1} m and terrain.clearance_m = {} m",
                    floor - t.clearance_m,
                    t.clearance_m
                ),
            ));
        }
    }
    if let Some(t) = s.terrain.as_mut() {
        t.loaded = Some(Arc::new(terrain));
    }
    Ok(())
}

impl Scenario {
    /// With `altitude_mode = "layers"` and the DEM loaded: the number of layers.
    pub fn layer_count(&self) -> Option<usize> {
        let t = self.terrain.as_ref()?.loaded.as_ref()?;
        let n = t.layers_m().len();
        (self.vehicle.altitude_mode == AltitudeMode::Layers && n > 0).then_some(n)
    }

    /// This scenario flown at layer `k` of `altitude_layers_m` throughout: `altitude_mode =
    /// "fixed"` at that altitude over the same terrain (a layer's masked risk, its fit, and
    /// the exact exposure of a step flown at it). Panics without layers.
    pub fn at_layer(&self, k: usize) -> Scenario {
        let z = self
            .terrain
            .as_ref()
            .and_then(|t| t.loaded.as_ref())
            .map(|t| t.layers_m()[k])
            .expect("a scenario with altitude layers");
        self.at_altitude(z)
    }

    /// This scenario flown at `msl_m` above mean sea level throughout (see
    /// [`Scenario::at_layer`]); the scenario itself where it has no loaded terrain.
    pub fn at_altitude(&self, msl_m: f64) -> Scenario {
        let mut s = self.clone();
        let origin_m = s.geo.map_or(0.0, |g| g.origin_alt_m);
        if let Some(t) = s.terrain.as_mut()
            && let Some(loaded) = t.loaded.as_ref()
        {
            t.loaded = Some(Arc::new(loaded.at_altitude(msl_m)));
            s.vehicle.altitude_mode = AltitudeMode::Fixed;
            s.vehicle.altitude_layers_m = None;
            s.vehicle.climb_rate_ms = None;
            s.vehicle.descent_rate_ms = None;
            s.vehicle.altitude_km = (msl_m - origin_m) / 1000.0;
        }
        s
    }
}
