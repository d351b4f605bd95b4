//! The optimistic fit (`risk.fit = "optimistic"`): per cell a plane that lies on or below the
//! exact risk function f (D, or the rate g/Δt with P_D models) at every position of the
//! closed cell and every velocity the MILP may pair with it, so that the MILP over these
//! planes is a **relaxation** of the exact-risk problem and its optimum — and the best bound
//! of any solve stopped at a limit — is a valid lower bound on the exact optimum.
//!
//! # Why a lower plane gives a lower bound
//!
//! The MILP and the exact problem share every constraint (dynamics, limits, region,
//! obstacles, arrival, waypoints; the risk box covers the region); they differ only in the
//! exposure. For any trajectory feasible in the exact problem, choose in the MILP the cell
//! that holds each position (any of them on a shared edge) and, with heading sectors, any
//! choice that holds each velocity: every such choice gives D_L(t) ≤ f(r_t, v_t), so
//! e_t = max(0, D_L(t))·Δt ≤ f(r_t, v_t)·Δt (f ≥ 0) and the MILP's objective at that point is at
//! most the exact J. A budget Σ e_t ≤ B is then also looser than the exact Σ f·Δt ≤ B. So
//! every exact-feasible trajectory is MILP-feasible with no larger objective, and
//! min_MILP ≤ min_exact. The solver's best bound is ≤ min_MILP (up to its tolerances).
//!
//! # Construction
//!
//! f depends on the velocity through its direction only, and every direction occurs at every
//! speed down to zero, so (as for the conservative fit) the plane has c = d = 0 and must lie
//! below the **best-heading envelope** min_θ f(x, y, θ), f at rest included:
//!
//! 1. slopes a, b: the plane below the best-heading envelope sampled on a 9 × 9 grid × 72
//!    headings (the `CellSample` shared with the conservative fit) with the largest mean over
//!    the cell (a concave maximisation in (a, b), by nested ternary searches); the slopes
//!    only shape the plane;
//! 2. the constant: e is lowered by a **proven** lower bound m ≤ min over the cell × headings
//!    of f − (a·x + b·y + e), found by branch and bound over boxes of positions × heading
//!    intervals ([`min_excess`]). Each box gets a rigorous lower bound of f
//!    ([`RiskModel::lower_bound`], by interval reasoning on the closed form, below) minus the
//!    plane's largest value on the box (a corner); the smallest box bound is a lower bound on
//!    the minimum. Boxes are split (along the side whose halves raise the bound most) until
//!    the smallest box bound is within 0.2 % of f's scale on the cell of the best value
//!    evaluated at a box centre. The result is proven whatever the slopes between samples:
//!    no Lipschitz estimate is involved.
//!
//! With heading sectors (`risk.heading_sectors = K`), the same slopes serve every sector and
//! the offset of sector k is the proven minimum of f − plane over the cell × the sector's
//! cone (widened by [`CONE_SLACK_RAD`] for the solver's tolerances; with K = 2, v = 0 lies in
//! both half-planes and counts too); the choice *at rest* (K ≥ 3) holds small velocities of
//! any direction and v = 0, so its offset is the minimum over every heading and v = 0. The
//! least offset is folded into e, leaving every Δ ≥ 0 as `risk::heading` requires.
//!
//! # With terrain
//!
//! The masked risk ([`crate::terrain`]) jumps at the shadows' edges and has no box bound of
//! its own ([`RiskModel::lower_bound`] is `None` for it). Each cell's planes are fitted and
//! proven instead on its lower proxy ([`RiskModel::lower_proxy`], [`super::masked`]): every
//! radar proven visible over the whole cell keeps its unmasked term at the worse end of the
//! cell's heights, the others their floor. The proxy lies below the masked risk at every
//! position, altitude, heading and speed of the cell, so planes below it are below the masked
//! risk and the relaxation argument above holds unchanged.
//!
//! # Extra planes
//!
//! Each cell also gets [`EXTRA_PLANES`] more planes ([`extra_planes`]), each proven exactly as
//! the cell's own plane (below f at every heading), each highest at the centre of one quarter
//! of the cell; the model's exposure is at least every one of them, so D_L is their maximum
//! with the own plane (plus the sector's offset, with heading sectors) — still on or below f,
//! so the argument above holds. With sectors the extra planes are fitted before the offsets
//! are folded into the own plane, and carry no offset themselves.
//!
//! # Heading cuts
//!
//! The planes follow the best heading, so a step flown across the radial direction at low
//! altitude is under-charged (by up to 1 − b/a of f). The certificate adds, where its
//! lower-bound trajectories fly, **heading cuts** ([`heading_cut`]): planes with velocity terms,
//! proven on or below f over the cell and every velocity up to the polygon's largest speed
//! (the branch and bound bounds their velocity part on each piece exactly,
//! `velocity_max`). The model's exposure is at least each, so the argument above holds.
//!
//! # The lower bound of f on a box
//!
//! For one radar (ground offset ρ = (x, y) − (x_R, y_R), height h, R² = |ρ|² + h², ψ the
//! direction of ρ, θ the heading): cos²β = (ρ·u)²/R² = q(|ρ|)·cos²(ψ − θ) with
//! q(r) = r²/(r² + h²) increasing in r. On a box, |ρ| ∈ [r_lo, r_hi] (nearest point and farthest
//! corner), ψ ∈ [ψ_lo, ψ_hi] (the corners' directions when the box does not hold the radar,
//! else all), so ψ − θ ranges over an interval on which |cos| attains 1 exactly when the
//! interval holds a multiple of π and 0 when it holds an odd multiple of π/2, and is
//! otherwise monotone (the extremes are at its ends). Hence
//! cos²β ≤ q(r_hi)·max cos² and ≥ q(r_lo)·min cos²; at rest cos²β = 0. The aspect factor
//! A = √(1 − (1 − k²)cos²β) (k = b/a) is smallest at the largest cos²β for k ≤ 1 and at the
//! smallest for k > 1, and 1/R⁴ is smallest at the farthest corner, so
//! D_R ≥ σ·A_min / (r_hi² + h²)² on the box. Radars add.
//!
//! With P_D models, g_R = −ln(1 − min(P_D, cap)) with the radar equation and Swerling I grows
//! with the SNR, which is proportional to RCS·A / R⁴ for the ellipsoid signature: the same
//! A_min and R_max bound it. **Tabulated** RCS or P_D are interpolated data with no
//! monotonicity to lean on: no lower bound is proven for them, and a scenario asking for the
//! optimistic fit with them is refused when it is read. Bounds are scaled by 1 − 1e-9 against
//! round-off.

use super::Cell;
use super::conservative::{CellSample, Sampling};
use super::detection::{DetectionModel, RadarSite};
use super::fit::Plane;
use super::heading::{HeadingOffsets, REST_FRACTION, sector_edges};
use super::probability::{PD_CAP, ProbabilityModel, RiskModel};

use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The velocities a lower bound is taken over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Headings {
    /// Every speed > 0 with its direction in [lo, hi] radians (hi − lo ≤ 2π).
    Within([f64; 2]),
    /// v = 0 (broadside: sin²β = 1).
    Rest,
}

/// Widening of each sector's cone against the solver's feasibility tolerance on the cone
/// rows, radians.
pub const CONE_SLACK_RAD: f64 = 1e-4;

/// Relative target of the branch and bound: stop when the proven bound is within this
/// fraction of f's scale on the cell from the best value found.
const REL_TOL: f64 = 2e-3;

/// The branch and bound's tolerance is never below this share of f's scale over the whole
/// region ([`region_scale`]). Far from the radars f is small and flat, a plane follows it
/// closely, and proving the last 0.2 % of that cell's own scale took up to the box limit:
/// 130 of the 640 proofs of the 1.5 km paper geometry's 8 × 8 cells examined over 20 000
/// boxes each, 7.2 of the 9.5 million boxes in all, nearly all in the outer cells. A plane
/// left this much lower changes the exposure of a step by at most this share of the largest
/// risk in the region.
pub const REGION_REL_TOL: f64 = 2e-4;

