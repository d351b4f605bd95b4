//! Polygonal no-fly zones (issue #14): `[[obstacles]] polygon_km = [[x, y], ...]` or
//! `polygon_latlon_deg = [[lat, lon], ...]` (with `[geo]`), next to the rectangles.
//!
//! A zone is a simple polygon, convex or not, in either orientation; it is open (touching its
//! boundary is allowed), as the rectangles are. Its geometry lives here so that the model,
//! the verifier and the analysis read one definition:
//!
//! - [`PolygonZone::ring`]: the vertices counter-clockwise, repeated and collinear vertices
//!   dropped;
//! - [`PolygonZone::convex_pieces`]: a decomposition into convex pieces (the `geo` crate's
//!   earcut triangulation, then Hertel–Mehlhorn merging: a diagonal is removed while the two
//!   pieces it separates stay convex, which leaves at most four times the fewest pieces);
//!   a convex zone is its own single piece;
//! - [`PolygonZone::depth_km`]: how far a point lies inside the zone (signed distance to the
//!   boundary), for validation and the verifier.
//!
//! The file's `[[obstacles]]` entries with a polygon are moved to [`Scenario::polygons`]
//! before the scenario is read (`resolve`), each checked there with the field named after its
//! place in the file (`obstacles[k].polygon_km`).

use super::{Geo, Scenario, ScenarioError};
use crate::geo::LocalFrame;
use ::geo::{Coord, LineString, Polygon, TriangulateEarcut, Validation};
use serde::{Deserialize, Serialize};

/// How far the convex pieces of a decomposed zone reach across the diagonals between them,
/// km (2 mm): the open pieces then overlap, so that no point of a diagonal is outside every
/// piece; 20 times HiGHS's feasibility tolerance, and twice the verifier's tolerance.
pub const PIECE_OVERLAP_KM: f64 = 2.0e-6;

/// Smallest area of a zone, km² (1 m²).
const MIN_AREA_KM2: f64 = 1.0e-6;

/// A polygonal no-fly zone in km of the local frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolygonZone {
    /// Vertices (x, y) in km, in order around the zone, either orientation; the ring closes
    /// by itself (a repeated first vertex at the end is allowed).
    pub polygon_km: Vec<[f64; 2]>,
}

/// One side of a convex piece: a point is outside the piece by this edge when
/// `normal · r ≥ offset_km`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlane {
    /// Outward unit normal.
    pub normal: [f64; 2],
    /// `normal · r` on the edge's line, km (moved outward by [`PIECE_OVERLAP_KM`] for a
    /// diagonal between two pieces).
    pub offset_km: f64,
    /// True for a diagonal of the decomposition (inside the zone), false for a zone edge.
    pub diagonal: bool,
}

/// A convex piece of a zone: the open set inside all its half-planes.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexPiece {
    /// Vertices counter-clockwise (before the overlap shift).
    pub vertices: Vec<[f64; 2]>,
    /// One half-plane per edge, edge i from vertex i to vertex i + 1.
    pub edges: Vec<HalfPlane>,
}

impl ConvexPiece {
    /// The least, over a box, of how far a point is outside the piece by edge `e`
    /// (`normal · r − offset`), and the greatest.
    pub fn edge_range_over_box(&self, e: usize, x: [f64; 2], y: [f64; 2]) -> (f64, f64) {
        let h = self.edges[e];
        let (ax, bx) = (h.normal[0] * x[0], h.normal[0] * x[1]);
        let (ay, by) = (h.normal[1] * y[0], h.normal[1] * y[1]);
        (
            ax.min(bx) + ay.min(by) - h.offset_km,
            ax.max(bx) + ay.max(by) - h.offset_km,
        )
    }
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

fn signed_area(ring: &[[f64; 2]]) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|i| {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        / 2.0
}

/// Distance from p to the segment a–b.
fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let s = if len2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - s * d[0]).powi(2) + (p[1] - a[1] - s * d[1]).powi(2)).sqrt()
}

