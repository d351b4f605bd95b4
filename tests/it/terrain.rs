//! Terrain (issue #15): DEMs written by the tests and read back, line-of-sight masking against
//! hand-computed cases, terrain following, and the errors on bad DEMs.

use std::path::Path;

use uavmilp::risk::{RiskFunction, RiskModel};
use uavmilp::scenario::Scenario;
use uavmilp::verify;

use crate::common::{scratch, solve};

/// The `[geo]` origin of every test here.
pub(crate) const LAT0: f64 = 36.5;
pub(crate) const LON0: f64 = -84.0;

/// Writes an ESRI ASCII grid: `nx × ny` nodes from (lon0, lat0) at `cell` degrees, the height
/// a function of (lon, lat) at each node; rows north first, as the format says.
pub(crate) fn write_asc(
    path: &Path,
    lon0: f64,
    lat0: f64,
    cell: f64,
    (nx, ny): (usize, usize),
    z: impl Fn(f64, f64) -> f64,
) {
    let mut s = format!(
        "ncols {nx}\nnrows {ny}\nxllcenter {lon0}\nyllcenter {lat0}\ncellsize {cell}\nNODATA_value -9999\n"
    );
    for row in (0..ny).rev() {
        let line: Vec<String> = (0..nx)
            .map(|i| format!("{}", z(lon0 + cell * i as f64, lat0 + cell * row as f64)))
            .collect();
        s.push_str(&line.join(" "));
        s.push('\n');
    }
    std::fs::write(path, s).expect("the DEM can be written");
}

/// Longitude of x km east of the origin (to well under a cell at these distances).
pub(crate) fn lon_of(x_km: f64) -> f64 {
    LON0 + x_km / (111.32 * LAT0.to_radians().cos())
}

/// A scenario over region x ∈ [0, 10], y ∈ [0, 4] km with one radar at (1, 2) km and the
/// given extra TOML.
pub(crate) fn scenario_text(dem: &str, extra: &str) -> String {
    format!(
        r#"
name = "terrain-test"
[vehicle]
v_max_kmh = 360.0
u_max_ms2 = 20.0
polygon_sides = 8
altitude_km = 0.45
rcs_axis_ratio = 0.5
[time]
dt_s = 10.0
horizon_steps = 14
[mission]
start_km = [0.5, 0.5]
target_km = [9.5, 3.5]
target_tolerance_km = 0.05
[region]
x_km = [0.0, 10.0]
y_km = [0.0, 4.0]
[[radars]]
position_km = [1.0, 2.0]
sigma = 1.0
[risk]
cells = [10, 4]
[objective]
mu_time = 1.0
mu_risk = 2000.0
[geo]
origin_lat_deg = {LAT0}
origin_lon_deg = {LON0}
origin_alt_m = 0.0
[terrain]
dem = "{dem}"
{extra}
"#
    )
}

/// The text with terrain following.
pub(crate) fn agl(text: &str) -> String {
    text.replace(
        "rcs_axis_ratio = 0.5\n",
        "rcs_axis_ratio = 0.5\naltitude_mode = \"agl\"\n",
    )
}

/// Rolling hills, 150 m up and down around 300 m.
pub(crate) fn hills_dem(dir: &Path) {
    smooth_dem(&dir.join("hills.asc"), |x, y| {
        300.0 + 150.0 * (x * 1.3).sin() * (y * 1.7).cos()
    });
}

/// A DEM over the test region (0.001° nodes from 0.05° south-west of the scenario origin),
/// heights in m from the position in km east and north of the origin.
pub(crate) fn smooth_dem(path: &Path, height_m: impl Fn(f64, f64) -> f64) {
    write_asc(
        path,
        LON0 - 0.05,
        LAT0 - 0.05,
        0.001,
        (221, 141),
        |lon, lat| height_m((lon - LON0) * 89.5, (lat - LAT0) * 111.0),
    );
}

