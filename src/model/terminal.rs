//! The terminal cost of a free-end model (receding-horizon planning, [`crate::receding`]):
//! the distance d ≥ |r_H − P|, bounded below by a 16-sided polygon, the exit-point choice β_j
//! with its cost-to-go c_j, the visibility rows that make the segment r_H → P_j miss every
//! obstacle (rectangles and the convex pieces of the polygon zones and of a non-convex
//! region's outside, grown by the margin as the model has them) when β_j = 1, and the
//! fallback choice; v_H = 0 (the plan ends at rest).

use super::Built;
use super::milp::{Milp, Var};
use crate::analysis::cost_to_go::{CostToGo, leg_rate};
use crate::analysis::reach::Interval;
use crate::scenario::Scenario;

/// Most exit points offered to one MILP (those with the smallest lower bounds).
pub const MAX_EXIT_POINTS: usize = 8;
/// Sample points per axis of the end box used to choose which exit points to offer.
const VISIBILITY_SAMPLES: usize = 7;
/// Sides of the polygon that bounds the Euclidean distance from below.
const DISTANCE_SIDES: usize = 16;

/// Where the terminal cost lives in a free-end model.
#[derive(Debug, Clone)]
pub struct Terminal {
    /// Per offered exit point, its index in [`CostToGo::points`] (`None`: the fallback)
    /// and its binary β (empty without cost-to-go).
    pub choices: Vec<(Option<usize>, Var)>,
}

/// Adds d ≥ n_k·(r_H − p) − m·(1 − β) for the polygon's directions (no β: m = 0).
fn distance_rows(
    milp: &mut Milp,
    name: &str,
    xy: (Var, Var),
    d: Var,
    p: [f64; 2],
    beta: Option<(Var, f64)>,
) {
    for k in 0..DISTANCE_SIDES {
        let phi = std::f64::consts::TAU * k as f64 / DISTANCE_SIDES as f64;
        let (c, sn) = (phi.cos(), phi.sin());
        // d − c·x − s·y (+ m·β ≥ … ) ≥ −c·p_x − s·p_y − m
        let mut terms = vec![(d, 1.0), (xy.0, -c), (xy.1, -sn)];
        let mut rhs = -c * p[0] - sn * p[1];
        if let Some((b, m)) = beta {
            terms.push((b, -m));
            rhs -= m;
        }
        milp.row(format!("{name}[n={k}]"), rhs, terms, f64::INFINITY);
    }
}

