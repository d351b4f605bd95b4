//! No-fly zones read from the files people draw them in (issue #14): GeoJSON (RFC 7946,
//! read by the georust `geojson` crate) and KML 2.2 (its `<Polygon>` elements, read with
//! `roxmltree`). Both give longitude and latitude in WGS-84 degrees, converted to the
//! local frame of `[geo]` here; the zones are then checked as any other.
//!
//! - GeoJSON: a FeatureCollection, a single Feature or a bare geometry; every Polygon and
//!   MultiPolygon (also inside a GeometryCollection) is one zone per polygon, its first ring
//!   the outer one and the others holes. Positions are `[lon, lat]` or `[lon, lat, alt]`
//!   (the altitude is ignored). Other geometries (points, lines) are skipped; a file with no
//!   polygon is an error. A feature's `name` property names its zones.
//! - KML: every `<Polygon>` anywhere in the document (in `<Placemark>`s, `<MultiGeometry>`
//!   and folders), `<outerBoundaryIs>` the outer ring, each `<innerBoundaryIs>` a hole;
//!   `<coordinates>` as `lon,lat[,alt]` tuples separated by white space. The enclosing
//!   `<Placemark>`'s `<name>` names its zones.

use super::polygon::PolygonZone;
use crate::geo::LocalFrame;
use std::path::Path;

/// What went wrong in a zone file: where in it (empty for the whole file) and what was
/// expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct FileIssue {
    /// The place in the file, e.g. `features[2] (name "CTR")`.
    pub at: String,
    /// What would have been accepted.
    pub expected: String,
}

fn whole(expected: String) -> FileIssue {
    FileIssue {
        at: String::new(),
        expected,
    }
}

/// A zone from rings of (lon, lat) degrees, the first outer; `at` names it in errors.
fn zone_from_rings(
    rings: &[Vec<[f64; 2]>],
    frame: &LocalFrame,
    name: Option<String>,
    at: &str,
) -> Result<PolygonZone, FileIssue> {
    let issue = |expected: String| FileIssue {
        at: at.to_string(),
        expected,
    };
    let Some((outer, holes)) = rings.split_first() else {
        return Err(issue("a polygon with an outer ring".into()));
    };
    let local = |ring: &Vec<[f64; 2]>| -> Result<Vec<[f64; 2]>, FileIssue> {
        ring.iter()
            .map(|&[lon, lat]| {
                let valid = lon.is_finite()
                    && lat.is_finite()
                    && (-90.0..=90.0).contains(&lat)
                    && (-180.0..=180.0).contains(&lon);
                if !valid {
                    return Err(issue(format!(
                        "positions [lon, lat] with the longitude in [-180, 180] and the latitude in [-90, 90] degrees (not [{lon}, {lat}])"
                    )));
                }
                Ok(frame.to_local_km(lat, lon))
            })
            .collect()
    };
    let zone = PolygonZone {
        polygon_km: local(outer)?,
        holes_km: holes.iter().map(local).collect::<Result<_, _>>()?,
        name,
    };
    zone.check().map_err(issue)?;
    Ok(zone)
}

/// "features\[2\] (name "CTR")".
fn feature_place(index: Option<usize>, name: Option<&str>) -> String {
    let mut at = match index {
        Some(i) => format!("features[{i}]"),
        None => "the feature".to_string(),
    };
    if let Some(n) = name {
        at.push_str(&format!(" (name {n:?})"));
    }
    at
}

/// Rings of (lon, lat) degrees, the first the outer one.
type Rings = Vec<Vec<[f64; 2]>>;

/// A polygon found in a file: its rings, where it is, the name it goes by.
struct Found {
    rings: Rings,
    at: String,
    name: Option<String>,
}

/// Every polygon of a GeoJSON geometry (recursing into collections).
fn geojson_polygons(g: &geojson::Geometry, at: &str, name: Option<&str>, out: &mut Vec<Found>) {
    use geojson::GeometryValue;
    let rings = |p: &geojson::PolygonType| -> Rings {
        p.iter()
            .map(|r| r.iter().map(|q| [q[0], q[1]]).collect())
            .collect()
    };
    let found = |rings: Rings, at: String| Found {
        rings,
        at,
        name: name.map(str::to_string),
    };
    match &g.value {
        GeometryValue::Polygon { coordinates } => {
            out.push(found(rings(coordinates), at.to_string()));
        }
        GeometryValue::MultiPolygon { coordinates } => {
            for (i, p) in coordinates.iter().enumerate() {
                out.push(found(
                    rings(p),
                    format!("{at} polygon {i} of the MultiPolygon"),
                ));
            }
        }
        GeometryValue::GeometryCollection { geometries } => {
            for (i, g) in geometries.iter().enumerate() {
                geojson_polygons(g, &format!("{at} geometries[{i}]"), name, out);
            }
        }
        _ => {}
    }
}

/// Every polygon of a GeoJSON feature, named by its `name` property.
fn feature_polygons(f: &geojson::Feature, index: Option<usize>, out: &mut Vec<Found>) {
    let name = f.property("name").and_then(serde_json::Value::as_str);
    if let Some(g) = &f.geometry {
        geojson_polygons(g, &feature_place(index, name), name, out);
    }
}

