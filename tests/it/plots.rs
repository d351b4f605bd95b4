//! The pictures: trajectory plots and risk maps in SVG and PNG, checked by parsing what was
//! written (XML for SVG, a decoded image for PNG).

use std::path::Path;
use std::sync::OnceLock;

use crate::common::{names_in, scratch};
use uavmilp::output::plot::{
    FrontMark, Track, plot_front, plot_risk_maps, plot_trajectories, track_colour,
};
use uavmilp::{PlanOptions, Report, Scenario, plan};

/// The paper's scenario with μ2 = 0 (minimum time): solves in well under a second.
fn fast_scenario() -> Scenario {
    let mut s = Scenario::paper_fig6();
    s.objective.mu_risk = 0.0;
    s
}

/// The report of `fast_scenario`, solved once for all tests.
fn report() -> &'static Report {
    static REPORT: OnceLock<Report> = OnceLock::new();
    REPORT.get_or_init(|| {
        let r = plan(&fast_scenario(), &PlanOptions::default()).unwrap();
        assert!(r.has_verified_trajectory(), "{:?}", r.status);
        r
    })
}

fn hex((r, g, b): (u8, u8, u8)) -> String {
    format!("#{r:02X}{g:02X}{b:02X}")
}

fn colour_of(index: usize) -> (u8, u8, u8) {
    let c = track_colour(index);
    (c.0, c.1, c.2)
}

/// All text of the SVG's `<text>` elements.
fn svg_texts(doc: &roxmltree::Document) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

/// Polylines stroked in `colour` with exactly `points` vertices.
fn polylines(doc: &roxmltree::Document, colour: (u8, u8, u8), points: usize) -> usize {
    let stroke = hex(colour);
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(stroke.as_str()))
        .filter(|n| {
            n.attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .count()
                == points
        })
        .count()
}

/// Decodes a PNG: (width, height, RGB bytes).
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn pixels_of(rgb: &[u8], colour: (u8, u8, u8)) -> usize {
    rgb.chunks_exact(3)
        .filter(|p| (p[0], p[1], p[2]) == colour)
        .count()
}

fn distinct_colours(rgb: &[u8]) -> usize {
    let set: std::collections::HashSet<(u8, u8, u8)> =
        rgb.chunks_exact(3).map(|p| (p[0], p[1], p[2])).collect();
    set.len()
}

