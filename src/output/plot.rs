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
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::Report;
use crate::risk::{RiskFunction, RiskModel, RiskQuantity, RiskTable};
use crate::scenario::{HalfPlane, Scenario};

/// One trajectory to draw with its legend label.
#[derive(Debug, Clone)]
pub struct Track<'a> {
    /// The legend label (for several tracks the key figures are appended to it).
    pub label: String,
    /// The planning run whose trajectory is drawn.
    pub report: &'a Report,
}

/// Size in pixels (width, height) of the front figure. A map's size follows its region's
/// aspect ratio (its plot at most 760 × 620 pixels), the legend's rows and the width of its
/// title lines.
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
    let mut figure = Figure {
        title,
        subtitle: String::new(),
        scenario,
        heat,
        scale,
        cell_text: Vec::new(),
        mission: true,
        tracks: tracks
            .iter()
            .enumerate()
            .map(|(i, t)| DrawnTrack {
                name: t.label.clone(),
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
    let stride = figure.arrow_stride();
    figure.subtitle = format!(
        "heat map: exact {} at {} km altitude, worst heading; grid: risk cells; \
         arrows: velocity × {} s{}",
        q.symbol,
        fmt_num(scenario.vehicle.altitude_km),
        fmt_num(arrow_s),
        if stride > 1 {
            format!(", dots and arrows every {stride} steps")
        } else {
            String::new()
        }
    );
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
                format!("{}%", plain_number(pct, 1))
            } else {
                format!("{}%", fmt_num(pct))
            }
        } else if self.log {
            plain_number(10f64.powf(axis_value), 2)
        } else if self.hi <= 1.0 {
            format!("{:.1}%", 100.0 * axis_value)
        } else {
            fmt_num(axis_value)
        }
    }
}

/// A trajectory as drawn.
struct DrawnTrack<'a> {
    /// The track's name as given (what another track's legend entry refers to it by).
    name: String,
    /// The legend label: the name and, with several tracks, the figures.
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
    /// The picture's (width, height) in pixels.
    fn size(&self) -> (u32, u32) {
        FIGURE_SIZE
    }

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
        let (w, h) = item.size();
        let fail = |e: DrawError| output_error(path, format!("cannot draw: {}", e.0));
        let bytes = match format {
            Format::Svg => {
                let mut svg = String::new();
                {
                    let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
                    item.draw(&root).map_err(fail)?;
                    root.present().map_err(|e| fail(e.into()))?;
                }
                svg.into_bytes()
            }
            Format::Png => {
                let mut rgb = vec![0u8; w as usize * h as usize * 3];
                {
                    // Text through GlyphText: plotters' own rasteriser misplaces glyphs.
                    let backend = super::plot_text::GlyphText::new(BitMapBackend::with_buffer(
                        &mut rgb,
                        (w, h),
                    ))
                    .map_err(|m| output_error(path, m))?;
                    let root = backend.into_drawing_area();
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
    fn size(&self) -> (u32, u32) {
        self.boxes().size
    }

    /// The whole figure: titles, chart with its layers, colour bar, legend under the chart.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        root.fill(&WHITE)?;
        let boxes = self.boxes();
        let mut y = boxes.title.y;
        for (i, line) in self.title_lines().iter().enumerate() {
            let (size, bold, colour) = TITLE_STYLES[i.min(TITLE_STYLES.len() - 1)];
            let style = if bold {
                ("sans-serif", size, FontStyle::Bold).into_font()
            } else {
                ("sans-serif", size).into_font()
            };
            let style = style
                .color(&colour)
                .pos(Pos::new(HPos::Center, VPos::Center));
            let h = title_line_height(size);
            root.draw(&Text::new(
                line.clone(),
                (boxes.size.0 as i32 / 2, y + h / 2),
                style,
            ))?;
            y += h;
        }
        let plot = boxes.plot;
        // The chart's area: the plot box with the axes' label areas left of and under it,
        // and room above and right for the tick labels at the ends.
        let area = root.clone().shrink(
            (plot.x - Y_LABEL_AREA as i32, plot.y - PAD as i32),
            (
                (plot.w + Y_LABEL_AREA as i32 + PAD as i32) as u32,
                (plot.h + X_LABEL_AREA as i32 + PAD as i32) as u32,
            ),
        );
        let [x0, x1] = self.scenario.region.x_km;
        let [y0, y1] = self.scenario.region.y_km;
        let mut chart = ChartBuilder::on(&area)
            .margin_top(PAD)
            .margin_right(PAD)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x [km]")
            .y_desc("y [km]")
            .x_label_formatter(&|v| fmt_num(*v))
            .y_label_formatter(&|v| fmt_num(*v))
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
            let drawn = self.drawn_tracks();
            let stride = self.arrow_stride();
            for (track, over) in self.tracks.iter().zip(&drawn) {
                draw_track(&mut chart, track, self.arrow_s, stride, *over)?;
            }
            draw_mission(&mut chart, self.scenario)?;
        }
        let bar = root.clone().shrink(
            (boxes.bar.x, boxes.bar.y),
            (boxes.bar.w as u32, boxes.bar.h as u32),
        );
        draw_colour_bar(&bar, &self.scale)?;
        draw_legend(root, boxes.legend, &self.legend_rows())
    }
}

