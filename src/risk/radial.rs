//! The radial lower bound (`risk.radial_wedges = K`): with one radar, a bound on the exposure
//! that follows the risk across the radial direction, where the cells' planes cannot.
//!
//! # Why
//!
//! Round one radar the best-heading risk is a function of the ground range alone,
//! φ(ρ) = min_θ f at range ρ (f depends on the position through the range and on the velocity
//! through the angle between the heading and the line of sight, at rest included). Across the
//! radial direction it is concave (curvature φ′/ρ < 0), so a plane below f on a cell of
//! tangential width w loses about w²/(2(ρ² + h²)) of f however it is placed: only narrower
//! cells help, and they cost binaries along the whole path. Along the radius φ is convex
//! beyond a short range, and lines follow it closely.
//!
//! # The bound
//!
//! The plane round the radar is cut into K wedges of bearing of width Δψ = 2π/K. Per step the
//! model chooses one wedge k (a binary per wedge the step can reach), keeps a copy d_k of the
//! ground offset from the radar in it (two rows through the radar) and a range r_k with
//! 0 ≤ r_k ≤ r_max and r_k ≤ c_k·d_k / cos(Δψ/2), c_k the wedge's middle direction; the
//! exposure is at least Δt·ε_k with ε_k ≥ 0 and ε_k ≥ s_j·r_k + e_j for every line j of a
//! convex, non-increasing L(r) = max_j (s_j·r + e_j) proven on or below φ on [0, r_max].
//!
//! **Valid.** For any position at offset d in wedge k, |d| ≤ r_max, the model may take
//! r_k = |d|: the angle α between d and c_k is at most Δψ/2, so
//! c_k·d / cos(Δψ/2) = |d|·cos α / cos(Δψ/2) ≥ |d|. Then ε_k = max(0, L(|d|)) ≤ φ(|d|) ≤ f at
//! every heading: the bound never exceeds the exact risk, and the MILP stays a relaxation of
//! the exact problem (`risk::optimistic`). The model's rows widen each wedge by three hairs
//! (3e-6 km, the range row too) and leave out wedges that meet a step's box only within a
//! hair: every point of the box still lies in a widened candidate and may take r = |d| there
//! (`model::cells`).
//!
//! **Tight.** The model may take r_k up to |d|/cos(Δψ/2) and L is non-increasing, so it charges
//! no less than L(|d|/cos(Δψ/2)): with φ ∝ (ρ² + h²)^(−2) that loses at most about
//! 4·(1/cos(Δψ/2) − 1) ≈ Δψ²/2 of f, at any range (32 wedges: 2 %), against the cells'
//! w²/(2(ρ² + h²)).
//!
//! # The lines
//!
//! φ is sampled on 513 ranges × 72 headings (and at rest), its lower convex hull taken, and
//! [`LINES`] of the hull's edges chosen so that their maximum falls as little below the hull
//! as that many lines allow (`choose_lines`).
//! Each line is then lowered by the proven least excess of f over it on the ray from the radar
//! ([`super::optimistic::min_excess`], by interval bounds, every heading and at rest), piece by
//! piece of the range with each piece's own scale, so that the far ranges, where f is small,
//! are proven to their own tolerance. f is symmetric about the radar, so the ray stands for
//! every bearing. Lines rising with the range are dropped (L must not increase).

use super::fit::Plane;
use super::optimistic::{Headings, min_excess};
use super::probability::RiskModel;
use std::f64::consts::{PI, TAU};

/// How many wedges a bound may have: at least 3 (each narrower than a half-plane, which the
/// rows need), at most 128 (finer wedges gain nothing the lines can follow).
pub const WEDGE_COUNTS: std::ops::RangeInclusive<usize> = 3..=128;

/// What a wedge count must be, where `k` is not one ([`WEDGE_COUNTS`]): the scenario's check
/// and the certificate's option say it alike.
pub fn unfit_wedge_count(k: usize) -> Option<String> {
    (!WEDGE_COUNTS.contains(&k)).then(|| {
        format!(
            "an integer from {} to {}",
            WEDGE_COUNTS.start(),
            WEDGE_COUNTS.end()
        )
    })
}

/// The rows' geometric tolerance, km (`model::cells`): ten times the reach bounds' slack, far
/// below any distance the risk changes over. A step's candidate wedges are those meeting its
/// box shrunk by it.
pub const HAIR_KM: f64 = 1e-6;

