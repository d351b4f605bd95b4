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

use super::{Obstacle, Region, Scenario};
use ::geo::{Coord, LineString, Polygon, TriangulateEarcut, Validation};
use serde::{Deserialize, Serialize};

/// How far the convex pieces of a decomposed zone reach across the diagonals between them,
/// km (2 mm): the open pieces then overlap, so that no point of a diagonal is outside every
/// piece; 20 times HiGHS's feasibility tolerance, and twice the verifier's tolerance.
pub const PIECE_OVERLAP_KM: f64 = 2.0e-6;

/// Smallest area of a zone, km² (1 m²).
const MIN_AREA_KM2: f64 = 1.0e-6;

/// How far the box around a non-convex region reaches past its bounding box, km (the
/// outside of the region is this box with the region as a hole; any width above 0 would do,
/// the positions stay in the bounding box by rows of their own).
pub const REGION_OUTSIDE_PAD_KM: f64 = 1.0;

/// A polygonal no-fly zone in km of the local frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolygonZone {
    /// Vertices (x, y) in km, in order around the zone, either orientation; the ring closes
    /// by itself (a repeated first vertex at the end is allowed).
    pub polygon_km: Vec<[f64; 2]>,
    /// Holes (flyable), each a ring of vertices (x, y) in km inside the outer ring, apart
    /// from it and from each other.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub holes_km: Vec<Vec<[f64; 2]>>,
    /// A name for messages and exports (a GeoJSON feature's `name` property, a KML
    /// placemark's `<name>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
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
    /// One half-plane per edge, edge i from vertex i to vertex i + 1; after those, where a
    /// diagonal ends at a convex corner of the zone, the zone's sides at that corner that
    /// are not the piece's own (they hold the piece and clip its overlap to the zone).
    pub edges: Vec<HalfPlane>,
}

impl ConvexPiece {
    /// The piece with every edge moved outward by `margin_km` (its vertices where the moved
    /// edges meet). It holds every point within `margin_km` of the piece (the Minkowski sum
    /// with a disc), and more: near a vertex of interior angle θ it reaches
    /// `margin_km / sin(θ/2)` out instead of `margin_km`, so it is conservative.
    pub fn grown(&self, margin_km: f64) -> ConvexPiece {
        if margin_km == 0.0 {
            return self.clone();
        }
        let m = self.vertices.len();
        let edges: Vec<HalfPlane> = self
            .edges
            .iter()
            .map(|h| HalfPlane {
                offset_km: h.offset_km + margin_km,
                ..*h
            })
            .collect();
        // Vertex i lies on edges i − 1 and i: moved by m·(n₁ + n₂)/(1 + n₁·n₂).
        let vertices = (0..m)
            .map(|i| {
                let (n1, n2) = (self.edges[(i + m - 1) % m].normal, self.edges[i].normal);
                let k = margin_km / (1.0 + n1[0] * n2[0] + n1[1] * n2[1]);
                let v = self.vertices[i];
                [v[0] + k * (n1[0] + n2[0]), v[1] + k * (n1[1] + n2[1])]
            })
            .collect();
        ConvexPiece { vertices, edges }
    }

