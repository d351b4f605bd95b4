//! Pictures of a scenario and its trajectories, drawn with `plotters`: SVG or PNG, chosen by
//! the file's extension, written whole through [`write_atomic`](super::write_atomic).
//!
//! Two figures:
//! - [`plot_trajectories`]: the region with a heat map of the exact D (at the vehicle's
//!   altitude and, at each point, the heading that makes D largest), the risk cells' grid,
//!   obstacles, radars, start, target, waypoints and one or more trajectories.
//! - [`plot_risk_maps`]: the paper's Figures 4 and 5 (D and the fitted D_L, on one shared
//!   colour scale) and the map of their relative error, in three files.
//!
//! Text is drawn with DejaVu Sans, embedded in the program (the `dejavu` crate), so that PNG
//! rendering needs no system font. Every figure is drawn by one set of layer functions,
//! generic over the `plotters` backend, so the SVG and the PNG show the same thing.
//!
//! One file of about 1 200 lines on purpose: the three figures share the layer functions, the
//! colour scale and the backend plumbing, and splitting them would only spread one drawing
//! style over several files (a split by figure is the natural one if a fourth arrives).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::Report;
use crate::risk::{RiskFunction, RiskModel, RiskQuantity, RiskTable};
use crate::scenario::Scenario;

/// One trajectory to draw with its legend label.
#[derive(Debug, Clone)]
pub struct Track<'a> {
    /// The legend label (for several tracks the key figures are appended to it).
    pub label: String,
    /// The planning run whose trajectory is drawn.
    pub report: &'a Report,
}

/// Size of every figure in pixels (width, height).
pub const FIGURE_SIZE: (u32, u32) = (900, 800);

/// The accepted file extensions.
const EXTENSIONS: &str = "`.svg` or `.png`";

/// Track colours in order; the i-th track gets `TRACK_COLOURS[i % len]`. They stand out
/// against the yellow-to-red heat map and from each other.
pub const TRACK_COLOURS: [(u8, u8, u8); 6] = [
    (0, 70, 200),  // blue
    (20, 20, 20),  // near black
    (190, 0, 190), // magenta
    (0, 140, 120), // teal
    (120, 60, 0),  // brown
    (90, 90, 255), // light blue
];

/// The colour of track `index` as drawn (in SVG: `stroke="#RRGGBB"` in upper-case hex).
pub fn track_colour(index: usize) -> RGBColor {
    let (r, g, b) = TRACK_COLOURS[index % TRACK_COLOURS.len()];
    RGBColor(r, g, b)
}

/// Draws the scenario and the trajectories into one figure at `path` (`.svg` or `.png`).
///
/// Layers, bottom to top: heat map of the true D at the vehicle's altitude and worst heading
/// (log colour scale, colour bar on the right), the risk cells' grid (thin lines at the
/// breakpoints), obstacles, radars, start, target (with its tolerance box where > 0),
/// numbered waypoints, then each trajectory: a polyline through the states, a dot at every
/// time step and an arrow per step showing the velocity (the distance flown in the number
/// of seconds given in the subtitle). With one track, its figures (status, arrival time,
/// linearised and true exposure) are in the title; with several, in the legend labels.
///
/// A report without a trajectory is listed in the legend with its status and not drawn.
pub fn plot_trajectories(
    scenario: &Scenario,
    tracks: &[Track],
    path: &Path,
) -> Result<(), crate::Error> {
    let bytes = render_trajectories(scenario, tracks, path)?;
    super::write_atomic(path, &bytes)
}

/// The figure of [`plot_trajectories`] as the bytes of the file `path` names (its extension
/// chooses SVG or PNG), without writing it: for runs that write several outputs together
/// through [`write_all_atomic`](super::write_all_atomic).
pub fn render_trajectories(
    scenario: &Scenario,
    tracks: &[Track],
    path: &Path,
) -> Result<Vec<u8>, crate::Error> {
    let format = Format::of(path)?;
    // Terrain: hillshade, viewsheds and the trajectory (plot_terrain.rs).
    if format == Format::Png
        && scenario
            .terrain
            .as_ref()
            .is_some_and(|t| t.loaded.is_some())
    {
        return super::plot_terrain::render_terrain(scenario, tracks, path);
    }
    let model = RiskFunction::from_scenario(scenario);
    let region = (scenario.region.x_km, scenario.region.y_km);
    let heat = HeatGrid::sample(region, format.heat_samples(), |x, y| {
        model.worst_heading(x, y)
    });
    let q = RiskQuantity::of(scenario);
    let scale = ColourScale::spanning(
        &format!("{}, worst heading (log scale)", q.symbol),
        &heat.values,
        true,
        HEAT,
    );
    let arrow_s = arrow_seconds(scenario);
    let mut title = vec![scenario.display_name().to_string()];
    match tracks {
        [one] => title.push(format!("{}: {}", one.label, figures(one.report))),
        _ => title.push(format!("{} trajectories", tracks.len())),
    }
    let figure = Figure {
        title,
        subtitle: format!(
            "heat map: exact {} at {} km altitude, worst heading; grid: risk cells; \
             arrows: velocity × {} s",
            q.symbol,
            scenario.vehicle.altitude_km,
            fmt_num(arrow_s)
        ),
        scenario,
        heat,
        scale,
        cell_text: Vec::new(),
        mission: true,
        tracks: tracks
            .iter()
            .enumerate()
            .map(|(i, t)| DrawnTrack {
                label: if tracks.len() == 1 {
                    t.label.to_string()
                } else {
                    format!("{}: {}", t.label, figures(t.report))
                },
                report: t.report,
                colour: track_colour(i),
            })
            .collect(),
        arrow_s,
    };
    render_bytes(&figure, path, format)
}

