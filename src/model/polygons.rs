//! The rows that keep the trajectory out of the polygon zones (issue #14).
//!
//! Each zone is cut into convex pieces (`scenario::PolygonZone::convex_pieces`); a position
//! is outside a convex piece when it is outside at least one edge's half-plane (Richards &
//! How 2002): one binary δ_e per edge, n_e·r_t ≥ c_e − M_e·δ_e, and Σ_e δ_e ≤ E − 1 + A_t,
//! voided after arrival as the rectangles are. Big-M per row from the reachable boxes: the
//! least of n_e·r over the pre-arrival box (and over the whole reachable box for the part
//! voided by A_t). An edge whose half-plane the box at a step cannot reach gets no binary
//! (δ_e ≡ 1), a piece that one edge's half-plane holds wholly at a step gets no row, and one
//! remaining edge is a hard row. With inter-step avoidance the positions at t − 1 and t share
//! the binaries: both in one half-plane, the segment between them is too (a half-plane is
//! convex), so the segment misses the piece, and missing every piece it misses the zone.
//! With `model.obstacle_margin_m` every piece's edges move out by the margin
//! (`ConvexPiece::grown`): the grown pieces hold every point within the margin of the zone.
//! A non-convex region's outside (`Region::outside_pieces`: its bounding box widened, less
//! the region) is avoided the same way, piece by piece, without the margin.

use super::builder::{Builder, ProvenInfeasible};
use super::milp::Var;
use crate::scenario::ConvexPiece;

const POS: f64 = f64::INFINITY;

impl Builder<'_> {
    /// The box of the pre-arrival positions at step t.
    fn pre_box(&self, t: usize) -> ([f64; 2], [f64; 2]) {
        let (x, y) = (self.pre_arrival(0, t), self.pre_arrival(1, t));
        ([x.lo, x.hi], [y.lo, y.hi])
    }

    pub(super) fn polygons(&mut self) -> Result<(), ProvenInfeasible> {
        let interstep = self.s.model.interstep_avoidance;
        let zones = self.s.polygons.clone();
        let margin = self.s.obstacle_margin_km();
        let mut avoided: Vec<(String, String, ConvexPiece)> = Vec::new();
        for (k, zone) in zones.iter().enumerate() {
            for (p, piece) in zone.avoided_pieces(margin).into_iter().enumerate() {
                avoided.push((
                    format!("polygon={k}][piece={p}"),
                    format!("polygons[{k}]"),
                    piece,
                ));
            }
        }
        // A non-convex region: its outside, cut into convex pieces, is avoided as a zone is
        // (without the margin); with inter-step avoidance the legs stay inside the region.
        for (p, piece) in self.s.region.outside_pieces().into_iter().enumerate() {
            avoided.push((
                format!("region_outside][piece={p}"),
                "the outside of the region polygon".into(),
                piece,
            ));
        }
        for (tag, who, piece) in &avoided {
            for t in 1..=self.horizon {
                let steps: Vec<usize> = if interstep { vec![t - 1, t] } else { vec![t] };
                self.avoid_piece(tag, who, piece, t, &steps)?;
            }
        }
        Ok(())
    }

    /// `tag` names the rows (`polygon=k][piece=p`), `who` the zone in messages.
    fn avoid_piece(
        &mut self,
        tag: &str,
        who: &str,
        piece: &ConvexPiece,
        t: usize,
        steps: &[usize],
    ) -> Result<(), ProvenInfeasible> {
        let n = piece.edges.len();
        let mut candidates = vec![true; n];
        if self.opts.prune {
            let mut possible = vec![true; n];
            let mut certain = vec![true; n];
            for &s in steps {
                let (bx, by) = self.pre_box(s);
                for e in 0..n {
                    let (lo, hi) = piece.edge_range_over_box(e, bx, by);
                    possible[e] &= hi >= 0.0;
                    certain[e] &= lo >= 0.0;
                }
            }
            if certain.iter().any(|&c| c) {
                return Ok(());
            }
            if !possible.iter().any(|&c| c) {
                if self.fixed() {
                    return Err(ProvenInfeasible(format!(
                        "at step {t} every reachable position is inside {who}"
                    )));
                }
                // Only arrival before t could void it: keep the full disjunction.
            } else {
                candidates = possible;
            }
        }
        let count = candidates.iter().filter(|&&c| c).count();
        let deltas: Vec<Option<Var>> = (0..n)
            .map(|e| {
                (candidates[e] && count > 1)
                    .then(|| self.milp.binary(format!("edge[{tag}][t={t}][edge={e}]")))
            })
            .collect();
        for &at in steps {
            let (bx, by) = self.pre_box(at);
            let (rx, ry) = (self.reach_pos(0, at), self.reach_pos(1, at));
            for e in 0..n {
                if !candidates[e] {
                    continue;
                }
                let h = piece.edges[e];
                // n·r + M_δ·δ + M_A·A ≥ c: before arrival n·r ≥ its least over the box.
                let (lo_pre, _) = piece.edge_range_over_box(e, bx, by);
                let (lo_all, _) = piece.edge_range_over_box(e, [rx.lo, rx.hi], [ry.lo, ry.hi]);
                let m_delta = (-lo_pre).max(0.0);
                let m_after = (-lo_all - m_delta).max(0.0);
                let mut terms: Vec<(Var, f64)> = (0..2)
                    .filter(|&a| h.normal[a] != 0.0)
                    .map(|a| (self.pos(a, at), h.normal[a]))
                    .collect();
                if let Some(d) = deltas[e] {
                    terms.push((d, m_delta));
                }
                terms.extend(self.arrived_before(t, m_after));
                let name = if at == t { "avoid" } else { "avoid_prev" };
                self.milp.row(
                    format!("{name}[{tag}][t={t}][edge={e}]"),
                    h.offset_km,
                    terms,
                    POS,
                );
            }
        }
        if count > 1 {
            let mut terms: Vec<(Var, f64)> = deltas.iter().flatten().map(|&d| (d, 1.0)).collect();
            terms.extend(self.arrived_before(t, -1.0));
            self.milp.row(
                format!("avoid_one_edge[{tag}][t={t}]"),
                f64::NEG_INFINITY,
                terms,
                count as f64 - 1.0,
            );
        }
        Ok(())
    }
}