    /// True when p lies inside every half-plane by more than `margin_km`.
    pub fn contains_strictly(&self, p: [f64; 2], margin_km: f64) -> bool {
        self.edges
            .iter()
            .all(|h| h.normal[0] * p[0] + h.normal[1] * p[1] < h.offset_km - margin_km)
    }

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

impl ConvexPiece {
    /// The corners of the piece as it is, the intersection of all its half-planes (the
    /// overlap shift and the clipping sides included), counter-clockwise: the polygon
    /// `vertices` widened by a kilometre, clipped by every half-plane (Sutherland–Hodgman).
    pub fn corners(&self) -> Vec<[f64; 2]> {
        let mut x = [f64::INFINITY, f64::NEG_INFINITY];
        let mut y = x;
        for v in &self.vertices {
            x = [x[0].min(v[0]), x[1].max(v[0])];
            y = [y[0].min(v[1]), y[1].max(v[1])];
        }
        // Every half-plane moves its own edge by at most the margin and the overlap; a box a
        // kilometre wider than those holds the piece.
        let pad = 1.0
            + self
                .edges
                .iter()
                .map(|h| {
                    let on_line = self
                        .vertices
                        .iter()
                        .map(|v| h.offset_km - h.normal[0] * v[0] - h.normal[1] * v[1])
                        .fold(f64::NEG_INFINITY, f64::max);
                    on_line.abs()
                })
                .fold(0.0, f64::max);
        let mut poly = vec![
            [x[0] - pad, y[0] - pad],
            [x[1] + pad, y[0] - pad],
            [x[1] + pad, y[1] + pad],
            [x[0] - pad, y[1] + pad],
        ];
        for h in &self.edges {
            let side = |p: [f64; 2]| h.normal[0] * p[0] + h.normal[1] * p[1] - h.offset_km;
            let n = poly.len();
            let mut out = Vec::with_capacity(n + 1);
            for i in 0..n {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                let (fa, fb) = (side(a), side(b));
                if fa <= 0.0 {
                    out.push(a);
                }
                if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
                    let s = fa / (fa - fb);
                    out.push([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]);
                }
            }
            poly = out;
            if poly.is_empty() {
                break;
            }
        }
        poly
    }