/// Figures 4 and 5 of the paper and the error map, written into `dir` (created if missing)
/// as `detection.{ext}`, `linearised.{ext}` and `relative-error.{ext}`; returns those paths.
///
/// `ext` is `svg` or `png` (a leading dot is allowed). All three maps are evaluated at speed
/// v_max with, at each point, the heading that makes the exact D largest; D_L is the fitted
/// plane of the cell holding the point at the same velocity. D and D_L share one log colour
/// scale so that they compare directly. The error map shows |D_L − D| / D at that heading
/// and prints in each cell the cell's largest error over 7 × 7 positions and 16 headings
/// ([`RiskTable::fit_error`]), which may exceed what the worst-heading map shows.
pub fn plot_risk_maps(
    scenario: &Scenario,
    dir: &Path,
    ext: &str,
) -> Result<Vec<PathBuf>, crate::Error> {
    let ext = ext.strip_prefix('.').unwrap_or(ext);
    let paths: Vec<PathBuf> = ["detection", "linearised", "relative-error"]
        .iter()
        .map(|name| dir.join(format!("{name}.{ext}")))
        .collect();
    let format = Format::of(&paths[0])?;
    std::fs::create_dir_all(dir).map_err(|e| output_error(dir, e.to_string()))?;

    let model = RiskFunction::from_scenario(scenario);
    let table = RiskTable::from_scenario(scenario, &model);
    let v_max = scenario.vehicle.v_max_kms();
    let region = (scenario.region.x_km, scenario.region.y_km);
    let n = format.heat_samples();
    // At each sample: the heading that makes D largest, then D, D_L and their error there.
    let heading = HeatGrid::sample(region, n, |x, y| worst_heading(&model, x, y).1);
    let d_at = |x: f64, y: f64, th: f64| model.value(x, y, th.cos(), th.sin());
    let dl_at = |x: f64, y: f64, th: f64| {
        table
            .eval(x, y, v_max * th.cos(), v_max * th.sin())
            .unwrap_or(f64::NAN)
    };
    let exact = heading.map_at(d_at);
    let linear = heading.map_at(dl_at);
    let error = heading.map_at(|x, y, th| {
        let d = d_at(x, y, th);
        if d > 0.0 {
            (dl_at(x, y, th) - d).abs() / d
        } else {
            f64::NAN
        }
    });
    let both: Vec<f64> = exact.values.iter().chain(&linear.values).copied().collect();
    let q = RiskQuantity::of(scenario);
    let shared = ColourScale::spanning(&format!("{} (log scale)", q.symbol), &both, true, HEAT);
    let fit = table.fit_error(&model, v_max, 7, 16);
    let cell_text: Vec<((f64, f64), String)> = table
        .cells
        .iter()
        .zip(&fit.per_cell)
        .map(|(c, e)| {
            let centre = (0.5 * (c.x_km[0] + c.x_km[1]), 0.5 * (c.y_km[0] + c.y_km[1]));
            (centre, format!("{:.1}%", 100.0 * e))
        })
        .collect();
    let name = scenario.display_name();
    let speed = format!(
        "at {} km altitude, speed v_max = {} km/h, heading worst for {}",
        scenario.vehicle.altitude_km,
        fmt_num(scenario.vehicle.v_max_kmh),
        q.symbol
    );
    let (what, fitted) = if scenario.detection.has_probability() {
        (
            "detection rate g/Δt(x, y), g = −ln(1 − P_D) per step",
            "linearised rate g_L/Δt(x, y)",
        )
    } else {
        (
            "radar detection function D(x, y)",
            "linearised radar function D_L(x, y)",
        )
    };
    let figures = [
        Figure {
            title: vec![format!("{name}: {what}")],
            subtitle: speed.clone(),
            heat: exact,
            scale: shared.clone(),
            cell_text: Vec::new(),
            ..Figure::map(scenario)
        },
        Figure {
            title: vec![format!("{name}: {fitted}, {} cells", table.cells.len())],
            subtitle: format!("{speed}; same colour scale as {}", q.symbol),
            heat: linear,
            scale: shared,
            cell_text: Vec::new(),
            ..Figure::map(scenario)
        },
        Figure {
            title: vec![format!(
                "{name}: relative error |{f} − {d}| / {d} (largest {:.1}%)",
                100.0 * fit.max_rel_error,
                f = q.fitted,
                d = q.symbol
            )],
            subtitle: format!(
                "map: at the worst heading for {}; numbers: each cell's largest error over \
                 7×7 positions × 16 headings",
                q.symbol
            ),
            scale: ColourScale::error(
                &format!("|{} − {d}| / {d}", q.fitted, d = q.symbol),
                &error.values,
            ),
            heat: error,
            cell_text,
            ..Figure::map(scenario)
        },
    ];
    let files = figures
        .iter()
        .zip(&paths)
        .map(|(figure, path)| Ok((path.clone(), render_bytes(figure, path, format)?)))
        .collect::<Result<Vec<_>, crate::Error>>()?;
    super::write_all_atomic(&files)?;
    Ok(paths)
}

// ---------------------------------------------------------------------------------------
// Output formats

/// Checks that `path` names a picture format this module draws (`.svg` or `.png`), so that a
/// run can refuse a bad output name before it spends time solving.
pub fn check_picture_path(path: &Path) -> Result<(), crate::Error> {
    Format::of(path).map(|_| ())
}

/// The file format, from the extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Svg,
    Png,
}

impl Format {
    fn of(path: &Path) -> Result<Format, crate::Error> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("svg") => Ok(Format::Svg),
            Some("png") => Ok(Format::Png),
            _ => Err(output_error(
                path,
                format!("unknown picture format: the file name must end in {EXTENSIONS}"),
            )),
        }
    }

    /// Heat map samples per axis: fewer in SVG, where each is an element of the file.
    fn heat_samples(self) -> usize {
        match self {
            Format::Svg => 60,
            Format::Png => 180,
        }
    }
}

fn output_error(path: &Path, message: String) -> crate::Error {
    crate::Error::Output {
        path: path.display().to_string(),
        message,
    }
}

/// [`fonts`] for the other figures of this folder.
pub(super) fn register_fonts() -> Result<(), String> {
    fonts()
}

