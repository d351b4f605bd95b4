//! The terrain figure (issue #15), PNG: a hillshade of the DEM (light from the north-west,
//! 45° up, over a height tint), each radar's viewshed at the flight altitude (the positions
//! where its antenna sees the vehicle at the altitude its mode gives there, tinted in the
//! radar's colour), the radars, the start and target, and the trajectories with a dot per
//! step: filled where some radar sees the vehicle, hollow where the ground masks it from all.
//!
//! `plot::render_trajectories` hands a scenario with `[terrain]` here when the file is a PNG.

use std::path::Path;

use plotters::prelude::*;

use super::plot::Track;
use crate::Report;
use crate::scenario::Scenario;
use crate::terrain::Terrain;

/// Picture size, pixels.
const SIZE: (u32, u32) = (900, 860);

/// Viewshed samples: one per this many pixels along each axis.
const VIEW_STEP: usize = 3;

const RADAR_TINTS: [RGBColor; 4] = [
    RGBColor(220, 30, 30),
    RGBColor(230, 140, 0),
    RGBColor(160, 40, 200),
    RGBColor(0, 150, 200),
];

fn fail(path: &Path, m: impl std::fmt::Display) -> crate::Error {
    crate::Error::Output {
        path: path.display().to_string(),
        message: format!("cannot draw the terrain figure: {m}"),
    }
}

/// The PNG bytes of the terrain figure of `scenario` (which must have a loaded `[terrain]`).
pub fn render_terrain(
    scenario: &Scenario,
    tracks: &[Track],
    path: &Path,
) -> Result<Vec<u8>, crate::Error> {
    let terrain = scenario
        .terrain
        .as_ref()
        .and_then(|t| t.loaded.clone())
        .ok_or_else(|| fail(path, "the scenario has no loaded [terrain]"))?;
    super::plot::register_fonts().map_err(|m| fail(path, m))?;
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(&root, scenario, &terrain, tracks).map_err(|e| fail(path, e))?;
        root.present().map_err(|e| fail(path, e))?;
    }
    super::plot::png_bytes(&rgb, w, h).map_err(|m| fail(path, m))
}