/// A DEM over the test region: flat at 0 m but a north–south ridge 400 m high between
/// x ≈ 4.5 and 5.5 km.
pub(crate) fn ridge_dem(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("ridge.asc");
    let (w, e) = (lon_of(4.5), lon_of(5.5));
    write_asc(
        &path,
        LON0 - 0.05,
        LAT0 - 0.05,
        0.001,
        (221, 141),
        |lon, _| {
            if lon >= w && lon <= e { 400.0 } else { 0.0 }
        },
    );
    path
}

pub(crate) fn read(dir: &Path, text: &str) -> Result<Scenario, uavmilp::ScenarioError> {
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).expect("written");
    Scenario::from_file(&file)
}

#[test]
fn a_ridge_between_radar_and_route_gives_zero_exposure_behind_it() {
    let dir = scratch("terrain-ridge");
    ridge_dem(&dir);
    let s = read(&dir, &scenario_text("ridge.asc", "")).expect("valid");
    let masked = RiskFunction::from_scenario(&s);
    // In front of the ridge the radar sees the vehicle, behind it nothing.
    assert!(masked.value(3.0, 2.0, 0.1, 0.0) > 0.0);
    for x in [6.0, 7.5, 9.5] {
        for y in [0.0, 2.0, 4.0] {
            let v = masked.value(x, y, 0.1, 0.05);
            assert!(v == 0.0, "({x}, {y}): {v}");
        }
    }
    // The same scenario without [terrain] sees everything.
    let mut flat = s.clone();
    flat.terrain = None;
    assert!(RiskFunction::from_scenario(&flat).value(7.5, 2.0, 0.1, 0.0) > 0.0);
    // A solved plan: the verifier's exposure counts only the steps in front of the ridge.
    let report = solve(&s);
    let tr = report.trajectory.as_ref().expect("a plan");
    let v = verify::verify(&s, tr);
    assert!(v.passed, "{:?}", v.violations);
    // Over the ridge's top (x ≤ 5.5 km) the vehicle may still be seen; beyond, never.
    let behind = tr
        .states
        .iter()
        .skip(1)
        .filter(|st| st.position_km[0] > 5.6)
        .count();
    assert!(behind >= 3, "{behind} steps behind the ridge");
    let in_front: f64 = tr
        .states
        .iter()
        .skip(1)
        .filter(|st| st.position_km[0] <= 5.6)
        .map(|st| {
            masked.value(
                st.position_km[0],
                st.position_km[1],
                st.velocity_kms[0],
                st.velocity_kms[1],
            ) * s.time.dt_s
        })
        .sum();
    assert!(
        (v.exposure_true - in_front).abs() <= 1e-12 * in_front.max(1e-30),
        "{} vs {in_front}",
        v.exposure_true
    );
    let check = v.terrain.expect("terrain figures");
    assert!(check.masked_share[0] > 0.3, "{:?}", check.masked_share);
    assert!(
        check.least_clearance_m >= 50.0 - 1e-6,
        "{}",
        check.least_clearance_m
    );
    assert!(check.alt_m.iter().all(|&z| (z - 450.0).abs() < 1e-9));
}

