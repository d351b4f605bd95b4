//! The grid hops one time step can make, and the min-plus dilation by them, for the
//! grid-path bounds ([`super::path_bounds`]).
//!
//! Between two samples the vehicle moves by (v_t + v_{t+1})·Δt/2, a vector of the hop
//! polygon P = Δt·(speed polygon). Two samples lying in closed grid cells whose index offset
//! is (di, dj) can be one step apart only if the box [di − 1, di + 1] × [dj − 1, dj + 1]
//! (in cell widths) meets P: that is the *hop set* S ([`hop_set`]), exact for the polygon.
//!
//! The dynamic programmes need, per step and cell, the least value over the cells one hop
//! away. Done naively that costs |S| ≈ π·(L/h)² per cell (about 3 000 at 32 cells per step
//! length), and fine cells are what make the bound tight: each hop may gain up to a cell's
//! width over the true step, and every step counts. S is convex row by row, so the minimum
//! over it is, per row offset dj, a minimum over a span [a_dj, b_dj] of a row: running minima
//! over windows of growing width (one pass per width, up to the widest span), and one
//! shifted, contiguous minimum per row offset — exact, and about 4·(L/h) operations per cell
//! instead of π·(L/h)².

/// The cell offsets one step can make on a grid of cells `hx` × `hy` km, for a hop polygon
/// given by its vertices (km): every (di, dj) whose cell box, widened by one cell each way,
/// meets the polygon. Includes (0, 0).
pub(super) fn hop_set(vertices_km: &[(f64, f64)], hx: f64, hy: f64) -> Vec<(isize, isize)> {
    let poly: Vec<(f64, f64)> = vertices_km.iter().map(|&(x, y)| (x / hx, y / hy)).collect();
    let (mut ex, mut ey) = (0.0f64, 0.0f64);
    for &(x, y) in &poly {
        ex = ex.max(x.abs());
        ey = ey.max(y.abs());
    }
    let (rx, ry) = (ex.floor() as isize + 1, ey.floor() as isize + 1);
    let mut out = Vec::new();
    for dj in -ry..=ry {
        for di in -rx..=rx {
            let (x, y) = (di as f64, dj as f64);
            if box_meets_polygon([x - 1.0, x + 1.0], [y - 1.0, y + 1.0], &poly) {
                out.push((di, dj));
            }
        }
    }
    out
}

/// Separating axes: a box and a convex polygon (vertices in order) are disjoint exactly
/// when a box axis or a polygon edge normal separates them. A relative slack keeps touching
/// sets (and round-off) on the meeting side.
pub(super) fn box_meets_polygon(x: [f64; 2], y: [f64; 2], poly: &[(f64, f64)]) -> bool {
    let slack = 1e-9 * (1.0 + x[1].abs().max(y[1].abs()).max(x[0].abs()).max(y[0].abs()));
    let (px0, px1) = poly
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (py0, py1) = poly
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    if px1 < x[0] - slack || px0 > x[1] + slack || py1 < y[0] - slack || py0 > y[1] + slack {
        return false;
    }
    let corners = [(x[0], y[0]), (x[1], y[0]), (x[1], y[1]), (x[0], y[1])];
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        let n = (b.1 - a.1, a.0 - b.0);
        let project = |p: (f64, f64)| n.0 * p.0 + n.1 * p.1;
        let (lo, hi) = poly
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &p| {
                (l.min(project(p)), h.max(project(p)))
            });
        let (blo, bhi) = corners
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &p| {
                (l.min(project(p)), h.max(project(p)))
            });
        let scale = n.0.hypot(n.1) * slack;
        if bhi < lo - scale || blo > hi + scale {
            return false;
        }
    }
    true
}

/// The hop set as row spans, and the dilation by it.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct HopKernel {
    /// Per row offset dj, the span [a, b] of di: (dj, a, b).
    spans: Vec<(isize, isize, isize)>,
}

impl HopKernel {
    /// The kernel of a hop set and its mirror image (so that the same kernel serves the
    /// forward and the backward programme), with (0, 0).
    pub(super) fn covering(required: &[(isize, isize)]) -> HopKernel {
        HopKernel {
            spans: row_spans(required),
        }
    }

    /// out(c) = min over offsets z of the kernel of values(c + z), on an nx × ny grid (row
    /// by row); positions off the grid hold +∞.
    pub(super) fn dilate(&self, values: &[f64], nx: usize, ny: usize) -> Vec<f64> {
        dilate_by_rows(&self.spans, values, nx, ny)
    }