/// True when the segment a–b meets the closed box x × y (Liang–Barsky clipping).
fn segment_meets_box(a: [f64; 2], b: [f64; 2], x: [f64; 2], y: [f64; 2]) -> bool {
    let (mut s0, mut s1) = (0.0f64, 1.0f64);
    for (axis, range) in [(0, x), (1, y)] {
        let d = b[axis] - a[axis];
        if d == 0.0 {
            if a[axis] < range[0] || a[axis] > range[1] {
                return false;
            }
            continue;
        }
        let (p, q) = ((range[0] - a[axis]) / d, (range[1] - a[axis]) / d);
        s0 = s0.max(p.min(q));
        s1 = s1.min(p.max(q));
    }
    s0 <= s1
}

/// Drops vertices on the line through their neighbours (and repeated ones).
// A repeated vertex is the same number written twice: exact equality is meant.
#[allow(clippy::float_cmp)]
fn drop_collinear(mut ring: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    loop {
        let n = ring.len();
        if n < 3 {
            return ring;
        }
        let scale = ring
            .iter()
            .flat_map(|p| p.iter())
            .fold(1.0f64, |m, v| m.max(v.abs()));
        let redundant = (0..n).find(|&i| {
            let (a, p, b) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
            p == a || cross(a, p, b).abs() <= 1e-12 * scale * scale
        });
        match redundant {
            Some(i) => {
                ring.remove(i);
            }
            None => return ring,
        }
    }
}

impl PolygonZone {
    /// The vertices counter-clockwise, without a closing repeat, repeated or collinear
    /// vertices.
    pub fn ring(&self) -> Vec<[f64; 2]> {
        let mut ring = self.polygon_km.clone();
        if ring.len() > 1 && ring.first() == ring.last() {
            ring.pop();
        }
        let mut ring = drop_collinear(ring);
        if signed_area(&ring) < 0.0 {
            ring.reverse();
        }
        ring
    }

    /// Checks the zone; the error is what was expected.
    pub fn check(&self) -> Result<(), String> {
        if let Some(p) = self
            .polygon_km
            .iter()
            .find(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(format!("finite vertices [x, y] in km (not {p:?})"));
        }
        if let Some(p) = self.polygon_km.iter().find(|p| {
            p.iter()
                .any(|c| c.abs() > super::validate::MAX_COORDINATE_KM)
        }) {
            return Err(format!(
                "vertices within ±{} km (not {p:?})",
                super::validate::MAX_COORDINATE_KM
            ));
        }
        let ring = self.ring();
        if ring.len() < 3 {
            return Err(
                "at least 3 distinct vertices [x, y] in km, not all on one line".to_string(),
            );
        }
        if let Err(e) = self.geo_polygon().check_validation() {
            return Err(format!(
                "a simple polygon (its ring must not cross itself): {e}"
            ));
        }
        let area = signed_area(&ring);
        if area < MIN_AREA_KM2 {
            return Err(format!(
                "a polygon of area at least {MIN_AREA_KM2:e} km² (1 m²), not {area:e} km²"
            ));
        }
        Ok(())
    }

    fn geo_polygon(&self) -> Polygon<f64> {
        let coords: Vec<Coord<f64>> = self
            .ring()
            .iter()
            .map(|p| Coord { x: p[0], y: p[1] })
            .collect();
        Polygon::new(LineString::new(coords), vec![])
    }