/// Reads every polygon of a GeoJSON file as zones in the local frame.
pub(super) fn read_geojson(path: &Path, frame: &LocalFrame) -> Result<Vec<PolygonZone>, FileIssue> {
    use geojson::GeoJson;
    let text = std::fs::read_to_string(path)
        .map_err(|e| whole(format!("a readable GeoJSON file ({}: {e})", path.display())))?;
    // JSON first, for the place of a syntax error; then the GeoJSON structure.
    if let Err(e) = serde_json::from_str::<serde_json::Value>(&text) {
        let (line, column) = (e.line(), e.column());
        let reason = e.to_string();
        let reason = reason
            .strip_suffix(&format!(" at line {line} column {column}"))
            .unwrap_or(&reason);
        return Err(whole(format!(
            "a GeoJSON file: not JSON at line {line}, column {column} ({reason})"
        )));
    }
    let gj: GeoJson = text.parse().map_err(|e: geojson::Error| {
        whole(format!(
            "a GeoJSON object (RFC 7946: a FeatureCollection, a Feature or a geometry): {e}"
        ))
    })?;
    let mut found = Vec::new();
    match &gj {
        GeoJson::Geometry(g) => geojson_polygons(g, "the geometry", None, &mut found),
        GeoJson::Feature(f) => feature_polygons(f, None, &mut found),
        GeoJson::FeatureCollection(c) => {
            for (i, f) in c.features.iter().enumerate() {
                feature_polygons(f, Some(i), &mut found);
            }
        }
    }
    if found.is_empty() {
        return Err(whole(
            "a GeoJSON file with at least one Polygon or MultiPolygon".into(),
        ));
    }
    found
        .into_iter()
        .map(|f| zone_from_rings(&f.rings, frame, f.name, &f.at))
        .collect()
}

/// The child elements of `n` named `name`.
fn child<'a, 'input>(
    n: roxmltree::Node<'a, 'input>,
    name: &str,
) -> Vec<roxmltree::Node<'a, 'input>> {
    n.children()
        .filter(|c| c.is_element() && c.tag_name().name() == name)
        .collect()
}

/// Reads every `<Polygon>` of a KML file as zones in the local frame.
pub(super) fn read_kml(path: &Path, frame: &LocalFrame) -> Result<Vec<PolygonZone>, FileIssue> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| whole(format!("a readable KML file ({}: {e})", path.display())))?;
    let doc = roxmltree::Document::parse(&text).map_err(|e| {
        let pos = e.pos();
        whole(format!(
            "a KML file: not XML at line {}, column {}: {e}",
            pos.row, pos.col
        ))
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "kml" {
        return Err(whole(format!(
            "a KML file (root element <kml>, not <{}>)",
            root.tag_name().name()
        )));
    }
    let mut zones = Vec::new();
    for (i, polygon) in root
        .descendants()
        .filter(|n| n.is_element() && n.tag_name().name() == "Polygon")
        .enumerate()
    {
        let placemark = polygon
            .ancestors()
            .find(|a| a.is_element() && a.tag_name().name() == "Placemark");
        let name = placemark
            .and_then(|p| child(p, "name").first().and_then(|n| n.text()))
            .map(|t| t.trim().to_string());
        let line = doc.text_pos_at(polygon.range().start).row;
        let mut at = format!("Polygon {i} (line {line})");
        if let Some(n) = &name {
            at.push_str(&format!(" of placemark {n:?}"));
        }
        let ring_of = |boundary: roxmltree::Node<'_, '_>| -> Result<Vec<[f64; 2]>, FileIssue> {
            let coords = boundary
                .descendants()
                .find(|n| n.is_element() && n.tag_name().name() == "coordinates")
                .and_then(|n| n.text())
                .unwrap_or("");
            coords
                .split_whitespace()
                .map(|tuple| {
                    let v: Vec<Option<f64>> =
                        tuple.split(',').map(|c| c.trim().parse().ok()).collect();
                    match v.as_slice() {
                        [Some(lon), Some(lat)] | [Some(lon), Some(lat), Some(_)] => {
                            Ok([*lon, *lat])
                        }
                        _ => Err(FileIssue {
                            at: at.clone(),
                            expected: format!(
                                "<coordinates> as lon,lat[,alt] tuples (not {tuple:?})"
                            ),
                        }),
                    }
                })
                .collect()
        };
        let outer = child(polygon, "outerBoundaryIs");
        let [outer] = outer.as_slice() else {
            return Err(FileIssue {
                at,
                expected: "one <outerBoundaryIs> in the <Polygon>".into(),
            });
        };
        let mut rings = vec![ring_of(*outer)?];
        // One <LinearRing> per <innerBoundaryIs> in KML 2.2; some writers put several.
        for inner in child(polygon, "innerBoundaryIs") {
            for ring in child(inner, "LinearRing") {
                rings.push(ring_of(ring)?);
            }
        }
        zones.push(zone_from_rings(&rings, frame, name, &at)?);
    }
    if zones.is_empty() {
        return Err(whole("a KML file with at least one <Polygon>".into()));
    }
    Ok(zones)
}