/// Most boxes one branch and bound examines; past it the bound found so far (still valid,
/// only looser) is used.
const MAX_BOXES: usize = 200_000;

/// Safety factor on every proven lower bound against floating-point round-off.
pub(crate) const ROUND_OFF: f64 = 1.0 - 1e-9;

/// The sample the slopes are fitted on.
fn slope_sampling() -> Sampling {
    Sampling {
        per_axis: 9,
        headings: 72,
        safety: 0.0,
    }
}

/// Bounds of cos²β for one radar over a box (offsets from the radar, km), headings and heights
/// |h| ∈ \[h_km\[0\], h_km\[1\]\] (cos²β = (ρ·u)²/(|ρ|² + h²) is largest at the least |h|, smallest
/// at the largest): (largest cos²β, smallest cos²β, largest |ρ|²).
fn cos_sq_bounds(
    rx: [f64; 2],
    ry: [f64; 2],
    h_km: [f64; 2],
    headings: Headings,
) -> (f64, f64, f64) {
    let far_sq = rx[0].abs().max(rx[1].abs()).powi(2) + ry[0].abs().max(ry[1].abs()).powi(2);
    let near = |lo: f64, hi: f64| {
        if lo <= 0.0 && hi >= 0.0 {
            0.0
        } else {
            lo.abs().min(hi.abs())
        }
    };
    let near_sq = near(rx[0], rx[1]).powi(2) + near(ry[0], ry[1]).powi(2);
    let [th_lo, th_hi] = match headings {
        Headings::Rest => return (0.0, 0.0, far_sq),
        Headings::Within(th) => th,
    };
    let q = |r_sq: f64, h: f64| r_sq / (r_sq + h * h);
    // The directions ψ of the box seen from the radar.
    let holds_radar = rx[0] <= 0.0 && rx[1] >= 0.0 && ry[0] <= 0.0 && ry[1] >= 0.0;
    let (cos_max, cos_min) = if holds_radar || th_hi - th_lo >= PI {
        (1.0, 0.0)
    } else {
        let centre = ((ry[0] + ry[1]) / 2.0).atan2((rx[0] + rx[1]) / 2.0);
        let (mut lo, mut hi) = (0.0_f64, 0.0_f64);
        for (x, y) in [
            (rx[0], ry[0]),
            (rx[0], ry[1]),
            (rx[1], ry[0]),
            (rx[1], ry[1]),
        ] {
            let d = (y.atan2(x) - centre + PI).rem_euclid(TAU) - PI;
            lo = lo.min(d);
            hi = hi.max(d);
        }
        // ψ − θ over [ψ_lo − θ_hi, ψ_hi − θ_lo], widened against round-off.
        let a = centre + lo - th_hi - 1e-9;
        let b = centre + hi - th_lo + 1e-9;
        if b - a >= PI {
            (1.0, 0.0)
        } else {
            let holds = |offset: f64| ((a - offset) / PI).ceil() * PI + offset <= b;
            let (ca, cb) = (a.cos().abs(), b.cos().abs());
            (
                if holds(0.0) { 1.0 } else { ca.max(cb) },
                if holds(FRAC_PI_2) { 0.0 } else { ca.min(cb) },
            )
        }
    };
    (
        (q(far_sq, h_km[0]) * cos_max * cos_max).min(1.0),
        q(near_sq, h_km[1]) * cos_min * cos_min,
        far_sq,
    )
}

/// The least aspect factor √(sin²β + k² cos²β) over the cos²β bounds.
fn least_aspect(axis_ratio: f64, cos_sq_max: f64, cos_sq_min: f64) -> f64 {
    let k_sq = axis_ratio * axis_ratio;
    let cos_sq = if k_sq <= 1.0 { cos_sq_max } else { cos_sq_min };
    ((1.0 - cos_sq) + k_sq * cos_sq).max(0.0).sqrt()
}

/// [`cos_sq_bounds`] of a box of positions (km) seen from a radar on the ground at `site_km`.
fn cos_sq_bounds_from(
    site_km: (f64, f64),
    x: [f64; 2],
    y: [f64; 2],
    h_km: [f64; 2],
    hd: Headings,
) -> (f64, f64, f64) {
    let (rx, ry) = (
        [x[0] - site_km.0, x[1] - site_km.0],
        [y[0] - site_km.1, y[1] - site_km.1],
    );
    cos_sq_bounds(rx, ry, h_km, hd)
}

/// A proven lower bound of one radar's D over a box of positions × headings × heights
/// |h| ∈ `h_km` above the antenna (r.h_km is not read): the least aspect factor over the
/// box's cos²β bounds over the farthest corner's range at the largest |h| (without the
/// round-off factor).
pub(crate) fn radar_lower_bound(
    r: &RadarSite,
    axis_ratio: f64,
    h_km: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
    hd: Headings,
) -> f64 {
    let (cmax, cmin, far_sq) = cos_sq_bounds_from((r.x_km, r.y_km), x, y, h_km, hd);
    let range_sq = far_sq + h_km[1] * h_km[1];
    r.sigma * least_aspect(axis_ratio, cmax, cmin) / (range_sq * range_sq)
}

/// A proven lower bound of one radar's look g = −ln(1 − min(P_D, cap)) (radar equation,
/// ellipsoid signature) over a box of positions × headings × heights |h| ∈ `h_km` (r.h_km
/// is not read; without the round-off factor and the division by Δt).
pub(crate) fn look_lower_bound(
    r: &super::probability::ProbabilityRadar,
    eq: &super::radar_equation::RadarEquation,
    (broadside_m2, axis_ratio): (f64, f64),
    h_km: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
    hd: Headings,
) -> f64 {
    let (cmax, cmin, far_sq) = cos_sq_bounds_from((r.x_km, r.y_km), x, y, h_km, hd);
    let rcs = broadside_m2 * least_aspect(axis_ratio, cmax, cmin);
    let pd = eq.pd(rcs, (far_sq + h_km[1] * h_km[1]).sqrt());
    -(-pd.min(PD_CAP)).ln_1p()
}

/// A proven lower bound of the risk over a closed box of positions (km) at every velocity:
/// every heading and speed, and at rest; `None` where the model proves none.
pub fn lower_bound_at_any_velocity<M: RiskModel + ?Sized>(
    model: &M,
    x_km: [f64; 2],
    y_km: [f64; 2],
) -> Option<f64> {
    let moving = model.lower_bound(x_km, y_km, Headings::Within([0.0, TAU]))?;
    Some(moving.min(model.lower_bound(x_km, y_km, Headings::Rest)?))
}

/// A proven lower bound of D over a box of positions (km) × headings (module docs).
pub fn detection_lower_bound(
    m: &DetectionModel,
    x_km: [f64; 2],
    y_km: [f64; 2],
    headings: Headings,
) -> f64 {
    ROUND_OFF
        * m.radars
            .iter()
            .map(|r| {
                let h = [r.h_km.abs(), r.h_km.abs()];
                radar_lower_bound(r, m.axis_ratio, h, x_km, y_km, headings)
            })
            .sum::<f64>()
}

/// A proven lower bound of the rate g/Δt over a box (module docs); `None` where a radar or
/// the signature is tabulated (no bound is proven for tables).
pub fn probability_lower_bound(
    m: &ProbabilityModel,
    x_km: [f64; 2],
    y_km: [f64; 2],
    headings: Headings,
) -> Option<f64> {
    let (signature, radars) = m.ellipsoid_equations()?;
    let g: f64 = radars
        .into_iter()
        .map(|(r, eq)| {
            let h = [r.h_km.abs(), r.h_km.abs()];
            look_lower_bound(r, eq, signature, h, x_km, y_km, headings)
        })
        .sum();
    Some(ROUND_OFF * g / m.dt_s)
}