/// Title lines: (size in pixels, bold, colour) of the first, the second and the subtitle.
const TITLE_STYLES: [(u32, bool, RGBColor); 3] = [
    (22, true, BLACK),
    (17, false, BLACK),
    (13, false, GREY_TEXT),
];

/// The height of a title line of `size` pixels.
fn title_line_height(size: u32) -> i32 {
    (size as f64 * 1.45).round() as i32
}

/// A box in pixels: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rect {
    x: i32,
    y: i32,
    w: i32,
    h: i32,
}

impl Rect {
    fn right(&self) -> i32 {
        self.x + self.w
    }

    fn bottom(&self) -> i32 {
        self.y + self.h
    }

    /// Whether the two boxes share any pixel.
    #[cfg(test)]
    fn overlaps(&self, o: &Rect) -> bool {
        self.w > 0
            && self.h > 0
            && o.w > 0
            && o.h > 0
            && self.x < o.right()
            && o.x < self.right()
            && self.y < o.bottom()
            && o.y < self.bottom()
    }
}

/// Where everything of a map figure goes, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Boxes {
    /// The figure's (width, height).
    size: (u32, u32),
    /// The title lines' band.
    title: Rect,
    /// The chart's data area: the region, one km as long on both axes.
    plot: Rect,
    /// The colour bar's column (its label on top), level with the plot.
    bar: Rect,
    /// The legend's band under the x axis' labels (no height without a legend).
    legend: Rect,
}

/// Pixels: margin round the figure, padding round the chart, the axes' label areas, the
/// colour bar's column, the largest plot, a legend row.
const OUTER: i32 = 8;
const PAD: u32 = 12;
const X_LABEL_AREA: u32 = 45;
const Y_LABEL_AREA: u32 = 60;
const COLOUR_BAR_WIDTH: i32 = 115;
const MAX_PLOT_W: f64 = 760.0;
const MAX_PLOT_H: f64 = 620.0;
/// The colour bar needs this much height for its label and a few ticks.
const MIN_BAR_H: i32 = 190;
const LEGEND_ROW: i32 = 22;
const LEGEND_FONT: u32 = 14;

/// The layout of a map figure: the plot box has the region's aspect ratio (as large as
/// [`MAX_PLOT_W`] × [`MAX_PLOT_H`] allows), and the figure is cut to fit it, so a wide
/// region leaves no blank band; the title lines above, the colour bar to the right and
/// `legend_rows` legend rows under the x axis, outside the map.
///
/// The figure is at least `min_width` wide (its title lines' width): a narrow plot is then
/// centred under them.
fn layout(
    region_km: (f64, f64),
    title_heights: &[i32],
    legend_rows: usize,
    min_width: i32,
) -> Boxes {
    let ratio = (region_km.0 / region_km.1).clamp(1e-3, 1e3);
    let (mut w, mut h) = (MAX_PLOT_W, MAX_PLOT_W / ratio);
    if h > MAX_PLOT_H {
        (w, h) = (MAX_PLOT_H * ratio, MAX_PLOT_H);
    }
    let (w, h) = (w.round().max(1.0) as i32, h.round().max(1.0) as i32);
    let title_h: i32 = title_heights.iter().sum();
    let title = Rect {
        x: OUTER,
        y: OUTER,
        w: 0,
        h: title_h,
    };
    // Plot, its labels and the colour bar side by side, centred in the figure.
    let block = Y_LABEL_AREA as i32 + PAD as i32 + w + PAD as i32 + COLOUR_BAR_WIDTH;
    let width = (block + 2 * OUTER).max(min_width);
    let plot = Rect {
        x: (width - block) / 2 + Y_LABEL_AREA as i32 + PAD as i32,
        y: title.bottom() + PAD as i32,
        w,
        h,
    };
    let bar = Rect {
        x: plot.right() + PAD as i32,
        y: plot.y,
        w: COLOUR_BAR_WIDTH,
        h: h.max(MIN_BAR_H),
    };
    // Under the x axis' labels and, for a very wide region, under the colour bar too.
    let below_axis = (plot.bottom() + X_LABEL_AREA as i32).max(bar.bottom() + 4);
    let legend_h = if legend_rows == 0 {
        0
    } else {
        8 + LEGEND_ROW * legend_rows as i32
    };
    let legend = Rect {
        x: OUTER + PAD as i32,
        y: below_axis,
        w: width - 2 * (OUTER + PAD as i32),
        h: legend_h,
    };
    let height = legend.bottom().max(bar.bottom()) + OUTER;
    Boxes {
        size: (width as u32, height as u32),
        title: Rect {
            w: width - 2 * OUTER,
            ..title
        },
        plot,
        bar,
        legend,
    }
}