/// [`encode_png`] for the other figures of this folder.
pub(super) fn png_bytes(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
    encode_png(rgb, w, h)
}

/// Registers the embedded fonts with `plotters` once.
fn fonts() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let bad = |_| "the embedded font is invalid".to_string();
            plotters::style::register_font(
                "sans-serif",
                FontStyle::Normal,
                dejavu::sans::regular(),
            )
            .map_err(bad)?;
            plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold())
                .map_err(bad)
        })
        .clone()
}

/// A drawing failure, in words.
#[derive(Debug)]
struct DrawError(String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawError(e.to_string())
    }
}

type Drawn = Result<(), DrawError>;

/// The chart every layer draws on: x and y in km.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

// ---------------------------------------------------------------------------------------
// Data

/// Values sampled at the centres of an n × n grid over a box.
#[derive(Debug, Clone)]
struct HeatGrid {
    x_km: [f64; 2],
    y_km: [f64; 2],
    n: usize,
    /// Row-major from the lowest y, x fastest.
    values: Vec<f64>,
}

impl HeatGrid {
    fn sample(region: ([f64; 2], [f64; 2]), n: usize, f: impl Fn(f64, f64) -> f64) -> HeatGrid {
        let (x_km, y_km) = region;
        let mut values = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                let (x, y) = HeatGrid::centre(x_km, y_km, n, i, j);
                values.push(f(x, y));
            }
        }
        HeatGrid {
            x_km,
            y_km,
            n,
            values,
        }
    }

    fn centre(x_km: [f64; 2], y_km: [f64; 2], n: usize, i: usize, j: usize) -> (f64, f64) {
        let at = |r: [f64; 2], k: usize| r[0] + (r[1] - r[0]) * (k as f64 + 0.5) / n as f64;
        (at(x_km, i), at(y_km, j))
    }

    /// A grid of `f(x, y, value)` at the same sample points.
    fn map_at(&self, f: impl Fn(f64, f64, f64) -> f64) -> HeatGrid {
        let values = self
            .values
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let (x, y) = HeatGrid::centre(self.x_km, self.y_km, self.n, k % self.n, k / self.n);
                f(x, y, v)
            })
            .collect();
        HeatGrid {
            values,
            ..self.clone()
        }
    }

    /// The sample boxes with their values.
    fn boxes(&self) -> impl Iterator<Item = ([(f64, f64); 2], f64)> + '_ {
        let dx = (self.x_km[1] - self.x_km[0]) / self.n as f64;
        let dy = (self.y_km[1] - self.y_km[0]) / self.n as f64;
        self.values.iter().enumerate().map(move |(k, &v)| {
            let (i, j) = ((k % self.n) as f64, (k / self.n) as f64);
            let x0 = self.x_km[0] + i * dx;
            let y0 = self.y_km[0] + j * dy;
            ([(x0, y0), (x0 + dx, y0 + dy)], v)
        })
    }
}

/// The largest D over 360 one-degree headings and the heading (radians) where it occurs.
fn worst_heading(model: &RiskFunction, x: f64, y: f64) -> (f64, f64) {
    (0..360)
        .map(|deg| {
            let th = f64::from(deg).to_radians();
            (model.value(x, y, th.cos(), th.sin()), th)
        })
        .fold((f64::NEG_INFINITY, 0.0), |best, c| {
            if c.0 > best.0 { c } else { best }
        })
}

/// Colour stops of the heat map: pale yellow → orange → dark red.
const HEAT: &[(u8, u8, u8)] = &[
    (255, 255, 229),
    (254, 227, 145),
    (254, 153, 41),
    (217, 72, 1),
    (127, 39, 4),
];

/// Colour stops of the error map: white → blue → dark purple.
const ERROR: &[(u8, u8, u8)] = &[
    (247, 252, 253),
    (158, 202, 225),
    (66, 146, 198),
    (8, 69, 148),
    (63, 0, 125),
];

/// Values to colours: linear or logarithmic between `lo` and `hi`.
#[derive(Debug, Clone)]
struct ColourScale {
    label: String,
    lo: f64,
    hi: f64,
    log: bool,
    /// Ticks as percentages (a relative error).
    percent: bool,
    stops: &'static [(u8, u8, u8)],
}

impl ColourScale {
    /// A scale over the finite (and, for a log scale, positive) values.
    fn spanning(label: &str, values: &[f64], log: bool, stops: &'static [(u8, u8, u8)]) -> Self {
        let usable = values
            .iter()
            .copied()
            .filter(|v| v.is_finite() && (!log || *v > 0.0));
        let (mut lo, mut hi) = usable.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        if lo > hi {
            (lo, hi) = if log { (1e-12, 1.0) } else { (0.0, 1.0) };
        }
        if !log {
            lo = lo.min(0.0);
        }
        if hi - lo <= f64::EPSILON * hi.abs().max(1e-300) {
            hi = if log { lo * 1.01 } else { lo + 1e-12 };
        }
        ColourScale {
            label: label.to_string(),
            lo,
            hi,
            log,
            percent: false,
            stops,
        }
    }

    /// The scale of a relative error, ticks in %: linear up to 1000 %, logarithmic above (a
    /// few huge errors where the rate is tiny would leave every other cell white).
    fn error(label: &str, values: &[f64]) -> Self {
        let hi = values
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let log = hi > 10.0;
        let suffix = if log { " (%, log scale)" } else { " (%)" };
        ColourScale {
            percent: true,
            ..ColourScale::spanning(&format!("{label}{suffix}"), values, log, ERROR)
        }
    }

    /// The value on the colour bar's axis (log10 for a log scale).
    fn axis(&self, v: f64) -> f64 {
        if self.log { v.max(self.lo).log10() } else { v }
    }

    fn axis_range(&self) -> (f64, f64) {
        (self.axis(self.lo), self.axis(self.hi))
    }

