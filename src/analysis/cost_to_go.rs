//! The cost-to-go of receding-horizon planning (Bellingham, Richards & How 2002; see
//! [`crate::receding`]): exit points at the corners of the obstacles and of the polygon
//! zones' convex pieces (grown by the margin) and their cost to the target
//! over the visibility graph, and the cost rate of the last leg towards one. Facts about the
//! scenario, computed once per run; the MILP rows that use them are `model/terminal.rs`.

use crate::risk::{RiskFunction, RiskModel};
use crate::scenario::{ConvexPiece, HalfPlane, Obstacle, Scenario};

/// An exit point and its cost-to-go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExitPoint {
    /// Position, km.
    pub position_km: [f64; 2],
    /// μ1·time + μ2·exposure of the cheapest visibility-graph path to the target.
    pub cost: f64,
}

/// The exit points of a scenario with their cost-to-go (Bellingham et al. 2002).
#[derive(Debug, Clone, PartialEq)]
pub struct CostToGo {
    /// Exit points connected to the target; the target itself (cost 0) is the last one.
    pub points: Vec<ExitPoint>,
    /// The shapes the graph avoids (the terminal rows avoid the same).
    pub avoided: Avoided,
}

/// The cost per second of the last leg r_H → P_j: μ1 + μ2·D_floor, with D_floor a lower bound
/// on the exact D anywhere in the region, Σ_radars σ·min(1, b/a) / R_max⁴ (R_max the largest
/// slant range from the region to the radar; 0 with the radars' P_D models). Without the risk part a plan with μ2 > 0 would
/// see every step towards the target cost exposure now and save none later, and hold back.
pub fn leg_rate(s: &Scenario) -> f64 {
    // Terrain: a masked radar adds nothing, so 0 is the floor.
    if s.terrain.is_some() || !matches!(RiskFunction::from_scenario(s), RiskFunction::Ellipsoid(_))
    {
        // P_D models: no closed-form floor here; 0 is a valid one.
        return s.objective.mu_time;
    }
    let ratio = s.vehicle.rcs_axis_ratio.min(1.0);
    let floor: f64 = s
        .radars
        .iter()
        .map(|r| {
            let h = s.vehicle.altitude_km - r.elevation_km;
            let dx = (s.region.x_km[0] - r.position_km[0])
                .abs()
                .max((s.region.x_km[1] - r.position_km[0]).abs());
            let dy = (s.region.y_km[0] - r.position_km[1])
                .abs()
                .max((s.region.y_km[1] - r.position_km[1]).abs());
            let range_sq = dx * dx + dy * dy + h * h;
            r.sigma * ratio / (range_sq * range_sq)
        })
        .sum();
    s.objective.mu_time + s.objective.mu_risk * floor
}

/// True when the segment a → b passes through the open interior of the rectangle (shrunk by
/// a hair, so that a segment along an edge or through a corner does not count).
pub fn segment_crosses(a: [f64; 2], b: [f64; 2], o: &crate::scenario::Obstacle) -> bool {
    crate::verify::segment_crosses(o, a, b, 1e-9)
}

/// What the vehicle must keep out of, as the model has it: the rectangles grown by the
/// margin ([`Scenario::avoided_obstacles`]), every convex piece of the zones grown by the
/// margin and of a non-convex region's outside ([`Scenario::avoided_pieces`]), and a convex
/// region polygon's sides. Computed once per run.
#[derive(Debug, Clone, PartialEq)]
pub struct Avoided {
    /// The rectangles grown by the margin.
    pub obstacles: Vec<Obstacle>,
    /// The convex pieces (zones grown by the margin, the outside of a non-convex region).
    pub pieces: Vec<ConvexPiece>,
    /// A convex region polygon's sides (empty for a box or a non-convex region).
    pub region_sides: Vec<HalfPlane>,
    /// The region's box.
    pub region_box: ([f64; 2], [f64; 2]),
}

/// How deep a segment must run into a shape to count as crossing it, km (a hair, so that a
/// segment along an edge or through a corner does not count).
const HAIR_KM: f64 = 1e-9;

impl Avoided {
    /// The shapes of a validated scenario.
    pub fn of(s: &Scenario) -> Avoided {
        Avoided {
            obstacles: s.avoided_obstacles(),
            pieces: s.avoided_pieces(),
            region_sides: s.region.polygon_sides(),
            region_box: (s.region.x_km, s.region.y_km),
        }
    }

    /// True when p lies in the closed region and outside every shape's open interior.
    pub fn free(&self, p: [f64; 2]) -> bool {
        let ([x0, x1], [y0, y1]) = self.region_box;
        p[0] >= x0
            && p[0] <= x1
            && p[1] >= y0
            && p[1] <= y1
            && self
                .region_sides
                .iter()
                .all(|h| h.normal[0] * p[0] + h.normal[1] * p[1] <= h.offset_km)
            && self
                .obstacles
                .iter()
                .all(|o| !o.contains_strictly(p[0], p[1], 0.0))
            && self.pieces.iter().all(|k| !k.contains_strictly(p, 0.0))
    }