fn draw(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    s: &Scenario,
    t: &Terrain,
    tracks: &[Track],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (xr, yr) = (s.region.x_km, s.region.y_km);
    let title = match tracks {
        [one] => format!("{}: {}", s.display_name(), figures(s, one.report)),
        _ => format!("{}: {} trajectories", s.display_name(), tracks.len()),
    };
    let sub = format!(
        "hillshade of {}; tint: ground seen by radar i at the flight altitude ({}); dots: steps, hollow = masked from every radar",
        Path::new(&t.source)
            .file_name()
            .map_or(t.source.clone(), |f| f.to_string_lossy().into_owned()),
        match s.vehicle.altitude_mode {
            crate::scenario::AltitudeMode::Fixed =>
                format!("{:.0} m above sea level", t.vehicle_msl_m(xr[0], yr[0])),
            crate::scenario::AltitudeMode::Agl =>
                format!("terrain following, {} m clearance", t.clearance_m),
            crate::scenario::AltitudeMode::Layers => format!(
                "lowest layer {:.0} m; dots at each step's own altitude",
                t.layers_m()[0]
            ),
        }
    );
    let area = root
        .titled(&title, ("sans-serif", 18).into_font())
        .map_err(e)?
        .titled(&sub, ("sans-serif", 12).into_font())
        .map_err(e)?;
    let mut chart = ChartBuilder::on(&area)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(xr[0]..xr[1], yr[0]..yr[1])
        .map_err(e)?;
    let (px, py) = chart.plotting_area().get_pixel_range();
    let (pw, ph) = ((px.end - px.start) as usize, (py.end - py.start) as usize);
    let to_km = |i: usize, j: usize| {
        (
            xr[0] + (xr[1] - xr[0]) * (i as f64 + 0.5) / pw as f64,
            yr[1] - (yr[1] - yr[0]) * (j as f64 + 0.5) / ph as f64,
        )
    };
    let (zlo, zhi) = t
        .grid
        .z_m
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &z| {
            (a.0.min(z), a.1.max(z))
        });
    // Viewshed on a coarser lattice of pixels.
    let (vw, vh) = (pw.div_ceil(VIEW_STEP), ph.div_ceil(VIEW_STEP));
    let seen: Vec<Vec<bool>> = (0..t.antennas.len())
        .map(|r| {
            (0..vw * vh)
                .map(|k| {
                    let (x, y) = to_km((k % vw) * VIEW_STEP, (k / vw) * VIEW_STEP);
                    t.visible(r, x, y, t.vehicle_msl_m(x, y))
                })
                .collect()
        })
        .collect();
    let hx = t.grid.dx_km;
    let hy = t.grid.dy_km;
    for j in 0..ph {
        for i in 0..pw {
            let (x, y) = to_km(i, j);
            let z = t.ground_m(x, y);
            let gx = (t.ground_m(x + hx, y) - t.ground_m(x - hx, y)) / (2000.0 * hx);
            let gy = (t.ground_m(x, y + hy) - t.ground_m(x, y - hy)) / (2000.0 * hy);
            // Light from azimuth 315°, 45° up; the normal is (−gx, −gy, 1).
            let (lx, ly, lz) = (-0.5, 0.5, std::f64::consts::FRAC_1_SQRT_2);
            let shade = ((-gx * lx - gy * ly + lz) / (gx * gx + gy * gy + 1.0).sqrt()).max(0.0);
            let f = if zhi > zlo {
                (z - zlo) / (zhi - zlo)
            } else {
                0.5
            };
            let base = [
                120.0 + 110.0 * f,
                170.0 + 40.0 * f - 60.0 * f * f,
                110.0 + 60.0 * f,
            ];
            let mut c = base.map(|b| b * (0.35 + 0.75 * shade));
            let k = (j / VIEW_STEP) * vw + i / VIEW_STEP;
            for (r, v) in seen.iter().enumerate() {
                if v[k] {
                    let tint = RADAR_TINTS[r % RADAR_TINTS.len()];
                    let a = 0.38;
                    c = [
                        c[0] * (1.0 - a) + a * f64::from(tint.0),
                        c[1] * (1.0 - a) + a * f64::from(tint.1),
                        c[2] * (1.0 - a) + a * f64::from(tint.2),
                    ];
                }
            }
            let px_c = RGBColor(
                c[0].clamp(0.0, 255.0) as u8,
                c[1].clamp(0.0, 255.0) as u8,
                c[2].clamp(0.0, 255.0) as u8,
            );
            root.draw_pixel((px.start + i as i32, py.start + j as i32), &px_c)
                .map_err(e)?;
        }
    }
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x, km (east)")
        .y_desc("y, km (north)")
        .draw()
        .map_err(e)?;
    for (r, radar) in s.radars.iter().enumerate() {
        let tint = RADAR_TINTS[r % RADAR_TINTS.len()];
        let p = (radar.position_km[0], radar.position_km[1]);
        chart
            .draw_series([
                TriangleMarker::new(p, 9, BLACK.filled()),
                TriangleMarker::new(p, 6, tint.filled()),
            ])
            .map_err(e)?;
        chart
            .draw_series([Text::new(
                format!("radar {r}"),
                (p.0, p.1),
                ("sans-serif", 13).into_font(),
            )])
            .map_err(e)?;
    }
    let m = &s.mission;
    chart
        .draw_series([
            Circle::new((m.start_km[0], m.start_km[1]), 6, BLACK.filled()),
            Circle::new((m.target_km[0], m.target_km[1]), 7, BLACK.stroke_width(2)),
        ])
        .map_err(e)?;
    for (k, track) in tracks.iter().enumerate() {
        let Some(tr) = &track.report.trajectory else {
            continue;
        };
        let colour = if tracks.len() == 1 {
            BLACK
        } else {
            super::plot::track_colour(k)
        };
        let pts: Vec<(f64, f64)> = tr
            .states
            .iter()
            .map(|st| (st.position_km[0], st.position_km[1]))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), WHITE.stroke_width(4)))
            .map_err(e)?;
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
            .map_err(e)?
            .label(format!("{}: {}", track.label, figures(s, track.report)))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], colour.stroke_width(3)));
        for (k, &(x, y)) in pts.iter().enumerate().skip(1) {
            // With altitude layers the step's own altitude.
            let z = tr
                .alt_m
                .as_ref()
                .and_then(|a| a.get(k).copied())
                .unwrap_or_else(|| t.vehicle_msl_m(x, y));
            let hidden = (0..t.antennas.len()).all(|r| !t.visible(r, x, y, z));
            let dot = if hidden {
                Circle::new((x, y), 4, BLACK.stroke_width(2))
            } else {
                Circle::new((x, y), 4, RGBColor(200, 0, 0).filled())
            };
            chart.draw_series([dot]).map_err(e)?;
        }
    }
    if tracks.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerLeft)
            .label_font(("sans-serif", 13).into_font())
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// Status, arrival and the true exposure over this terrain (a plan made on another model,
/// e.g. flat earth, is judged on this one).
fn figures(s: &Scenario, r: &Report) -> String {
    match (r.arrival_time_s(), &r.trajectory) {
        (Some(t), Some(tr)) => format!(
            "{}, arrival {t} s, true masked exposure {:.3e}",
            r.status.word(),
            crate::verify::true_exposure(s, tr)
        ),
        _ => r.status.word().to_string(),
    }
}