    /// Position 0..1 of a value on the scale; `None` for a value that has no colour.
    fn position(&self, v: f64) -> Option<f64> {
        if !v.is_finite() || (self.log && v <= 0.0) {
            return None;
        }
        let (a, b) = self.axis_range();
        Some(((self.axis(v) - a) / (b - a)).clamp(0.0, 1.0))
    }

    fn colour_at(&self, t: f64) -> RGBColor {
        let last = self.stops.len() - 1;
        let s = t.clamp(0.0, 1.0) * last as f64;
        let k = (s.floor() as usize).min(last.saturating_sub(1));
        let f = s - k as f64;
        let (a, b) = (self.stops[k], self.stops[(k + 1).min(last)]);
        let mix = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }

    /// The colour of a value; grey where it has none.
    fn colour(&self, v: f64) -> RGBColor {
        self.position(v)
            .map_or(RGBColor(200, 200, 200), |t| self.colour_at(t))
    }

    /// Black or white, whichever reads better on the colour of `v`.
    fn text_colour(&self, v: f64) -> RGBColor {
        let RGBColor(r, g, b) = self.colour(v);
        let luma = 0.299 * f64::from(r) + 0.587 * f64::from(g) + 0.114 * f64::from(b);
        if luma > 140.0 { BLACK } else { WHITE }
    }

    /// A tick label of the colour bar's axis.
    fn tick_label(&self, axis_value: f64) -> String {
        if self.percent {
            let v = if self.log {
                10f64.powf(axis_value)
            } else {
                axis_value
            };
            let pct = 100.0 * v;
            if pct.abs() >= 1e4 {
                format!("{pct:.0e}%")
            } else {
                format!("{}%", fmt_num(pct))
            }
        } else if self.log {
            format!("{:.1e}", 10f64.powf(axis_value))
        } else if self.hi <= 1.0 {
            format!("{:.1}%", 100.0 * axis_value)
        } else {
            fmt_num(axis_value)
        }
    }
}

/// A trajectory as drawn.
struct DrawnTrack<'a> {
    label: String,
    report: &'a Report,
    colour: RGBColor,
}

/// Everything one figure shows.
struct Figure<'a> {
    /// Title lines (the first in bold).
    title: Vec<String>,
    /// A smaller line under the title that explains the layers.
    subtitle: String,
    scenario: &'a Scenario,
    heat: HeatGrid,
    scale: ColourScale,
    /// Text printed at points (the error map's per-cell figures).
    cell_text: Vec<((f64, f64), String)>,
    /// Draw start, target and waypoints.
    mission: bool,
    tracks: Vec<DrawnTrack<'a>>,
    /// Velocity arrows show the distance flown in this many seconds.
    arrow_s: f64,
}

impl<'a> Figure<'a> {
    /// A risk map of the scenario's region: no mission points, no tracks.
    fn map(scenario: &'a Scenario) -> Figure<'a> {
        Figure {
            title: Vec::new(),
            subtitle: String::new(),
            scenario,
            heat: HeatGrid::sample((scenario.region.x_km, scenario.region.y_km), 1, |_, _| 0.0),
            scale: ColourScale::spanning("", &[], false, HEAT),
            cell_text: Vec::new(),
            mission: false,
            tracks: Vec::new(),
            arrow_s: 0.0,
        }
    }
}

/// Something drawn on any backend, so that one piece of code makes both SVG and PNG.
trait Drawable {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn;
}

/// Draws with the backend the format asks for; `path` only names the file in errors.
fn render_bytes(
    item: &impl Drawable,
    path: &Path,
    format: Format,
) -> Result<Vec<u8>, crate::Error> {
    {
        fonts().map_err(|m| output_error(path, m))?;
        let (w, h) = FIGURE_SIZE;
        let fail = |e: DrawError| output_error(path, format!("cannot draw: {}", e.0));
        let bytes = match format {
            Format::Svg => {
                let mut svg = String::new();
                {
                    let root = SVGBackend::with_string(&mut svg, FIGURE_SIZE).into_drawing_area();
                    item.draw(&root).map_err(fail)?;
                    root.present().map_err(|e| fail(e.into()))?;
                }
                svg.into_bytes()
            }
            Format::Png => {
                let mut rgb = vec![0u8; w as usize * h as usize * 3];
                {
                    let root =
                        BitMapBackend::with_buffer(&mut rgb, FIGURE_SIZE).into_drawing_area();
                    item.draw(&root).map_err(fail)?;
                    root.present().map_err(|e| fail(e.into()))?;
                }
                encode_png(&rgb, w, h).map_err(|m| output_error(path, m))?
            }
        };
        Ok(bytes)
    }
}

impl Drawable for Figure<'_> {
    /// The whole figure: titles, chart with its layers, colour bar.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        root.fill(&WHITE)?;
        let mut area = root.margin(8, 4, 8, 8);
        for (i, line) in self.title.iter().enumerate() {
            let style = if i == 0 {
                ("sans-serif", 22, FontStyle::Bold).into_font()
            } else {
                ("sans-serif", 17).into_font()
            };
            area = area.titled(line, style)?;
        }
        area = area.titled(
            &self.subtitle,
            ("sans-serif", 13).into_font().color(&GREY_TEXT),
        )?;
        let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 - COLOUR_BAR_WIDTH);
        let layout = self.layout(main.dim_in_pixel());
        let [x0, x1] = self.scenario.region.x_km;
        let [y0, y1] = self.scenario.region.y_km;
        let mut chart = ChartBuilder::on(&main)
            .margin_top(layout.top)
            .margin_bottom(layout.bottom)
            .margin_left(layout.left)
            .margin_right(layout.right)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x [km]")
            .y_desc("y [km]")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .draw()?;
        draw_heat_map(&mut chart, &self.heat, &self.scale)?;
        draw_cells(&mut chart, self.scenario)?;
        draw_cell_text(&mut chart, &self.cell_text, &self.heat, &self.scale)?;
        if self.mission {
            draw_obstacles(&mut chart, self.scenario)?;
        }
        draw_radars(&mut chart, self.scenario)?;
        if self.mission {
            for track in &self.tracks {
                draw_track(&mut chart, track, self.arrow_s)?;
            }
            draw_mission(&mut chart, self.scenario)?;
            chart
                .configure_series_labels()
                .position(self.legend_corner())
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .margin(8)
                .draw()?;
        }
        draw_colour_bar(&bar, &self.scale, layout.top, layout.bottom + X_LABEL_AREA)
    }
}