/// Adds the terminal cost (and its exit-point choice and visibility rows) to a free-end
/// model of horizon h, and pins v_h = 0.
pub(crate) fn add_terminal(
    built: &mut Built,
    sub: &Scenario,
    ctg: Option<&CostToGo>,
    h: usize,
) -> Terminal {
    let milp = &mut built.milp;
    let layout = &built.layout;
    for v in [layout.vx[h], layout.vy[h]] {
        milp.columns[v.0].lower = 0.0;
        milp.columns[v.0].upper = 0.0;
    }
    let (xh, yh) = (layout.x[h], layout.y[h]);
    let bx = Interval {
        lo: milp.columns[xh.0].lower,
        hi: milp.columns[xh.0].upper,
    };
    let by = Interval {
        lo: milp.columns[yh.0].lower,
        hi: milp.columns[yh.0].upper,
    };
    let v = sub.vehicle.v_max_kms();
    let mu_time = leg_rate(sub);
    let far = |p: [f64; 2]| {
        let dx = bx.max_distance_from(p[0]);
        let dy = by.max_distance_from(p[1]);
        (dx * dx + dy * dy).sqrt()
    };
    let near = |p: [f64; 2]| {
        let dx = (bx.lo - p[0]).max(p[0] - bx.hi).max(0.0);
        let dy = (by.lo - p[1]).max(p[1] - by.hi).max(0.0);
        (dx * dx + dy * dy).sqrt()
    };
    let target = sub.mission.target_km;
    let Some(ctg) = ctg else {
        let d = milp.continuous("terminal_distance".into(), 0.0, far(target));
        milp.add_cost(d, mu_time / v);
        distance_rows(milp, "terminal_distance", (xh, yh), d, target, None);
        return Terminal {
            choices: Vec::new(),
        };
    };
    // Sample points of the end box (cut by the region, outside the obstacles): an exit point
    // none of them sees is not offered.
    let cut = |b: Interval, r: [f64; 2]| Interval {
        lo: b.lo.max(r[0]),
        hi: b.hi.min(r[1]),
    };
    let (sx, sy) = (cut(bx, sub.region.x_km), cut(by, sub.region.y_km));
    let samples: Vec<[f64; 2]> = (0..VISIBILITY_SAMPLES)
        .flat_map(|i| (0..VISIBILITY_SAMPLES).map(move |k| (i, k)))
        .map(|(i, k)| {
            let f = |n: usize| n as f64 / (VISIBILITY_SAMPLES - 1) as f64;
            [
                sx.lo + f(i) * (sx.hi - sx.lo),
                sy.lo + f(k) * (sy.hi - sy.lo),
            ]
        })
        .filter(|&q| ctg.avoided.free(q))
        .collect();
    let seen = |p: [f64; 2]| samples.iter().any(|&q| ctg.avoided.clear(q, p));
    let mut order: Vec<(f64, usize)> = ctg
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| seen(p.position_km))
        .map(|(j, p)| (p.cost + mu_time * near(p.position_km) / v, j))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    order.truncate(MAX_EXIT_POINTS);
    let width = |r: [f64; 2]| r[1] - r[0];
    let region_diagonal = width(sub.region.x_km).hypot(width(sub.region.y_km));
    let worst = ctg.points.iter().map(|p| p.cost).fold(0.0, f64::max);
    let d_max = ctg
        .points
        .iter()
        .map(|p| far(p.position_km))
        .fold(0.0, f64::max);
    let d = milp.continuous("terminal_distance".into(), 0.0, d_max);
    milp.add_cost(d, mu_time / v);
    let mut choices = Vec::new();
    let mut once = Vec::new();
    for &(_, j) in &order {
        let p = ctg.points[j];
        let beta = milp.binary(format!("exit[point={j}]"));
        milp.add_cost(beta, p.cost);
        once.push((beta, 1.0));
        choices.push((Some(j), beta));
        let m = far(p.position_km);
        distance_rows(
            milp,
            &format!("terminal_distance[point={j}]"),
            (xh, yh),
            d,
            p.position_km,
            Some((beta, m)),
        );
        visibility_rows(
            milp,
            j,
            beta,
            p.position_km,
            (bx, by),
            (xh, yh),
            &ctg.avoided.obstacles,
        );
        for (k, piece) in ctg.avoided.pieces.iter().enumerate() {
            piece_visibility_rows(
                milp,
                &format!("visible[point={j}][piece={k}]"),
                beta,
                p.position_km,
                (bx, by),
                (xh, yh),
                piece,
            );
        }
    }
    // The fallback keeps the model feasible when no offered exit point is visible.
    let fallback = milp.binary("exit[none]".into());
    milp.add_cost(fallback, worst + mu_time * region_diagonal / v);
    once.push((fallback, 1.0));
    choices.push((None, fallback));
    milp.row("exit_once".into(), 1.0, once, 1.0);
    Terminal { choices }
}