    /// The signed distance of p to the zone's boundary, km: positive inside, negative
    /// outside, 0 on it.
    pub fn depth_km(&self, p: [f64; 2]) -> f64 {
        let ring = self.ring();
        let n = ring.len();
        let mut inside = false;
        let mut dist = f64::INFINITY;
        for i in 0..n {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            dist = dist.min(segment_distance(p, a, b));
            // Crossing number: an edge straddling the horizontal line through p, right of p.
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if x > p[0] {
                    inside = !inside;
                }
            }
        }
        if inside { dist } else { -dist }
    }

    /// True when p lies inside the zone by more than `margin_km`.
    pub fn contains_strictly(&self, x: f64, y: f64, margin_km: f64) -> bool {
        self.depth_km([x, y]) > margin_km
    }

    /// The bounding box ([x_min, x_max], [y_min, y_max]), km.
    pub fn bounding_box(&self) -> ([f64; 2], [f64; 2]) {
        let mut x = [f64::INFINITY, f64::NEG_INFINITY];
        let mut y = x;
        for p in &self.polygon_km {
            x = [x[0].min(p[0]), x[1].max(p[0])];
            y = [y[0].min(p[1]), y[1].max(p[1])];
        }
        (x, y)
    }

    /// True when every interior angle is below 180°.
    pub fn is_convex(&self) -> bool {
        let ring = self.ring();
        let n = ring.len();
        (0..n).all(|i| cross(ring[i], ring[(i + 1) % n], ring[(i + 2) % n]) > 0.0)
    }

    /// The convex pieces whose union is the zone (with [`PIECE_OVERLAP_KM`] of overlap
    /// across their diagonals); one piece for a convex zone.
    pub fn convex_pieces(&self) -> Vec<ConvexPiece> {
        let ring = self.ring();
        let pieces: Vec<Vec<usize>> = if self.is_convex() {
            vec![(0..ring.len()).collect()]
        } else {
            hertel_mehlhorn(&ring, self.triangles(&ring))
        };
        let n = ring.len();
        let boundary = |a: usize, b: usize| (a + 1) % n == b;
        pieces
            .into_iter()
            .map(|idx| {
                let m = idx.len();
                let vertices: Vec<[f64; 2]> = idx.iter().map(|&i| ring[i]).collect();
                let edges = (0..m)
                    .map(|e| {
                        let (a, b) = (vertices[e], vertices[(e + 1) % m]);
                        let d = [b[0] - a[0], b[1] - a[1]];
                        let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
                        // Counter-clockwise: the interior is on the left, outward is right.
                        let normal = [d[1] / len, -d[0] / len];
                        let diagonal = !boundary(idx[e], idx[(e + 1) % m]);
                        let mut offset_km = normal[0] * a[0] + normal[1] * a[1];
                        if diagonal {
                            offset_km += PIECE_OVERLAP_KM;
                        }
                        HalfPlane {
                            normal,
                            offset_km,
                            diagonal,
                        }
                    })
                    .collect();
                ConvexPiece { vertices, edges }
            })
            .collect()
    }

    /// The longest stretch [s0, s1] of the segment a + s·(b − a), s ∈ [0, 1], that runs
    /// inside one convex piece deeper than `margin_km` from the zone's edges (a diagonal
    /// between pieces counts as inside, `margin_km` beyond it), if any.
    pub fn segment_inside(&self, a: [f64; 2], b: [f64; 2], margin_km: f64) -> Option<(f64, f64)> {
        let d = [b[0] - a[0], b[1] - a[1]];
        let mut best: Option<(f64, f64)> = None;
        for piece in self.convex_pieces() {
            let (mut s0, mut s1) = (0.0f64, 1.0f64);
            for h in &piece.edges {
                let c = if h.diagonal {
                    h.offset_km - PIECE_OVERLAP_KM + margin_km
                } else {
                    h.offset_km - margin_km
                };
                // Inside: n·a + s·n·d < c.
                let (na, nd) = (
                    h.normal[0] * a[0] + h.normal[1] * a[1],
                    h.normal[0] * d[0] + h.normal[1] * d[1],
                );
                if nd == 0.0 {
                    if na >= c {
                        s1 = f64::NEG_INFINITY;
                    }
                } else if nd > 0.0 {
                    s1 = s1.min((c - na) / nd);
                } else {
                    s0 = s0.max((c - na) / nd);
                }
            }
            if s1 > s0 && best.is_none_or(|(p, q)| s1 - s0 > q - p) {
                best = Some((s0, s1));
            }
        }
        best
    }

    /// True when the closed box x × y lies in the open zone: a corner inside, and no edge
    /// of the zone meets the box.
    pub fn contains_box(&self, x: [f64; 2], y: [f64; 2]) -> bool {
        if self.depth_km([x[0], y[0]]) <= 0.0 {
            return false;
        }
        let ring = self.ring();
        let n = ring.len();
        (0..n).all(|i| !segment_meets_box(ring[i], ring[(i + 1) % n], x, y))
    }

    /// The earcut triangles as counter-clockwise triples of ring indices.
    // earcut hands back the ring's own coordinates: exact equality finds them.
    #[allow(clippy::float_cmp)]
    fn triangles(&self, ring: &[[f64; 2]]) -> Vec<Vec<usize>> {
        let index = |c: Coord<f64>| {
            ring.iter()
                .position(|p| p[0] == c.x && p[1] == c.y)
                .expect("earcut returns the polygon's own vertices")
        };
        self.geo_polygon()
            .earcut_triangles()
            .into_iter()
            .map(|t| {
                let mut tri = vec![index(t.v1()), index(t.v2()), index(t.v3())];
                if cross(ring[tri[0]], ring[tri[1]], ring[tri[2]]) < 0.0 {
                    tri.swap(1, 2);
                }
                tri
            })
            .collect()
    }
}

