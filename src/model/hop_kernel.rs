//! The grid hops one time step can make, and a fast min-plus dilation by them, for the
//! grid-path bounds ([`super::path_cuts`]).
//!
//! Between two samples the vehicle moves by (v_t + v_{t+1})·Δt/2, a vector of the hop
//! polygon P = Δt·(speed polygon). Two samples lying in closed grid cells whose index offset
//! is (di, dj) can be one step apart only if the box [di − 1, di + 1] × [dj − 1, dj + 1]
//! (in cell widths) meets P: that is the *hop set* S ([`hop_set`]), exact for the polygon.
//!
//! The dynamic programmes need, per step and cell, the least value over the cells one hop
//! away. Done naively that costs |S| ≈ π·(L/h)² per cell, which caps the grid at about 12
//! cells per step length, and the cells' width is what makes the bound loose: each hop may
//! gain up to a cell diagonal, and every step counts. So S is covered by a lattice zonotope
//! Z = Σ_g [−K_g, K_g]·g over the eight directions g ∈ {(1, 0), (0, 1), (1, ±1), (2, ±1),
//! (1, ±2)}: a minimum over Z is eight sliding-window minima along lattice lines, each
//! O(1) per cell whatever the window. Z ⊇ S is checked offset by offset, so the bounds stay
//! bounds; Z is a 16-gon close to round, so it adds a few per cent of hop length at most.

/// The eight lattice directions of the zonotope, and the weight that makes it round: the
/// angle (degrees) of the directions each one stands for, over its length.
const DIRECTIONS: [((isize, isize), f64); 8] = [
    ((1, 0), 26.565),
    ((0, 1), 26.565),
    ((1, 1), 18.435),
    ((1, -1), 18.435),
    ((2, 1), 22.5),
    ((1, 2), 22.5),
    ((2, -1), 22.5),
    ((1, -2), 22.5),
];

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

/// Hop sets of at most this many offsets are used as they are (a minimum over each costs
/// less than the zonotope's eight sliding minima, and has no slack).
const EXACT_OFFSETS: usize = 128;

/// A set of offsets covering a hop set, and the dilation by it: the hop set itself when it
/// is small, else a lattice zonotope Σ [−K_g, K_g]·g.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum HopKernel {
    /// The offsets, mirrored.
    Offsets(Vec<(isize, isize)>),
    /// (direction g, half-count K_g) with K_g > 0.
    Zonotope(Vec<((isize, isize), usize)>),
}