    /// True when the segment a–b runs through the piece deeper than `hair_km` inside every
    /// half-plane (so that a segment along an edge or through a corner does not count).
    pub fn segment_crosses(&self, a: [f64; 2], b: [f64; 2], hair_km: f64) -> bool {
        let d = [b[0] - a[0], b[1] - a[1]];
        let (mut s0, mut s1) = (0.0f64, 1.0f64);
        for h in &self.edges {
            let c = h.offset_km - hair_km;
            let na = h.normal[0] * a[0] + h.normal[1] * a[1];
            let nd = h.normal[0] * d[0] + h.normal[1] * d[1];
            if nd == 0.0 {
                if na >= c {
                    return false;
                }
            } else if nd > 0.0 {
                s1 = s1.min((c - na) / nd);
            } else {
                s0 = s0.max((c - na) / nd);
            }
            if s0 >= s1 {
                return false;
            }
        }
        s0 < s1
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

/// The half-plane right of a → b (outward for a counter-clockwise piece, or for a ring with
/// the zone on its left).
fn half_plane(a: [f64; 2], b: [f64; 2], diagonal: bool) -> HalfPlane {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let normal = [d[1] / len, -d[0] / len];
    HalfPlane {
        normal,
        offset_km: normal[0] * a[0] + normal[1] * a[1],
        diagonal,
    }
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

/// The vertices of a ring as given, without a closing repeat, repeated or collinear vertices,
/// counter-clockwise when `ccw`, clockwise otherwise.
fn clean_ring(given: &[[f64; 2]], ccw: bool) -> Vec<[f64; 2]> {
    let mut ring = given.to_vec();
    if ring.len() > 1 && ring.first() == ring.last() {
        ring.pop();
    }
    let mut ring = drop_collinear(ring);
    if (signed_area(&ring) > 0.0) != ccw {
        ring.reverse();
    }
    ring
}

/// The closest two points of the segments a–b and c–d are this far apart (0 when they meet).
fn segments_distance(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> f64 {
    let (d1, d2) = (cross(a, b, c), cross(a, b, d));
    let (d3, d4) = (cross(c, d, a), cross(c, d, b));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    segment_distance(a, c, d)
        .min(segment_distance(b, c, d))
        .min(segment_distance(c, a, b))
        .min(segment_distance(d, a, b))
}

impl PolygonZone {
    /// A zone with this outer ring, no hole and no name.
    pub fn new(polygon_km: Vec<[f64; 2]>) -> PolygonZone {
        PolygonZone {
            polygon_km,
            holes_km: Vec::new(),
            name: None,
        }
    }

    /// The outer ring's vertices counter-clockwise, without a closing repeat, repeated or
    /// collinear vertices.
    pub fn ring(&self) -> Vec<[f64; 2]> {
        clean_ring(&self.polygon_km, true)
    }

    /// The holes' rings, each clockwise (the zone on the left), cleaned as [`Self::ring`].
    pub fn holes(&self) -> Vec<Vec<[f64; 2]>> {
        self.holes_km.iter().map(|h| clean_ring(h, false)).collect()
    }

    /// Every ring, the outer one first: the zone's boundary.
    fn rings(&self) -> Vec<Vec<[f64; 2]>> {
        let mut rings = vec![self.ring()];
        rings.extend(self.holes());
        rings
    }

    /// Every edge of the boundary (outer ring and holes).
    fn boundary_edges(&self) -> Vec<([f64; 2], [f64; 2])> {
        self.rings()
            .iter()
            .flat_map(|r| {
                let n = r.len();
                (0..n).map(move |i| (r[i], r[(i + 1) % n]))
            })
            .collect()
    }

    /// Checks the zone; the error is what was expected.
    // A vertex repeated across rings is the same number written twice: exact equality.
    #[allow(clippy::float_cmp)]
    pub fn check(&self) -> Result<(), String> {
        let all = || self.polygon_km.iter().chain(self.holes_km.iter().flatten());
        if let Some(p) = all().find(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(format!("finite vertices [x, y] in km (not {p:?})"));
        }
        if let Some(p) = all().find(|p| {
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
        let holes = self.holes();
        for (h, hole) in holes.iter().enumerate() {
            if hole.len() < 3 {
                return Err(format!(
                    "holes[{h}] with at least 3 distinct vertices [x, y] in km, not all on one line"
                ));
            }
            if -signed_area(hole) < MIN_AREA_KM2 {
                return Err(format!(
                    "holes[{h}] of area at least {MIN_AREA_KM2:e} km² (1 m²)"
                ));
            }
        }
        if let Err(e) = self.geo_polygon().check_validation() {
            return Err(format!(
                "a simple polygon (its ring must not cross itself; holes inside it, apart from each other): {e}"
            ));
        }
        let vertices: Vec<[f64; 2]> = self.rings().concat();
        for (i, p) in vertices.iter().enumerate() {
            if vertices[..i].contains(p) {
                return Err(format!(
                    "rings that share no vertex (a hole touching the outer ring or another hole at {p:?})"
                ));
            }
        }
        let area = signed_area(&ring) + holes.iter().map(|h| signed_area(h)).sum::<f64>();
        if area < MIN_AREA_KM2 {
            return Err(format!(
                "a polygon of area at least {MIN_AREA_KM2:e} km² (1 m²), not {area:e} km²"
            ));
        }
        Ok(())
    }

    fn geo_polygon(&self) -> Polygon<f64> {
        let line = |ring: &[[f64; 2]]| {
            LineString::new(ring.iter().map(|p| Coord { x: p[0], y: p[1] }).collect())
        };
        Polygon::new(
            line(&self.ring()),
            self.holes().iter().map(|h| line(h)).collect(),
        )
    }

    /// The signed distance of p to the zone's boundary, km: positive inside, negative
    /// outside (in a hole too), 0 on it.
    pub fn depth_km(&self, p: [f64; 2]) -> f64 {
        let mut inside = false;
        let mut dist = f64::INFINITY;
        for (a, b) in self.boundary_edges() {
            dist = dist.min(segment_distance(p, a, b));
            // Crossing number over every ring: an edge straddling the horizontal line
            // through p, right of p.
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

    /// The distance from the segment a–b to the closed zone, km: 0 when the segment meets
    /// it.
    pub fn clearance_km(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        if self.depth_km(a) >= 0.0 || self.depth_km(b) >= 0.0 {
            return 0.0;
        }
        self.boundary_edges()
            .into_iter()
            .map(|(c, d)| segments_distance(a, b, c, d))
            .fold(f64::INFINITY, f64::min)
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

    /// True when the zone has no hole and every interior angle is below 180°.
    pub fn is_convex(&self) -> bool {
        let ring = self.ring();
        let n = ring.len();
        self.holes_km.is_empty()
            && (0..n).all(|i| cross(ring[i], ring[(i + 1) % n], ring[(i + 2) % n]) > 0.0)
    }

    /// The convex pieces whose union is the zone (with [`PIECE_OVERLAP_KM`] of overlap
    /// across their diagonals); one piece for a convex zone. A hole's edges are zone edges:
    /// the pieces tile the zone around it.
    pub fn convex_pieces(&self) -> Vec<ConvexPiece> {
        let rings = self.rings();
        let vertices: Vec<[f64; 2]> = rings.concat();
        // Ring r holds the vertex indices starts[r] .. starts[r + 1].
        let mut starts = vec![0];
        for r in &rings {
            starts.push(starts.last().copied().unwrap_or(0) + r.len());
        }
        let boundary = |a: usize, b: usize| {
            (0..rings.len()).any(|r| {
                let (lo, n) = (starts[r], rings[r].len());
                let inside = |i: usize| (lo..lo + n).contains(&i);
                inside(a) && inside(b) && (a - lo + 1) % n == b - lo
            })
        };
        // The ring neighbours of vertex i: the zone lies left of prev → i → next.
        let neighbours = |i: usize| {
            let r = (0..rings.len())
                .find(|&r| i < starts[r + 1])
                .expect("every index is on a ring");
            let (lo, n) = (starts[r], rings[r].len());
            (lo + (i - lo + n - 1) % n, lo + (i - lo + 1) % n)
        };
        let pieces: Vec<Vec<usize>> = if self.is_convex() {
            vec![(0..vertices.len()).collect()]
        } else {
            hertel_mehlhorn(&vertices, self.triangles(&vertices))
        };
        pieces
            .into_iter()
            .map(|idx| {
                let m = idx.len();
                let corners: Vec<[f64; 2]> = idx.iter().map(|&i| vertices[i]).collect();
                let mut edges: Vec<HalfPlane> = (0..m)
                    .map(|e| {
                        let diagonal = !boundary(idx[e], idx[(e + 1) % m]);
                        let mut h = half_plane(corners[e], corners[(e + 1) % m], diagonal);
                        if diagonal {
                            h.offset_km += PIECE_OVERLAP_KM;
                        }
                        h
                    })
                    .collect();
                // Moved across a diagonal, the piece would also reach past the zone's
                // corner where the diagonal ends, along its other side's line. At a convex
                // corner the piece lies in the zone's angle there, so the zone's two sides
                // at that corner hold it: they clip the overlap to the zone.
                let mut extra: Vec<usize> = Vec::new();
                let diagonals: Vec<usize> = (0..m).filter(|&e| edges[e].diagonal).collect();
                for e in diagonals {
                    for v in [idx[e], idx[(e + 1) % m]] {
                        let (prev, next) = neighbours(v);
                        if cross(vertices[prev], vertices[v], vertices[next]) <= 0.0 {
                            continue;
                        }
                        for (a, b) in [(prev, v), (v, next)] {
                            let own = (0..m).any(|f| idx[f] == a && idx[(f + 1) % m] == b);
                            if !own && !extra.contains(&(a * vertices.len() + b)) {
                                extra.push(a * vertices.len() + b);
                                edges.push(half_plane(vertices[a], vertices[b], false));
                            }
                        }
                    }
                }
                ConvexPiece {
                    vertices: corners,
                    edges,
                }
            })
            .collect()
    }

    /// The convex pieces the model keeps the vehicle out of with a margin of `margin_km`:
    /// [`Self::convex_pieces`], each grown by `margin_km` ([`ConvexPiece::grown`]). Their
    /// union holds every point within `margin_km` of the zone.
    pub fn avoided_pieces(&self, margin_km: f64) -> Vec<ConvexPiece> {
        self.convex_pieces()
            .into_iter()
            .map(|p| p.grown(margin_km))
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
    /// of the zone (holes' included) meets the box.
    pub fn contains_box(&self, x: [f64; 2], y: [f64; 2]) -> bool {
        if self.depth_km([x[0], y[0]]) <= 0.0 {
            return false;
        }
        self.boundary_edges()
            .into_iter()
            .all(|(a, b)| !segment_meets_box(a, b, x, y))
    }

    /// The earcut triangles as counter-clockwise triples of indices into `vertices` (every
    /// ring's, the outer one first).
    // earcut hands back the rings' own coordinates: exact equality finds them.
    #[allow(clippy::float_cmp)]
    fn triangles(&self, vertices: &[[f64; 2]]) -> Vec<Vec<usize>> {
        let index = |c: Coord<f64>| {
            vertices
                .iter()
                .position(|p| p[0] == c.x && p[1] == c.y)
                .expect("earcut returns the polygon's own vertices")
        };
        self.geo_polygon()
            .earcut_triangles()
            .into_iter()
            .map(|t| {
                let mut tri = vec![index(t.v1()), index(t.v2()), index(t.v3())];
                if cross(vertices[tri[0]], vertices[tri[1]], vertices[tri[2]]) < 0.0 {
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

impl Scenario {
    /// `model.obstacle_margin_m` in km.
    pub fn obstacle_margin_km(&self) -> f64 {
        self.model.obstacle_margin_m / 1000.0
    }

    /// The rectangles the model keeps the vehicle out of: each obstacle grown by
    /// `model.obstacle_margin_m` on every side (a rectangle holding every point within the
    /// margin of the obstacle, its corners square rather than round: conservative).
    pub fn avoided_obstacles(&self) -> Vec<Obstacle> {
        let m = self.obstacle_margin_km();
        self.obstacles
            .iter()
            .map(|o| Obstacle {
                x_km: [o.x_km[0] - m, o.x_km[1] + m],
                y_km: [o.y_km[0] - m, o.y_km[1] + m],
            })
            .collect()
    }
}

impl Scenario {
    /// Every convex piece the model keeps the vehicle out of besides the rectangles: each
    /// zone's pieces grown by the margin ([`PolygonZone::avoided_pieces`]), then the
    /// outside of a non-convex region ([`Region::outside_pieces`], not grown).
    pub fn avoided_pieces(&self) -> Vec<ConvexPiece> {
        let margin = self.obstacle_margin_km();
        let mut pieces: Vec<ConvexPiece> = self
            .polygons
            .iter()
            .flat_map(|z| z.avoided_pieces(margin))
            .collect();
        pieces.extend(self.region.outside_pieces());
        pieces
    }
}

impl Obstacle {
    /// The rectangle as a polygon zone (for distances).
    pub fn as_zone(&self) -> PolygonZone {
        let ([x0, x1], [y0, y1]) = (self.x_km, self.y_km);
        PolygonZone::new(vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    }
}

impl Region {
    /// The region polygon's sides, where the region is a convex polygon: a point is inside
    /// when `normal · r ≤ offset_km` for every one. Empty for a box region (its sides are
    /// `x_km` / `y_km`) and for a non-convex polygon (see [`Self::outside_pieces`]).
    pub fn polygon_sides(&self) -> Vec<HalfPlane> {
        let Some(ring) = self.polygon_ring() else {
            return Vec::new();
        };
        if !self.polygon_is_convex() {
            return Vec::new();
        }
        let n = ring.len();
        (0..n)
            .map(|i| {
                let (a, b) = (ring[i], ring[(i + 1) % n]);
                half_plane(a, b, false)
            })
            .collect()
    }

    /// The region polygon's vertices counter-clockwise, cleaned as a zone's ring; `None`
    /// for a box region.
    pub fn polygon_ring(&self) -> Option<Vec<[f64; 2]>> {
        self.polygon_km.as_ref().map(|r| clean_ring(r, true))
    }

    /// How far p lies outside the region polygon, km (≤ 0 inside): for a convex polygon the
    /// largest `normal · p − offset` over its sides, for a non-convex one the distance to
    /// its boundary (negative inside); `None` for a box region.
    pub fn polygon_excess_km(&self, p: [f64; 2]) -> Option<f64> {
        let ring = self.polygon_ring()?;
        if !self.polygon_is_convex() {
            return Some(-PolygonZone::new(ring).depth_km(p));
        }
        Some(
            self.polygon_sides()
                .iter()
                .map(|h| h.normal[0] * p[0] + h.normal[1] * p[1] - h.offset_km)
                .fold(f64::NEG_INFINITY, f64::max),
        )
    }

    /// True for a convex region polygon (and a box region).
    pub fn polygon_is_convex(&self) -> bool {
        self.polygon_ring()
            .is_none_or(|ring| PolygonZone::new(ring).is_convex())
    }

    /// For a non-convex region polygon, what lies outside it: the bounding box widened by
    /// [`REGION_OUTSIDE_PAD_KM`] with the region as a hole (a zone the model and the
    /// verifier keep the vehicle out of, as any other, but never grown by the margin).
    /// `None` for a box region or a convex polygon (whose sides are rows of their own).
    pub fn outside_zone(&self) -> Option<PolygonZone> {
        let ring = self.polygon_ring()?;
        if self.polygon_is_convex() {
            return None;
        }
        let ([x0, x1], [y0, y1]) = (self.x_km, self.y_km);
        let d = REGION_OUTSIDE_PAD_KM;
        Some(PolygonZone {
            polygon_km: vec![
                [x0 - d, y0 - d],
                [x1 + d, y0 - d],
                [x1 + d, y1 + d],
                [x0 - d, y1 + d],
            ],
            holes_km: vec![ring],
            name: Some("outside the region".into()),
        })
    }

    /// The convex pieces of [`Self::outside_zone`] (empty for a box or convex region): the
    /// earcut and Hertel–Mehlhorn machinery of the zones, with the region's edges as hole
    /// edges, so the pieces' union is the widened box less the closed region.
    pub fn outside_pieces(&self) -> Vec<ConvexPiece> {
        self.outside_zone()
            .map(|z| z.convex_pieces())
            .unwrap_or_default()
    }

    /// Checks a region polygon: a simple ring, convex or not, of at least 3 vertices and
    /// 1 m² (as a zone's) whose bounding box is `x_km` × `y_km`; the error is what was
    /// expected.
    pub(super) fn check_polygon(&self) -> Result<(), String> {
        let Some(given) = &self.polygon_km else {
            return Ok(());
        };
        let zone = PolygonZone::new(given.clone());
        zone.check()?;
        let (x, y) = zone.bounding_box();
        let close = |a: [f64; 2], b: [f64; 2]| {
            (a[0] - b[0]).abs() <= 1e-9 * a[0].abs().max(1.0)
                && (a[1] - b[1]).abs() <= 1e-9 * a[1].abs().max(1.0)
        };
        if !close(x, self.x_km) || !close(y, self.y_km) {
            return Err(format!(
                "x_km = {:?} and y_km = {:?}: the polygon's bounding box (leave x_km and y_km out \
                 of a file with a region polygon)",
                x, y
            ));
        }
        Ok(())
    }
}

impl PolygonZone {
    /// How messages name zone k: `polygons[k]`, with its name where it has one.
    pub fn label(&self, k: usize) -> String {
        match &self.name {
            Some(name) => format!("polygons[{k}] ({name:?})"),
            None => format!("polygons[{k}]"),
        }
    }
}

/// Largest obstacle margin accepted, m.
const MAX_MARGIN_M: f64 = 1.0e5;

/// The polygon checks on a scenario built in code (a file's zones were checked when read
/// already): each zone simple, the region polygon simple with its bounding box as `x_km` /
/// `y_km`, the margin a finite number ≥ 0, and no start, target or waypoint outside the
/// region polygon or inside an avoided obstacle (a zone or rectangle grown by the margin).
pub(super) fn checks(s: &Scenario) -> Result<(), super::validate::Issue> {
    use super::validate::Issue;
    for (k, z) in s.polygons.iter().enumerate() {
        z.check().map_err(|expected| Issue {
            field: format!("polygons[{k}].polygon_km"),
            value: format!("{:?}", z.polygon_km),
            expected,
        })?;
    }
    if let Some(ring) = &s.region.polygon_km {
        s.region.check_polygon().map_err(|expected| Issue {
            field: "region.polygon_km".into(),
            value: format!("{ring:?}"),
            expected,
        })?;
    }
    let margin_m = s.model.obstacle_margin_m;
    if !margin_m.is_finite() || !(0.0..=MAX_MARGIN_M).contains(&margin_m) {
        return Err(Issue {
            field: "model.obstacle_margin_m".into(),
            value: format!("{margin_m}"),
            expected: format!("a margin in metres from 0 to {MAX_MARGIN_M:e}"),
        });
    }
    let margin = s.obstacle_margin_km();
    let m = &s.mission;
    let mut points = vec![
        ("mission.start_km".to_string(), m.start_km),
        ("mission.target_km".to_string(), m.target_km),
    ];
    for (i, w) in m.waypoints.iter().enumerate() {
        points.push((format!("mission.waypoints[{i}].position_km"), w.position_km));
    }
    let with_margin = if margin > 0.0 {
        format!(" grown by model.obstacle_margin_m = {margin_m} m")
    } else {
        String::new()
    };
    for (field, p) in points {
        if let Some(out) = s.region.polygon_excess_km(p)
            && out > 1e-9 * p[0].abs().max(p[1].abs()).max(1.0)
        {
            return Err(Issue {
                field,
                value: format!("{p:?}"),
                expected: format!(
                    "a point inside the region polygon (it is {out:e} km outside; vertices {:?} km)",
                    s.region.polygon_km.as_deref().unwrap_or_default()
                ),
            });
        }
        for (k, z) in s.polygons.iter().enumerate() {
            if z.avoided_pieces(margin)
                .iter()
                .any(|piece| piece.contains_strictly(p, 0.0))
            {
                return Err(Issue {
                    field,
                    value: format!("{p:?}"),
                    expected: format!(
                        "a point outside polygon zone {}{with_margin} (vertices {:?} km); its boundary is allowed",
                        z.label(k),
                        z.polygon_km
                    ),
                });
            }
        }
        if margin > 0.0 {
            for (k, o) in s.avoided_obstacles().iter().enumerate() {
                if o.contains_strictly(p[0], p[1], 0.0) {
                    return Err(Issue {
                        field,
                        value: format!("{p:?}"),
                        expected: format!(
                            "a point outside obstacles[{k}]{with_margin} (x ∈ [{}, {}], y ∈ [{}, {}] km); its boundary is allowed",
                            o.x_km[0], o.x_km[1], o.y_km[0], o.y_km[1]
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12
    }

    #[test]
    fn a_grown_square_has_its_sides_and_corners_moved_by_the_margin() {
        let square = PolygonZone::new(vec![[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]);
        let pieces = square.avoided_pieces(0.25);
        assert_eq!(pieces.len(), 1);
        let p = &pieces[0];
        for h in &p.edges {
            assert!((h.offset_km - 1.25).abs() < 1e-12, "{h:?}");
        }
        for v in &p.vertices {
            assert!(close([v[0].abs(), v[1].abs()], [1.25, 1.25]), "{v:?}");
        }
        // The corner (1.2, 1.2) is inside the grown square but 0.28 km from the square:
        // the shift is conservative by up to m·(√2 − 1) at a right angle.
        assert!(p.contains_strictly([1.2, 1.2], 0.0));
        assert!(-square.depth_km([1.2, 1.2]) > 0.25);
    }

    #[test]
    fn clearance_is_the_distance_from_a_segment_to_the_zone() {
        let square = PolygonZone::new(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        // A leg passing 0.5 km above the top side.
        assert!((square.clearance_km([-1.0, 1.5], [2.0, 1.5]) - 0.5).abs() < 1e-12);
        // A leg passing the corner (1, 1) diagonally: √2/2·0.2 km away.
        let c = square.clearance_km([1.2, 1.0], [1.0, 1.2]);
        assert!((c - 0.1 * 2f64.sqrt()).abs() < 1e-12, "{c}");
        // A leg through the square, from outside to outside.
        assert!(square.clearance_km([-1.0, 0.5], [2.0, 0.5]) < 1e-15);
    }

    #[test]
    fn a_hole_is_outside_the_zone() {
        let mut z = PolygonZone::new(vec![[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]);
        z.holes_km = vec![vec![[1.0, 1.0], [3.0, 1.0], [3.0, 3.0], [1.0, 3.0]]];
        assert!(z.check().is_ok());
        assert!((z.depth_km([2.0, 2.0]) + 1.0).abs() < 1e-12);
        assert!((z.depth_km([0.5, 2.0]) - 0.5).abs() < 1e-12);
        assert!(!z.is_convex());
        assert!(!z.contains_box([1.5, 2.5], [1.5, 2.5]));
        assert!(z.contains_box([0.2, 0.8], [0.2, 3.8]));
        // A hole crossing the outer ring is refused.
        z.holes_km = vec![vec![[3.0, 1.0], [5.0, 1.0], [5.0, 3.0], [3.0, 3.0]]];
        assert!(z.check().unwrap_err().contains("simple polygon"));
        // A hole sharing a vertex with the outer ring is refused.
        z.holes_km = vec![vec![[0.0, 0.0], [2.0, 1.0], [1.0, 2.0]]];
        assert!(z.check().is_err());
    }

    #[test]
    fn a_pieces_corners_are_its_half_planes_meeting() {
        // A unit square grown by 0.25: corners at ±1.25.
        let square = PolygonZone::new(vec![[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]);
        let grown = square.avoided_pieces(0.25).remove(0);
        let corners = grown.corners();
        assert_eq!(corners.len(), 4, "{corners:?}");
        for c in &corners {
            assert!(close([c[0].abs(), c[1].abs()], [1.25, 1.25]), "{c:?}");
        }
        // A piece of an L: every corner on the boundary of every half-plane it meets, inside
        // the others.
        let l = PolygonZone::new(vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 2.0],
            [1.0, 2.0],
            [1.0, 1.0],
            [0.0, 1.0],
        ]);
        for piece in l.convex_pieces() {
            let corners = piece.corners();
            assert!(corners.len() >= 3);
            for c in &corners {
                let slack: Vec<f64> = piece
                    .edges
                    .iter()
                    .map(|h| h.offset_km - h.normal[0] * c[0] - h.normal[1] * c[1])
                    .collect();
                assert!(slack.iter().all(|&d| d >= -1e-12), "{slack:?}");
                assert!(slack.iter().filter(|&&d| d.abs() < 1e-12).count() >= 2);
            }
        }
        // Segments: through the piece, along its edge, past its corner.
        let unit = PolygonZone::new(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
            .convex_pieces()
            .remove(0);
        assert!(unit.segment_crosses([-1.0, 0.5], [2.0, 0.5], 1e-9));
        assert!(!unit.segment_crosses([-1.0, 0.0], [2.0, 0.0], 1e-9));
        assert!(!unit.segment_crosses([-1.0, 1.0], [1.0, -1.0], 1e-9));
        assert!(!unit.segment_crosses([-1.0, 0.5], [-0.1, 0.5], 1e-9));
    }

    /// The outside of a U-shaped region: a point of the widened box is in an open piece
    /// exactly when it is outside the closed U (sampled away from the boundary), and the
    /// pieces reach no deeper into the U than their overlap.
    #[test]
    fn the_outside_pieces_of_a_non_convex_region_tile_its_outside() {
        let ring = vec![
            [0.0, 0.0],
            [6.0, 0.0],
            [6.0, 5.0],
            [3.5, 5.0],
            [3.5, 1.5],
            [2.5, 1.5],
            [2.5, 5.0],
            [0.0, 5.0],
        ];
        let region = Region {
            x_km: [0.0, 6.0],
            y_km: [0.0, 5.0],
            polygon_km: Some(ring.clone()),
        };
        assert!(region.check_polygon().is_ok());
        assert!(!region.polygon_is_convex());
        assert!(region.polygon_sides().is_empty());
        let pieces = region.outside_pieces();
        assert!(!pieces.is_empty());
        let u = PolygonZone::new(ring);
        for i in 0..=80 {
            for k in 0..=70 {
                let p = [
                    -0.9 + 7.8 * f64::from(i) / 80.0,
                    -0.9 + 6.8 * f64::from(k) / 70.0,
                ];
                let depth = u.depth_km(p);
                let out = pieces.iter().any(|piece| piece.contains_strictly(p, 0.0));
                if depth.abs() > 1e-3 {
                    assert_eq!(out, depth < 0.0, "{p:?}: depth {depth}");
                }
                let excess = region.polygon_excess_km(p).unwrap();
                assert!((excess + depth).abs() < 1e-12);
            }
        }
        // A convex region has no outside pieces: its sides are rows.
        let square = Region {
            x_km: [0.0, 1.0],
            y_km: [0.0, 1.0],
            polygon_km: Some(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]),
        };
        assert!(square.outside_pieces().is_empty());
        assert_eq!(square.polygon_sides().len(), 4);
    }
}