#[test]
fn the_radar_horizon_over_flat_ground_is_at_the_hand_computed_distance() {
    let dir = scratch("terrain-horizon");
    let path = dir.join("flat.asc");
    write_asc(&path, LON0 - 0.02, LAT0 - 0.02, 0.005, (161, 13), |_, _| {
        0.0
    });
    // Antenna 10 m up, vehicle 100 m up, k = 4/3: d = √(2kR·0.010) + √(2kR·0.100) km.
    let kr = 4.0 / 3.0 * 6371.0088;
    let d = (2.0 * kr * 0.010_f64).sqrt() + (2.0 * kr * 0.100_f64).sqrt();
    let text = format!(
        r#"
[vehicle]
v_max_kmh = 360.0
u_max_ms2 = 20.0
polygon_sides = 8
altitude_km = 0.1
rcs_axis_ratio = 0.5
[time]
dt_s = 10.0
horizon_steps = 10
[mission]
start_km = [1.0, 0.0]
target_km = [60.0, 0.0]
[region]
x_km = [0.0, 62.0]
y_km = [-1.0, 1.0]
[[radars]]
position_km = [0.0, 0.0]
[geo]
origin_lat_deg = {LAT0}
origin_lon_deg = {LON0}
origin_alt_m = 0.0
[terrain]
dem = "flat.asc"
"#
    );
    let s = read(&dir, &text).expect("valid");
    let f = RiskFunction::from_scenario(&s);
    assert!((d - 54.25).abs() < 0.05, "{d}");
    // The tangent plane's own curvature is below a millimetre here; the margin is 0.5 %.
    assert!(f.value(0.995 * d, 0.0, 1.0, 0.0) > 0.0);
    assert!(f.value(1.005 * d, 0.0, 1.0, 0.0) == 0.0);
    // A larger k (more refraction) pushes the horizon out.
    let mut far = s.clone();
    far.terrain.as_mut().unwrap().refraction_k = 2.0;
    let far = Scenario::from_toml_table_in(far.to_toml_table(), "k = 2", &dir).expect("valid");
    assert!(RiskFunction::from_scenario(&far).value(1.005 * d, 0.0, 1.0, 0.0) > 0.0);
}

#[test]
fn terrain_following_never_comes_below_the_clearance() {
    let dir = scratch("terrain-agl");
    let path = dir.join("hills.asc");
    smooth_dem(&path, |x, y| {
        300.0 + 150.0 * (x * 1.3).sin() * (y * 1.7).cos() + 80.0 * (x * 0.4 + y).sin()
    });
    let s = read(
        &dir,
        &agl(&scenario_text("hills.asc", "clearance_m = 60.0")),
    )
    .expect("valid");
    assert_eq!(
        s.vehicle.altitude_mode,
        uavmilp::scenario::AltitudeMode::Agl
    );
    let report = solve(&s);
    let tr = report.trajectory.as_ref().expect("a plan");
    let v = verify::verify(&s, tr);
    assert!(v.passed, "{:?}", v.violations);
    let check = v.terrain.expect("terrain figures");
    assert!(
        check.least_clearance_m >= 60.0 - 1e-3,
        "{}",
        check.least_clearance_m
    );
    // The altitude follows the ground: it is not one level.
    let (lo, hi) = check
        .alt_m
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |a, &z| (a.0.min(z), a.1.max(z)));
    assert!(hi - lo > 20.0, "{lo} … {hi}");
    // The JSON carries alt_m and ground_m per point.
    let json: serde_json::Value =
        serde_json::from_str(&uavmilp::output::json::to_json(&report)).unwrap();
    let p = &json["trajectory"][1];
    assert!(
        p["alt_m"].as_f64().unwrap() - p["ground_m"].as_f64().unwrap() >= 60.0 - 1e-3,
        "{p}"
    );
    // The GeoJSON track and the QGroundControl plan carry the per-step altitudes.
    let geo: serde_json::Value =
        serde_json::from_str(&uavmilp::output::geojson::to_geojson(&s, &report).unwrap()).unwrap();
    let track = geo["features"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["properties"]["kind"] == "trajectory")
        .expect("a trajectory feature");
    for (k, c) in track["geometry"]["coordinates"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        let z = c[2].as_f64().unwrap();
        assert!(
            (z - check.alt_m[k]).abs() < 1e-3,
            "step {k}: {z} vs {}",
            check.alt_m[k]
        );
    }
    // The start and the target stand at the trajectory's own altitudes there (not at
    // altitude_km), and the track states no single flight level.
    let arrival = report.arrival_step().expect("arrived");
    let feature_z = |kind: &str| {
        geo["features"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["properties"]["kind"] == kind)
            .unwrap_or_else(|| panic!("a {kind} feature"))["geometry"]["coordinates"][2]
            .as_f64()
            .unwrap()
    };
    assert!((feature_z("start") - check.alt_m[0]).abs() < 1e-3);
    assert!((feature_z("target") - check.alt_m[arrival]).abs() < 1e-3);
    assert!(track["properties"]["altitude_m"].is_null());
    // So do the KML's start and target placemarks (parsed back).
    let kml = uavmilp::output::kml::to_kml(&s, &report).unwrap();
    let doc = roxmltree::Document::parse(&kml).expect("KML is XML");
    let placemark_z = |name: &str| -> f64 {
        let pm = doc
            .descendants()
            .find(|n| {
                n.has_tag_name("Placemark")
                    && n.children()
                        .any(|c| c.has_tag_name("name") && c.text() == Some(name))
            })
            .unwrap_or_else(|| panic!("a {name} placemark"));
        let text = pm
            .descendants()
            .find(|n| n.has_tag_name("coordinates"))
            .and_then(|n| n.text())
            .expect("coordinates");
        text.trim().split(',').nth(2).unwrap().parse().unwrap()
    };
    assert!((placemark_z("start") - check.alt_m[0]).abs() < 1e-2);
    assert!((placemark_z("target") - check.alt_m[arrival]).abs() < 1e-2);
    let qgc: serde_json::Value =
        serde_json::from_str(&uavmilp::output::qgc_plan::to_qgc_plan(&s, &report).unwrap())
            .unwrap();
    let items = qgc["mission"]["items"].as_array().unwrap();
    let alts: Vec<f64> = items
        .iter()
        .filter_map(|i| i["Altitude"].as_f64())
        .collect();
    assert!(alts.len() > 3, "{items:?}");
    let spread = alts.iter().fold(0.0_f64, |a, &z| a.max(z))
        - alts.iter().fold(f64::INFINITY, |a, &z| a.min(z));
    assert!(spread > 20.0, "per-waypoint altitudes {alts:?}");
}