    /// True when the segment a → b misses every shape's open interior. Between two free
    /// points it then stays in the region too: the box and a convex region polygon are
    /// convex, and a non-convex region's outside is among the pieces.
    pub fn clear(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        self.obstacles.iter().all(|o| !segment_crosses(a, b, o))
            && self
                .pieces
                .iter()
                .all(|k| !k.segment_crosses(a, b, HAIR_KM))
    }
}

impl CostToGo {
    /// The exit points of a validated scenario and their cost-to-go by Dijkstra from the
    /// target over the visibility graph.
    ///
    /// The nodes are the corners of every avoided shape ([`Avoided`]: the rectangles and the
    /// convex pieces, grown by the margin), pushed out by a small `push` (each edge moved
    /// out by it, the corners where the moved edges meet), kept where they are free (in
    /// the region, outside every shape). An edge of the graph is a segment that misses every
    /// shape's open interior ([`Avoided::clear`]).
    ///
    /// What the cost-to-go must satisfy, and why it still does with polygons, margins and a
    /// polygon region: (1) every graph path is one the vehicle may fly (its edges miss every
    /// shape the model avoids and stay in the region), so c_j never prices a route through
    /// a zone, which the terminal cost would otherwise steer into; (2) with μ2 = 0, c_j is,
    /// up to the push, the least time of any flyable route from P_j at v_max, a lower bound
    /// on the rest of the mission (with a circumscribed speed polygon, whose corners allow
    /// v_max/cos(π/N), up to that factor too): a shortest path among polygonal obstacles bends only at their
    /// convex corners (Lozano-Pérez & Wesley 1979), and the convex corners of the union of
    /// the pieces are corners of single pieces (where two pieces' edges cross, the union's
    /// corner is reflex), all of them nodes (with μ2 > 0 the exposure along the graph's
    /// edges is an estimate, as it is with rectangles only); (3) the terms
    /// the terminal cost adds are lower bounds: the last leg at the floor rate
    /// ([`leg_rate`], whose R_max over the region's bounding box is at least that over a
    /// polygon region inside it) and the distance by an inscribed 16-gon; so the bound the
    /// MILP ranks exit points by, c_j + rate·dist(end box, P_j)/v_max, stays below the
    /// terminal cost of every end point of the box choosing P_j.
    pub fn of(s: &Scenario) -> CostToGo {
        let v = s.vehicle.v_max_kms();
        let step_km = v * s.time.dt_s;
        let push = (0.02 * step_km).max(0.01);
        let avoided = Avoided::of(s);
        let mut nodes: Vec<[f64; 2]> = Vec::new();
        for o in &avoided.obstacles {
            for (x, dx) in [(o.x_km[0], -push), (o.x_km[1], push)] {
                for (y, dy) in [(o.y_km[0], -push), (o.y_km[1], push)] {
                    nodes.push([x + dx, y + dy]);
                }
            }
        }
        for piece in &avoided.pieces {
            nodes.extend(piece.grown(push).corners());
        }
        // A node on another rectangle's edge is dropped too (closed rectangles, as before
        // the polygons came).
        nodes.retain(|&p| {
            avoided.free(p)
                && avoided.obstacles.iter().all(|k| {
                    !(p[0] >= k.x_km[0]
                        && p[0] <= k.x_km[1]
                        && p[1] >= k.y_km[0]
                        && p[1] <= k.y_km[1])
                })
        });
        nodes.push(s.mission.target_km);
        let detection = RiskFunction::from_scenario(s);
        let (mu_time, mu_risk) = (s.objective.mu_time, s.objective.mu_risk);
        let edge = |a: [f64; 2], b: [f64; 2]| -> Option<f64> {
            if !avoided.clear(a, b) {
                return None;
            }
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            let time = len / v;
            let mut cost = mu_time * time;
            if mu_risk > 0.0 && len > 0.0 {
                let n = (len / step_km).ceil().max(1.0) as usize;
                let dt = time / n as f64;
                let vel = [v * (b[0] - a[0]) / len, v * (b[1] - a[1]) / len];
                let exposure: f64 = (0..n)
                    .map(|i| {
                        let f = (i as f64 + 0.5) / n as f64;
                        let p = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
                        detection.value(p[0], p[1], vel[0], vel[1]) * dt
                    })
                    .sum();
                cost += mu_risk * exposure;
            }
            Some(cost)
        };
        let n = nodes.len();
        let target = n - 1;
        let mut dist = vec![f64::INFINITY; n];
        let mut done = vec![false; n];
        dist[target] = 0.0;
        for _ in 0..n {
            let Some(u) = (0..n)
                .filter(|&i| !done[i] && dist[i].is_finite())
                .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
            else {
                break;
            };
            done[u] = true;
            for w in 0..n {
                if !done[w]
                    && let Some(c) = edge(nodes[u], nodes[w])
                    && dist[u] + c < dist[w]
                {
                    dist[w] = dist[u] + c;
                }
            }
        }
        let mut points: Vec<ExitPoint> = (0..target)
            .filter(|&i| dist[i].is_finite())
            .map(|i| ExitPoint {
                position_km: nodes[i],
                cost: dist[i],
            })
            .collect();
        points.push(ExitPoint {
            position_km: s.mission.target_km,
            cost: 0.0,
        });
        CostToGo { points, avoided }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Obstacle;

    fn square() -> Obstacle {
        Obstacle {
            x_km: [0.0, 1.0],
            y_km: [0.0, 1.0],
        }
    }

    #[test]
    fn segments_through_the_interior_cross_and_edges_do_not() {
        let o = square();
        assert!(segment_crosses([-1.0, 0.5], [2.0, 0.5], &o));
        assert!(segment_crosses([-1.0, -1.0], [2.0, 2.0], &o));
        // Along an edge, through a corner only, or outside: no crossing.
        assert!(!segment_crosses([-1.0, 0.0], [2.0, 0.0], &o));
        assert!(!segment_crosses([-1.0, 1.0], [1.0, -1.0], &o));
        assert!(!segment_crosses([-1.0, 2.0], [2.0, 2.0], &o));
        assert!(!segment_crosses([1.0, 0.0], [1.0, 1.0], &o));
    }

    #[test]
    fn the_cost_to_go_goes_round_a_wall_between_a_corner_and_the_target() {
        let mut s = Scenario::paper_fig6();
        s.objective.mu_risk = 0.0;
        s.mission.target_km = [2.0, -5.5];
        let ctg = CostToGo::of(&s);
        let v = s.vehicle.v_max_kms();
        // The target is the last point, at cost 0; the corner north-west of the obstacle
        // (−1, −2) sees the target only round the obstacle's west side.
        assert_eq!(ctg.points.last().map(|p| p.cost), Some(0.0));
        let nw = ctg
            .points
            .iter()
            .find(|p| p.position_km[0] < -1.0 && p.position_km[1] > -2.0)
            .expect("the north-west corner is an exit point");
        let straight = (nw.position_km[0] - 2.0).hypot(nw.position_km[1] + 5.5) / v;
        assert!(nw.cost > straight * 1.05, "{} vs {straight}", nw.cost);
        // Every cost is at least the straight-line time (triangle inequality).
        for p in &ctg.points {
            let d = (p.position_km[0] - 2.0).hypot(p.position_km[1] + 5.5) / v;
            assert!(p.cost >= d - 1e-9);
        }
    }

    /// The L-shaped zone and the rotated square of the receding bench, with a 50 m margin:
    /// every exit point keeps the margin from both zones by their exact distance, costs at
    /// least its straight-line time, and one in the L's pocket (left of the wall, above the
    /// arm) goes round the zone.
    #[test]
    fn the_cost_to_go_goes_round_an_l_shaped_zone_grown_by_a_margin() {
        let s = Scenario::from_file(std::path::Path::new(
            "benches/scenarios/receding-polygons.toml",
        ))
        .unwrap();
        let ctg = CostToGo::of(&s);
        let v = s.vehicle.v_max_kms();
        let t = s.mission.target_km;
        let straight = |p: [f64; 2]| (p[0] - t[0]).hypot(p[1] - t[1]) / v;
        assert!(ctg.points.len() > 8, "{}", ctg.points.len());
        for p in &ctg.points {
            for z in &s.polygons {
                assert!(-z.depth_km(p.position_km) > 0.05, "{p:?}");
            }
            assert!(p.cost >= straight(p.position_km) - 1e-9);
        }
        let pocket = ctg
            .points
            .iter()
            .find(|p| {
                let [x, y] = p.position_km;
                (1.5..4.0).contains(&x) && (-1.5..-1.0).contains(&y)
            })
            .expect("the arm's upper corner is an exit point");
        // Round the wall's top (5, 3) or under the arm by (2, −2.5) and (5, −2.5): at least
        // the shorter of those paths through the zone's corners.
        let [x, y] = pocket.position_km;
        let top = ((5.0 - x).hypot(3.0 - y) + (t[0] - 5.0).hypot(t[1] - 3.0)) / v;
        let bottom = ((2.0 - x).hypot(-2.5 - y) + 3.0 + (t[0] - 5.0).hypot(t[1] + 2.5)) / v;
        let round = top.min(bottom);
        assert!(pocket.cost >= round - 1e-9, "{} vs {round}", pocket.cost);
        assert!(pocket.cost > 1.05 * straight(pocket.position_km));
    }
}