    /// Every offset of the kernel.
    #[cfg(test)]
    fn offsets(&self) -> Vec<(isize, isize)> {
        self.spans
            .iter()
            .flat_map(|&(dj, a, b)| (a..=b).map(move |di| (di, dj)))
            .collect()
    }
}

/// Per row offset dj of a set of offsets (mirrored), the span [a, b] of its di: a superset of
/// the set, equal to it where each row of the set is contiguous (a hop set is: the lattice
/// points of a convex polygon widened by a box).
fn row_spans(required: &[(isize, isize)]) -> Vec<(isize, isize, isize)> {
    let mut spans: std::collections::BTreeMap<isize, (isize, isize)> = Default::default();
    for &(a, b) in required.iter().chain(&[(0, 0)]) {
        for (di, dj) in [(a, b), (-a, -b)] {
            let span = spans.entry(dj).or_insert((di, di));
            span.0 = span.0.min(di);
            span.1 = span.1.max(di);
        }
    }
    spans.into_iter().map(|(dj, (a, b))| (dj, a, b)).collect()
}

/// out(i, j) = min over the spans (dj, a, b) and a ≤ di ≤ b of values(i + di, j + dj). For
/// every row with finite values, the running minima G_W(x) = min values(x .. x + W − 1) grow
/// one width at a time (G_{W+1}(x) = min(G_W(x), values(x + W)), one pass each); at each
/// width a span uses, its rows are taken into the output as one shifted, contiguous minimum.
/// Only the box of finite values is visited.
fn dilate_by_rows(
    spans: &[(isize, isize, isize)],
    values: &[f64],
    nx: usize,
    ny: usize,
) -> Vec<f64> {
    let mut out = vec![f64::INFINITY; nx * ny];
    let mut finite = (usize::MAX, 0, usize::MAX, 0);
    for (c, v) in values.iter().enumerate() {
        if v.is_finite() {
            let (i, j) = (c % nx, c / nx);
            finite = (
                finite.0.min(i),
                finite.1.max(i),
                finite.2.min(j),
                finite.3.max(j),
            );
        }
    }
    if finite.0 == usize::MAX || spans.is_empty() {
        return out;
    }
    let (i0, i1, j0, j1) = (
        finite.0 as isize,
        finite.1 as isize,
        finite.2 as isize,
        finite.3 as isize,
    );
    let mut by_width: Vec<(isize, isize, isize)> =
        spans.iter().map(|&(dj, a, b)| (b - a + 1, dj, a)).collect();
    by_width.sort_unstable();
    let widest = by_width.last().expect("spans").0;
    // Row r of the box, padded by widest − 1 values +∞ on the left (and the right): padded
    // index q holds values(i0 − (widest − 1) + q).
    let pad = widest - 1;
    let m = (i1 - i0 + 1 + 2 * pad) as usize;
    let rows = (j1 - j0 + 1) as usize;
    let mut padded = vec![f64::INFINITY; rows * m];
    for r in 0..rows {
        let row = (j0 as usize + r) * nx;
        padded[r * m + pad as usize..r * m + pad as usize + (i1 - i0 + 1) as usize]
            .copy_from_slice(&values[row + i0 as usize..=row + i1 as usize]);
    }
    let mut running = padded.clone(); // G_1
    let mut width = 1;
    for &(w, dj, a) in &by_width {
        while width < w {
            // G_{W+1}(q) = min(G_W(q), values at q + W).
            for r in 0..rows {
                let (g, p) = (
                    &mut running[r * m..(r + 1) * m - width as usize],
                    &padded[r * m + width as usize..(r + 1) * m],
                );
                for (x, &y) in g.iter_mut().zip(p) {
                    *x = x.min(y);
                }
            }
            width += 1;
        }
        // Output column i reads G_w at padded index q = i + a − i0 + pad; its window meets
        // finite values only for i + a ∈ [i0 − w + 1, i1].
        let lo = (i0 - w + 1 - a).max(0);
        let hi = (i1 - a).min(nx as isize - 1);
        if lo > hi {
            continue;
        }
        let n = (hi - lo + 1) as usize;
        let q0 = (lo + a - i0 + pad) as usize;
        for r in 0..rows {
            let j = j0 + r as isize - dj;
            if j < 0 || j >= ny as isize {
                continue;
            }
            let src = &running[r * m + q0..r * m + q0 + n];
            let start = j as usize * nx + lo as usize;
            for (d, &v) in out[start..start + n].iter_mut().zip(src) {
                *d = d.min(v);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn regular_polygon(sides: u32, apothem: f64) -> Vec<(f64, f64)> {
        let radius = apothem / (std::f64::consts::PI / f64::from(sides)).cos();
        (0..sides)
            .map(|k| {
                let a = std::f64::consts::TAU * (f64::from(k) + 0.5) / f64::from(sides);
                (radius * a.cos(), radius * a.sin())
            })
            .collect()
    }

    /// The hop set of a square polygon is the widened box, exactly.
    #[test]
    fn the_hop_set_of_a_square_is_its_widened_box() {
        let square = [(1.5, 1.5), (-1.5, 1.5), (-1.5, -1.5), (1.5, -1.5)];
        let set = hop_set(&square, 1.0, 1.0);
        // Box [di−1, di+1] meets [−1.5, 1.5] when |di| ≤ 2.
        assert_eq!(set.len(), 25);
        assert!(set.contains(&(2, -2)) && !set.contains(&(3, 0)));
    }

    /// A diagonal offset just outside the round polygon's reach is left out; the axis one at
    /// the same distance is in.
    #[test]
    fn the_hop_set_follows_the_polygon_not_its_box() {
        let poly = regular_polygon(32, 10.0);
        let set = hop_set(&poly, 1.0, 1.0);
        assert!(
            set.contains(&(11, 0)),
            "box [10, 12] meets the polygon at x = 10"
        );
        assert!(!set.contains(&(12, 0)));
        // (9, 9): box corner (8, 8) lies 11.3 from the centre, beyond the polygon.
        assert!(!set.contains(&(9, 9)));
        assert!(set.contains(&(8, 8)), "corner (7, 7) is 9.9 away");
    }

    /// The kernel's offsets are exactly the hop set with its mirror image where that union
    /// is convex row by row (even polygons are centrally symmetric), and cover it otherwise.
    #[test]
    fn the_kernel_is_exactly_the_mirrored_hop_set() {
        for (sides, reach, hy) in [
            (16, 48.0, 1.0),
            (12, 32.0, 1.3),
            (12, 0.4, 1.0),
            (5, 20.0, 1.0),
        ] {
            let set = hop_set(&regular_polygon(sides, reach), 1.0, hy);
            let mut mirrored: Vec<(isize, isize)> =
                set.iter().flat_map(|&(a, b)| [(a, b), (-a, -b)]).collect();
            mirrored.sort_unstable();
            mirrored.dedup();
            let mut offsets = HopKernel::covering(&set).offsets();
            offsets.sort_unstable();
            let covered = mirrored.iter().all(|o| offsets.binary_search(o).is_ok());
            assert!(
                covered,
                "{sides}-gon of {reach} cells: an offset is missing"
            );
            if sides % 2 == 0 {
                assert_eq!(
                    offsets.len(),
                    mirrored.len(),
                    "{sides}-gon of {reach} cells"
                );
            }
        }
    }

    /// The dilation equals the brute-force minimum over the kernel's offsets.
    #[test]
    fn the_dilation_is_the_minimum_over_the_kernel() {
        let (nx, ny) = (23, 17);
        let scattered: Vec<f64> = (0..nx * ny)
            .map(|c| {
                if c % 7 == 3 {
                    f64::INFINITY
                } else {
                    ((c * 7919) % 101) as f64
                }
            })
            .collect();
        // Finite on a patch near a corner only (the first steps of a programme).
        let patch: Vec<f64> = (0..nx * ny)
            .map(|c| {
                let (i, j) = (c % nx, c / nx);
                if (19..22).contains(&i) && (1..3).contains(&j) {
                    (i * j) as f64
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        for values in [&scattered, &patch] {
            for reach in [8.0, 1.0] {
                check_dilation(values, nx, ny, reach);
            }
        }
        assert!(
            HopKernel::covering(&[(0, 0)])
                .dilate(&[f64::INFINITY; 6], 3, 2)
                .iter()
                .all(|v| v.is_infinite())
        );
    }

    fn check_dilation(values: &[f64], nx: usize, ny: usize, reach: f64) {
        let set = hop_set(&regular_polygon(12, reach), 1.0, 1.3);
        let kernel = HopKernel::covering(&set);
        let fast = kernel.dilate(values, nx, ny);
        let offsets = kernel.offsets();
        for j in 0..ny as isize {
            for i in 0..nx as isize {
                let mut best = f64::INFINITY;
                for &(di, dj) in &offsets {
                    let (a, b) = (i + di, j + dj);
                    if a >= 0 && b >= 0 && a < nx as isize && b < ny as isize {
                        best = best.min(values[b as usize * nx + a as usize]);
                    }
                }
                // A minimum selects one of the values: equal to the bit.
                assert_eq!(
                    fast[j as usize * nx + i as usize].to_bits(),
                    best.to_bits(),
                    "cell ({i}, {j})"
                );
            }
        }
    }
}