#[test]
fn the_verifier_fails_a_leg_that_cuts_the_ground() {
    let dir = scratch("terrain-cut");
    ridge_dem(&dir);
    let s = read(&dir, &scenario_text("ridge.asc", "clearance_m = 30.0")).expect("valid");
    // Flat ground is fine with altitude 450 m; lower the ridge clearance asked to fail it.
    let mut strict = s.clone();
    let t = strict.terrain.as_mut().unwrap();
    let mut loaded = (**t.loaded.as_ref().unwrap()).clone();
    loaded.clearance_m = 60.0;
    t.loaded = Some(std::sync::Arc::new(loaded));
    let report = solve(&s);
    let tr = report.trajectory.as_ref().expect("a plan");
    assert!(verify::verify(&s, tr).passed);
    let v = verify::verify(&strict, tr);
    assert!(!v.passed);
    let m = &v.violations[0];
    assert_eq!(m.kind, verify::ViolationKind::Clearance);
    assert!(
        m.message
            .contains("clears the ground by 50.00 m, below terrain.clearance_m = 60 m"),
        "{}",
        m.message
    );
}

fn expect_error(dir: &Path, text: &str, wanted: &str) {
    let e = read(dir, text).expect_err("must be refused").to_string();
    assert!(e.contains(wanted), "{e}\n(wanted: {wanted})");
}