/// What a legend entry shows beside its words.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Swatch {
    Obstacle,
    Radar,
    Start,
    Target,
    Waypoint,
    /// A trajectory's line; dashed when drawn over an earlier one.
    Track {
        colour: RGBColor,
        dashed: bool,
    },
    /// A run without a trajectory.
    Missing {
        colour: RGBColor,
    },
    /// Nothing: the continuation of the entry above.
    Blank,
}

/// One legend row: its entries from the left.
type LegendRow = Vec<(Swatch, String)>;

/// The width of an entry: swatch, gap, words, space after.
fn legend_entry_width(label: &str) -> i32 {
    28 + super::plot_text::text_width(LEGEND_FONT as f32, label).ceil() as i32 + 18
}

/// A legend label in lines that fit `width` pixels as entries, broken after a comma or
/// before a parenthesis (a word where neither fits).
fn wrap_label(label: &str, width: i32) -> Vec<String> {
    let fits = |text: &str| legend_entry_width(text) <= width;
    let mut lines = Vec::new();
    let mut rest = label.trim().to_string();
    while !fits(&rest) {
        let breaks: Vec<usize> = rest
            .char_indices()
            .filter(|&(i, c)| (c == ' ' && rest[..i].ends_with(',')) || rest[i..].starts_with(" ("))
            .map(|(i, _)| i)
            .collect();
        let words: Vec<usize> = rest.match_indices(' ').map(|(i, _)| i).collect();
        let at = breaks
            .iter()
            .rev()
            .find(|&&i| fits(&rest[..i]))
            .or_else(|| words.iter().rev().find(|&&i| fits(&rest[..i])))
            .copied();
        let Some(at) = at.filter(|&i| i > 0) else {
            break;
        };
        lines.push(rest[..at].trim_end().to_string());
        rest = format!("  {}", rest[at..].trim_start());
    }
    lines.push(rest);
    lines
}

impl Figure<'_> {
    fn title_lines(&self) -> Vec<String> {
        let mut lines = self.title.clone();
        lines.push(self.subtitle.clone());
        lines
    }

    /// Steps between drawn arrows: [`figure_stride`] at this figure's scale.
    fn arrow_stride(&self) -> usize {
        let [x0, x1] = self.scenario.region.x_km;
        let px_per_km = f64::from(self.boxes().plot.w) / (x1 - x0);
        figure_stride(&self.tracks, self.arrow_s, px_per_km)
    }

    fn boxes(&self) -> Boxes {
        let [x0, x1] = self.scenario.region.x_km;
        let [y0, y1] = self.scenario.region.y_km;
        let heights: Vec<i32> = (0..self.title_lines().len())
            .map(|i| title_line_height(TITLE_STYLES[i.min(TITLE_STYLES.len() - 1)].0))
            .collect();
        // The title lines' width, bold measured as about 8 % wider than regular.
        let min_width = self
            .title_lines()
            .iter()
            .enumerate()
            .map(|(i, line)| {
                let (size, bold, _) = TITLE_STYLES[i.min(TITLE_STYLES.len() - 1)];
                let w = super::plot_text::text_width(size as f32, line);
                (if bold { 1.08 * w } else { w }).ceil() as i32 + 2 * OUTER + 8
            })
            .max()
            .unwrap_or(0);
        // The legend's rows depend on the width only, which the rows do not change.
        let width = layout((x1 - x0, y1 - y0), &heights, 0, min_width).legend.w;
        layout(
            (x1 - x0, y1 - y0),
            &heights,
            self.legend_rows_in(width).len(),
            min_width,
        )
    }

    fn legend_rows(&self) -> Vec<LegendRow> {
        self.legend_rows_in(self.boxes().legend.w)
    }

    /// The legend in rows of at most `width` pixels: the map's symbols packed side by side,
    /// then one row per track (its label carries its figures).
    fn legend_rows_in(&self, width: i32) -> Vec<LegendRow> {
        if !self.mission {
            return Vec::new();
        }
        let s = self.scenario;
        let mut symbols: Vec<(Swatch, String)> = Vec::new();
        if !s.obstacles.is_empty() || !s.polygons.is_empty() {
            symbols.push((Swatch::Obstacle, "obstacle".into()));
        }
        if s.radars.iter().any(|r| on_map(s, r.position_km)) {
            symbols.push((Swatch::Radar, "radar".into()));
        }
        symbols.push((Swatch::Start, "start".into()));
        let tol = s.mission.target_tolerance_km;
        symbols.push((
            Swatch::Target,
            if tol > 0.0 {
                format!("target (± {} km)", fmt_num(tol))
            } else {
                "target".into()
            },
        ));
        if !s.mission.waypoints.is_empty() {
            symbols.push((Swatch::Waypoint, "waypoint (in order)".into()));
        }
        let mut rows: Vec<LegendRow> = Vec::new();
        let mut used = width;
        for entry in symbols {
            let w = legend_entry_width(&entry.1);
            match rows.last_mut() {
                Some(row) if used + w <= width => {
                    row.push(entry);
                    used += w;
                }
                _ => {
                    rows.push(vec![entry]);
                    used = w;
                }
            }
        }
        let drawn = self.drawn_tracks();
        for (i, t) in self.tracks.iter().enumerate() {
            let swatch = if t.report.trajectory.is_some() {
                Swatch::Track {
                    colour: t.colour,
                    dashed: drawn[i].is_some(),
                }
            } else {
                Swatch::Missing { colour: t.colour }
            };
            let label = match drawn[i] {
                Some(Over { under, same: true }) => format!(
                    "{} (same path as {}: dashed over it)",
                    t.label, self.tracks[under].name
                ),
                Some(Over { under, same: false }) => format!(
                    "{} (drawn dashed: on top of {})",
                    t.label, self.tracks[under].name
                ),
                None => t.label.clone(),
            };
            for (k, line) in wrap_label(&label, width).into_iter().enumerate() {
                rows.push(vec![(if k == 0 { swatch } else { Swatch::Blank }, line)]);
            }
        }
        rows
    }

    /// For each track, the earlier track it would hide (see [`Over`]), if any.
    fn drawn_tracks(&self) -> Vec<Option<Over>> {
        let [x0, x1] = self.scenario.region.x_km;
        let [y0, y1] = self.scenario.region.y_km;
        // Two pixels of the largest plot, in km: paths closer than this look like one.
        let near_km = 2.0 * (x1 - x0).max(y1 - y0) / MAX_PLOT_W;
        let paths: Vec<Option<Vec<[f64; 2]>>> = self
            .tracks
            .iter()
            .map(|t| {
                t.report
                    .trajectory
                    .as_ref()
                    .map(|tr| tr.states.iter().map(|s| s.position_km).collect())
            })
            .collect();
        (0..paths.len())
            .map(|i| {
                let mine = paths[i].as_ref()?;
                (0..i).find_map(|j| {
                    let theirs = paths[j].as_ref()?;
                    let gap = path_gap_km(mine, theirs)?;
                    (gap <= near_km).then_some(Over {
                        under: j,
                        same: gap <= SAME_PATH_KM,
                    })
                })
            })
            .collect()
    }
}