impl HopKernel {
    /// A tight zonotope of the eight directions that covers `required` (and its mirror
    /// image, so the same kernel serves the forward and the backward programme): among the
    /// counts near those of a round zonotope, the one that contains the offsets' hull and
    /// reaches least beyond it along its facet normals; then the axis segments grow until
    /// every offset is a lattice sum of the segments (checked one by one).
    pub(super) fn covering(required: &[(isize, isize)]) -> HopKernel {
        if required.len() <= EXACT_OFFSETS {
            let mut offsets: Vec<(isize, isize)> = required
                .iter()
                .flat_map(|&(a, b)| [(a, b), (-a, -b)])
                .chain([(0, 0)])
                .collect();
            offsets.sort_unstable();
            offsets.dedup();
            return HopKernel::Offsets(offsets);
        }
        // Support of the hull of ±required along n.
        let need = |n: (f64, f64)| {
            required
                .iter()
                .map(|&(a, b)| (a as f64 * n.0 + b as f64 * n.1).abs())
                .fold(0.0, f64::max)
        };
        let dot = |g: (isize, isize), n: (f64, f64)| (g.0 as f64 * n.0 + g.1 as f64 * n.1).abs();
        // Z's facets are normal to its generators: h_Z(n) = Σ_g K_g·|g·n|.
        let normals: Vec<(f64, f64)> = DIRECTIONS
            .iter()
            .map(|&((gx, gy), _)| (-(gy as f64), gx as f64))
            .collect();
        let needed: Vec<f64> = normals.iter().map(|&n| need(n)).collect();
        let contains = |counts: &[usize]| {
            normals.iter().zip(&needed).all(|(&n, &want)| {
                let support: f64 = DIRECTIONS
                    .iter()
                    .zip(counts)
                    .map(|(&(g, _), &k)| k as f64 * dot(g, n))
                    .sum();
                support >= want - 1e-9
            })
        };
        // How far Z reaches beyond the hull, along its worst facet normal.
        let overshoot = |counts: &[usize]| {
            normals
                .iter()
                .zip(&needed)
                .map(|(&n, &want)| {
                    let support: f64 = DIRECTIONS
                        .iter()
                        .zip(counts)
                        .map(|(&(g, _), &k)| k as f64 * dot(g, n))
                        .sum();
                    support / want.max(1.0)
                })
                .fold(0.0, f64::max)
        };
        let scale = normals
            .iter()
            .zip(&needed)
            .map(|(&n, &want)| {
                let per_scale: f64 = DIRECTIONS.iter().map(|&(g, w)| w * dot(g, n)).sum();
                want / per_scale
            })
            .fold(0.0, f64::max);
        // Every count within two of the round zonotope's: the one that contains the hull and
        // overshoots least.
        let centre: Vec<isize> = DIRECTIONS
            .iter()
            .map(|&(_, w)| (scale * w).round() as isize)
            .collect();
        let mut best: Option<(f64, Vec<usize>)> = None;
        let mut counts = vec![0usize; DIRECTIONS.len()];
        let combinations = 5usize.pow(DIRECTIONS.len() as u32);
        for code in 0..combinations {
            let mut rest = code;
            let mut valid = true;
            for (g, count) in counts.iter_mut().enumerate() {
                let k = centre[g] + (rest % 5) as isize - 2;
                rest /= 5;
                if k < 0 {
                    valid = false;
                    break;
                }
                *count = k as usize;
            }
            if !valid || !contains(&counts) {
                continue;
            }
            let o = overshoot(&counts);
            if best.as_ref().is_none_or(|(b, _)| o < *b) {
                best = Some((o, counts.clone()));
            }
        }
        let mut counts = match best {
            Some((_, c)) => c,
            // The round one, scaled up until it contains the hull.
            None => DIRECTIONS
                .iter()
                .map(|&(_, w)| (scale * w).ceil() as usize + 2)
                .collect(),
        };
        loop {
            let kernel = HopKernel::Zonotope(
                DIRECTIONS
                    .iter()
                    .zip(&counts)
                    .map(|(&(g, _), &k)| (g, k))
                    .filter(|&(_, k)| k > 0)
                    .collect(),
            );
            if kernel.covers(required) {
                return kernel;
            }
            // The two axis segments alone reach every offset of their square.
            counts[0] += 1;
            counts[1] += 1;
        }
    }

    /// Largest |di| and |dj| of the zonotope's offsets.
    pub(super) fn extent(&self) -> (usize, usize) {
        match self {
            HopKernel::Offsets(offsets) => offsets.iter().fold((0, 0), |(x, y), &(a, b)| {
                (x.max(a.unsigned_abs()), y.max(b.unsigned_abs()))
            }),
            HopKernel::Zonotope(segments) => {
                segments.iter().fold((0, 0), |(x, y), &((gx, gy), k)| {
                    (x + k * gx.unsigned_abs(), y + k * gy.unsigned_abs())
                })
            }
        }
    }

    /// Every offset the kernel reaches, as a bitmap of (2·ex + 1) × (2·ey + 1) centred on 0.
    fn offsets(&self) -> (Vec<bool>, usize, usize) {
        let (ex, ey) = self.extent();
        let (w, h) = (2 * ex + 1, 2 * ey + 1);
        let mut set = vec![false; w * h];
        let segments = match self {
            HopKernel::Offsets(offsets) => {
                for &(a, b) in offsets {
                    set[(b + ey as isize) as usize * w + (a + ex as isize) as usize] = true;
                }
                return (set, ex, ey);
            }
            HopKernel::Zonotope(segments) => segments,
        };
        set[ey * w + ex] = true;
        for &((gx, gy), k) in segments {
            let mut next = set.clone();
            for (c, &on) in set.iter().enumerate() {
                if !on {
                    continue;
                }
                let (i, j) = ((c % w) as isize, (c / w) as isize);
                for m in -(k as isize)..=(k as isize) {
                    let (a, b) = (i + m * gx, j + m * gy);
                    if a >= 0 && b >= 0 && (a as usize) < w && (b as usize) < h {
                        next[b as usize * w + a as usize] = true;
                    }
                }
            }
            set = next;
        }
        (set, ex, ey)
    }