/// Why the optimistic fit refuses a risk function.
pub const NOT_PROVABLE: &str = "risk.fit = \"optimistic\": no lower bound can be proven for \
    this risk function: tabulated RCS or P_D (detection.rcs_table, detection.radars[i].model = \
    \"table\") are interpolated data with no bound between their samples; use the ellipsoid \
    signature and the radar equation, or another fit";

/// True when the optimistic fit can prove its bound for this risk function (or, with
/// terrain, for its lower proxies, [`RiskModel::lower_proxy`]).
pub fn provable<M: RiskModel + ?Sized>(model: &M) -> bool {
    let (b, h) = ([0.0, 0.0], Headings::Rest);
    match model.lower_proxy(b, b) {
        Some(p) => p.lower_bound(b, b, h).is_some(),
        None => model.lower_bound(b, b, h).is_some(),
    }
}

/// One box of the branch and bound.
#[derive(Debug, Clone, Copy)]
struct Piece {
    x: [f64; 2],
    y: [f64; 2],
    headings: Headings,
    /// Proven lower bound of f − plane on it.
    bound: f64,
}

impl PartialEq for Piece {
    fn eq(&self, other: &Self) -> bool {
        self.bound.total_cmp(&other.bound).is_eq()
    }
}
impl Eq for Piece {}
impl PartialOrd for Piece {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Piece {
    /// Reversed, so that the heap pops the smallest bound first.
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.bound.total_cmp(&self.bound)
    }
}

/// A proven lower bound on min (f − plane) over the closed box x_km × y_km and the given
/// velocities (module docs); `None` when the model has no proven lower bound. The search
/// stops within max(`REL_TOL`·`scale`, `floor_tol`) of the minimum (`scale`: f's typical
/// value on the cell); the bound is proven whatever the tolerance. `seen`: a value of
/// f − plane already known on the cell (e.g. its least value on the sample the plane was
/// fitted on; ∞ if none), the search's first best value — it need not come from these very
/// velocities, since the result, at most the best value, only gets lower and stays a bound.
///
/// A plane with velocity terms (a heading cut, [`heading_cut`]) is bounded over every speed in
/// [0, `speed_kms`] of the headings (`velocity_max`); planes without them ignore `speed_kms`.
#[allow(clippy::too_many_arguments)]
pub fn min_excess<M: RiskModel + ?Sized>(
    model: &M,
    plane: &Plane,
    x_km: [f64; 2],
    y_km: [f64; 2],
    headings: Headings,
    speed_kms: f64,
    scale: f64,
    floor_tol: f64,
    seen: f64,
) -> Option<f64> {
    let bound_of = |x: [f64; 2], y: [f64; 2], h: Headings| -> Option<Piece> {
        let f = model.lower_bound(x, y, h)?;
        Some(Piece {
            x,
            y,
            headings: h,
            bound: f - plane.max_over(x, y, 0.0) - velocity_max(plane, h, speed_kms),
        })
    };
    // f − plane at the box's centre and at the corner where the plane is largest (where
    // the box's bound is taken): an upper bound on the minimum.
    let centre_value = |p: &Piece| {
        let (vx, vy) = match p.headings {
            Headings::Rest => (0.0, 0.0),
            Headings::Within([lo, hi]) => {
                let th = (lo + hi) / 2.0;
                (th.cos(), th.sin())
            }
        };
        let moving = velocity_at_heading(plane, (vx, vy), speed_kms);
        let corner = (
            if plane.a >= 0.0 { p.x[1] } else { p.x[0] },
            if plane.b >= 0.0 { p.y[1] } else { p.y[0] },
        );
        let centre = ((p.x[0] + p.x[1]) / 2.0, (p.y[0] + p.y[1]) / 2.0);
        [centre, corner]
            .into_iter()
            .map(|(x, y)| model.value(x, y, vx, vy) - plane.eval(x, y, 0.0, 0.0) - moving)
            .fold(f64::INFINITY, f64::min)
    };
    let tol = (REL_TOL * scale.abs())
        .max(floor_tol)
        .max(f64::MIN_POSITIVE);
    let mut heap = std::collections::BinaryHeap::new();
    // Start from 4 × 4 positions × heading pieces of at most π/8.
    let split = |r: [f64; 2], n: usize| -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let lo = r[0] + (r[1] - r[0]) * i as f64 / n as f64;
                let hi = if i + 1 == n {
                    r[1]
                } else {
                    r[0] + (r[1] - r[0]) * (i + 1) as f64 / n as f64
                };
                [lo, hi]
            })
            .collect()
    };
    let heading_pieces: Vec<Headings> = match headings {
        Headings::Rest => vec![Headings::Rest],
        Headings::Within(th) => {
            let n = ((th[1] - th[0]) / (PI / 8.0)).ceil().max(1.0) as usize;
            split(th, n).into_iter().map(Headings::Within).collect()
        }
    };
    let mut best = seen;
    for x in split(x_km, 4) {
        for y in split(y_km, 4) {
            for &h in &heading_pieces {
                let p = bound_of(x, y, h)?;
                best = best.min(centre_value(&p));
                heap.push(p);
            }
        }
    }
    let mut examined = 0;
    while let Some(p) = heap.pop() {
        examined += 1;
        if p.bound >= best - tol || examined >= MAX_BOXES {
            return Some(p.bound.min(best));
        }
        // Halve along the side whose halves raise the bound most.
        let halves = |p: &Piece, side: usize| -> Option<[Piece; 2]> {
            let mid = |r: [f64; 2]| (r[0] + r[1]) / 2.0;
            let (a, b) = match (side, p.headings) {
                (0, h) => (
                    bound_of([p.x[0], mid(p.x)], p.y, h)?,
                    bound_of([mid(p.x), p.x[1]], p.y, h)?,
                ),
                (1, h) => (
                    bound_of(p.x, [p.y[0], mid(p.y)], h)?,
                    bound_of(p.x, [mid(p.y), p.y[1]], h)?,
                ),
                (_, Headings::Within(th)) => (
                    bound_of(p.x, p.y, Headings::Within([th[0], mid(th)]))?,
                    bound_of(p.x, p.y, Headings::Within([mid(th), th[1]]))?,
                ),
                (_, Headings::Rest) => return None,
            };
            Some([a, b])
        };
        // Widths relative to the start, so that a side no split improves still shrinks.
        let relative = |p: &Piece, side: usize| match (side, p.headings) {
            (0, _) => (p.x[1] - p.x[0]) / (x_km[1] - x_km[0]).max(f64::MIN_POSITIVE),
            (1, _) => (p.y[1] - p.y[0]) / (y_km[1] - y_km[0]).max(f64::MIN_POSITIVE),
            (_, Headings::Within(th)) => (th[1] - th[0]) / TAU,
            (_, Headings::Rest) => 0.0,
        };
        let mut choice: Option<([Piece; 2], f64, f64)> = None;
        for side in 0..3 {
            if let Some(pair) = halves(&p, side) {
                let gain = pair[0].bound.min(pair[1].bound) - p.bound;
                let width = relative(&p, side);
                let better = match &choice {
                    None => true,
                    Some((_, g, w)) => {
                        // A clear gain decides; otherwise the widest side.
                        if (gain - g).abs() > 1e-3 * tol {
                            gain > *g
                        } else {
                            width > *w
                        }
                    }
                };
                if better {
                    choice = Some((pair, gain, width));
                }
            }
        }
        let choice = choice.map(|c| c.0);
        let pair = choice?;
        for q in pair {
            best = best.min(centre_value(&q));
            heap.push(q);
        }
    }
    Some(best)
}

/// f's scale on a cell (its largest sampled best-heading value), for the tolerance.
fn scale_of(envelope: &[f64]) -> f64 {
    envelope.iter().copied().fold(0.0, f64::max)
}