/// Paths closer than this (1 mm) are the same path.
const SAME_PATH_KM: f64 = 1e-6;

/// A track drawn over an earlier one that it would hide: `under` is that track's index,
/// `same` says the two paths are equal (not merely within two pixels of each other).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Over {
    under: usize,
    same: bool,
}

/// The largest distance between the states of two paths of the same length (`None` for
/// paths of different lengths, which never look like one).
fn path_gap_km(a: &[[f64; 2]], b: &[[f64; 2]]) -> Option<f64> {
    (a.len() == b.len()).then(|| {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
            .fold(0.0, f64::max)
    })
}

/// Whether a point is in the scenario's region.
fn on_map(s: &Scenario, p: [f64; 2]) -> bool {
    let ([x0, x1], [y0, y1]) = (s.region.x_km, s.region.y_km);
    (x0..=x1).contains(&p[0]) && (y0..=y1).contains(&p[1])
}

/// The legend rows in the band `at`, each entry a swatch and its words.
fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    at: Rect,
    rows: &[LegendRow],
) -> Drawn {
    let font = ("sans-serif", LEGEND_FONT)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (r, row) in (0i32..).zip(rows) {
        let y = at.y + 8 + r * LEGEND_ROW + LEGEND_ROW / 2;
        let mut x = at.x;
        for (swatch, label) in row {
            draw_swatch(root, *swatch, (x + 11, y))?;
            root.draw(&Text::new(label.clone(), (x + 28, y), font.clone()))?;
            x += legend_entry_width(label);
        }
    }
    Ok(())
}