/// When β = 1, the segment r_H → P misses every obstacle's open interior. By the separating
/// axis theorem a segment and an open rectangle are disjoint exactly when one of these
/// holds: both ends left of it (r_x ≤ x_min, possible only when P_x ≤ x_min), right, below,
/// above, or all four corners c on one side of the line through r_H and P, i.e.
/// f_c(r) = (P − r) × (c − r) ≥ 0 for every c, or ≤ 0 for every c. The product's r_x·r_y terms
/// cancel, so f_c is linear in r: f_c(r) = P_x c_y − P_y c_x + r_x (P_y − c_y) + r_y (c_x − P_x).
/// One binary γ per condition, Σ γ ≥ β, big-M from the box of r_H; obstacles outside the
/// bounding box of (box ∪ {P}), or certainly separated over the box, need no rows.
fn visibility_rows(
    milp: &mut Milp,
    j: usize,
    beta: Var,
    p: [f64; 2],
    (bx, by): (Interval, Interval),
    (xh, yh): (Var, Var),
    obstacles: &[crate::scenario::Obstacle],
) {
    let (neg, pos) = (f64::NEG_INFINITY, f64::INFINITY);
    let hull_x = Interval {
        lo: bx.lo.min(p[0]),
        hi: bx.hi.max(p[0]),
    };
    let hull_y = Interval {
        lo: by.lo.min(p[1]),
        hi: by.hi.max(p[1]),
    };
    for (k, o) in obstacles.iter().enumerate() {
        if o.x_km[1] <= hull_x.lo
            || o.x_km[0] >= hull_x.hi
            || o.y_km[1] <= hull_y.lo
            || o.y_km[0] >= hull_y.hi
        {
            continue;
        }
        let corners = [
            [o.x_km[0], o.y_km[0]],
            [o.x_km[1], o.y_km[0]],
            [o.x_km[0], o.y_km[1]],
            [o.x_km[1], o.y_km[1]],
        ];
        // f_c(r) = a·r_x + b·r_y + k0, and its range over the box.
        let planes: Vec<(f64, f64, f64, f64, f64)> = corners
            .iter()
            .map(|c| {
                let (a, b, k0) = (p[1] - c[1], c[0] - p[0], p[0] * c[1] - p[1] * c[0]);
                let ends = |i: Interval, w: f64| {
                    let (u, v) = (w * i.lo, w * i.hi);
                    (u.min(v), u.max(v))
                };
                let (ax0, ax1) = ends(bx, a);
                let (by0, by1) = ends(by, b);
                (a, b, k0, ax0 + by0 + k0, ax1 + by1 + k0)
            })
            .collect();
        // Axis conditions that P allows: (axis, below, certain over the box).
        let mut axis = Vec::new();
        if p[0] <= o.x_km[0] {
            axis.push((0, true, bx.hi <= o.x_km[0]));
        }
        if p[0] >= o.x_km[1] {
            axis.push((0, false, bx.lo >= o.x_km[1]));
        }
        if p[1] <= o.y_km[0] {
            axis.push((1, true, by.hi <= o.y_km[0]));
        }
        if p[1] >= o.y_km[1] {
            axis.push((1, false, by.lo >= o.y_km[1]));
        }
        let left_certain = planes.iter().all(|f| f.3 >= 0.0);
        let right_certain = planes.iter().all(|f| f.4 <= 0.0);
        if left_certain || right_certain || axis.iter().any(|a| a.2) {
            continue;
        }
        let name = format!("visible[point={j}][obstacle={k}]");
        let mut any = vec![(beta, -1.0)];
        for &(ax, below, _) in &axis {
            let gamma = milp.binary(format!("{name}[axis={ax}][below={below}]"));
            any.push((gamma, 1.0));
            let (col, box_, range) = if ax == 0 {
                (xh, bx, o.x_km)
            } else {
                (yh, by, o.y_km)
            };
            if below {
                let m = (box_.hi - range[0]).max(0.0);
                milp.row(
                    format!("{name}[axis={ax}][below=true]"),
                    neg,
                    vec![(col, 1.0), (gamma, m)],
                    range[0] + m,
                );
            } else {
                let m = (range[1] - box_.lo).max(0.0);
                milp.row(
                    format!("{name}[axis={ax}][below=false]"),
                    range[1] - m,
                    vec![(col, 1.0), (gamma, -m)],
                    pos,
                );
            }
        }
        line_side_rows(milp, &name, &planes, (xh, yh), &mut any);
        if any.len() == 1 {
            // No condition can hold: P is never visible from the box past this obstacle.
            milp.columns[beta.0].upper = 0.0;
        } else {
            milp.row(format!("{name}[some_axis]"), 0.0, any, pos);
        }
    }
}

/// When β = 1, the segment r_H → P misses the open convex piece {r : n_e·r < c_e for every
/// half-plane e}. By the separating axis theorem (the candidate axes of a segment and a
/// convex polygon are the polygon's edge normals and the segment's normal) they are disjoint
/// exactly when both ends lie outside one half-plane (n_e·r_H ≥ c_e, possible only when
/// n_e·P ≥ c_e), or every corner c of the piece lies on one side of the line through r_H
/// and P (f_c(r) ≥ 0 for every c, or ≤ 0; f_c is linear in r, see [`visibility_rows`]). The
/// rectangles' rows are the case of four axis-aligned half-planes. The piece's own corners
/// ([`crate::scenario::ConvexPiece::corners`]) are used, so the overlap across diagonals and
/// the clipping sides are counted. One binary γ per condition, Σ γ ≥ β, big-M from the box
/// of r_H; a piece outside the bounding box of (box ∪ {P}), or certainly separated over the
/// box, needs no rows.
/// The two sides of the line through the plan's end and its exit point: every corner's
/// f_c ≥ 0, or every f_c ≤ 0 (`planes`: per corner f_c = (a, b, c, least, largest) over the
/// end's box), each side a binary γ pushed on `any` where the box allows it, with
/// sign·f_c(r) ≥ −M(1 − γ), M = max(0, −min over the box of sign·f_c).
fn line_side_rows(
    milp: &mut Milp,
    name: &str,
    planes: &[(f64, f64, f64, f64, f64)],
    (xh, yh): (Var, Var),
    any: &mut Vec<(Var, f64)>,
) {
    for (side, sign) in [("left", 1.0), ("right", -1.0)] {
        let possible = planes
            .iter()
            .all(|f| if sign > 0.0 { f.4 >= 0.0 } else { f.3 <= 0.0 });
        if !possible {
            continue;
        }
        let gamma = milp.binary(format!("{name}[line={side}]"));
        any.push((gamma, 1.0));
        for (c, f) in planes.iter().enumerate() {
            let least = if sign > 0.0 { f.3 } else { -f.4 };
            let m = (-least).max(0.0);
            milp.row(
                format!("{name}[line={side}][corner={c}]"),
                -sign * f.2 - m,
                vec![(xh, sign * f.0), (yh, sign * f.1), (gamma, -m)],
                f64::INFINITY,
            );
        }
    }
}