/// The plane below the sampled envelope with the largest mean over the cell: maximise
/// F(a, b) = min_ij (m_ij − a·(x_i − x_c) − b·(y_j − y_c)), the plane's value at the centre.
/// F is concave (a minimum of affine functions), and so is max_b F(·, b), so nested ternary
/// searches find the maximum; they start from the least-squares slopes' neighbourhood. Only
/// the slopes matter: the constant is proven afterwards ([`min_excess`]).
fn best_lower_plane(sample: &CellSample, envelope: &[f64]) -> Plane {
    best_lower_plane_at(sample, envelope, sample.centre())
}

/// As [`best_lower_plane`], with the largest value at `anchor` instead of the centre.
fn best_lower_plane_at(sample: &CellSample, envelope: &[f64], anchor: (f64, f64)) -> Plane {
    let ls = sample.least_squares(envelope);
    let n = sample.n;
    let (xc, yc) = anchor;
    let points: Vec<(f64, f64, f64)> = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| {
            let (x, y) = sample.pos(i, j);
            (x - xc, y - yc, envelope[i * n + j])
        })
        .collect();
    let f = |a: f64, b: f64| {
        points
            .iter()
            .map(|&(u, w, m)| m - a * u - b * w)
            .fold(f64::INFINITY, f64::min)
    };
    let (lo, hi) = envelope
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &m| {
            (l.min(m), h.max(m))
        });
    // Slopes steeper than the envelope's whole range over one sample spacing never help.
    let reach = |d: f64| if d > 0.0 { 2.0 * (hi - lo) / d } else { 0.0 };
    let (ra, rb) = (reach(sample.dx), reach(sample.dy));
    let ternary = |mut l: f64, mut h: f64, g: &dyn Fn(f64) -> f64| {
        for _ in 0..60 {
            let (m1, m2) = (l + (h - l) / 3.0, h - (h - l) / 3.0);
            if g(m1) < g(m2) {
                l = m1;
            } else {
                h = m2;
            }
        }
        (l + h) / 2.0
    };
    let best_b = |a: f64| ternary(ls.b - rb, ls.b + rb, &|b| f(a, b));
    let a = ternary(ls.a - ra, ls.a + ra, &|a| f(a, best_b(a)));
    let b = best_b(a);
    // Never worse than least squares shifted to the sample.
    let (a, b) = if f(a, b) >= f(ls.a, ls.b) {
        (a, b)
    } else {
        (ls.a, ls.b)
    };
    let centre = f(a, b);
    Plane {
        a,
        b,
        c: 0.0,
        d: 0.0,
        e: centre - a * xc - b * yc,
    }
}

/// The optimistic plane of one cell (module docs); `None` when the model has no proven
/// lower bound (tabulated RCS or P_D). `floor_tol`: the least tolerance of its proof
/// ([`REGION_REL_TOL`] times [`region_scale`]; 0 for the cell's own 0.2 % alone).
pub fn optimistic<M: RiskModel + ?Sized>(
    model: &M,
    x_km: [f64; 2],
    y_km: [f64; 2],
    floor_tol: f64,
) -> Option<Plane> {
    let sample = CellSample::new(model, x_km, y_km, &slope_sampling());
    let envelope = sample.envelope(f64::min, f64::INFINITY);
    let plane = best_lower_plane(&sample, &envelope);
    proven_below(model, plane, (x_km, y_km), (&sample, &envelope), floor_tol)
}

/// f's scale over a whole region: the largest best-heading value (f at rest included) on a
/// 33 × 33 grid of it. It sets the tolerance floor of the proofs ([`REGION_REL_TOL`]); it
/// depends on the region only, not on its cells, so that every grid of a certificate proves
/// its cells alike.
pub fn region_scale<M: RiskModel + ?Sized>(model: &M, x_km: [f64; 2], y_km: [f64; 2]) -> f64 {
    let sampling = Sampling {
        per_axis: 33,
        headings: 72,
        safety: 0.0,
    };
    scale_of(&CellSample::new(model, x_km, y_km, &sampling).envelope(f64::min, f64::INFINITY))
}

/// `plane` lowered by the proven least excess of f over it on the cell, every heading and at
/// rest ([`min_excess`]): on or below f everywhere on the cell. The sample and envelope it was
/// fitted on give the proofs their first best value.
fn proven_below<M: RiskModel + ?Sized>(
    model: &M,
    mut plane: Plane,
    (x_km, y_km): ([f64; 2], [f64; 2]),
    (sample, envelope): (&CellSample, &[f64]),
    floor_tol: f64,
) -> Option<Plane> {
    let scale = scale_of(envelope);
    let n = sample.n;
    let seen = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| {
            let (x, y) = sample.pos(i, j);
            envelope[i * n + j] - plane.eval(x, y, 0.0, 0.0)
        })
        .fold(f64::INFINITY, f64::min);
    let moving = min_excess(
        model,
        &plane,
        x_km,
        y_km,
        Headings::Within([0.0, TAU]),
        0.0,
        scale,
        floor_tol,
        seen,
    )?;
    let rest = min_excess(
        model,
        &plane,
        x_km,
        y_km,
        Headings::Rest,
        0.0,
        scale,
        floor_tol,
        seen,
    )?;
    plane.e += moving.min(rest);
    Some(plane)
}

/// How many extra lower planes a heading-blind optimistic cell gets (one per quarter of the
/// cell, [`extra_planes`]).
pub const EXTRA_PLANES: usize = 4;

/// Extra planes of one cell, each on or below f over the whole cell and every velocity
/// (proven as the cell's own plane is, [`min_excess`]), each as high as it can be at the centre
/// of one quarter of the cell. One plane under a peaked f (a radar in or near the cell) is
/// far below it in most of the cell; the MILP's exposure is at least each of these planes as
/// well, so it rises to their maximum, still on or below f: a tighter relaxation, no binary
/// more. `None` when the model has no proven lower bound.
pub fn extra_planes<M: RiskModel + ?Sized>(
    model: &M,
    x_km: [f64; 2],
    y_km: [f64; 2],
    main: &Plane,
    floor_tol: f64,
) -> Option<Vec<Plane>> {
    let sample = CellSample::new(model, x_km, y_km, &slope_sampling());
    let envelope = sample.envelope(f64::min, f64::INFINITY);
    let scale = scale_of(&envelope);
    // Where the cell's own plane already follows the envelope (the risk is nearly flat on
    // the cell, as far from a radar), more planes gain little and their proofs cost the
    // most of the fit: the cell keeps its own plane in every slot.
    let n = sample.n;
    let shortfall = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| {
            let (x, y) = sample.pos(i, j);
            envelope[i * n + j] - main.eval(x, y, 0.0, 0.0)
        })
        .fold(0.0, f64::max);
    if shortfall <= EXTRA_PLANES_WORTH * scale {
        return Some(vec![*main; EXTRA_PLANES]);
    }
    let (w, l) = (x_km[1] - x_km[0], y_km[1] - y_km[0]);
    let mut planes = Vec::with_capacity(EXTRA_PLANES);
    for (qx, qy) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
        let anchor = (x_km[0] + qx * w, y_km[0] + qy * l);
        let plane = best_lower_plane_at(&sample, &envelope, anchor);
        planes.push(proven_below(
            model,
            plane,
            (x_km, y_km),
            (&sample, &envelope),
            floor_tol,
        )?);
    }
    Some(planes)
}

/// A cell whose own plane is within this share of f's scale of the sampled envelope
/// everywhere gets no extra planes of its own ([`extra_planes`]).
const EXTRA_PLANES_WORTH: f64 = 0.1;

/// The largest value of c·vx + d·vy at the unit heading `u` over every speed in
/// [0, `speed_kms`]: f depends on the heading only, so the velocity terms are largest at the
/// full speed, or (when negative) as the speed goes to 0.
fn velocity_at_heading(plane: &Plane, u: (f64, f64), speed_kms: f64) -> f64 {
    (speed_kms * (plane.c * u.0 + plane.d * u.1)).max(0.0)
}