/// How far the rows widen each wedge, km: three hairs, so that every point of a step's box,
/// within √2 hairs of a candidate, may take r = |d| in it (`model::cells`).
pub const WIDEN_KM: f64 = 3.0 * HAIR_KM;

/// How many lines L has at most.
pub const LINES: usize = 16;

/// How many ranges φ is sampled at (and the hull built on), 0 and r_max included.
const SAMPLES: usize = 513;

/// How many headings the best-heading φ is sampled over.
const HEADINGS: usize = 72;

/// How many pieces of [0, r_max] each line is proven on, each to its own scale.
const PROOF_PIECES: usize = 32;

/// Why the radial bound cannot be built for a scenario, where it cannot: it needs one radar
/// and no terrain (so no altitude layers either), the risk then being symmetric about the
/// radar.
pub fn refusal(s: &crate::scenario::Scenario) -> Option<String> {
    (s.radars.len() != 1 || s.terrain.is_some()).then(|| {
        format!(
            "the radial bound only with one radar and no [terrain] (the risk is then symmetric \
             about the radar); the scenario has {} radar(s){}",
            s.radars.len(),
            if s.terrain.is_some() {
                " and [terrain]"
            } else {
                ""
            }
        )
    })
}

/// The radial lower bound of one radar (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct RadialBound {
    /// The radar's ground position, km.
    pub radar_km: [f64; 2],
    /// How many wedges of bearing the plane is cut into (K ≥ 3).
    pub wedges: usize,
    /// The largest range the bound holds to (the risk box's farthest corner), km.
    pub r_max_km: f64,
    /// The lines of L: (slope per km of range, value at range 0), each non-increasing and
    /// proven on or below φ on [0, r_max].
    pub lines: Vec<[f64; 2]>,
}

impl RadialBound {
    /// The bound of the radar at `radar_km` for risk function `model` over the risk box
    /// `x_km` × `y_km`; `floor_tol` is the proofs' least tolerance
    /// ([`super::optimistic::REGION_REL_TOL`] times the region's scale). `None` when the model
    /// has no proven lower bound. The model must be symmetric about the radar (one radar, no
    /// terrain): the caller's to ensure.
    pub fn fit<M: RiskModel + ?Sized>(
        model: &M,
        radar_km: [f64; 2],
        (x_km, y_km): ([f64; 2], [f64; 2]),
        wedges: usize,
        floor_tol: f64,
    ) -> Option<RadialBound> {
        assert!(WEDGE_COUNTS.contains(&wedges), "{wedges} wedges");
        let r_max_km = [x_km[0], x_km[1]]
            .iter()
            .flat_map(|&x| [y_km[0], y_km[1]].map(|y| (x - radar_km[0]).hypot(y - radar_km[1])))
            .fold(0.0, f64::max);
        let best_heading = |r: f64| {
            let x = radar_km[0] + r;
            (0..HEADINGS)
                .map(|k| {
                    let th = TAU * k as f64 / HEADINGS as f64;
                    model.value(x, radar_km[1], th.cos(), th.sin())
                })
                .fold(model.value(x, radar_km[1], 0.0, 0.0), f64::min)
        };
        let ranges: Vec<f64> = (0..SAMPLES)
            .map(|i| r_max_km * i as f64 / (SAMPLES - 1) as f64)
            .collect();
        let phi: Vec<f64> = ranges.iter().map(|&r| best_heading(r)).collect();
        let hull = lower_hull(&ranges, &phi);
        let chosen = choose_lines(&hull, &ranges, &phi, LINES);
        let mut lines = Vec::with_capacity(chosen.len());
        for [s, e] in chosen {
            let lowered = e + proven_excess(model, radar_km, r_max_km, [s, e], floor_tol)?;
            lines.push([s, lowered]);
        }
        Some(RadialBound {
            radar_km,
            wedges,
            r_max_km,
            lines,
        })
    }

    /// L(r) = max(0, the lines at r), r clamped to [0, r_max].
    pub fn at_range(&self, r_km: f64) -> f64 {
        let r = r_km.clamp(0.0, self.r_max_km);
        self.lines
            .iter()
            .map(|&[s, e]| s * r + e)
            .fold(0.0, f64::max)
    }

    /// Half a wedge's width, radians.
    pub fn half_width_rad(&self) -> f64 {
        PI / self.wedges as f64
    }