    /// True when every offset and its mirror image is a lattice sum of the segments.
    fn covers(&self, required: &[(isize, isize)]) -> bool {
        let (set, ex, ey) = self.offsets();
        let w = 2 * ex + 1;
        required.iter().all(|&(a, b)| {
            [(a, b), (-a, -b)].iter().all(|&(a, b)| {
                a.unsigned_abs() <= ex
                    && b.unsigned_abs() <= ey
                    && set[(b + ey as isize) as usize * w + (a + ex as isize) as usize]
            })
        })
    }

    /// How many offsets the kernel reaches (for measuring its slack over the hop set).
    #[cfg(test)]
    fn size(&self) -> usize {
        self.offsets().0.iter().filter(|&&on| on).count()
    }

    /// out(c) = min over offsets z of the kernel of values(c + z), on an nx × ny grid (row
    /// by row); positions off the grid hold +∞.
    pub(super) fn dilate(&self, values: &[f64], nx: usize, ny: usize) -> Vec<f64> {
        let segments = match self {
            HopKernel::Offsets(offsets) => return dilate_by_offsets(offsets, values, nx, ny),
            HopKernel::Zonotope(segments) => segments,
        };
        // Work on the box of finite values widened by the kernel's extent: nothing outside
        // it can become finite, and every partial sum of the segments stays inside it.
        let (px, py) = self.extent();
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
        let mut out = vec![f64::INFINITY; nx * ny];
        if finite.0 == usize::MAX {
            return out;
        }
        let (i0, j0) = (
            finite.0 as isize - px as isize,
            finite.2 as isize - py as isize,
        );
        let (w, h) = (
            finite.1 - finite.0 + 1 + 2 * px,
            finite.3 - finite.2 + 1 + 2 * py,
        );
        let mut grid = vec![f64::INFINITY; w * h];
        for j in finite.2..=finite.3 {
            let row = (j as isize - j0) as usize * w;
            let from = (finite.0 as isize - i0) as usize;
            grid[row + from..row + from + finite.1 - finite.0 + 1]
                .copy_from_slice(&values[j * nx + finite.0..=j * nx + finite.1]);
        }
        let mut line = Vec::new();
        let mut scratch = Scratch::default();
        let (wi, hi) = (w as isize, h as isize);
        for &((gx, gy), k) in segments {
            let stride = gy * wi + gx;
            // Steps a line starting at (i, j) takes before it leaves the window.
            let steps_along = |from: isize, g: isize, size: isize| match g {
                0 => isize::MAX,
                g if g > 0 => (size - 1 - from) / g + 1,
                g => from / (-g) + 1,
            };
            let outside = |v: isize, size: isize| v < 0 || v >= size;
            for j in 0..hi {
                let whole_row = outside(j - gy, hi);
                for i in 0..wi {
                    if !whole_row && !outside(i - gx, wi) {
                        continue; // not the first cell of its line
                    }
                    let length = steps_along(i, gx, wi).min(steps_along(j, gy, hi)) as usize;
                    let first = j * wi + i;
                    line.clear();
                    line.extend((0..length).map(|n| grid[(first + n as isize * stride) as usize]));
                    sliding_min(&line, k, &mut scratch, |n, v| {
                        grid[(first + n as isize * stride) as usize] = v
                    });
                }
            }
        }
        // The part of the window on the grid.
        let (ia, ib) = (
            i0.max(0) as usize,
            ((i0 + w as isize).min(nx as isize)) as usize,
        );
        let (ja, jb) = (
            j0.max(0) as usize,
            ((j0 + h as isize).min(ny as isize)) as usize,
        );
        for j in ja..jb {
            let row = (j as isize - j0) as usize * w;
            let from = (ia as isize - i0) as usize;
            out[j * nx + ia..j * nx + ib].copy_from_slice(&grid[row + from..row + from + ib - ia]);
        }
        out
    }
}