/// The largest value of c·vx + d·vy over every speed in [0, `speed_kms`] and the given
/// headings (0 at rest): the velocity part of a plane's largest value on a piece of the
/// branch and bound.
fn velocity_max(plane: &Plane, headings: Headings, speed_kms: f64) -> f64 {
    let norm = plane.c.hypot(plane.d);
    let [lo, hi] = match headings {
        _ if norm == 0.0 => return 0.0,
        Headings::Rest => return 0.0,
        Headings::Within(th) => [th[0] - 1e-9, th[1] + 1e-9],
    };
    // cos(θ − φ) over [lo, hi] reaches 1 where the interval holds φ (mod 2π); otherwise it is
    // largest at an end.
    let phi = plane.d.atan2(plane.c);
    let holds = hi - lo >= TAU || ((lo - phi) / TAU).ceil() * TAU + phi <= hi;
    let cos_max = if holds {
        1.0
    } else {
        (lo - phi).cos().max((hi - phi).cos())
    };
    speed_kms * norm * cos_max.max(0.0)
}

/// A heading cut is kept only where it lifts the cell's D_L at its state by this share of f
/// there ([`heading_cut`]): smaller gains cost the MILP more rows than they give the bound.
pub const CUT_GAIN: f64 = 0.02;

/// How many heading cuts a cell keeps at most ([`heading_cut`]; the newest are kept). Six
/// did better than three (1.5 km, μ2 = 20: 4.97 % against 5.09 % in 120 s; 2 km, μ2 = 100:
/// 8.87 % against 9.52 %): the lower-bound trajectories alternate between routes, and the
/// cells they share keep the cuts of both.
pub const MAX_HEADING_CUTS: usize = 6;

/// A **heading cut** of one cell: a plane with velocity terms, a·x + b·y + c·vx + d·vy + e,
/// on or below f over the closed cell and every velocity of speed at most `speed_kms` (v = 0
/// included), as high as the candidates tried make it at the state (`anchor`, `velocity`).
///
/// Why: the cell's planes lie below the best-heading envelope min_θ f, but at low altitude f
/// flying broadside to a radar is up to 1/(b/a) times f flying radially, so a trajectory
/// flying across the radial is under-charged by the difference. As a function of the angle φ
/// between the heading and the radial direction, f ≈ f_radial + G·sin²φ, and sin²φ lies above
/// its tangent 2σ·sin φ − σ² at σ = sin φ_0: a term linear in the velocity across the radial
/// (its speed at most `speed_kms`) recovers the whole difference at the heading φ_0 and
/// under-charges the others. The velocity term's direction is tried across the best heading at
/// `anchor` and along `velocity`, each at four weights; each candidate's constant is set to
/// its least excess on the cell's sample (9 × 9 positions × 72 headings, full speed or rest),
/// and only the best candidate at the state is proven: its constant is lowered by the proven
/// least excess ([`min_excess`], the velocity terms bounded over every speed up to
/// `speed_kms`, to 1 % of f's scale on the cell), so the cut is valid whatever the
/// weights. The MILP's exposure is at least the cut too (one row, `model::cells`), so the
/// relaxation argument of the module docs holds unchanged.
///
/// `None` when no candidate beats `current` (the cell's D_L at the state) by [`CUT_GAIN`] of f
/// there, or the model has no proven bound.
#[allow(clippy::too_many_arguments)]
pub fn heading_cut<M: RiskModel + ?Sized>(
    model: &M,
    x_km: [f64; 2],
    y_km: [f64; 2],
    anchor: (f64, f64),
    velocity_kms: (f64, f64),
    speed_kms: f64,
    floor_tol: f64,
    current: f64,
) -> Option<Plane> {
    let (ax, ay) = anchor;
    let (vx, vy) = velocity_kms;
    let speed = vx.hypot(vy);
    if speed <= 0.0 || speed_kms <= 0.0 {
        return None;
    }
    let f_here = model.value(ax, ay, vx, vy);
    // The best heading at the anchor (f depends on the heading only).
    let headings = 360;
    let (best_heading, envelope_here) = (0..headings)
        .map(|k| {
            let th = TAU * k as f64 / headings as f64;
            (th, model.value(ax, ay, th.cos(), th.sin()))
        })
        .fold((0.0, f64::INFINITY), |b, h| if h.1 < b.1 { h } else { b });
    let gain = f_here - envelope_here;
    // (NaN-safe: a NaN gain gives no cut.)
    if gain.is_nan() || gain <= CUT_GAIN * f_here {
        return None;
    }
    let sample = CellSample::new(model, x_km, y_km, &slope_sampling());
    let envelope = sample.envelope(f64::min, f64::INFINITY);
    let scale = scale_of(&envelope);
    let base = best_lower_plane_at(&sample, &envelope, anchor);
    let (ux, uy) = (vx / speed, vy / speed);
    // Across the best heading, on the side the velocity lies.
    let (nx, ny) = (-best_heading.sin(), best_heading.cos());
    let side = if nx * ux + ny * uy >= 0.0 { 1.0 } else { -1.0 };
    let across = (side * nx, side * ny);
    let sin_across = (across.0 * ux + across.1 * uy).clamp(0.0, 1.0);
    // The least excess of f over a plane on the sample, at full speed where its velocity term
    // is positive and towards rest where not (f depends on the heading only): an upper bound
    // on the proven constant, cheap enough to rank the candidates before one proof.
    let n = sample.n;
    let sampled_least = |plane: &Plane| {
        let mut least = f64::INFINITY;
        for i in 0..n {
            for j in 0..n {
                let (x, y) = sample.pos(i, j);
                let at = plane.eval(x, y, 0.0, 0.0);
                for h in 0..sample.k {
                    let th = sample.dth * h as f64;
                    let moving = velocity_at_heading(plane, (th.cos(), th.sin()), speed_kms);
                    least = least.min(sample.at(i, j, h) - at - moving);
                }
                least = least.min(sample.at(i, j, sample.k) - at);
            }
        }
        least
    };
    let mut candidates: Vec<(f64, Plane)> = Vec::new();
    for (dir, sigma) in [(across, sin_across), ((ux, uy), 1.0)] {
        if sigma <= 1e-3 {
            continue;
        }
        // The tangent's weight: 2·G·σ per unit of the full speed, with G ≈ gain/σ².
        let weight = 2.0 * gain / (sigma * speed_kms);
        for rho in [0.5, 0.75, 1.0, 1.5] {
            let mut plane = Plane {
                c: rho * weight * dir.0,
                d: rho * weight * dir.1,
                ..base
            };
            plane.e += sampled_least(&plane);
            candidates.push((plane.eval(ax, ay, vx, vy), plane));
        }
    }
    let (sampled, mut plane) = candidates.into_iter().max_by(|a, b| a.0.total_cmp(&b.0))?;
    if sampled <= current + CUT_GAIN * f_here {
        return None;
    }
    // The proof, to 1 % of f's scale on the cell (the cut is a refinement of planes already
    // proven, and tighter proofs cost the certificate's rounds more than they give).
    let excess = |h: Headings| {
        min_excess(
            model,
            &plane,
            x_km,
            y_km,
            h,
            speed_kms,
            CUT_REL_TOL / REL_TOL * scale,
            floor_tol,
            0.0,
        )
    };
    let least = excess(Headings::Within([0.0, TAU]))?.min(excess(Headings::Rest)?);
    plane.e += least;
    Some(plane).filter(|p| p.eval(ax, ay, vx, vy) > current + CUT_GAIN * f_here)
}

/// The proofs of heading cuts stop within this share of f's scale on the cell.
const CUT_REL_TOL: f64 = 1e-2;

/// Headings at which [`box_planes`] anchors its heading cuts.
pub const BOX_PLANE_HEADINGS: usize = 16;