impl Figure<'_> {
    /// The corner of the chart where the legend hides the fewest states and mission points.
    fn legend_corner(&self) -> SeriesLabelPosition {
        let [x0, x1] = self.scenario.region.x_km;
        let [y0, y1] = self.scenario.region.y_km;
        let m = &self.scenario.mission;
        let points: Vec<[f64; 2]> = self
            .tracks
            .iter()
            .filter_map(|t| t.report.trajectory.as_ref())
            .flat_map(|t| t.states.iter().map(|s| s.position_km))
            .chain([m.start_km, m.target_km])
            .chain(m.waypoints.iter().map(|w| w.position_km))
            .collect();
        // About the legend's size: most of the width, a third of the height.
        let (w, h) = (0.7 * (x1 - x0), 0.35 * (y1 - y0));
        let corners = [
            (SeriesLabelPosition::UpperLeft, [x0, x0 + w], [y1 - h, y1]),
            (SeriesLabelPosition::UpperRight, [x1 - w, x1], [y1 - h, y1]),
            (SeriesLabelPosition::LowerLeft, [x0, x0 + w], [y0, y0 + h]),
            (SeriesLabelPosition::LowerRight, [x1 - w, x1], [y0, y0 + h]),
        ];
        let hidden = |xr: [f64; 2], yr: [f64; 2]| {
            points
                .iter()
                .filter(|p| p[0] >= xr[0] && p[0] <= xr[1] && p[1] >= yr[0] && p[1] <= yr[1])
                .count()
        };
        corners
            .into_iter()
            .min_by_key(|(_, xr, yr)| hidden(*xr, *yr))
            .map_or(SeriesLabelPosition::UpperLeft, |c| c.0)
    }

    /// Margins of the chart in an area of `(w, h)` pixels so that one km has the same length
    /// on both axes: the roomier axis gets the extra margin, half on each side.
    fn layout(&self, (w, h): (u32, u32)) -> Margins {
        let [x0, x1] = self.scenario.region.x_km;
        let [y0, y1] = self.scenario.region.y_km;
        let inner_w = f64::from(w.saturating_sub(Y_LABEL_AREA + 2 * PAD).max(1));
        let inner_h = f64::from(h.saturating_sub(X_LABEL_AREA + 2 * PAD).max(1));
        let ratio = (x1 - x0) / (y1 - y0);
        let (extra_w, extra_h) = if inner_w / inner_h > ratio {
            ((inner_w - inner_h * ratio) as u32, 0)
        } else {
            (0, (inner_h - inner_w / ratio) as u32)
        };
        Margins {
            top: PAD + extra_h / 2,
            bottom: PAD + extra_h - extra_h / 2,
            left: PAD + extra_w / 2,
            right: PAD + extra_w - extra_w / 2,
        }
    }
}

/// Chart margins in pixels.
struct Margins {
    top: u32,
    bottom: u32,
    left: u32,
    right: u32,
}

/// Pixels: padding round the chart, the axes' label areas, the colour bar's column.
const PAD: u32 = 12;
const X_LABEL_AREA: u32 = 45;
const Y_LABEL_AREA: u32 = 60;
const COLOUR_BAR_WIDTH: u32 = 115;

const GREY_TEXT: RGBColor = RGBColor(70, 70, 70);

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Layers

fn draw_heat_map<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    heat: &HeatGrid,
    scale: &ColourScale,
) -> Drawn {
    chart.draw_series(
        heat.boxes()
            .map(|(corners, v)| Rectangle::new(corners, scale.colour(v).filled())),
    )?;
    Ok(())
}

/// Thin lines at the risk cells' breakpoints.
fn draw_cells<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, s: &Scenario) -> Drawn {
    let [x0, x1] = s.region.x_km;
    let [y0, y1] = s.region.y_km;
    let style = RGBColor(90, 90, 90).mix(0.45).stroke_width(1);
    let vertical = s.x_breaks_km().into_iter().map(|x| vec![(x, y0), (x, y1)]);
    let horizontal = s.y_breaks_km().into_iter().map(|y| vec![(x0, y), (x1, y)]);
    chart.draw_series(
        vertical
            .chain(horizontal)
            .map(|line| PathElement::new(line, style)),
    )?;
    Ok(())
}

/// Text centred at points, black or white by the heat map's colour under it.
fn draw_cell_text<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    text: &[((f64, f64), String)],
    heat: &HeatGrid,
    scale: &ColourScale,
) -> Drawn {
    let value_at = |(x, y): (f64, f64)| {
        let n = heat.n as f64;
        let i = ((x - heat.x_km[0]) / (heat.x_km[1] - heat.x_km[0]) * n).clamp(0.0, n - 1.0);
        let j = ((y - heat.y_km[0]) / (heat.y_km[1] - heat.y_km[0]) * n).clamp(0.0, n - 1.0);
        heat.values[j as usize * heat.n + i as usize]
    };
    chart.draw_series(text.iter().map(|(at, label)| {
        let style = ("sans-serif", 14)
            .into_font()
            .color(&scale.text_colour(value_at(*at)))
            .pos(Pos::new(HPos::Center, VPos::Center));
        Text::new(label.clone(), *at, style)
    }))?;
    Ok(())
}