#[test]
fn bad_dems_and_settings_are_refused_with_the_field_and_what_was_expected() {
    let dir = scratch("terrain-bad");
    ridge_dem(&dir);
    // Not covering: a DEM west of the region.
    write_asc(
        &dir.join("west.asc"),
        LON0 - 0.2,
        LAT0 - 0.05,
        0.001,
        (120, 141),
        |_, _| 0.0,
    );
    expect_error(
        &dir,
        &scenario_text("west.asc", ""),
        "terrain.dem = \"west.asc\" (",
    );
    expect_error(
        &dir,
        &scenario_text("west.asc", ""),
        "expected a DEM covering the region, the radars",
    );
    // NODATA inside the region.
    let hole = lon_of(7.0);
    write_asc(
        &dir.join("hole.asc"),
        LON0 - 0.05,
        LAT0 - 0.05,
        0.001,
        (221, 141),
        |lon, lat| {
            if (lon - hole).abs() < 0.0015 && (lat - (LAT0 + 0.018)).abs() < 0.0015 {
                -9999.0
            } else {
                0.0
            }
        },
    );
    expect_error(&dir, &scenario_text("hole.asc", ""), "NODATA at lon");
    // A malformed header names its line.
    std::fs::write(dir.join("broken.asc"), "ncols 3\nnrows two\n").unwrap();
    expect_error(
        &dir,
        &scenario_text("broken.asc", ""),
        "broken.asc: line 2 (nrows) = two): expected a finite number after the keyword",
    );
    // A missing file.
    expect_error(
        &dir,
        &scenario_text("nowhere.asc", ""),
        "terrain.dem = \"nowhere.asc\"",
    );
    // A flight level below the ridge.
    expect_error(
        &dir,
        &scenario_text("ridge.asc", "").replace("altitude_km = 0.45", "altitude_km = 0.3"),
        "vehicle.altitude_km = 0.3: expected a flight level of at least 400.0 m above mean sea level",
    );
    // [terrain] needs [geo].
    let no_geo = scenario_text("ridge.asc", "").replace("[geo]\n", "[ignored]\n");
    let no_geo = no_geo.replace(
        "[ignored]\norigin_lat_deg = 36.5\norigin_lon_deg = -84\norigin_alt_m = 0.0\n",
        "",
    );
    expect_error(
        &dir,
        &no_geo,
        "terrain = dem = \"ridge.asc\": expected a [geo] table as well",
    );
    // The optimistic fit's sector offsets are not built on the lower proxies.
    expect_error(
        &dir,
        &scenario_text("ridge.asc", "").replace(
            "cells = [10, 4]",
            "cells = [10, 4]\nfit = \"optimistic\"\nheading_sectors = 4",
        ),
        "risk.heading_sectors = 4: expected no heading sectors with risk.fit = \"optimistic\" and [terrain]",
    );
    // A mast without terrain.
    let mast = scenario_text("ridge.asc", "")
        .replace("sigma = 1.0\n", "sigma = 1.0\nmast_m = 20.0\n")
        .replace("[terrain]\ndem = \"ridge.asc\"\n", "");
    expect_error(
        &dir,
        &mast,
        "radars[0].mast_m = 20: expected no mast height without a [terrain] table",
    );
    // An unknown projection in a GeoTIFF.
    std::fs::write(dir.join("utm.tif"), utm_tiff()).unwrap();
    expect_error(
        &dir,
        &scenario_text("utm.tif", ""),
        "ProjectedCSTypeGeoKey = EPSG:32616): expected a geographic WGS-84 grid",
    );
}

/// A 2 × 2 GeoTIFF in UTM zone 16N.
fn utm_tiff() -> Vec<u8> {
    use tiff::encoder::{TiffEncoder, colortype};
    use tiff::tags::Tag;
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut enc = TiffEncoder::new(&mut buf).unwrap();
        let mut img = enc.new_image::<colortype::Gray32Float>(2, 2).unwrap();
        let e = img.encoder();
        e.write_tag(Tag::ModelPixelScaleTag, &[30.0f64, 30.0, 0.0][..])
            .unwrap();
        e.write_tag(
            Tag::ModelTiepointTag,
            &[0.0f64, 0.0, 0.0, 500000.0, 4000000.0, 0.0][..],
        )
        .unwrap();
        e.write_tag(
            Tag::GeoKeyDirectoryTag,
            &[1u16, 1, 0, 2, 1024, 0, 1, 1, 3072, 0, 1, 32616][..],
        )
        .unwrap();
        img.write_data(&[0.0f32; 4]).unwrap();
    }
    buf.into_inner()
}