/// Planes on or below f over a small box of positions and every velocity of speed at most
/// `speed_kms` (v = 0 included): the proven least value of f on the box at any velocity (a
/// constant), and the heading cuts ([`heading_cut`]) through its centre at
/// [`BOX_PLANE_HEADINGS`] headings flown at `anchor_speed_kms`. Where a step's position is known
/// to lie in a box much smaller than its cell (the target, at the arrival step), these bound
/// the exact risk there far more closely than the cell's planes, which must hold on the whole
/// cell. Empty when the model has no proven bound.
pub fn box_planes<M: RiskModel + ?Sized>(
    model: &M,
    x_km: [f64; 2],
    y_km: [f64; 2],
    anchor_speed_kms: f64,
    speed_kms: f64,
    floor_tol: f64,
) -> Vec<Plane> {
    // A box of at least a metre a side: the samples and the proofs want an interior, and a
    // plane below f on the larger box is below it on the smaller.
    let pad = |r: [f64; 2]| {
        let half = ((r[1] - r[0]) / 2.0).max(5e-4);
        let mid = (r[0] + r[1]) / 2.0;
        [mid - half, mid + half]
    };
    let (x_km, y_km) = (pad(x_km), pad(y_km));
    let Some(least) = lower_bound_at_any_velocity(model, x_km, y_km) else {
        return Vec::new();
    };
    let constant = Plane {
        a: 0.0,
        b: 0.0,
        c: 0.0,
        d: 0.0,
        e: least,
    };
    let centre = ((x_km[0] + x_km[1]) / 2.0, (y_km[0] + y_km[1]) / 2.0);
    let mut planes = vec![constant];
    for k in 0..BOX_PLANE_HEADINGS {
        let th = TAU * k as f64 / BOX_PLANE_HEADINGS as f64;
        let velocity = (anchor_speed_kms * th.cos(), anchor_speed_kms * th.sin());
        // What the planes so far give at this velocity: a cut must beat them all.
        let current = planes
            .iter()
            .map(|p| p.eval(centre.0, centre.1, velocity.0, velocity.1))
            .fold(0.0, f64::max);
        if let Some(cut) = heading_cut(
            model, x_km, y_km, centre, velocity, speed_kms, floor_tol, current,
        ) {
            planes.push(cut);
        }
    }
    planes
}

/// The optimistic sector offsets of every cell (module docs): each cell's plane is lowered by
/// its least offset so that every Δ ≥ 0; `None` when the model has no proven lower bound.
pub fn sector_offsets<M: RiskModel + ?Sized>(
    model: &M,
    cells: &mut [Cell],
    sectors: usize,
    v_max_kms: f64,
    floor_tol: f64,
) -> Option<HeadingOffsets> {
    let with_rest = sectors >= 3;
    let mut offsets = Vec::with_capacity(cells.len());
    let mut rest_offsets = Vec::new();
    for cell in cells.iter_mut() {
        let sample = CellSample::new(model, cell.x_km, cell.y_km, &slope_sampling());
        let scale = scale_of(&sample.envelope(f64::min, f64::INFINITY));
        let excess = |h: Headings| {
            min_excess(
                model,
                &cell.plane,
                cell.x_km,
                cell.y_km,
                h,
                0.0,
                scale,
                floor_tol,
                // Only the sector's own values: another heading's would lower its offset.
                f64::INFINITY,
            )
        };
        let at_rest = excess(Headings::Rest)?;
        let mut raw = Vec::with_capacity(sectors);
        for k in 0..sectors {
            let (lo, hi) = sector_edges(k, sectors);
            let moving = excess(Headings::Within([lo - CONE_SLACK_RAD, hi + CONE_SLACK_RAD]))?;
            // With K = 2, v = 0 lies in both half-planes.
            raw.push(if with_rest {
                moving
            } else {
                moving.min(at_rest)
            });
        }
        let rest = if with_rest {
            Some(excess(Headings::Within([0.0, TAU]))?.min(at_rest))
        } else {
            None
        };
        let least = raw
            .iter()
            .copied()
            .chain(rest)
            .fold(f64::INFINITY, f64::min);
        cell.plane.e += least;
        offsets.push(raw.iter().map(|r| r - least).collect());
        if let Some(r) = rest {
            rest_offsets.push(r - least);
        }
    }
    Some(HeadingOffsets {
        sectors,
        offsets,
        rest_offsets,
        rest_speed_kms: if with_rest {
            REST_FRACTION * v_max_kms
        } else {
            0.0
        },
    })
}

#[cfg(test)]
mod tests {
    use super::super::probability::ProbabilityRadar;
    use super::super::probability::{PdModel, Signature};
    use super::super::radar_equation::RadarEquation;
    use super::*;

    fn radar(h: f64, ratio: f64) -> DetectionModel {
        DetectionModel {
            radars: vec![RadarSite {
                x_km: 0.3,
                y_km: -0.2,
                h_km: h,
                sigma: 1.0,
            }],
            axis_ratio: ratio,
            terrain: None,
        }
    }