/// Hertel–Mehlhorn: merges pieces across a shared diagonal while the union stays convex.
fn hertel_mehlhorn(ring: &[[f64; 2]], mut pieces: Vec<Vec<usize>>) -> Vec<Vec<usize>> {
    let convex = |p: &[usize]| {
        let m = p.len();
        (0..m).all(|i| cross(ring[p[i]], ring[p[(i + 1) % m]], ring[p[(i + 2) % m]]) >= 0.0)
    };
    'again: loop {
        for i in 0..pieces.len() {
            for j in i + 1..pieces.len() {
                if let Some(merged) = merge(&pieces[i], &pieces[j])
                    && convex(&merged)
                {
                    pieces[i] = merged;
                    pieces.remove(j);
                    continue 'again;
                }
            }
        }
        break;
    }
    // Drop vertices a merge left on a straight line (two edges, one half-plane).
    pieces
        .into_iter()
        .map(|p| {
            let m = p.len();
            let keep: Vec<usize> = (0..m)
                .filter(|&i| {
                    cross(ring[p[(i + m - 1) % m]], ring[p[i]], ring[p[(i + 1) % m]]) != 0.0
                })
                .map(|i| p[i])
                .collect();
            keep
        })
        .collect()
}

/// The union of two counter-clockwise pieces sharing the edge a→b in `p` (b→a in `q`).
fn merge(p: &[usize], q: &[usize]) -> Option<Vec<usize>> {
    let (m, k) = (p.len(), q.len());
    for i in 0..m {
        let (a, b) = (p[i], p[(i + 1) % m]);
        if let Some(j) = (0..k).find(|&j| q[j] == b && q[(j + 1) % k] == a) {
            // p from b round to a, then q's vertices strictly between a and b.
            let mut out: Vec<usize> = (0..m).map(|s| p[(i + 1 + s) % m]).collect();
            out.extend((2..k).map(|s| q[(j + s) % k]));
            return Some(out);
        }
    }
    None
}

/// Names of a polygon entry's fields in a file.
const KM: &str = "polygon_km";
const LATLON: &str = "polygon_latlon_deg";

/// True when some `[[obstacles]]` entry of the table has a polygon.
pub(super) fn has_polygons(table: &toml::Table) -> bool {
    table
        .get("obstacles")
        .and_then(toml::Value::as_array)
        .is_some_and(|a| {
            a.iter().any(|o| {
                o.as_table()
                    .is_some_and(|t| t.contains_key(KM) || t.contains_key(LATLON))
            })
        })
}