/// A legend swatch centred at `(x, y)` pixels, drawn as the map draws the thing.
fn draw_swatch<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    swatch: Swatch,
    (x, y): (i32, i32),
) -> Drawn {
    match swatch {
        Swatch::Obstacle => {
            root.draw(&Rectangle::new(
                [(x - 7, y - 7), (x + 7, y + 7)],
                OBSTACLE_FILL.filled(),
            ))?;
            root.draw(&Rectangle::new(
                [(x - 7, y - 7), (x + 7, y + 7)],
                BLACK.stroke_width(1),
            ))?;
        }
        Swatch::Radar => root.draw(&TriangleMarker::new((x, y), 8, RADAR_RED.filled()))?,
        Swatch::Start => root.draw(&Circle::new((x, y), 6, START_GREEN.filled()))?,
        Swatch::Target => {
            root.draw(&Circle::new((x, y), 8, BLACK.stroke_width(2)))?;
            root.draw(&Cross::new((x, y), 5, BLACK.stroke_width(2)))?;
        }
        Swatch::Waypoint => root.draw(&Rectangle::new(
            [(x - 4, y - 4), (x + 4, y + 4)],
            WAYPOINT_PURPLE.filled(),
        ))?,
        Swatch::Track { colour, dashed } => {
            if dashed {
                root.draw(&DashedPathElement::new(
                    vec![(x - 11, y), (x + 11, y)],
                    4,
                    3,
                    colour.stroke_width(3),
                ))?;
            } else {
                root.draw(&PathElement::new(
                    vec![(x - 11, y), (x + 11, y)],
                    colour.stroke_width(3),
                ))?;
            }
        }
        Swatch::Missing { colour } => {
            root.draw(&Cross::new((x, y), 4, colour.stroke_width(2)))?;
        }
        Swatch::Blank => {}
    }
    Ok(())
}

const OBSTACLE_FILL: RGBColor = RGBColor(130, 130, 140);
const RADAR_RED: RGBColor = RGBColor(200, 0, 0);
const START_GREEN: RGBColor = RGBColor(0, 150, 0);
const WAYPOINT_PURPLE: RGBColor = RGBColor(120, 0, 160);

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
    let fill = OBSTACLE_FILL.mix(0.85);
    if !s.polygons.is_empty() {
        let points = |r: &[[f64; 2]]| r.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>();
        let closed = |r: &[[f64; 2]]| {
            let mut line = points(r);
            line.push(line[0]);
            line
        };
        chart.draw_series(s.polygons.iter().flat_map(|z| {
            // A zone with holes is filled piece by piece (the pieces leave the holes out).
            let fills: Vec<Vec<[f64; 2]>> = if z.holes_km.is_empty() {
                vec![z.ring()]
            } else {
                z.convex_pieces().into_iter().map(|p| p.vertices).collect()
            };
            let mut elements: Vec<_> = fills
                .iter()
                .map(|r| Polygon::new(points(r), fill.filled()).into_dyn())
                .collect();
            elements.extend(
                std::iter::once(z.ring())
                    .chain(z.holes())
                    .map(|r| PathElement::new(closed(&r), BLACK.stroke_width(2)).into_dyn()),
            );
            elements
        }))?;
    }
    // A non-convex region: its outside within the frame washed out, piece by piece.
    let ([x0, x1], [y0, y1]) = (s.region.x_km, s.region.y_km);
    let frame = [
        ([-1.0, 0.0], -x0),
        ([1.0, 0.0], x1),
        ([0.0, -1.0], -y0),
        ([0.0, 1.0], y1),
    ];
    chart.draw_series(s.region.outside_pieces().into_iter().map(|mut piece| {
        piece
            .edges
            .extend(frame.iter().map(|&(normal, offset_km)| HalfPlane {
                normal,
                offset_km,
                diagonal: false,
            }));
        let corners: Vec<(f64, f64)> = piece.corners().iter().map(|p| (p[0], p[1])).collect();
        Polygon::new(corners, WHITE.mix(0.75).filled())
    }))?;
    if let Some(ring) = s.region.polygon_ring() {
        let mut line: Vec<(f64, f64)> = ring.iter().map(|p| (p[0], p[1])).collect();
        line.push(line[0]);
        chart.draw_series(std::iter::once(PathElement::new(
            line,
            BLACK.stroke_width(3),
        )))?;
    }
    if s.obstacles.is_empty() {
        return Ok(());
    }
    chart.draw_series(s.obstacles.iter().flat_map(|o| {
        let corners = [(o.x_km[0], o.y_km[0]), (o.x_km[1], o.y_km[1])];
        [
            Rectangle::new(corners, fill.filled()),
            Rectangle::new(corners, BLACK.stroke_width(2)),
        ]
    }))?;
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
    let red = RADAR_RED;
    let radar = |at| {
        EmptyElement::at(at)
            + TriangleMarker::new((0, 0), 11, WHITE.filled())
            + TriangleMarker::new((0, 0), 8, red.filled())
    };
    let ([x0, x1], [y0, y1]) = (s.region.x_km, s.region.y_km);
    let inside = |p: [f64; 2]| on_map(s, p);
    chart.draw_series(
        s.radars
            .iter()
            .filter(|r| inside(r.position_km))
            .map(|r| radar((r.position_km[0], r.position_km[1]))),
    )?;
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
    let start = (m.start_km[0], m.start_km[1]);
    chart.draw_series([EmptyElement::at(start)
        + Circle::new((0, 0), 8, WHITE.filled())
        + Circle::new((0, 0), 6, START_GREEN.filled())])?;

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
    chart.draw_series([target_mark(target)])?;

    if m.waypoints.is_empty() {
        return Ok(());
    }
    let purple = WAYPOINT_PURPLE;
    for w in m.waypoints.iter().filter(|w| w.tolerance_km > 0.0) {
        let (x, y, t) = (w.position_km[0], w.position_km[1], w.tolerance_km);
        chart.draw_series([Rectangle::new(
            [(x - t, y - t), (x + t, y + t)],
            purple.stroke_width(1),
        )])?;
    }
    chart.draw_series(m.waypoints.iter().enumerate().map(|(i, w)| {
        let label_style = ("sans-serif", 14, FontStyle::Bold)
            .into_font()
            .color(&purple)
            .pos(Pos::new(HPos::Left, VPos::Bottom));
        EmptyElement::at((w.position_km[0], w.position_km[1]))
            + Rectangle::new([(-5, -5), (5, 5)], WHITE.filled())
            + Rectangle::new([(-4, -4), (4, 4)], purple.filled())
            + Text::new(format!("{}", i + 1), (7, -5), label_style)
    }))?;
    Ok(())
}