    /// A deterministic pseudo-random sequence in [0, 1) (xorshift).
    fn uniform(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    const CELLS: [([f64; 2], [f64; 2]); 4] = [
        ([-0.5, 1.0], [-1.0, 0.5]),
        ([1.5, 3.0], [0.0, 1.5]),
        ([-6.0, -4.5], [4.5, 6.0]),
        ([0.2, 0.4], [-0.3, -0.1]),
    ];

    /// The largest excess of the plane over f on a dense random sample (negative: below).
    fn worst_excess<M: RiskModel>(
        m: &M,
        p: &Plane,
        cell: ([f64; 2], [f64; 2]),
        seed: u64,
    ) -> (f64, f64) {
        let mut state = seed;
        let (mut worst, mut tightest) = (f64::NEG_INFINITY, f64::INFINITY);
        for n in 0..20_000 {
            let x = cell.0[0] + (cell.0[1] - cell.0[0]) * uniform(&mut state);
            let y = cell.1[0] + (cell.1[1] - cell.1[0]) * uniform(&mut state);
            let th = TAU * uniform(&mut state);
            let speed = if n % 50 == 0 {
                0.0
            } else {
                0.05 * uniform(&mut state)
            };
            let (vx, vy) = (speed * th.cos(), speed * th.sin());
            let f = m.value(x, y, vx, vy);
            let dl = p.eval(x, y, vx, vy);
            worst = worst.max((dl - f) / f);
            tightest = tightest.min((f - dl) / f);
        }
        (worst, tightest)
    }

    #[test]
    fn heading_cuts_stay_below_d_and_charge_the_costly_heading() {
        let speed = 0.05;
        // The proofs to the cell's own 0.2 % (no region floor), so that the cut's tightness
        // is the construction's, not the tolerance's.
        let floor_tol = 0.0;
        for h in [1.5] {
            for ratio in [0.5, 1.6] {
                let m = radar(h, ratio);
                for (c, &cell) in CELLS[1..3].iter().enumerate() {
                    let anchor = (
                        cell.0[0] + 0.3 * (cell.0[1] - cell.0[0]),
                        cell.1[0] + 0.6 * (cell.1[1] - cell.1[0]),
                    );
                    // Flying at the heading where D is largest there (broadside for b/a < 1).
                    let worst_heading = (0..360)
                        .map(|k| TAU * f64::from(k) / 360.0)
                        .max_by(|a, b| {
                            let f = |t: f64| m.value(anchor.0, anchor.1, t.cos(), t.sin());
                            f(*a).total_cmp(&f(*b))
                        })
                        .unwrap();
                    let v = (0.04 * worst_heading.cos(), 0.04 * worst_heading.sin());
                    let own = optimistic(&m, cell.0, cell.1, 0.0).unwrap();
                    let current = own.eval(anchor.0, anchor.1, 0.0, 0.0);
                    let case = format!("h = {h}, k = {ratio}, cell {cell:?}");
                    let cut = heading_cut(&m, cell.0, cell.1, anchor, v, speed, floor_tol, current)
                        .unwrap_or_else(|| panic!("{case}: no cut"));
                    assert!(cut.c != 0.0 || cut.d != 0.0, "{case}");
                    let (worst, _) = worst_excess(&m, &cut, cell, 0x51ed + c as u64);
                    assert!(worst <= 0.0, "{case}: cut above D by {worst:e}");
                    // At full speed, where the velocity term binds, the cut comes within 8 % of
                    // D somewhere: a cut that much too high would be caught.
                    let mut state = 0x7a11 + c as u64;
                    let (mut worst_full, mut tightest) = (f64::NEG_INFINITY, f64::INFINITY);
                    for _ in 0..20_000 {
                        let x = cell.0[0] + (cell.0[1] - cell.0[0]) * uniform(&mut state);
                        let y = cell.1[0] + (cell.1[1] - cell.1[0]) * uniform(&mut state);
                        let th = TAU * uniform(&mut state);
                        let (vx, vy) = (speed * th.cos(), speed * th.sin());
                        let f = m.value(x, y, vx, vy);
                        let excess = (f - cut.eval(x, y, vx, vy)) / f;
                        worst_full = worst_full.max(-excess);
                        tightest = tightest.min(excess);
                    }
                    assert!(worst_full <= 0.0, "{case}: cut above D by {worst_full:e}");
                    assert!(tightest < 0.08, "{case}: {tightest}");
                    // It charges a good share of what the best heading leaves out there.
                    let f = m.value(anchor.0, anchor.1, v.0, v.1);
                    let envelope = (0..360)
                        .map(|k| {
                            let t = TAU * f64::from(k) / 360.0;
                            m.value(anchor.0, anchor.1, t.cos(), t.sin())
                        })
                        .fold(f64::INFINITY, f64::min);
                    let here = cut.eval(anchor.0, anchor.1, v.0, v.1);
                    // Measured: 9–18 % next to the radar (the cell spans 50° of bearing from
                    // it, and one velocity term cannot follow the radial across them), over
                    // half on the far cell (10°).
                    let share = if c == 0 { 0.05 } else { 0.45 };
                    assert!(
                        here - current >= share * (f - envelope),
                        "{case}: cut {here}, planes {current}, envelope {envelope}, D {f}"
                    );
                }
            }
        }
    }

    #[test]
    fn box_planes_stay_below_d_on_their_box_and_follow_it_at_every_heading() {
        let speed = 0.05;
        for ratio in [0.5, 1.6] {
            let m = radar(1.5, ratio);
            // A point (a target with no tolerance) and a box of 200 m × 100 m, both 1.3 km
            // from the radar's ground point.
            for (b, cell) in [([1.1, 1.1], [0.9, 0.9]), ([1.0, 1.2], [0.85, 0.95])]
                .into_iter()
                .enumerate()
            {
                let case = format!("k = {ratio}, box {cell:?}");
                let planes = box_planes(&m, cell.0, cell.1, 0.04, speed, 0.0);
                assert!(planes.len() > 1, "{case}: {} planes", planes.len());
                for (k, p) in planes.iter().enumerate() {
                    let (worst, _) = worst_excess(&m, p, cell, 0xb0c5 + (4 * b + k) as u64);
                    assert!(worst <= 0.0, "{case}, plane {k}: above D by {worst:e}");
                    let rest = m.value(cell.0[0], cell.1[0], 0.0, 0.0);
                    assert!(
                        p.eval(cell.0[0], cell.1[0], 0.0, 0.0) <= rest,
                        "{case}: rest"
                    );
                }
                // At the centre, flown at the anchors' speed, their largest value follows D
                // at every heading, between the anchors too.
                let (x, y) = ((cell.0[0] + cell.0[1]) / 2.0, (cell.1[0] + cell.1[1]) / 2.0);
                let mut least_share = f64::INFINITY;
                for k in 0..360 {
                    let th = TAU * f64::from(k) / 360.0;
                    let (vx, vy) = (0.04 * th.cos(), 0.04 * th.sin());
                    let best = planes
                        .iter()
                        .map(|p| p.eval(x, y, vx, vy))
                        .fold(f64::NEG_INFINITY, f64::max);
                    least_share = least_share.min(best / m.value(x, y, vx, vy));
                }
                // Measured: 0.91 at the point and 0.89 on the box (k = 0.5, the worst heading
                // lies between two anchors).
                assert!(least_share > 0.85, "{case}: {least_share}");
            }
        }
    }

    #[test]
    fn a_heading_cut_bounds_the_velocity_term_over_every_speed_and_heading() {
        let plane = Plane {
            a: 0.0,
            b: 0.0,
            c: 3.0,
            d: 4.0,
            e: 0.0,
        };
        let phi = 4.0_f64.atan2(3.0);
        // An interval holding the direction reaches the full 5·speed; one beside it its end.
        let full = velocity_max(&plane, Headings::Within([phi - 0.1, phi + 0.2]), 2.0);
        assert!((full - 10.0).abs() < 1e-9, "{full}");
        let beside = velocity_max(&plane, Headings::Within([phi + 0.5, phi + 1.0]), 2.0);
        assert!((beside - 10.0 * 0.5_f64.cos()).abs() < 1e-6, "{beside}");
        // Opposite the direction the best speed is 0; at rest there is no velocity.
        let behind = velocity_max(&plane, Headings::Within([phi + 2.0, phi + 4.0]), 2.0);
        assert!(behind.abs() < f64::MIN_POSITIVE, "{behind}");
        assert!(velocity_max(&plane, Headings::Rest, 2.0).abs() < f64::MIN_POSITIVE);
        // Wrapping past 2π.
        let wrapped = velocity_max(
            &plane,
            Headings::Within([phi + TAU - 0.1, phi + TAU + 0.1]),
            1.0,
        );
        assert!((wrapped - 5.0).abs() < 1e-9, "{wrapped}");
    }

    #[test]
    fn never_above_d_on_a_dense_random_sample_and_not_absurdly_low() {
        for h in [0.5, 1.0, 1.5, 2.0, 10.0] {
            for ratio in [0.5, 1.0, 1.6] {
                let m = radar(h, ratio);
                for (c, &cell) in CELLS.iter().enumerate() {
                    let p = optimistic(&m, cell.0, cell.1, 0.0).expect("D has a proven bound");
                    assert!(p.c.abs() < f64::MIN_POSITIVE && p.d.abs() < f64::MIN_POSITIVE);
                    let (worst, tightest) =
                        worst_excess(&m, &p, cell, 0x9e37_79b9_7f4a_7c15 + c as u64);
                    assert!(
                        worst <= 0.0,
                        "h = {h}, k = {ratio}, cell {cell:?}: plane above D by {worst:e}"
                    );
                    // Somewhere within 40 % of D (the best heading's envelope).
                    assert!(
                        tightest < 0.4,
                        "h = {h}, k = {ratio}, cell {cell:?}: {tightest}"
                    );
                }
            }
        }
    }

    #[test]
    fn extra_planes_never_rise_above_d_and_lift_the_bound_where_d_peaks() {
        for h in [0.5, 1.5, 10.0] {
            for ratio in [0.5, 1.6] {
                let m = radar(h, ratio);
                for (c, &cell) in CELLS.iter().enumerate() {
                    let main = optimistic(&m, cell.0, cell.1, 0.0).unwrap();
                    let extra =
                        extra_planes(&m, cell.0, cell.1, &main, 0.0).expect("D has a proven bound");
                    assert_eq!(extra.len(), EXTRA_PLANES);
                    for (k, p) in extra.iter().enumerate() {
                        let (worst, _) =
                            worst_excess(&m, p, cell, 0x51ed + 7 * c as u64 + k as u64);
                        assert!(
                            worst <= 0.0,
                            "h = {h}, k = {ratio}, cell {cell:?}, plane {k}: above D by {worst:e}"
                        );
                    }
                    if (h - 0.5).abs() < 1e-12 && c == 0 {
                        // The radar (0.3, −0.2) lies in this cell: one plane under its peak is
                        // far below D at the quarters' centres; the quarter planes are not.
                        let gain: f64 = [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)]
                            .iter()
                            .map(|&(qx, qy)| {
                                let x = cell.0[0] + qx * (cell.0[1] - cell.0[0]);
                                let y = cell.1[0] + qy * (cell.1[1] - cell.1[0]);
                                let best = extra
                                    .iter()
                                    .map(|p| p.eval(x, y, 0.0, 0.0))
                                    .fold(f64::NEG_INFINITY, f64::max);
                                best - main.eval(x, y, 0.0, 0.0)
                            })
                            .sum();
                        assert!(gain > 0.0, "the quarter planes add nothing: {gain:e}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_sample_catches_a_plane_shifted_up_a_little() {
        // The dense-sample check above fails for a plane a little too high: the proven
        // plane touches f within the branch and bound's tolerance (0.2 % of D's largest
        // value on the cell), so a shift of 1 % of that value breaks it.
        for h in [10.0, 1.5] {
            let m = radar(h, 0.5);
            let cell = CELLS[1];
            let mut p = optimistic(&m, cell.0, cell.1, 0.0).unwrap();
            let (worst, _) = worst_excess(&m, &p, cell, 7);
            assert!(worst <= 0.0);
            let sample = CellSample::new(&m, cell.0, cell.1, &slope_sampling());
            p.e += 0.01 * scale_of(&sample.envelope(f64::min, f64::INFINITY));
            let (worst, _) = worst_excess(&m, &p, cell, 7);
            assert!(worst > 0.0, "h = {h}: {worst}");
        }
    }

    #[test]
    fn the_box_bound_holds_on_random_sub_boxes() {
        let mut state = 0x1234_5678_9abc_def1;
        for h in [0.3, 1.5, 10.0] {
            for ratio in [0.4, 1.0, 2.0] {
                let m = radar(h, ratio);
                for _ in 0..300 {
                    let x0 = -2.0 + 4.0 * uniform(&mut state);
                    let y0 = -2.0 + 4.0 * uniform(&mut state);
                    let (w, l) = (0.5 * uniform(&mut state), 0.5 * uniform(&mut state));
                    let th0 = TAU * uniform(&mut state) - PI;
                    let tw = 2.0 * uniform(&mut state);
                    let lb = detection_lower_bound(
                        &m,
                        [x0, x0 + w],
                        [y0, y0 + l],
                        Headings::Within([th0, th0 + tw]),
                    );
                    let rest =
                        detection_lower_bound(&m, [x0, x0 + w], [y0, y0 + l], Headings::Rest);
                    for _ in 0..200 {
                        let x = x0 + w * uniform(&mut state);
                        let y = y0 + l * uniform(&mut state);
                        let th = th0 + tw * uniform(&mut state);
                        let d = m.d(x, y, th.cos(), th.sin());
                        assert!(lb <= d, "h {h} k {ratio}: {lb:e} > {d:e}");
                        assert!(rest <= m.d(x, y, 0.0, 0.0));
                    }
                }
            }
        }
    }

    fn probability(sig: Signature) -> super::super::RiskFunction {
        super::super::RiskFunction::Probability(ProbabilityModel {
            radars: vec![ProbabilityRadar {
                x_km: 0.3,
                y_km: -0.2,
                h_km: 1.5,
                pd: PdModel::RadarEquation(RadarEquation::from_db(13.0, 10.0, 1.0, 1e-6)),
            }],
            signature: sig,
            dt_s: 20.0,
            terrain: None,
        })
    }

    #[test]
    fn the_rate_of_a_radar_equation_has_a_proven_lower_plane() {
        let m = probability(Signature::Ellipsoid {
            broadside_m2: 1.0,
            axis_ratio: 0.5,
        });
        assert!(provable(&m));
        for (c, &cell) in CELLS.iter().enumerate() {
            let p = optimistic(&m, cell.0, cell.1, 0.0).unwrap();
            let (worst, _) = worst_excess(&m, &p, cell, 99 + c as u64);
            assert!(worst <= 0.0, "cell {cell:?}: {worst:e}");
        }
    }

    #[test]
    fn sector_offsets_stay_below_d_in_their_cones() {
        let m = radar(1.5, 0.5);
        for k_total in [2, 3, 8] {
            let mut cells: Vec<Cell> = CELLS
                .iter()
                .map(|&(x, y)| Cell {
                    x_km: x,
                    y_km: y,
                    plane: optimistic(&m, x, y, 0.0).unwrap(),
                })
                .collect();
            let h = sector_offsets(&m, &mut cells, k_total, 0.04, 0.0).unwrap();
            let mut state = 42;
            for (i, cell) in cells.iter().enumerate() {
                assert!(h.offsets[i].iter().all(|&o| o >= 0.0));
                for n in 0..20_000 {
                    let x = cell.x_km[0] + (cell.x_km[1] - cell.x_km[0]) * uniform(&mut state);
                    let y = cell.y_km[0] + (cell.y_km[1] - cell.y_km[0]) * uniform(&mut state);
                    let th = TAU * uniform(&mut state);
                    let speed = if n % 40 == 0 {
                        0.0
                    } else {
                        0.045 * uniform(&mut state)
                    };
                    let (vx, vy) = (speed * th.cos(), speed * th.sin());
                    let d = m.d(x, y, vx, vy);
                    // Every choice the MILP may make for v, not only the cheapest.
                    let base = cell.plane.eval(x, y, vx, vy);
                    for k in (0..k_total).filter(|&k| h.moves_in(k, vx, vy)) {
                        assert!(
                            base + h.offsets[i][k] <= d,
                            "K {k_total} cell {i} sector {k}"
                        );
                    }
                    if h.at_rest(vx, vy) {
                        assert!(
                            base + h.rest_offsets[i] <= d,
                            "K {k_total} cell {i} at rest"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn tables_have_no_proven_bound() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/tables/rcs-example.csv"
        ))
        .unwrap();
        let rcs = super::super::table::RcsTable::parse(&text).unwrap();
        let m = probability(Signature::Table(std::sync::Arc::new(rcs)));
        assert!(!provable(&m));
        assert!(optimistic(&m, [0.0, 1.0], [0.0, 1.0], 0.0).is_none());
        let m = probability(Signature::Ellipsoid {
            broadside_m2: 1.0,
            axis_ratio: 0.5,
        });
        assert!(provable(&m));
    }

    #[test]
    fn the_region_floor_keeps_every_plane_below_d_and_costs_at_most_its_tolerance() {
        let m = radar(1.5, 0.5);
        let floor = REGION_REL_TOL * region_scale(&m, [-6.0, 6.0], [-6.0, 6.0]);
        assert!(floor > 0.0);
        for (c, &cell) in CELLS.iter().enumerate() {
            let tight = optimistic(&m, cell.0, cell.1, 0.0).unwrap();
            let loose = optimistic(&m, cell.0, cell.1, floor).unwrap();
            let (worst, _) = worst_excess(&m, &loose, cell, 0xf100 + c as u64);
            assert!(worst <= 0.0, "cell {cell:?}: plane above D by {worst:e}");
            // The same slopes; each proof stops within its tolerance of the true least
            // excess, from below, so the constants differ by at most the larger tolerance.
            assert_eq!(tight.a.to_bits(), loose.a.to_bits());
            assert_eq!(tight.b.to_bits(), loose.b.to_bits());
            let tol = (REL_TOL * region_scale(&m, cell.0, cell.1)).max(floor);
            assert!(
                (tight.e - loose.e).abs() <= tol,
                "cell {cell:?}: constants {} and {} differ by more than {tol:e}",
                tight.e,
                loose.e
            );
        }
    }
}