    /// Wedge k's bounding directions (unit vectors at bearings 2πk/K and 2π(k+1)/K) and its
    /// middle direction.
    pub fn directions(&self, k: usize) -> [(f64, f64); 3] {
        let at = |a: f64| (a.cos(), a.sin());
        let lo = TAU * k as f64 / self.wedges as f64;
        [
            at(lo),
            at(lo + 2.0 * self.half_width_rad()),
            at(lo + self.half_width_rad()),
        ]
    }

    /// The wedge that holds the ground point (x, y) (the radar's own point: wedge 0).
    pub fn wedge_of(&self, x_km: f64, y_km: f64) -> usize {
        let b = (y_km - self.radar_km[1])
            .atan2(x_km - self.radar_km[0])
            .rem_euclid(TAU);
        ((b / TAU * self.wedges as f64) as usize).min(self.wedges - 1)
    }

    /// The least the model can charge at (x, y): L at the largest range it may take there,
    /// min(r_max, c_k·d / cos(Δψ/2)) in the point's wedge k.
    pub fn value(&self, x_km: f64, y_km: f64) -> f64 {
        let k = self.wedge_of(x_km, y_km);
        let [_, _, c] = self.directions(k);
        let d = (x_km - self.radar_km[0], y_km - self.radar_km[1]);
        self.at_range((c.0 * d.0 + c.1 * d.1) / self.half_width_rad().cos())
    }

    /// A lower bound of what the model may charge in a box: L at the farthest range it may
    /// take there, (c_k·d + [`WIDEN_KM`]) / cos(Δψ/2) with c_k·d at most the farthest range.
    pub fn min_over(&self, x_km: [f64; 2], y_km: [f64; 2]) -> f64 {
        let (_, far) = self.range_span(x_km, y_km);
        self.at_range((far + WIDEN_KM) / self.half_width_rad().cos())
    }

    /// An upper bound of what the model may be made to charge in a box: L at its nearest
    /// point (where the model takes the exact range, it charges L(|d|); it is never forced
    /// higher).
    pub fn max_over(&self, x_km: [f64; 2], y_km: [f64; 2]) -> f64 {
        self.at_range(self.range_span(x_km, y_km).0)
    }

    /// The nearest and farthest ground range of a box from the radar.
    fn range_span(&self, x_km: [f64; 2], y_km: [f64; 2]) -> (f64, f64) {
        let gap = |r: [f64; 2], c: f64| (r[0] - c).max(c - r[1]).max(0.0);
        let far = |r: [f64; 2], c: f64| (r[0] - c).abs().max((r[1] - c).abs());
        let (cx, cy) = (self.radar_km[0], self.radar_km[1]);
        (
            gap(x_km, cx).hypot(gap(y_km, cy)),
            far(x_km, cx).hypot(far(y_km, cy)),
        )
    }

    /// The wedges a box meets (all of them when it holds the radar).
    pub fn wedges_meeting(&self, x_km: [f64; 2], y_km: [f64; 2]) -> Vec<usize> {
        let (cx, cy) = (self.radar_km[0], self.radar_km[1]);
        if x_km[0] <= cx && cx <= x_km[1] && y_km[0] <= cy && cy <= y_km[1] {
            return (0..self.wedges).collect();
        }
        // The box is convex and does not hold the radar: its bearings form one interval of
        // less than π round the bearing of its centre.
        let wrap = |a: f64| (a + PI).rem_euclid(TAU) - PI;
        let centre = ((y_km[0] + y_km[1]) / 2.0 - cy).atan2((x_km[0] + x_km[1]) / 2.0 - cx);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for x in x_km {
            for y in y_km {
                let a = wrap((y - cy).atan2(x - cx) - centre);
                lo = lo.min(a);
                hi = hi.max(a);
            }
        }
        let half = self.half_width_rad();
        const SLACK_RAD: f64 = 1e-9;
        (0..self.wedges)
            .filter(|&k| {
                let mid = wrap(TAU * k as f64 / self.wedges as f64 + half - centre);
                [-TAU, 0.0, TAU]
                    .iter()
                    .any(|s| mid + s - half <= hi + SLACK_RAD && mid + s + half >= lo - SLACK_RAD)
            })
            .collect()
    }
}