#[test]
fn svg_of_one_track_has_its_polyline_labels_and_title() {
    let dir = scratch("one-svg");
    let path = dir.join("trajectory.svg");
    let r = report();
    let tracks = [Track {
        label: "minimum time".into(),
        report: r,
    }];
    plot_trajectories(&fast_scenario(), &tracks, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("the SVG is well-formed XML");
    let states = r.trajectory.as_ref().unwrap().states.len();
    assert!(states > 5);
    assert_eq!(
        polylines(&doc, colour_of(0), states),
        1,
        "one polyline through the {states} states in the track's colour"
    );
    assert_eq!(polylines(&doc, colour_of(1), states), 0, "no second track");
    let texts = svg_texts(&doc);
    let has = |s: &str| texts.iter().any(|t| t.contains(s));
    for expected in [
        "x [km]",
        "y [km]",
        "minimum time",
        "paper-fig6",
        "start",
        "target",
    ] {
        assert!(has(expected), "no text {expected:?} in {texts:?}");
    }
    let arrival = format!("arrival {} s", r.arrival_time_s().unwrap());
    assert!(
        has(&arrival),
        "title names the arrival: {arrival:?} in {texts:?}"
    );
    assert!(
        has("linearised") && has("true"),
        "title names both exposures"
    );
    assert_eq!(names_in(&dir), ["trajectory.svg"], "no temporary left");
}

#[test]
fn svg_of_two_tracks_has_two_coloured_polylines_and_both_labels() {
    let dir = scratch("two-svg");
    let path = dir.join("both.svg");
    let r = report();
    // A second path 1 km north of the first (the same path would be drawn dashed over it).
    let mut shifted = r.clone();
    for state in &mut shifted.trajectory.as_mut().unwrap().states {
        state.position_km[1] += 1.0;
    }
    let tracks = [
        Track {
            label: "first run".into(),
            report: r,
        },
        Track {
            label: "second run".into(),
            report: &shifted,
        },
    ];
    plot_trajectories(&fast_scenario(), &tracks, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let states = r.trajectory.as_ref().unwrap().states.len();
    assert_ne!(colour_of(0), colour_of(1));
    assert_eq!(polylines(&doc, colour_of(0), states), 1);
    assert_eq!(polylines(&doc, colour_of(1), states), 1);
    let texts = svg_texts(&doc);
    for label in ["first run", "second run"] {
        let entry = texts
            .iter()
            .find(|t| t.starts_with(label))
            .unwrap_or_else(|| panic!("no legend entry {label:?} in {texts:?}"));
        assert!(
            entry.contains("optimal") && entry.contains("exposure"),
            "figures in the legend: {entry:?}"
        );
    }
}

#[test]
fn png_has_the_figure_size_and_shows_the_track() {
    let dir = scratch("png");
    let path = dir.join("trajectory.png");
    let tracks = [Track {
        label: "minimum time".into(),
        report: report(),
    }];
    plot_trajectories(&fast_scenario(), &tracks, &path).unwrap();
    let (w, h, rgb) = decode_png(&path);
    // The paper's region is square: a square plot, the legend under it.
    assert!(
        (700..=1000).contains(&w) && (700..=1000).contains(&h),
        "{w} × {h}"
    );
    assert!(
        distinct_colours(&rgb) > 50,
        "a real picture, not a flat colour"
    );
    assert!(
        pixels_of(&rgb, colour_of(0)) > 100,
        "the track's colour is drawn"
    );
    // Text is rendered (the embedded font): the title's black pixels are in the top band.
    let top_dark = rgb[..(w * 40 * 3) as usize]
        .chunks_exact(3)
        .filter(|p| p.iter().all(|&c| c < 80))
        .count();
    assert!(top_dark > 100, "title text drawn: {top_dark} dark pixels");
}

#[test]
fn a_track_without_trajectory_is_only_listed() {
    let dir = scratch("none");
    let path = dir.join("none.svg");
    let mut failed = report().clone();
    failed.trajectory = None;
    failed.exposure = None;
    failed.status = uavmilp::PlanStatus::Infeasible;
    let tracks = [
        Track {
            label: "solved".into(),
            report: report(),
        },
        Track {
            label: "unsolved".into(),
            report: &failed,
        },
    ];
    plot_trajectories(&fast_scenario(), &tracks, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let texts = svg_texts(&doc);
    assert!(
        texts
            .iter()
            .any(|t| t.contains("unsolved") && t.contains("infeasible")),
        "{texts:?}"
    );
    let stroke = hex(colour_of(1));
    let long = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(stroke.as_str()))
        .filter(|n| {
            n.attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .count()
                > 5
        })
        .count();
    assert_eq!(long, 0, "nothing drawn for the missing trajectory");
}

#[test]
fn a_bad_extension_is_an_error_naming_the_path_and_writes_nothing() {
    let dir = scratch("bad");
    let tracks = [Track {
        label: "x".into(),
        report: report(),
    }];
    for name in ["trajectory.jpg", "trajectory", "trajectory.svg.txt"] {
        let path = dir.join(name);
        match plot_trajectories(&fast_scenario(), &tracks, &path) {
            Err(uavmilp::Error::Output { path: p, message }) => {
                assert!(p.ends_with(name), "{p}");
                assert!(
                    message.contains(".svg") && message.contains(".png"),
                    "{message}"
                );
            }
            other => panic!("{name}: {other:?}"),
        }
    }
    match plot_risk_maps(&fast_scenario(), &dir.join("maps"), "pdf") {
        Err(uavmilp::Error::Output { path, message }) => {
            assert!(path.ends_with(".pdf"), "{path}");
            assert!(message.contains(".svg") && message.contains(".png"));
        }
        other => panic!("{other:?}"),
    }
    assert!(names_in(&dir).is_empty(), "{:?}", names_in(&dir));
}

#[test]
fn risk_maps_write_three_svg_files_with_the_cell_errors() {
    let root = scratch("maps-svg");
    let dir = root.join("out");
    let s = fast_scenario();
    let paths = plot_risk_maps(&s, &dir, "svg").unwrap();
    let names: Vec<_> = paths
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["detection.svg", "linearised.svg", "relative-error.svg"]
    );
    assert_eq!(
        names_in(&dir),
        ["detection.svg", "linearised.svg", "relative-error.svg"]
    );
    let cells = (s.x_breaks_km().len() - 1) * (s.y_breaks_km().len() - 1);
    for path in &paths {
        let text = std::fs::read_to_string(path).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let texts = svg_texts(&doc);
        assert!(texts.iter().any(|t| t == "x [km]"), "{path:?}");
        let percents = texts
            .iter()
            .filter(|t| t.ends_with('%') && t.chars().next().is_some_and(|c| c.is_ascii_digit()))
            .count();
        if path.ends_with("relative-error.svg") {
            assert!(
                percents >= cells,
                "one figure per cell: {percents} < {cells}"
            );
        } else {
            assert_eq!(percents, 0, "{path:?}: no cell figures on the D maps");
        }
    }
}

#[test]
fn risk_maps_write_three_png_files() {
    let dir = scratch("maps-png");
    let paths = plot_risk_maps(&fast_scenario(), &dir, ".png").unwrap();
    assert_eq!(paths.len(), 3);
    let mut pictures = Vec::new();
    for path in &paths {
        let (w, h, rgb) = decode_png(path);
        assert!(
            (700..=1000).contains(&w) && (600..=1000).contains(&h),
            "{path:?}: {w} × {h}"
        );
        assert!(distinct_colours(&rgb) > 50, "{path:?} is not flat");
        pictures.push(rgb);
    }
    assert_ne!(pictures[0], pictures[1], "D and D_L differ");
    assert_ne!(pictures[1], pictures[2]);
}

/// Issue #20.5: a radar outside the region is not drawn as if it stood on the region's edge:
/// the map marks it as off the map with its position, distance and direction.
#[test]
fn a_radar_outside_the_region_is_marked_off_the_map() {
    let root = scratch("radar-off-map");
    let s = Scenario::from_file(Path::new("scenarios/heading-low-altitude.toml")).unwrap();
    // The radar at (0, 0) is 4.5 km south of the region's southern edge y = 4.5.
    assert_eq!(s.radars[0].position_km, [0.0, 0.0]);
    assert_eq!(s.region.y_km[0], 4.5);
    let paths = plot_risk_maps(&s, &root.join("out"), "svg").unwrap();
    let red = hex((200, 0, 0));
    for path in &paths {
        let text = std::fs::read_to_string(path).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let texts = svg_texts(&doc);
        assert!(
            texts
                .iter()
                .any(|t| t.contains("radar at (0, 0) km, 4.5 km south off the map")),
            "{path:?}: {texts:?}"
        );
        // No filled red radar marker: the one radar is not on the map.
        let filled = doc
            .descendants()
            .filter(|n| n.has_tag_name("polygon"))
            .filter(|n| {
                n.attribute("fill")
                    .is_some_and(|f| f.eq_ignore_ascii_case(&red))
            })
            .count();
        assert_eq!(filled, 0, "{path:?}");
    }
}

/// Issue #20: no number in a picture is written as a program writes it (`8.000e0`,
/// `1.863e-2`, `0.0000e0`): titles, legends, axis ticks and colour bars.
#[test]
fn no_number_in_a_picture_is_in_e_notation() {
    let dir = scratch("plain-numbers");
    let e_notation = |t: &str| {
        let b = t.as_bytes();
        (1..b.len().saturating_sub(1)).any(|i| {
            b[i] == b'e'
                && b[i - 1].is_ascii_digit()
                && (b[i + 1].is_ascii_digit() || b[i + 1] == b'-' || b[i + 1] == b'+')
        })
    };
    let tracks = [Track {
        label: "minimum time".into(),
        report: report(),
    }];
    let path = dir.join("map.svg");
    plot_trajectories(&fast_scenario(), &tracks, &path).unwrap();
    let front = dir.join("front.svg");
    let marks = [
        FrontMark {
            arrival_time_s: 160.0,
            exposure_linear: 8.0,
            exposure_true: 7.75,
            supported: true,
        },
        FrontMark {
            arrival_time_s: 220.0,
            exposure_linear: 0.0,
            exposure_true: 0.018,
            supported: false,
        },
    ];
    plot_front("front", &marks, &front).unwrap();
    let maps = plot_risk_maps(&fast_scenario(), &dir.join("maps"), "svg").unwrap();
    for file in [path, front].iter().chain(&maps) {
        let text = std::fs::read_to_string(file).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let texts = svg_texts(&doc);
        assert!(texts.len() > 5, "{file:?}");
        let bad: Vec<&String> = texts.iter().filter(|t| e_notation(t)).collect();
        assert!(bad.is_empty(), "{file:?}: {bad:?}");
    }
}

/// Issue #20: a track with the same path as an earlier one (μ2 = 27000 and 28000 in the
/// paper's sweep) is drawn dashed over it and says so in the legend, instead of hiding it.
#[test]
fn a_track_on_the_same_path_is_dashed_and_named() {
    let dir = scratch("same-path");
    let path = dir.join("same.svg");
    let tracks = [
        Track {
            label: "first".into(),
            report: report(),
        },
        Track {
            label: "second".into(),
            report: report(),
        },
    ];
    plot_trajectories(&fast_scenario(), &tracks, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let texts = svg_texts(&doc);
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("second") && t.contains("same path as first")),
        "{texts:?}"
    );
    // The second track's colour draws dashes (many short segments), the first a polyline.
    let states = report().trajectory.as_ref().unwrap().states.len();
    assert_eq!(polylines(&doc, colour_of(0), states), 1);
    assert_eq!(
        polylines(&doc, colour_of(1), states),
        0,
        "not a full line on top"
    );
    let stroke = hex(colour_of(1));
    let dashes = doc
        .descendants()
        .filter(|n| n.attribute("stroke") == Some(stroke.as_str()))
        .count();
    assert!(dashes > 10, "{dashes} dashes");
}

/// Issue #20: the front's exposure axis carries the unit it is given (dimensionless with
/// P_D models), not "D·s" always.
#[test]
fn the_front_axis_says_the_exposure_unit() {
    let dir = scratch("front-unit");
    let marks = [
        FrontMark {
            arrival_time_s: 540.0,
            exposure_linear: 0.0149,
            exposure_true: 0.12,
            supported: true,
        },
        FrontMark {
            arrival_time_s: 600.0,
            exposure_linear: 0.0036,
            exposure_true: 0.0031,
            supported: true,
        },
    ];
    for (unit, path) in [("Σ g_t, dimensionless", "pd.svg"), ("D·s", "d.svg")] {
        let path = dir.join(path);
        let bytes = uavmilp::output::plot::render_front_of("f", unit, &marks, &path).unwrap();
        let text = String::from_utf8(bytes).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let texts = svg_texts(&doc);
        assert!(
            texts.iter().any(|t| t == &format!("exposure [{unit}]")),
            "{texts:?}"
        );
    }
}