fn piece_visibility_rows(
    milp: &mut Milp,
    name: &str,
    beta: Var,
    p: [f64; 2],
    (bx, by): (Interval, Interval),
    (xh, yh): (Var, Var),
    piece: &crate::scenario::ConvexPiece,
) {
    let pos = f64::INFINITY;
    let corners = piece.corners();
    if corners.is_empty() {
        return;
    }
    let (hull_x, hull_y) = (
        [bx.lo.min(p[0]), bx.hi.max(p[0])],
        [by.lo.min(p[1]), by.hi.max(p[1])],
    );
    let fold = |axis: usize| {
        corners
            .iter()
            .fold([f64::INFINITY, f64::NEG_INFINITY], |r, c| {
                [r[0].min(c[axis]), r[1].max(c[axis])]
            })
    };
    let (cx, cy) = (fold(0), fold(1));
    if cx[1] <= hull_x[0] || cx[0] >= hull_x[1] || cy[1] <= hull_y[0] || cy[0] >= hull_y[1] {
        return;
    }
    let ends = |i: Interval, w: f64| {
        let (u, v) = (w * i.lo, w * i.hi);
        (u.min(v), u.max(v))
    };
    // Half-planes P is outside of: (index, least of n·r − c over the box).
    let mut sides = Vec::new();
    for (e, h) in piece.edges.iter().enumerate() {
        if h.normal[0] * p[0] + h.normal[1] * p[1] < h.offset_km {
            continue;
        }
        let least = ends(bx, h.normal[0]).0 + ends(by, h.normal[1]).0 - h.offset_km;
        if least >= 0.0 {
            return; // Certain over the box.
        }
        sides.push((e, least));
    }
    // f_c(r) = a·r_x + b·r_y + k0, and its range over the box.
    let planes: Vec<(f64, f64, f64, f64, f64)> = corners
        .iter()
        .map(|c| {
            let (a, b, k0) = (p[1] - c[1], c[0] - p[0], p[0] * c[1] - p[1] * c[0]);
            let (ax0, ax1) = ends(bx, a);
            let (by0, by1) = ends(by, b);
            (a, b, k0, ax0 + by0 + k0, ax1 + by1 + k0)
        })
        .collect();
    if planes.iter().all(|f| f.3 >= 0.0) || planes.iter().all(|f| f.4 <= 0.0) {
        return;
    }
    let mut any = vec![(beta, -1.0)];
    for (e, least) in sides {
        // n·r ≥ c − M(1 − γ), M = c − least of n·r over the box.
        let h = piece.edges[e];
        let gamma = milp.binary(format!("{name}[edge={e}]"));
        any.push((gamma, 1.0));
        let m = -least;
        let mut terms: Vec<(Var, f64)> = [(xh, h.normal[0]), (yh, h.normal[1])]
            .into_iter()
            .filter(|t| t.1 != 0.0)
            .collect();
        terms.push((gamma, -m));
        milp.row(format!("{name}[edge={e}]"), h.offset_km - m, terms, pos);
    }
    line_side_rows(milp, name, &planes, (xh, yh), &mut any);
    if any.len() == 1 {
        milp.columns[beta.0].upper = 0.0;
    } else {
        milp.row(format!("{name}[some_side]"), 0.0, any, pos);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::cost_to_go::segment_crosses;
    use crate::scenario::Obstacle;

    /// The visibility rows admit r exactly when the segment r → P misses the obstacles: a
    /// fixed r and β = 1 in a MILP of only those rows, against [`segment_crosses`].
    #[test]
    fn visibility_rows_are_exact_on_random_segments() {
        use crate::solver::{MilpSolver, SolveOptions, highs::Highs};
        let obstacles = vec![
            Obstacle {
                x_km: [1.0, 2.0],
                y_km: [0.0, 3.0],
            },
            Obstacle {
                x_km: [3.0, 5.0],
                y_km: [1.0, 1.5],
            },
        ];
        // A small deterministic generator (no extra dependency).
        let mut seed = 12345u64;
        let mut next = |lo: f64, hi: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        let (mut seen, mut hidden) = (0, 0);
        for case in 0..120 {
            let free = |q: [f64; 2]| {
                obstacles
                    .iter()
                    .all(|o| !o.contains_strictly(q[0], q[1], 0.0))
            };
            let (r, p) = loop {
                let r = [next(-1.0, 6.0), next(-1.0, 4.0)];
                let p = [next(-1.0, 6.0), next(-1.0, 4.0)];
                if free(r) && free(p) {
                    break (r, p);
                }
            };
            let mut milp = Milp::default();
            let box_x = Interval { lo: -1.0, hi: 6.0 };
            let box_y = Interval { lo: -1.0, hi: 4.0 };
            let x = milp.continuous("x".into(), r[0], r[0]);
            let y = milp.continuous("y".into(), r[1], r[1]);
            let beta = milp.binary("beta".into());
            milp.columns[beta.0].lower = 1.0;
            visibility_rows(&mut milp, 0, beta, p, (box_x, box_y), (x, y), &obstacles);
            let result = Highs.solve(&milp, &SolveOptions::default()).unwrap();
            let feasible = result.outcome.incumbent().is_some();
            let visible = obstacles.iter().all(|o| !segment_crosses(r, p, o));
            assert_eq!(feasible, visible, "case {case}: r = {r:?}, P = {p:?}");
            if visible {
                seen += 1;
            } else {
                hidden += 1;
            }
        }
        assert!(seen > 20 && hidden > 20, "{seen} visible, {hidden} hidden");
    }

    /// The piece rows admit r exactly when the segment r → P misses the open piece: the
    /// pieces of an L-shaped zone (with their overlap and clipping sides) and of a rotated
    /// square grown by a margin, fixed r and β = 1, against `ConvexPiece::segment_crosses`.
    #[test]
    fn piece_visibility_rows_are_exact_on_random_segments() {
        use crate::scenario::PolygonZone;
        use crate::solver::{MilpSolver, SolveOptions, highs::Highs};
        let l = PolygonZone::new(vec![
            [1.0, 0.0],
            [3.0, 0.0],
            [3.0, 3.0],
            [2.0, 3.0],
            [2.0, 1.0],
            [1.0, 1.0],
        ]);
        let (c, h, a) = ([4.5, 2.0], 0.7f64, std::f64::consts::FRAC_PI_6);
        let square = PolygonZone::new(
            [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
                .iter()
                .map(|[u, v]| {
                    [
                        c[0] + h * (u * a.cos() - v * a.sin()),
                        c[1] + h * (u * a.sin() + v * a.cos()),
                    ]
                })
                .collect(),
        );
        let mut pieces = l.avoided_pieces(0.0);
        assert!(pieces.len() >= 2);
        pieces.extend(square.avoided_pieces(0.05));
        let mut seed = 987654321u64;
        let mut next = |lo: f64, hi: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        let (mut seen, mut hidden) = (0, 0);
        let free = |q: [f64; 2]| pieces.iter().all(|k| !k.contains_strictly(q, 0.0));
        for case in 0..150 {
            let (r, p) = loop {
                let r = [next(0.0, 6.0), next(-1.0, 4.0)];
                let p = [next(0.0, 6.0), next(-1.0, 4.0)];
                if free(r) && free(p) {
                    break (r, p);
                }
            };
            let mut milp = Milp::default();
            let box_x = Interval { lo: 0.0, hi: 6.0 };
            let box_y = Interval { lo: -1.0, hi: 4.0 };
            let x = milp.continuous("x".into(), r[0], r[0]);
            let y = milp.continuous("y".into(), r[1], r[1]);
            let beta = milp.binary("beta".into());
            milp.columns[beta.0].lower = 1.0;
            for (k, piece) in pieces.iter().enumerate() {
                piece_visibility_rows(
                    &mut milp,
                    &format!("visible[piece={k}]"),
                    beta,
                    p,
                    (box_x, box_y),
                    (x, y),
                    piece,
                );
            }
            let result = Highs.solve(&milp, &SolveOptions::default()).unwrap();
            let feasible = result.outcome.incumbent().is_some();
            let visible = pieces.iter().all(|k| !k.segment_crosses(r, p, 1e-9));
            assert_eq!(feasible, visible, "case {case}: r = {r:?}, P = {p:?}");
            if visible {
                seen += 1;
            } else {
                hidden += 1;
            }
        }
        assert!(seen > 20 && hidden > 20, "{seen} visible, {hidden} hidden");
    }
}