/// Indices of the lower convex hull of the points (x_i, y_i), x increasing.
fn lower_hull(x: &[f64], y: &[f64]) -> Vec<usize> {
    let mut hull: Vec<usize> = Vec::new();
    for i in 0..x.len() {
        while hull.len() >= 2 {
            let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            // Drop b when it lies on or above the segment from a to i.
            let cross = (x[b] - x[a]) * (y[i] - y[a]) - (y[b] - y[a]) * (x[i] - x[a]);
            if cross <= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(i);
    }
    hull
}

/// At most `n` lines along the lower convex hull (indices `hull` into the samples `r`, `phi`),
/// each the hull's edge at a sample, so that their maximum is within a relative shortfall ε of
/// the hull everywhere (relative to the hull, with a floor of 1e-3 of its peak), ε as small as
/// `n` lines allow (bisection). Each next line is the edge at the first sample the previous
/// one falls more than ε below; the hull is convex, so each line's shortfall only grows away
/// from its own edge. Edges rising with the range are left out.
fn choose_lines(hull: &[usize], r: &[f64], phi: &[f64], n: usize) -> Vec<[f64; 2]> {
    // The hull's value and edge at every sample.
    let mut edge_at = vec![[0.0, 0.0]; r.len()];
    for w in hull.windows(2) {
        let (i, j) = (w[0], w[1]);
        let s = (phi[j] - phi[i]) / (r[j] - r[i]);
        for e in &mut edge_at[i..=j] {
            *e = [s, phi[i] - s * r[i]];
        }
    }
    let on_hull: Vec<f64> = (0..r.len())
        .map(|i| edge_at[i][0] * r[i] + edge_at[i][1])
        .collect();
    let floor = 1e-3 * on_hull.iter().copied().fold(0.0, f64::max);
    let short =
        |l: &[f64; 2], i: usize| (on_hull[i] - (l[0] * r[i] + l[1])) / on_hull[i].max(floor);
    let lines_within = |eps: f64| {
        let mut lines: Vec<[f64; 2]> = Vec::new();
        let mut i = 0;
        while i < r.len() {
            let line = edge_at[i];
            if line[0] <= 0.0 {
                lines.push(line);
            }
            match (i + 1..r.len()).find(|&j| short(&line, j) > eps) {
                Some(j) => i = j,
                None => break,
            }
        }
        lines
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    let mut best = lines_within(hi);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        let lines = lines_within(mid);
        if lines.len() <= n {
            hi = mid;
            best = lines;
        } else {
            lo = mid;
        }
    }
    best
}

/// The proven least excess of f over the line s·r + e on the ray from the radar to r_max, at
/// every heading and at rest; `None` where the model has no proven lower bound.
fn proven_excess<M: RiskModel + ?Sized>(
    model: &M,
    radar_km: [f64; 2],
    r_max_km: f64,
    [s, e]: [f64; 2],
    floor_tol: f64,
) -> Option<f64> {
    // The line as a plane in x along the ray y = y_R: s·(x − x_R) + e.
    let plane = Plane {
        a: s,
        b: 0.0,
        c: 0.0,
        d: 0.0,
        e: e - s * radar_km[0],
    };
    let y = [radar_km[1], radar_km[1]];
    let mut least = f64::INFINITY;
    for p in 0..PROOF_PIECES {
        let piece = |i: usize| radar_km[0] + r_max_km * i as f64 / PROOF_PIECES as f64;
        let x = [piece(p), piece(p + 1)];
        // The piece's scale: f at its near end at rest (broadside, the largest of f there).
        let scale = model.value(x[0], y[0], 0.0, 0.0);
        for headings in [Headings::Within([0.0, TAU]), Headings::Rest] {
            let m = min_excess(
                model,
                &plane,
                x,
                y,
                headings,
                0.0,
                scale,
                floor_tol,
                f64::INFINITY,
            )?;
            least = least.min(m);
        }
    }
    Some(least)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::risk::detection::{DetectionModel, RadarSite};

    fn radar(h_km: f64) -> DetectionModel {
        DetectionModel {
            radars: vec![RadarSite {
                x_km: 0.5,
                y_km: -0.25,
                h_km,
                sigma: 1.0,
            }],
            axis_ratio: 0.5,
            terrain: None,
        }
    }

    fn bound(m: &DetectionModel, wedges: usize) -> RadialBound {
        RadialBound::fit(m, [0.5, -0.25], ([-6.0, 6.0], [-6.0, 6.0]), wedges, 0.0).unwrap()
    }

    /// The (n + 1)² points of a box on a regular grid, its edges included.
    fn grid(x: [f64; 2], y: [f64; 2], n: usize) -> impl Iterator<Item = (f64, f64)> {
        let at = move |r: [f64; 2], i: usize| r[0] + (r[1] - r[0]) * i as f64 / n as f64;
        (0..=n).flat_map(move |i| (0..=n).map(move |j| (at(x, i), at(y, j))))
    }

    /// The closed form of the best-heading D at ground range ρ (nose on: cos²β = ρ²/R²).
    fn phi(h: f64, rho: f64) -> f64 {
        let r2 = rho * rho + h * h;
        let cos_sq = rho * rho / r2;
        (1.0 - cos_sq + 0.25 * cos_sq).sqrt() / (r2 * r2)
    }

    #[test]
    fn the_bound_never_exceeds_the_exact_risk_anywhere_at_any_heading() {
        for h in [1.5, 2.0, 10.0] {
            let m = radar(h);
            let b = bound(&m, 16);
            for i in 0..=120 {
                for j in 0..=120 {
                    let (x, y) = (-6.0 + 0.1 * i as f64, -6.0 + 0.1 * j as f64);
                    let charged = b.value(x, y);
                    for k in 0..36 {
                        let th = TAU * k as f64 / 36.0;
                        let d = m.d(x, y, th.cos(), th.sin());
                        assert!(
                            charged <= d * (1.0 + 1e-9),
                            "h {h} ({x}, {y}) θ {th}: {charged} > {d}"
                        );
                    }
                    assert!(charged <= m.d(x, y, 0.0, 0.0) * (1.0 + 1e-9));
                }
            }
        }
    }

    #[test]
    fn the_lines_follow_the_best_heading_risk_to_within_the_wedge_loss() {
        // On the ray through a wedge's middle the model takes r = |d|/cos(Δψ/2) at most, and L
        // itself is within a few per cent of φ: 32 wedges lose a few per cent, not the tens of
        // per cent of a plane across a wide cell.
        let h = 2.0;
        let m = radar(h);
        let b = bound(&m, 32);
        for rho in [1.0_f64, 2.0, 3.0, 5.0, 8.0] {
            let [_, _, c] = b.directions(3);
            let (x, y) = (0.5 + rho * c.0, -0.25 + rho * c.1);
            let exact = phi(h, rho);
            let charged = b.value(x, y);
            assert!(
                charged <= exact * (1.0 + 1e-9),
                "ρ {rho}: {charged} > {exact}"
            );
            assert!(
                charged >= 0.95 * exact,
                "ρ {rho}: {charged} against {exact}"
            );
        }
    }

    #[test]
    fn box_bounds_hold_the_values_inside_the_box() {
        let m = radar(2.0);
        let b = bound(&m, 12);
        for (x, y) in [
            ([1.0, 2.5], [0.5, 1.0]),
            ([-3.0, -1.0], [-4.0, 2.0]),
            ([0.0, 1.0], [-1.0, 0.0]),
        ] {
            let (lo, hi) = (b.min_over(x, y), b.max_over(x, y));
            let wedges = b.wedges_meeting(x, y);
            for (px, py) in grid(x, y, 20) {
                let v = b.value(px, py);
                assert!(
                    lo <= v + 1e-12 && v <= hi + 1e-12,
                    "{v} outside [{lo}, {hi}]"
                );
                assert!(
                    wedges.contains(&b.wedge_of(px, py)),
                    "({px}, {py}) in an unlisted wedge"
                );
            }
        }
        assert_eq!(
            b.wedges_meeting([0.0, 1.0], [-1.0, 0.0]).len(),
            12,
            "the radar's box"
        );
        // A box east of the radar, across bearing 0, meets the first and the last wedge.
        let across = b.wedges_meeting([2.0, 3.0], [-0.5, 0.0]);
        assert!(
            across.contains(&0) && across.contains(&11) && across.len() == 2,
            "{across:?}"
        );
    }

    #[test]
    fn every_point_of_a_box_lies_in_a_wedge_listed_for_it() {
        let b = RadialBound {
            radar_km: [0.0, 0.0],
            wedges: 8,
            r_max_km: 9.0,
            lines: vec![[-0.01, 0.1]],
        };
        // A fixed linear congruential sequence: boxes anywhere round the radar.
        let mut seed = 12345_u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1_u64 << 53) as f64) * 12.0 - 6.0
        };
        for _ in 0..5000 {
            let (a, c, d, e) = (next(), next(), next(), next());
            let (x, y) = ([a.min(c), a.max(c)], [d.min(e), d.max(e)]);
            let listed = b.wedges_meeting(x, y);
            for (px, py) in grid(x, y, 10) {
                let k = b.wedge_of(px, py);
                assert!(
                    listed.contains(&k),
                    "{x:?} × {y:?}: ({px}, {py}) in wedge {k}, listed {listed:?}"
                );
            }
        }
    }
}