fn draw_obstacles<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, s: &Scenario) -> Drawn {
    let fill = RGBColor(110, 110, 120).mix(0.85);
    if !s.polygons.is_empty() {
        chart.draw_series(s.polygons.iter().flat_map(|z| {
            let ring: Vec<(f64, f64)> = z.ring().iter().map(|p| (p[0], p[1])).collect();
            let mut outline = ring.clone();
            outline.push(ring[0]);
            [
                Polygon::new(ring, fill.filled()).into_dyn(),
                PathElement::new(outline, BLACK.stroke_width(2)).into_dyn(),
            ]
        }))?;
    }
    if s.obstacles.is_empty() {
        return Ok(());
    }
    chart
        .draw_series(s.obstacles.iter().flat_map(|o| {
            let corners = [(o.x_km[0], o.y_km[0]), (o.x_km[1], o.y_km[1])];
            [
                Rectangle::new(corners, fill.filled()),
                Rectangle::new(corners, BLACK.stroke_width(2)),
            ]
        }))?
        .label("obstacle")
        .legend(move |(x, y)| Rectangle::new([(x - 6, y - 6), (x + 6, y + 6)], fill.filled()));
    Ok(())
}

/// Radars inside the region as red triangles where they stand; a radar outside it (its
/// detection still reaches in) as a hollow triangle on the region's edge, labelled with its
/// position and its distance and direction from the edge, so it is never mistaken for a
/// radar on the map.
fn draw_radars<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, s: &Scenario) -> Drawn {
    if s.radars.is_empty() {
        return Ok(());
    }
    let red = RGBColor(200, 0, 0);
    let radar = |at| {
        EmptyElement::at(at)
            + TriangleMarker::new((0, 0), 11, WHITE.filled())
            + TriangleMarker::new((0, 0), 8, red.filled())
    };
    let ([x0, x1], [y0, y1]) = (s.region.x_km, s.region.y_km);
    let inside = |p: [f64; 2]| (x0..=x1).contains(&p[0]) && (y0..=y1).contains(&p[1]);
    if s.radars.iter().any(|r| inside(r.position_km)) {
        chart
            .draw_series(
                s.radars
                    .iter()
                    .filter(|r| inside(r.position_km))
                    .map(|r| radar((r.position_km[0], r.position_km[1]))),
            )?
            .label("radar")
            .legend(move |(x, y)| TriangleMarker::new((x, y), 8, red.filled()));
    }
    let style = ("sans-serif", 13).into_font().color(&red);
    for r in s.radars.iter().filter(|r| !inside(r.position_km)) {
        let [px, py] = r.position_km;
        let edge = (px.clamp(x0, x1), py.clamp(y0, y1));
        let (dx, dy) = (px - edge.0, py - edge.1);
        // The label sits inside the map, away from the edge the radar lies beyond.
        let pos = Pos::new(
            if dx > 0.0 {
                HPos::Right
            } else if dx < 0.0 {
                HPos::Left
            } else {
                HPos::Center
            },
            if dy > 0.0 {
                VPos::Top
            } else if dy < 0.0 {
                VPos::Bottom
            } else {
                VPos::Center
            },
        );
        let offset = (
            if dx > 0.0 {
                -10
            } else if dx < 0.0 {
                10
            } else {
                0
            },
            if dy > 0.0 {
                12
            } else if dy < 0.0 {
                -12
            } else {
                0
            },
        );
        chart.draw_series(std::iter::once(
            EmptyElement::at(edge)
                // Hollow (an outline), unlike the filled marker of a radar on the map.
                + PathElement::new(
                    vec![(0, -8), (7, 4), (-7, 4), (0, -8)],
                    red.stroke_width(2),
                )
                + Text::new(
                    format!(
                        "radar at ({}, {}) km, {} km {} off the map",
                        fmt_num(px),
                        fmt_num(py),
                        fmt_num(dx.hypot(dy)),
                        compass(dx, dy)
                    ),
                    offset,
                    style.clone().pos(pos),
                ),
        ))?;
    }
    Ok(())
}

/// The compass direction of (dx, dy) (x east, y north) in eight words.
fn compass(dx: f64, dy: f64) -> &'static str {
    const WORDS: [&str; 8] = [
        "east",
        "north-east",
        "north",
        "north-west",
        "west",
        "south-west",
        "south",
        "south-east",
    ];
    let k = (dy.atan2(dx) / std::f64::consts::FRAC_PI_4)
        .round()
        .rem_euclid(8.0) as usize;
    WORDS[k]
}

/// Start (green disc), target (cross in a ring, with its tolerance box) and numbered waypoints.
fn draw_mission<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, s: &Scenario) -> Drawn {
    let m = &s.mission;
    let green = RGBColor(0, 150, 0);
    let start = (m.start_km[0], m.start_km[1]);
    chart
        .draw_series([EmptyElement::at(start)
            + Circle::new((0, 0), 8, WHITE.filled())
            + Circle::new((0, 0), 6, green.filled())])?
        .label("start")
        .legend(move |(x, y)| Circle::new((x, y), 6, green.filled()));

    let target = (m.target_km[0], m.target_km[1]);
    let tol = m.target_tolerance_km;
    if tol > 0.0 {
        chart.draw_series([Rectangle::new(
            [
                (target.0 - tol, target.1 - tol),
                (target.0 + tol, target.1 + tol),
            ],
            BLACK.stroke_width(1),
        )])?;
    }
    let target_mark = |at| {
        EmptyElement::at(at)
            + Circle::new((0, 0), 9, WHITE.filled())
            + Circle::new((0, 0), 9, BLACK.stroke_width(2))
            + Cross::new((0, 0), 5, BLACK.stroke_width(2))
    };
    chart
        .draw_series([target_mark(target)])?
        .label(if tol > 0.0 {
            format!("target (± {} km)", fmt_num(tol))
        } else {
            "target".to_string()
        })
        .legend(move |(x, y)| Cross::new((x, y), 5, BLACK.stroke_width(2)));

    if m.waypoints.is_empty() {
        return Ok(());
    }
    let purple = RGBColor(120, 0, 160);
    for w in m.waypoints.iter().filter(|w| w.tolerance_km > 0.0) {
        let (x, y, t) = (w.position_km[0], w.position_km[1], w.tolerance_km);
        chart.draw_series([Rectangle::new(
            [(x - t, y - t), (x + t, y + t)],
            purple.stroke_width(1),
        )])?;
    }
    chart
        .draw_series(m.waypoints.iter().enumerate().map(|(i, w)| {
            let label_style = ("sans-serif", 14, FontStyle::Bold)
                .into_font()
                .color(&purple)
                .pos(Pos::new(HPos::Left, VPos::Bottom));
            EmptyElement::at((w.position_km[0], w.position_km[1]))
                + Rectangle::new([(-5, -5), (5, 5)], WHITE.filled())
                + Rectangle::new([(-4, -4), (4, 4)], purple.filled())
                + Text::new(format!("{}", i + 1), (7, -5), label_style)
        }))?
        .label("waypoint (in order)")
        .legend(move |(x, y)| Rectangle::new([(x - 4, y - 4), (x + 4, y + 4)], purple.filled()));
    Ok(())
}