/// The dilation by a short list of offsets, offset by offset.
fn dilate_by_offsets(offsets: &[(isize, isize)], values: &[f64], nx: usize, ny: usize) -> Vec<f64> {
    let mut out = vec![f64::INFINITY; nx * ny];
    let (w, h) = (nx as isize, ny as isize);
    for j in 0..h {
        for i in 0..w {
            let best = &mut out[(j * w + i) as usize];
            for &(a, b) in offsets {
                let (x, y) = (i + a, j + b);
                if x >= 0 && y >= 0 && x < w && y < h {
                    *best = best.min(values[(y * w + x) as usize]);
                }
            }
        }
    }
    out
}

/// Calls `put(i, min of line[i − k ..= i + k])` for every i, by van Herk and Gil-Werman:
/// with the line padded by k values +∞ each side and cut into blocks of 2k + 1, every window
/// spans at most two blocks, so its minimum is the suffix minimum of its first block at its
/// start and the prefix minimum of its last block at its end. Three passes, no branches on
/// the window.
fn sliding_min(line: &[f64], k: usize, scratch: &mut Scratch, mut put: impl FnMut(usize, f64)) {
    let width = 2 * k + 1;
    let m = line.len();
    let n = m + 2 * k;
    let Scratch {
        padded,
        prefix,
        suffix,
    } = scratch;
    padded.clear();
    padded.resize(k, f64::INFINITY);
    padded.extend_from_slice(line);
    padded.resize(n, f64::INFINITY);
    prefix.resize(n, 0.0);
    suffix.resize(n, 0.0);
    for start in (0..n).step_by(width) {
        let end = (start + width).min(n);
        let mut run = f64::INFINITY;
        for i in start..end {
            run = run.min(padded[i]);
            prefix[i] = run;
        }
        run = f64::INFINITY;
        for i in (start..end).rev() {
            run = run.min(padded[i]);
            suffix[i] = run;
        }
    }
    // Window of line index i: padded [i, i + 2k].
    for i in 0..m {
        put(i, suffix[i].min(prefix[i + 2 * k]));
    }
}

/// Buffers of the sliding minimum, kept between lines.
#[derive(Default)]
struct Scratch {
    padded: Vec<f64>,
    prefix: Vec<f64>,
    suffix: Vec<f64>,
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

    /// The kernel covers the hop set, and its slack over it is a few per cent.
    #[test]
    fn the_kernel_covers_the_hop_set_with_little_slack() {
        for (sides, reach, most) in [
            (16, 48.0, 1.07),
            (12, 48.0, 1.08),
            (12, 32.0, 1.10),
            (5, 40.0, 1.6),
            (12, 12.0, 1.2),
            (8, 3.0, 1.0),
            (12, 0.4, 1.0),
        ] {
            let set = hop_set(&regular_polygon(sides, reach), 1.0, 1.0);
            let kernel = HopKernel::covering(&set);
            assert!(kernel.covers(&set), "{sides}, {reach}");
            let slack = kernel.size() as f64 / set.len() as f64;
            assert!(slack <= most, "{sides}-gon of {reach} cells: {slack}");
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
            for (reach, zonotope) in [(8.0, true), (1.0, false)] {
                check_dilation(values, nx, ny, reach, zonotope);
            }
        }
        assert!(
            HopKernel::covering(&[(0, 0)])
                .dilate(&[f64::INFINITY; 6], 3, 2)
                .iter()
                .all(|v| v.is_infinite())
        );
    }

    fn check_dilation(values: &[f64], nx: usize, ny: usize, reach: f64, zonotope: bool) {
        let set = hop_set(&regular_polygon(12, reach), 1.0, 1.3);
        let kernel = HopKernel::covering(&set);
        assert_eq!(matches!(kernel, HopKernel::Zonotope(_)), zonotope);
        let fast = kernel.dilate(values, nx, ny);
        let (offsets, ex, ey) = kernel.offsets();
        let w = 2 * ex + 1;
        for j in 0..ny as isize {
            for i in 0..nx as isize {
                let mut best = f64::INFINITY;
                for (o, &on) in offsets.iter().enumerate() {
                    let (a, b) = (
                        i + (o % w) as isize - ex as isize,
                        j + (o / w) as isize - ey as isize,
                    );
                    if on && a >= 0 && b >= 0 && a < nx as isize && b < ny as isize {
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