/// Moves every `[[obstacles]]` entry with a polygon to `polygons` (converting
/// `polygon_latlon_deg` to km with `[geo]`), each checked with its place in the file named.
pub(super) fn resolve(table: &mut toml::Table, source_name: &str) -> Result<(), ScenarioError> {
    let invalid = |field: String, value: String, expected: String| ScenarioError::Invalid {
        source_name: source_name.to_string(),
        field,
        value,
        expected,
    };
    let geo: Option<Geo> = table.get("geo").and_then(|v| v.clone().try_into().ok());
    let Some(toml::Value::Array(entries)) = table.remove("obstacles") else {
        return Ok(());
    };
    let mut rectangles = Vec::new();
    let mut polygons: Vec<toml::Value> = match table.remove("polygons") {
        Some(toml::Value::Array(a)) => a,
        _ => Vec::new(),
    };
    for (k, entry) in entries.into_iter().enumerate() {
        let Some(t) = entry.as_table() else {
            rectangles.push(entry);
            continue;
        };
        let (has_km, has_latlon) = (t.contains_key(KM), t.contains_key(LATLON));
        if !has_km && !has_latlon {
            rectangles.push(entry);
            continue;
        }
        let field = format!("obstacles[{k}].{}", if has_km { KM } else { LATLON });
        if let Some(other) = t
            .keys()
            .find(|key| key.as_str() != KM && key.as_str() != LATLON)
        {
            return Err(invalid(
                format!("obstacles[{k}].{other}"),
                t[other].to_string(),
                format!(
                    "a polygon entry with only {KM} or {LATLON} (x_km/y_km are for rectangles)"
                ),
            ));
        }
        if has_km && has_latlon {
            return Err(invalid(
                field,
                t[KM].to_string(),
                format!("either {KM} or {LATLON}, not both"),
            ));
        }
        let raw = if has_km { &t[KM] } else { &t[LATLON] };
        let pairs: Option<Vec<[f64; 2]>> = raw.as_array().and_then(|a| {
            a.iter()
                .map(|p| {
                    let p = p.as_array()?;
                    let num =
                        |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
                    match p.as_slice() {
                        [x, y] => Some([num(x)?, num(y)?]),
                        _ => None,
                    }
                })
                .collect()
        });
        let Some(mut pairs) = pairs else {
            return Err(invalid(
                field,
                raw.to_string(),
                if has_km {
                    "a list of vertices [[x, y], ...] in km".into()
                } else {
                    "a list of vertices [[lat, lon], ...] in WGS-84 degrees".into()
                },
            ));
        };
        if has_latlon {
            let Some(g) = &geo else {
                return Err(invalid(
                    field,
                    raw.to_string(),
                    "a [geo] table (origin_lat_deg, origin_lon_deg, origin_alt_m) to place latitude and longitude in the local frame".into(),
                ));
            };
            super::validate::geo_origin(g).map_err(|i| invalid(i.field, i.value, i.expected))?;
            let frame = LocalFrame::new(g);
            for p in &mut pairs {
                if !(-90.0..=90.0).contains(&p[0]) || !(-180.0..=180.0).contains(&p[1]) {
                    return Err(invalid(
                        field,
                        format!("{p:?}"),
                        "[lat, lon] with the latitude in [-90, 90] and the longitude in [-180, 180] degrees".into(),
                    ));
                }
                *p = frame.to_local_km(p[0], p[1]);
            }
        }
        let zone = PolygonZone { polygon_km: pairs };
        zone.check().map_err(|expected| {
            invalid(field.clone(), format!("{:?}", zone.polygon_km), expected)
        })?;
        polygons.push(toml::Value::try_from(&zone).expect("a zone is representable in TOML"));
    }
    if !rectangles.is_empty() {
        table.insert("obstacles".into(), toml::Value::Array(rectangles));
    }
    if !polygons.is_empty() {
        table.insert("polygons".into(), toml::Value::Array(polygons));
    }
    Ok(())
}

/// The polygon zones' checks on a scenario built in code (a file's zones were checked by
/// `resolve` already): each zone simple, and no start, target or waypoint inside one.
pub(super) fn checks(s: &Scenario) -> Result<(), super::validate::Issue> {
    for (k, z) in s.polygons.iter().enumerate() {
        z.check().map_err(|expected| super::validate::Issue {
            field: format!("polygons[{k}].polygon_km"),
            value: format!("{:?}", z.polygon_km),
            expected,
        })?;
    }
    let m = &s.mission;
    let mut points = vec![
        ("mission.start_km".to_string(), m.start_km),
        ("mission.target_km".to_string(), m.target_km),
    ];
    for (i, w) in m.waypoints.iter().enumerate() {
        points.push((format!("mission.waypoints[{i}].position_km"), w.position_km));
    }
    for (field, p) in points {
        for (k, z) in s.polygons.iter().enumerate() {
            if z.contains_strictly(p[0], p[1], 0.0) {
                return Err(super::validate::Issue {
                    field,
                    value: format!("{p:?}"),
                    expected: format!(
                        "a point outside polygon zone polygons[{k}] (vertices {:?} km); its boundary is allowed",
                        z.polygon_km
                    ),
                });
            }
        }
    }
    Ok(())
}