/// The polyline through the states, a dot per step and a velocity arrow per step.
fn draw_track<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    track: &DrawnTrack,
    arrow_s: f64,
) -> Drawn {
    let colour = track.colour;
    let Some(trajectory) = track.report.trajectory.as_ref() else {
        // Listed in the legend only.
        chart
            .draw_series(std::iter::empty::<EmptyElement<(f64, f64), DB>>())?
            .label(track.label.clone())
            .legend(move |(x, y)| Cross::new((x, y), 4, colour.stroke_width(2)));
        return Ok(());
    };
    let points: Vec<(f64, f64)> = trajectory
        .states
        .iter()
        .map(|s| (s.position_km[0], s.position_km[1]))
        .collect();
    chart
        .draw_series([PathElement::new(points.clone(), colour.stroke_width(2))])?
        .label(track.label.clone())
        .legend(move |(x, y)| {
            PathElement::new(vec![(x - 10, y), (x + 10, y)], colour.stroke_width(3))
        });
    chart.draw_series(
        points
            .iter()
            .map(|&p| EmptyElement::at(p) + Circle::new((0, 0), 3, colour.filled())),
    )?;
    // Arrows: a thin shaft from the state along v·arrow_s and a filled head (fixed size in
    // pixels, wider than the polyline) at its tip, so that the heads stay visible where the
    // shaft runs along the polyline.
    let arrows = trajectory.states.iter().filter_map(|s| {
        let (x, y) = (s.position_km[0], s.position_km[1]);
        let (dx, dy) = (s.velocity_kms[0] * arrow_s, s.velocity_kms[1] * arrow_s);
        let length = dx.hypot(dy);
        if length < 1e-9 {
            return None;
        }
        // Pixel y points down.
        let (ux, uy) = (dx / length, -dy / length);
        let head = |len: f64, half: f64| {
            let px = |along: f64, across: f64| {
                (
                    (along * ux - across * uy).round() as i32,
                    (along * uy + across * ux).round() as i32,
                )
            };
            vec![px(0.0, 0.0), px(-len, half), px(-len, -half)]
        };
        let tip = (x + dx, y + dy);
        Some(EmptyElement::at(tip) + Polygon::new(head(12.0, 5.0), colour.filled()))
    });
    let shafts = trajectory.states.iter().map(|s| {
        let (x, y) = (s.position_km[0], s.position_km[1]);
        let tip = (
            x + s.velocity_kms[0] * arrow_s,
            y + s.velocity_kms[1] * arrow_s,
        );
        PathElement::new(vec![(x, y), tip], colour.stroke_width(1))
    });
    chart.draw_series(shafts)?;
    chart.draw_series(arrows)?;
    Ok(())
}

/// Seconds of flight an arrow shows: half a step, kept so that an arrow at v_max is between
/// 3% and 8% of the region's smaller side, rounded to a readable number.
fn arrow_seconds(s: &Scenario) -> f64 {
    let span = (s.region.x_km[1] - s.region.x_km[0]).min(s.region.y_km[1] - s.region.y_km[0]);
    let v = s.vehicle.v_max_kms().max(1e-12);
    let seconds = (0.5 * s.time.dt_s).clamp(0.03 * span / v, 0.08 * span / v);
    round_readable(seconds)
}

/// 1, 2 or 5 times a power of ten, the nearest below or at `v`.
fn round_readable(v: f64) -> f64 {
    if v <= 0.0 || !v.is_finite() {
        return 1.0;
    }
    let p = 10f64.powf(v.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&c| c <= v * (1.0 + 1e-9))
        .unwrap_or(p)
}

