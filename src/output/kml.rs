//! KML 2.2 (OGC 07-147r2) for Google Earth and GIS tools.
//!
//! One `Document` with shared styles and four folders:
//! - *Trajectory*: a LineString at flight altitude, `altitudeMode` `absolute` (m above mean
//!   sea level), extruded to the ground so that its height reads at a glance; one Point
//!   placemark per step with its time and speed.
//! - *Obstacles*: one extruded Polygon per obstacle, a wall from the ground to the flight
//!   altitude; the outer ring is closed and counter-clockwise as the specification asks,
//!   sides cut as in [`crate::geo::LocalFrame::ring`].
//! - *Radars*: a Point placemark per radar at its ground height, with σ and the elevation in
//!   the description and in `ExtendedData`.
//! - *Mission*: start, waypoints and target.
//!
//! Also the region's outline. Text (names, descriptions) is XML-escaped. Coordinates are
//! `lon,lat,alt` with 9 decimals in degrees and 3 in metres.

use std::fmt::Write;

use crate::geo::{LatLon, LocalFrame};
use crate::output::json::trajectory_rows;
use crate::report::Report;
use crate::scenario::Scenario;

/// The format's name in messages.
pub const FORMAT: &str = "KML (.kml)";

/// `text` with the five XML special characters escaped.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Control characters other than tab and newlines are not allowed in XML 1.0.
            c if c.is_control() && !matches!(c, '\t' | '\n' | '\r') => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

fn coordinate(p: LatLon, alt_m: f64) -> String {
    format!("{:.9},{:.9},{:.3}", p.lon_deg, p.lat_deg, alt_m)
}

const STYLES: &str = r#"  <Style id="trajectory">
    <LineStyle><color>ff0000ff</color><width>3</width></LineStyle>
    <PolyStyle><color>400000ff</color></PolyStyle>
  </Style>
  <Style id="step">
    <IconStyle><color>ff0000ff</color><scale>0.5</scale><Icon><href>http://maps.google.com/mapfiles/kml/shapes/shaded_dot.png</href></Icon></IconStyle>
    <LabelStyle><scale>0</scale></LabelStyle>
  </Style>
  <Style id="obstacle">
    <LineStyle><color>ff202020</color><width>1</width></LineStyle>
    <PolyStyle><color>a0404040</color></PolyStyle>
  </Style>
  <Style id="region">
    <LineStyle><color>ff00a0ff</color><width>2</width></LineStyle>
    <PolyStyle><fill>0</fill></PolyStyle>
  </Style>
  <Style id="radar">
    <IconStyle><color>ff00ffff</color><scale>1.2</scale><Icon><href>http://maps.google.com/mapfiles/kml/shapes/target.png</href></Icon></IconStyle>
  </Style>
  <Style id="mission">
    <IconStyle><color>ff00ff00</color><Icon><href>http://maps.google.com/mapfiles/kml/shapes/flag.png</href></Icon></IconStyle>
  </Style>
"#;

fn placemark(out: &mut String, name: &str, description: &str, style: &str, geometry: &str) {
    let _ = writeln!(
        out,
        "    <Placemark>\n      <name>{}</name>\n      <description>{}</description>\n      <styleUrl>#{style}</styleUrl>\n{geometry}    </Placemark>",
        escape(name),
        escape(description)
    );
}

fn point(p: LatLon, alt_m: f64) -> String {
    format!(
        "      <Point>\n        <altitudeMode>absolute</altitudeMode>\n        <coordinates>{}</coordinates>\n      </Point>\n",
        coordinate(p, alt_m)
    )
}

