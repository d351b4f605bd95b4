//! With altitude layers: a proof, without solving, that the ground walls the target off.
//!
//! A step may fly at layer z only where z clears by `clearance_m` the highest ground node
//! within one step's reach L of its position (`model/layers.rs`, on boxes holding the
//! position). So a position p is closed to every layer when some node n higher than
//! z_top − `clearance_m` lies in the square |p − n|∞ ≤ L (every grid cell that has n as a
//! corner meets that square, and the model's floor takes every node of such cells). The
//! region is cut into boxes of side about L/4; a box wholly inside one such square is closed,
//! the others are open (they may hold a usable position). Consecutive positions lie at most L
//! apart per axis, and positions at steps 1..=arrival lie in the region, so every feasible
//! trajectory hops from open box to open box with gaps of at most L: when no chain of open
//! boxes reaches the target's box from the start, or only in more steps than the horizon,
//! no plan exists. The test is one-sided (open boxes may still be unusable), never wrong.

use crate::scenario::Scenario;

/// Boxes per reach along each axis.
const PER_REACH: f64 = 4.0;

/// Largest number of boxes (beyond it the test is skipped).
const MAX_BOXES: usize = 250_000;

/// Why no trajectory can clear the ground at any layer, where that can be shown; `None`
/// without layers or when a chain of open boxes reaches the target in time.
pub(crate) fn walled_by_layers(s: &Scenario) -> Option<String> {
    s.layer_count()?;
    let t = s.terrain.as_ref()?.loaded.as_ref()?;
    let crate::terrain::Flight::Layers { alt_m, reach_km } = &t.flight else {
        return None;
    };
    let l = *reach_km;
    let top = alt_m[alt_m.len() - 1];
    let limit = top - t.clearance_m + 2e-9;
    let g = &t.grid;
    let (rx, ry) = (s.region.x_km, s.region.y_km);
    let side = (l / PER_REACH).max(1e-3);
    let nx = (((rx[1] - rx[0]) / side).ceil() as usize).max(1);
    let ny = (((ry[1] - ry[0]) / side).ceil() as usize).max(1);
    if nx.saturating_mul(ny) > MAX_BOXES {
        return None;
    }
    let (bw, bh) = ((rx[1] - rx[0]) / nx as f64, (ry[1] - ry[0]) / ny as f64);
    let bx = |i: usize| [rx[0] + bw * i as f64, rx[0] + bw * (i + 1) as f64];
    let by = |j: usize| [ry[0] + bh * j as f64, ry[0] + bh * (j + 1) as f64];
    // Node index range [lo, hi] with coordinates in [a, b] along one axis.
    let nodes = |a: f64, b: f64, o: f64, d: f64, n: usize| -> Option<(usize, usize)> {
        let lo = ((a - o) / d).ceil().max(0.0);
        let hi = ((b - o) / d).floor().min((n - 1) as f64);
        (lo <= hi).then_some((lo as usize, hi as usize))
    };
    let open: Vec<bool> = (0..nx * ny)
        .map(|c| {
            let (x, y) = (bx(c % nx), by(c / nx));
            // Nodes n with the box inside n's square: x_n ∈ [x1 − L, x0 + L], likewise y.
            let (Some((i0, i1)), Some((j0, j1))) = (
                nodes(x[1] - l, x[0] + l, g.x0_km, g.dx_km, g.nx),
                nodes(y[1] - l, y[0] + l, g.y0_km, g.dy_km, g.ny),
            ) else {
                return true;
            };
            !(j0..=j1).any(|j| {
                g.z_m[i0 + g.nx * j..=i1 + g.nx * j]
                    .iter()
                    .any(|&z| z > limit)
            })
        })
        .collect();
    // The per-axis gap between two intervals (0 when they meet).
    let gap = |a: [f64; 2], b: [f64; 2]| (a[0] - b[1]).max(b[0] - a[1]).max(0.0);
    let near = |a: [f64; 2], b: [f64; 2]| gap(a, b) <= l;
    let [sx, sy] = s.mission.start_km;
    let tol = s.mission.target_tolerance_km;
    let [tx, ty] = s.mission.target_km;
    let is_target = |c: usize| {
        gap(bx(c % nx), [tx - tol, tx + tol]) <= 0.0 && gap(by(c / nx), [ty - tol, ty + tol]) <= 0.0
    };
    let mut frontier: Vec<usize> = (0..nx * ny)
        .filter(|&c| open[c] && near(bx(c % nx), [sx, sx]) && near(by(c / nx), [sy, sy]))
        .collect();
    let mut seen = vec![false; nx * ny];
    for &c in &frontier {
        seen[c] = true;
    }
    let horizon = s.time.horizon_steps as usize;
    let span_x = (l / bw).ceil() as usize + 1;
    let span_y = (l / bh).ceil() as usize + 1;
    let mut step = 1;
    let reached = loop {
        if frontier.iter().any(|&c| is_target(c)) {
            break Some(step);
        }
        if frontier.is_empty() {
            break None;
        }
        let mut next = Vec::new();
        for &c in &frontier {
            let (i, j) = (c % nx, c / nx);
            for jj in j.saturating_sub(span_y)..=(j + span_y).min(ny - 1) {
                for ii in i.saturating_sub(span_x)..=(i + span_x).min(nx - 1) {
                    let d = ii + nx * jj;
                    if !seen[d] && open[d] && near(bx(i), bx(ii)) && near(by(j), by(jj)) {
                        seen[d] = true;
                        next.push(d);
                    }
                }
            }
        }
        frontier = next;
        step += 1;
    };
    let closed = format!(
        "a step may use a layer only where it clears by terrain.clearance_m = {} m the highest \
         ground within one step's reach ({l:.3} km), and with the highest layer at {top} m every \
         position within that reach of ground above {:.1} m is closed",
        t.clearance_m,
        top - t.clearance_m
    );
    match reached {
        Some(n) if n <= horizon => None,
        Some(n) => Some(format!(
            "target out of reach within the horizon over the terrain: {closed}; around the closed \
             positions the target takes at least {n} steps, but time.horizon_steps = {horizon}; \
             raise it, or add a higher layer to vehicle.altitude_layers_m"
        )),
        None => Some(format!(
            "no altitude layer clears the ground on any route to the target: {closed}, and those \
             positions wall the target off from the start. Add a higher layer to \
             vehicle.altitude_layers_m, lower terrain.clearance_m or move the mission"
        )),
    }
}