/// The colour bar: a column of the scale's colours with ticks on its left, level with the
/// chart (`top` and `bottom` margins in pixels), its label above it.
fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: &ColourScale,
    top: u32,
    bottom: u32,
) -> Drawn {
    const LABEL_LINES: u32 = 3;
    let (a, b) = scale.axis_range();
    let mut bar = ChartBuilder::on(area)
        .margin_top(top + 16 * LABEL_LINES)
        .margin_bottom(bottom)
        .margin_left(12)
        .margin_right(4)
        .right_y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, a..b)?;
    let steps = 100;
    bar.draw_series((0..steps).map(|k| {
        let t0 = f64::from(k) / f64::from(steps);
        let t1 = f64::from(k + 1) / f64::from(steps);
        Rectangle::new(
            [(0.0, a + t0 * (b - a)), (1.0, a + t1 * (b - a))],
            scale.colour_at(0.5 * (t0 + t1)).filled(),
        )
    }))?;
    bar.draw_series([Rectangle::new([(0.0, a), (1.0, b)], BLACK.stroke_width(1))])?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(7)
        .y_label_formatter(&|v| scale.tick_label(*v))
        .label_style(("sans-serif", 13))
        .draw()?;
    // The label above the bar, wrapped at words to about 14 characters a line.
    let (w, _) = area.dim_in_pixel();
    let style = ("sans-serif", 13)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    let mut lines: Vec<String> = Vec::new();
    for word in scale.label.split(' ') {
        match lines.last_mut() {
            Some(line) if line.chars().count() + 1 + word.chars().count() <= 14 => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    for (i, line) in (0i32..).zip(lines.iter().take(LABEL_LINES as usize)) {
        let at = (w as i32 / 2, top as i32 + 16 * i);
        area.draw(&Text::new(line.clone(), at, style.clone()))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Words and numbers

/// Status, arrival time and exposures of a run, for a title or a legend label.
fn figures(r: &Report) -> String {
    let status = r.status.word();
    match (r.arrival_time_s(), r.exposure.as_ref()) {
        (Some(t), Some(e)) => format!(
            "{status}, arrival {} s, exposure {:.3e} linearised / {:.3e} true",
            fmt_num(t),
            e.exposure_linear,
            e.exposure_true
        ),
        (Some(t), None) => format!("{status}, arrival {} s", fmt_num(t)),
        (None, _) if r.trajectory.is_some() => format!("{status}, did not arrive"),
        (None, _) => format!("{status}, no trajectory"),
    }
}

/// A number without needless digits: 300, 2.5, 0.125.
fn fmt_num(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readable_rounding_and_numbers() {
        assert!((round_readable(10.0) - 10.0).abs() < 1e-12);
        assert!((round_readable(7.3) - 5.0).abs() < 1e-12);
        assert!((round_readable(0.031) - 0.02).abs() < 1e-12);
        assert_eq!(fmt_num(300.0), "300");
        assert_eq!(fmt_num(2.50), "2.5");
        assert_eq!(fmt_num(-0.0001), "0");
    }

    #[test]
    fn colour_scale_ends_and_log_positions() {
        let s = ColourScale::spanning("D", &[1e-5, 1e-4, f64::NAN, -1.0], true, HEAT);
        assert!((s.position(1e-5).unwrap()).abs() < 1e-12);
        assert!((s.position(1e-4).unwrap() - 1.0).abs() < 1e-12);
        assert!((s.position(10f64.powf(-4.5)).unwrap() - 0.5).abs() < 1e-12);
        assert!(s.position(-1.0).is_none());
        let RGBColor(r, g, b) = s.colour_at(0.0);
        assert_eq!((r, g, b), HEAT[0]);
        let RGBColor(r, g, b) = s.colour_at(1.0);
        assert_eq!((r, g, b), HEAT[HEAT.len() - 1]);
    }
}

// ---------------------------------------------------------------------------------------
// Trade-off front

/// One point of a time-versus-exposure plot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontMark {
    /// Arrival time in seconds.
    pub arrival_time_s: f64,
    /// Linearised exposure, D·s.
    pub exposure_linear: f64,
    /// True exposure, D·s.
    pub exposure_true: f64,
    /// Also an optimum of some weighted sum (drawn filled; unsupported points hollow).
    pub supported: bool,
}

struct FrontFigure<'a> {
    title: String,
    marks: &'a [FrontMark],
}

impl Drawable for FrontFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        root.fill(&WHITE)?;
        let t = |m: &FrontMark| m.arrival_time_s;
        let (t0, t1) = self
            .marks
            .iter()
            .map(t)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let (e0, e1) = self
            .marks
            .iter()
            .flat_map(|m| [m.exposure_linear, m.exposure_true])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let pad = |lo: f64, hi: f64| {
            let d = (hi - lo).abs().max(1e-12 * hi.abs().max(1.0)).max(1e-300);
            (lo - 0.08 * d, hi + 0.08 * d)
        };
        let ((t0, t1), (e0, e1)) = (pad(t0, t1), pad(e0, e1));
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 20, FontStyle::Bold))
            .margin(16)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA + 30)
            .build_cartesian_2d(t0..t1, e0..e1)?;
        chart
            .configure_mesh()
            .x_desc("arrival time [s]")
            .y_desc("exposure [D·s]")
            .y_label_formatter(&|v| {
                if *v == 0.0 {
                    "0".to_string()
                } else {
                    format!("{v:.3e}")
                }
            })
            .label_style(("sans-serif", 14))
            .draw()?;
        let linear = RGBColor(31, 90, 200);
        let exact = RGBColor(200, 60, 30);
        let series =
            |get: fn(&FrontMark) -> f64| self.marks.iter().map(move |m| (m.arrival_time_s, get(m)));
        chart
            .draw_series(LineSeries::new(
                series(|m| m.exposure_linear),
                linear.stroke_width(2),
            ))?
            .label("linearised exposure (filled: also a weighted-sum optimum)")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], linear.stroke_width(2))
            });
        chart
            .draw_series(LineSeries::new(
                series(|m| m.exposure_true),
                exact.stroke_width(2),
            ))?
            .label("true exposure")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], exact.stroke_width(2))
            });
        for m in self.marks {
            let style = if m.supported {
                linear.filled()
            } else {
                linear.stroke_width(2)
            };
            chart.draw_series(std::iter::once(Circle::new(
                (m.arrival_time_s, m.exposure_linear),
                6,
                style,
            )))?;
            chart.draw_series(std::iter::once(Circle::new(
                (m.arrival_time_s, m.exposure_true),
                4,
                exact.filled(),
            )))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
        Ok(())
    }
}

/// The trade-off front: linearised and true exposure against arrival time, one mark per
/// Pareto point (filled where a weighted sum also finds it).
pub fn plot_front(title: &str, marks: &[FrontMark], path: &Path) -> Result<(), crate::Error> {
    let bytes = render_front(title, marks, path)?;
    super::write_atomic(path, &bytes)
}

/// The figure of [`plot_front`] as the bytes of the file `path` names, without writing it.
pub fn render_front(
    title: &str,
    marks: &[FrontMark],
    path: &Path,
) -> Result<Vec<u8>, crate::Error> {
    let format = Format::of(path)?;
    if marks.is_empty() {
        return Err(output_error(path, "no front points to draw".into()));
    }
    render_bytes(
        &FrontFigure {
            title: title.to_string(),
            marks,
        },
        path,
        format,
    )
}