fn ring(frame: &LocalFrame, x_km: [f64; 2], y_km: [f64; 2], alt_m: f64) -> String {
    frame
        .ring(x_km, y_km)
        .into_iter()
        .map(|p| coordinate(p, alt_m))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The KML text of a scenario and its report (error: no `[geo]`).
pub fn to_kml(scenario: &Scenario, report: &Report) -> Result<String, crate::Error> {
    let frame = LocalFrame::of(scenario.geo.as_ref(), FORMAT)?;
    let flight_alt_m = frame.altitude_m(scenario.vehicle.altitude_km);
    let name = scenario.display_name();
    let summary = match (report.arrival_time_s(), report.has_verified_trajectory()) {
        (Some(t), true) => format!(
            "status {}, arrival after {t} s, verified",
            report.status.word()
        ),
        (Some(t), false) => format!(
            "status {}, arrival after {t} s, NOT verified: do not fly",
            report.status.word()
        ),
        (None, _) => format!("status {}: no trajectory", report.status.word()),
    };
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    out.push_str("<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n");
    let _ = writeln!(
        out,
        "  <name>{}</name>\n  <description>{}</description>",
        escape(name),
        escape(&summary)
    );
    out.push_str(STYLES);

    out.push_str("  <Folder>\n    <name>Trajectory</name>\n");
    let rows = trajectory_rows(report);
    if !rows.is_empty() {
        let coordinates = rows
            .iter()
            .map(|r| {
                coordinate(
                    frame.to_geodetic([r.x_km, r.y_km]),
                    r.alt_m.unwrap_or(flight_alt_m),
                )
            })
            .collect::<Vec<_>>()
            .join(" ");
        let geometry = format!(
            "      <LineString>\n        <extrude>1</extrude>\n        <altitudeMode>absolute</altitudeMode>\n        <coordinates>{coordinates}</coordinates>\n      </LineString>\n"
        );
        placemark(
            &mut out,
            &format!("{name}: trajectory"),
            &summary,
            "trajectory",
            &geometry,
        );
        for r in &rows {
            let speed = r.vx_kmh.hypot(r.vy_kmh);
            placemark(
                &mut out,
                &format!("t = {}", r.t),
                &format!(
                    "step {}, {} s, ({:.3}, {:.3}) km, {speed:.1} km/h",
                    r.t, r.time_s, r.x_km, r.y_km
                ),
                "step",
                &point(
                    frame.to_geodetic([r.x_km, r.y_km]),
                    r.alt_m.unwrap_or(flight_alt_m),
                ),
            );
        }
    }
    out.push_str("  </Folder>\n");

    out.push_str("  <Folder>\n    <name>Obstacles</name>\n");
    for (k, o) in scenario.obstacles.iter().enumerate() {
        let geometry = format!(
            "      <Polygon>\n        <extrude>1</extrude>\n        <altitudeMode>absolute</altitudeMode>\n        <outerBoundaryIs><LinearRing><coordinates>{}</coordinates></LinearRing></outerBoundaryIs>\n      </Polygon>\n",
            ring(&frame, o.x_km, o.y_km, flight_alt_m)
        );
        placemark(
            &mut out,
            &format!("obstacle {k}"),
            &format!(
                "x ∈ [{}, {}] km, y ∈ [{}, {}] km",
                o.x_km[0], o.x_km[1], o.y_km[0], o.y_km[1]
            ),
            "obstacle",
            &geometry,
        );
    }
    for (k, z) in scenario.polygons.iter().enumerate() {
        let coordinates = |r: &[[f64; 2]]| {
            frame
                .polygon_ring_with(r, crate::geo::RING_SEGMENT_KM)
                .into_iter()
                .map(|p| coordinate(p, flight_alt_m))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let inner: String = z
            .holes()
            .iter()
            .map(|h| {
                format!(
                    "        <innerBoundaryIs><LinearRing><coordinates>{}</coordinates></LinearRing></innerBoundaryIs>\n",
                    coordinates(h)
                )
            })
            .collect();
        let geometry = format!(
            "      <Polygon>\n        <extrude>1</extrude>\n        <altitudeMode>absolute</altitudeMode>\n        <outerBoundaryIs><LinearRing><coordinates>{}</coordinates></LinearRing></outerBoundaryIs>\n{inner}      </Polygon>\n",
            coordinates(&z.ring())
        );
        let title = match &z.name {
            Some(name) => format!("polygon zone {k}: {name}"),
            None => format!("polygon zone {k}"),
        };
        placemark(
            &mut out,
            &title,
            &format!("{} vertices", z.ring().len()),
            "obstacle",
            &geometry,
        );
    }
    let r = &scenario.region;
    let region = format!(
        "      <Polygon>\n        <altitudeMode>absolute</altitudeMode>\n        <outerBoundaryIs><LinearRing><coordinates>{}</coordinates></LinearRing></outerBoundaryIs>\n      </Polygon>\n",
        match r.polygon_ring() {
            Some(p) => frame
                .polygon_ring_with(&p, crate::geo::RING_SEGMENT_KM)
                .into_iter()
                .map(|q| coordinate(q, flight_alt_m))
                .collect::<Vec<_>>()
                .join(" "),
            None => ring(&frame, r.x_km, r.y_km, flight_alt_m),
        }
    );
    placemark(
        &mut out,
        "planning region",
        &format!(
            "x ∈ [{}, {}] km, y ∈ [{}, {}] km",
            r.x_km[0], r.x_km[1], r.y_km[0], r.y_km[1]
        ),
        "region",
        &region,
    );
    out.push_str("  </Folder>\n");

    out.push_str("  <Folder>\n    <name>Radars</name>\n");
    for (k, radar) in scenario.radars.iter().enumerate() {
        let ground = frame.altitude_m(radar.elevation_km);
        let description = format!(
            "σ = {}, elevation {} km, {} km below the vehicle",
            radar.sigma,
            radar.elevation_km,
            scenario.vehicle.altitude_km - radar.elevation_km
        );
        let mut geometry = format!(
            "      <ExtendedData>\n        <Data name=\"sigma\"><value>{}</value></Data>\n        <Data name=\"elevation_km\"><value>{}</value></Data>\n        <Data name=\"position_km\"><value>{}, {}</value></Data>\n      </ExtendedData>\n",
            radar.sigma, radar.elevation_km, radar.position_km[0], radar.position_km[1]
        );
        geometry.push_str(&point(frame.to_geodetic(radar.position_km), ground));
        placemark(
            &mut out,
            &format!("radar {k}"),
            &description,
            "radar",
            &geometry,
        );
    }
    out.push_str("  </Folder>\n");

    out.push_str("  <Folder>\n    <name>Mission</name>\n");
    let m = &scenario.mission;
    let at = |p: [f64; 2], step: Option<usize>| {
        super::mission::point_alt_m(scenario, &rows, p, step, flight_alt_m)
    };
    placemark(
        &mut out,
        "start",
        &format!("({}, {}) km", m.start_km[0], m.start_km[1]),
        "mission",
        &point(frame.to_geodetic(m.start_km), at(m.start_km, Some(0))),
    );
    for (k, w) in m.waypoints.iter().enumerate() {
        placemark(
            &mut out,
            &format!("waypoint {k}"),
            &format!(
                "({}, {}) km ± {} km",
                w.position_km[0], w.position_km[1], w.tolerance_km
            ),
            "mission",
            &point(frame.to_geodetic(w.position_km), at(w.position_km, None)),
        );
    }
    placemark(
        &mut out,
        "target",
        &format!(
            "({}, {}) km ± {} km",
            m.target_km[0], m.target_km[1], m.target_tolerance_km
        ),
        "mission",
        &point(
            frame.to_geodetic(m.target_km),
            at(m.target_km, report.arrival_step()),
        ),
    );
    out.push_str("  </Folder>\n</Document>\n</kml>\n");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::escape;

    #[test]
    fn escapes_the_five_and_control_characters() {
        assert_eq!(
            escape("a<b>&\"c\"'d'\u{1}"),
            "a&lt;b&gt;&amp;&quot;c&quot;&apos;d&apos;\u{FFFD}"
        );
        assert_eq!(escape("plain\ttext\n"), "plain\ttext\n");
    }
}