/// The polyline through the states, a dot and a velocity arrow every `stride` steps (and at
/// the last state). A track `over` an earlier one it would hide is drawn as a dashed line
/// only, so that the earlier track shows between the dashes.
fn draw_track<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    track: &DrawnTrack,
    arrow_s: f64,
    stride: usize,
    over: Option<Over>,
) -> Drawn {
    let colour = track.colour;
    let Some(trajectory) = track.report.trajectory.as_ref() else {
        // Listed in the legend only.
        return Ok(());
    };
    let points: Vec<(f64, f64)> = trajectory
        .states
        .iter()
        .map(|s| (s.position_km[0], s.position_km[1]))
        .collect();
    if over.is_some() {
        chart.draw_series([DashedPathElement::new(points, 8, 6, colour.stroke_width(3))])?;
        return Ok(());
    }
    chart.draw_series([PathElement::new(points.clone(), colour.stroke_width(2))])?;
    let last = trajectory.states.len().saturating_sub(1);
    let marked = |k: usize| k.is_multiple_of(stride.max(1)) || k == last;
    chart.draw_series(
        points
            .iter()
            .enumerate()
            .filter(|(k, _)| marked(*k))
            .map(|(_, &p)| EmptyElement::at(p) + Circle::new((0, 0), 3, colour.filled())),
    )?;
    let states = || {
        trajectory
            .states
            .iter()
            .enumerate()
            .filter(|(k, _)| marked(*k))
            .map(|(_, s)| s)
    };
    // Arrows: a thin shaft from the state along v·arrow_s and a filled head (fixed size in
    // pixels, wider than the polyline) at its tip, so that the heads stay visible where the
    // shaft runs along the polyline.
    let arrows = states().filter_map(|s| {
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
    let shafts = states().map(|s| {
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

/// Steps between two drawn arrows (and dots) so that they stand at least
/// [`MIN_ARROW_SPACING_PX`] apart and do not run into each other: `step_px` is the mean
/// distance flown in a step, `arrow_px` an arrow's length at that speed, both in pixels.
fn arrow_stride(step_px: f64, arrow_px: f64) -> usize {
    let want = MIN_ARROW_SPACING_PX.max(1.2 * arrow_px);
    if step_px.is_nan() || step_px <= 0.0 || !want.is_finite() {
        return 1;
    }
    ((want / step_px).ceil() as usize).max(1)
}

/// The closest that two drawn arrows stand, in pixels.
const MIN_ARROW_SPACING_PX: f64 = 20.0;

/// One arrow stride for all the tracks of a figure, from the track with the shortest mean
/// step (so that no track is cluttered), at `px_per_km` pixels per km.
fn figure_stride(tracks: &[DrawnTrack], arrow_s: f64, px_per_km: f64) -> usize {
    tracks
        .iter()
        .filter_map(|t| t.report.trajectory.as_ref())
        .filter(|tr| tr.states.len() > 1)
        .map(|tr| {
            let steps = (tr.states.len() - 1) as f64;
            let length: f64 = tr
                .states
                .windows(2)
                .map(|w| {
                    let (a, b) = (w[0].position_km, w[1].position_km);
                    (b[0] - a[0]).hypot(b[1] - a[1])
                })
                .sum();
            let step_km = length / steps;
            // At the mean speed of the track an arrow is step_km · arrow_s / dt long.
            let arrow_km = step_km * arrow_s / tr.dt_s.max(1e-12);
            arrow_stride(step_km * px_per_km, arrow_km * px_per_km)
        })
        .max()
        .unwrap_or(1)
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

/// The colour bar: its label on top of `area`, under it a column of the scale's colours
/// with ticks on its right, down to the bottom of `area`.
fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: &ColourScale,
) -> Drawn {
    const LABEL_LINES: u32 = 3;
    let (a, b) = scale.axis_range();
    let mut bar = ChartBuilder::on(area)
        .margin_top(16 * LABEL_LINES)
        .margin_bottom(0)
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
        let at = (w as i32 / 2, 16 * i);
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
            "{status}, arrival {} s, exposure {} linearised / {} true",
            fmt_num(t),
            plain_number(e.exposure_linear, 4),
            plain_number(e.exposure_true, 4)
        ),
        (Some(t), None) => format!("{status}, arrival {} s", fmt_num(t)),
        (None, _) if r.trajectory.is_some() => format!("{status}, did not arrive"),
        (None, _) => format!("{status}, no trajectory"),
    }
}

/// A number in `digits` significant digits as one reads it: plain decimals from 0.001 to a
/// million (8, 0.01863, 27000), a power of ten outside (7.9 × 10⁻⁵, 3 × 10⁷), never the
/// `e` notation of a program (`8.000e0`). Trailing zeros are dropped (0.188, not 0.1880).
///
/// ```
/// use uavmilp::output::plot::plain_number;
/// assert_eq!(plain_number(0.018631, 4), "0.01863");
/// assert_eq!(plain_number(7.9e-5, 2), "7.9 × 10⁻⁵");
/// ```
pub fn plain_number(v: f64, digits: usize) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let digits = digits.max(1);
    let exponent = v.abs().log10().floor() as i32;
    // Round to the digits first: 9.999 at two digits is 10, one power up.
    let rounded = {
        let unit = 10f64.powi(exponent + 1 - digits as i32);
        (v / unit).round() * unit
    };
    let exponent = rounded.abs().log10().floor() as i32;
    if (-3..6).contains(&exponent) {
        let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
        let s = format!("{rounded:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        return s;
    }
    let mantissa = rounded / 10f64.powi(exponent);
    let m = format!("{mantissa:.prec$}", prec = digits - 1);
    let m = if m.contains('.') {
        m.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        m
    };
    let power = superscript(exponent);
    if m == "1" {
        format!("10{power}")
    } else {
        format!("{m} × 10{power}")
    }
}

/// An integer in superscript digits: −5 → "⁻⁵".
fn superscript(n: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut out = String::new();
    if n < 0 {
        out.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        out.push(DIGITS[c as usize - '0' as usize]);
    }
    out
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

    /// Issue #20: numbers read as numbers, never `8.000e0` or `0.0000e0`.
    #[test]
    fn significant_digits_in_plain_notation() {
        assert_eq!(plain_number(8.0, 4), "8");
        assert_eq!(plain_number(0.0, 4), "0");
        assert_eq!(plain_number(-0.0, 4), "0");
        assert_eq!(plain_number(0.018631, 4), "0.01863");
        assert_eq!(plain_number(7.920968, 4), "7.921");
        assert_eq!(plain_number(27000.0, 4), "27000");
        assert_eq!(plain_number(0.5, 2), "0.5");
        assert_eq!(plain_number(0.001, 2), "0.001");
        assert_eq!(plain_number(7.9e-5, 2), "7.9 × 10⁻⁵");
        assert_eq!(plain_number(1e-14, 2), "10⁻¹⁴");
        assert_eq!(
            plain_number(9.99e-4, 2),
            "0.001",
            "rounding carries into the next power"
        );
        assert_eq!(plain_number(2.5e7, 2), "2.5 × 10⁷");
        assert_eq!(plain_number(-3.25, 3), "-3.25");
        for v in [8.0, 0.0, 1e-9, 123456.0, 1e12, 0.0042] {
            let text = plain_number(v, 4);
            assert!(!text.contains('e'), "{v}: {text}");
        }
    }

    fn region(w: f64, h: f64) -> Boxes {
        layout((w, h), &[32, 25, 19], 5, 0)
    }

    /// A tall region's figure is as wide as its title lines, the plot centred under them
    /// (long-diagonal's 70 × 100 km map cut its title at both ends).
    #[test]
    fn a_narrow_figure_keeps_its_titles() {
        let narrow = layout((5.0, 40.0), &[32, 25, 19], 2, 0);
        let wide = layout((5.0, 40.0), &[32, 25, 19], 2, 900);
        assert!(narrow.size.0 < 900);
        assert_eq!(wide.size.0, 900);
        assert_eq!(wide.plot.w, narrow.plot.w);
        let left = wide.plot.x - Y_LABEL_AREA as i32 - PAD as i32;
        let right = wide.size.0 as i32 - wide.bar.right();
        assert!((left - right).abs() <= 2, "centred: {wide:?}");
    }

    /// Issue #20: the legend lies outside the map, under the x axis' labels, whatever the
    /// region's shape, and inside the figure.
    #[test]
    fn the_legend_never_covers_the_map() {
        for (w, h) in [
            (12.0, 12.0),
            (90.0, 40.0),
            (24.0, 13.5),
            (5.0, 40.0),
            (400.0, 1.0),
        ] {
            let b = region(w, h);
            let axis = Rect {
                h: b.plot.h + X_LABEL_AREA as i32,
                ..b.plot
            };
            assert!(!b.legend.overlaps(&axis), "{w}×{h}: {b:?}");
            assert!(!b.legend.overlaps(&b.bar), "{w}×{h}: {b:?}");
            assert!(!b.legend.overlaps(&b.title), "{w}×{h}: {b:?}");
            assert!(!b.plot.overlaps(&b.bar), "{w}×{h}: {b:?}");
            assert!(b.legend.right() <= b.size.0 as i32 && b.legend.bottom() <= b.size.1 as i32);
            assert!(b.bar.right() <= b.size.0 as i32 && b.bar.bottom() <= b.size.1 as i32);
        }
    }

    /// Issue #20: the plot has the region's aspect ratio and the figure is cut to it, so a
    /// wide region leaves no blank band above or below the map.
    #[test]
    fn the_figure_fits_the_region() {
        for (w, h) in [(12.0, 12.0), (90.0, 40.0), (24.0, 13.5), (5.0, 40.0)] {
            let b = region(w, h);
            let ratio = f64::from(b.plot.w) / f64::from(b.plot.h);
            assert!((ratio - w / h).abs() < 0.01 * w / h, "{w}×{h}: {b:?}");
            // Under the plot: its axis labels, then the legend, then the margin.
            let below = b.size.1 as i32 - b.plot.bottom() - X_LABEL_AREA as i32;
            assert_eq!(below, b.legend.h + OUTER, "{w}×{h}: {b:?}");
            assert!(b.plot.w <= MAX_PLOT_W as i32 && b.plot.h <= MAX_PLOT_H as i32);
        }
        let wide = region(90.0, 40.0);
        assert_eq!(wide.plot.w, MAX_PLOT_W as i32);
        assert!(
            wide.size.1 < 650,
            "a 90 × 40 km map is not 800 px tall: {wide:?}"
        );
        let tall = region(5.0, 40.0);
        assert_eq!(tall.plot.h, MAX_PLOT_H as i32);
        assert!(tall.size.0 < 400, "a 5 × 40 km map is narrow: {tall:?}");
    }

    /// Issue #20: at 200 steps over a long region the arrows are thinned to a readable
    /// spacing; where steps are long, every step keeps its arrow.
    #[test]
    fn arrows_are_thinned_on_long_paths() {
        assert_eq!(arrow_stride(30.0, 15.0), 1);
        assert_eq!(arrow_stride(4.0, 2.0), 5);
        assert_eq!(arrow_stride(4.0, 40.0), 12, "long arrows need more room");
        assert_eq!(arrow_stride(0.0, 0.0), 1);
        assert_eq!(arrow_stride(f64::NAN, 1.0), 1);
    }

    #[test]
    fn long_legend_labels_wrap_at_commas() {
        let label = "μ2 = 28000: optimal, arrival 220 s, exposure 0.01778 linearised / 0.01785 \
                     true (same path as μ2 = 27000: dashed over it)";
        let lines = wrap_label(label, 500);
        assert!(lines.len() >= 2, "{lines:?}");
        for line in &lines {
            assert!(legend_entry_width(line) <= 500, "{line:?}");
        }
        let joined: String = lines.iter().map(|l| l.trim()).collect::<Vec<_>>().join(" ");
        assert_eq!(joined, label);
        assert_eq!(wrap_label("start", 500), ["start"]);
    }

    #[test]
    fn paths_apart_and_alike() {
        let a = [[0.0, 0.0], [1.0, 1.0]];
        let b = [[0.0, 0.0], [1.0, 1.5]];
        assert_eq!(path_gap_km(&a, &a), Some(0.0));
        assert!((path_gap_km(&a, &b).unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(path_gap_km(&a, &a[..1]), None);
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
    /// The exposure's unit on the y axis ("D·s", or dimensionless with P_D models).
    exposure_axis: String,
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
            .y_desc(format!("exposure [{}]", self.exposure_axis))
            .x_label_formatter(&|v| plain_number(*v, 4))
            .y_label_formatter(&|v| plain_number(*v, 4))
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
    render_front_of(title, "D·s", marks, path)
}

/// [`render_front`] with the exposure's unit for the y axis as the scenario states it
/// ([`RiskQuantity::exposure_axis`]: "D·s", or dimensionless with P_D models).
pub fn render_front_of(
    title: &str,
    exposure_axis: &str,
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
            exposure_axis: exposure_axis.to_string(),
            marks,
        },
        path,
        format,
    )
}