#[test]
fn a_geotiff_dem_reads_as_the_same_terrain_as_its_asc() {
    use tiff::encoder::{TiffEncoder, colortype};
    use tiff::tags::Tag;
    let dir = scratch("terrain-tif");
    let asc = ridge_dem(&dir);
    let dem = uavmilp::terrain::Dem::read(&asc).unwrap();
    // The same grid as a GeoTIFF: pixel-is-area, tie point at the north-west pixel's corner.
    let (nx, ny) = (dem.nx, dem.ny);
    let mut rows = Vec::with_capacity(nx * ny);
    for j in (0..ny).rev() {
        for i in 0..nx {
            rows.push(dem.node(i, j).unwrap() as f32);
        }
    }
    let north = dem.lat0_deg + dem.dlat_deg * (ny as f64 - 0.5);
    let west = dem.lon0_deg - dem.dlon_deg / 2.0;
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut enc = TiffEncoder::new(&mut buf).unwrap();
        let mut img = enc
            .new_image::<colortype::Gray32Float>(nx as u32, ny as u32)
            .unwrap();
        let e = img.encoder();
        e.write_tag(
            Tag::ModelPixelScaleTag,
            &[dem.dlon_deg, dem.dlat_deg, 0.0][..],
        )
        .unwrap();
        e.write_tag(
            Tag::ModelTiepointTag,
            &[0.0, 0.0, 0.0, west, north, 0.0][..],
        )
        .unwrap();
        e.write_tag(
            Tag::GeoKeyDirectoryTag,
            &[
                1u16, 1, 0, 3, 1024, 0, 1, 2, 1025, 0, 1, 1, 2048, 0, 1, 4326,
            ][..],
        )
        .unwrap();
        img.write_data(&rows).unwrap();
    }
    std::fs::write(dir.join("ridge.tif"), buf.into_inner()).unwrap();
    let tif = uavmilp::terrain::Dem::read(&dir.join("ridge.tif")).unwrap();
    assert_eq!((tif.nx, tif.ny), (nx, ny));
    assert!(
        (tif.lon0_deg - dem.lon0_deg).abs() < 1e-9 && (tif.lat0_deg - dem.lat0_deg).abs() < 1e-9
    );
    assert_eq!(tif.heights_m, dem.heights_m);
    let a = read(&dir, &scenario_text("ridge.asc", "")).unwrap();
    let b = read(&dir, &scenario_text("ridge.tif", "")).unwrap();
    let (ta, tb) = (
        a.terrain.unwrap().loaded.unwrap(),
        b.terrain.unwrap().loaded.unwrap(),
    );
    assert_eq!(ta.grid.nx, tb.grid.nx);
    let worst = ta
        .grid
        .z_m
        .iter()
        .zip(&tb.grid.z_m)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "{worst}");
}

/// The conservative planes stay above the masked exact risk at every position and heading of
/// their cells, in shadow or not, fixed altitude or terrain following (they are fitted to the
/// unmasked risk at each cell's least height over the antenna).
#[test]
fn conservative_planes_lie_above_the_masked_risk() {
    use uavmilp::risk::RiskTable;
    let dir = scratch("terrain-conservative");
    ridge_dem(&dir);
    hills_dem(&dir);
    let conservative =
        |t: String| t.replace("cells = [10, 4]", "cells = [10, 4]\nfit = \"conservative\"");
    for text in [
        conservative(scenario_text("ridge.asc", "")),
        conservative(agl(&scenario_text("hills.asc", "clearance_m = 60.0"))),
    ] {
        let s = read(&dir, &text).expect("valid");
        let f = RiskFunction::from_scenario(&s);
        let table = RiskTable::from_scenario(&s, &f);
        let mut state = 7_u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut positive = 0;
        for _ in 0..3000 {
            let (x, y) = (10.0 * next(), 4.0 * next());
            let th = std::f64::consts::TAU * next();
            let (vx, vy) = (0.1 * th.cos(), 0.1 * th.sin());
            let exact = f.value(x, y, vx, vy);
            let plane = table.eval(x, y, vx, vy).expect("inside the grid");
            assert!(
                plane >= exact * (1.0 - 1e-9),
                "({x}, {y}, {th}): plane {plane} < exact {exact}"
            );
            positive += usize::from(exact > 0.0);
        }
        assert!(positive > 300, "{positive} visible samples");
    }
}
