//! The conservative fit (`risk.fit = "conservative"`): per cell a plane that lies on or above
//! the exact risk function f at every position of the (closed) cell and every feasible
//! velocity, so that the linearised exposure and any budget on it are upper bounds on the truth.
//!
//! # Construction
//!
//! The risk functions here ([`super::RiskModel`]: D, or g/Δt with P_D models) depend on the
//! velocity through its direction only, and the speed polygon holds every direction at every
//! speed down to zero. A plane a·x + b·y + c·vx + d·vy + e lies above f for all those
//! velocities only if its velocity-free part a·x + b·y + e does (let |v| → 0 along each
//! heading), so the conservative plane has c = d = 0 and must dominate the **worst-heading
//! envelope** h(x, y) = max_θ f(x, y, θ) (including |v| = 0) over the cell:
//!
//! 1. sample f on an n × n grid of the cell's positions (edges included) × K headings (and
//!    |v| = 0); h_ij = the largest value at each grid position;
//! 2. least squares of h on (x, y, 1) over the grid (the grid is symmetric about the cell's
//!    centre, so the normal equations are diagonal);
//! 3. shift e up by the largest under-estimate max_ij (h_ij − P(x_i, y_j)) **plus a bound
//!    between samples**: every position lies within Δx/2, Δy/2 of a grid position and every
//!    heading within Δθ/2 of a sampled one, so
//!    f(p, θ) − P(p) ≤ max_ij (h_ij − P_ij) + s·(L_x Δx/2 + L_y Δy/2 + L_θ Δθ/2) + |a| Δx/2 + |b| Δy/2,
//!    with L_x, L_y, L_θ the largest slopes of f between neighbouring samples and s = 2 a
//!    safety factor on those estimated slopes.
//!
//! **With terrain** ([`crate::terrain`]) the masked risk is discontinuous at the shadows'
//! edges and no slope bound holds between samples; the plane is then fitted to
//! [`super::RiskModel::upper_proxy`], the unmasked risk with each radar at the least height
//! above its antenna over the cell, which lies above the masked risk at every position and
//! heading of the cell (masking only removes risk, and the worst heading's risk falls with
//! height). The masking is then not used by this fit: valid, and pessimistic in shadows.
//!
//! The bound is exact for functions whose slope between neighbouring samples never exceeds
//! twice the largest slope seen on the sample; D and g are smooth at the scale of the default
//! sample (17 × 17 positions per cell, 144 headings), and the tests check the guarantee on
//! dense random samples. What it costs: the plane follows the worst heading, so where the
//! aspect matters (low altitude, far from a radar) it over-estimates nose-on flight by up to
//! 1/(b/a) − 1.

use super::fit::Plane;
use super::probability::RiskModel;

/// The sample a conservative plane is built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    /// Positions per axis of the cell (edges included), ≥ 2.
    pub per_axis: usize,
    /// Headings, evenly spaced over 360°, ≥ 4.
    pub headings: usize,
    /// Factor on the slopes estimated between samples.
    pub safety: f64,
}

impl Default for Sampling {
    fn default() -> Self {
        Sampling {
            per_axis: 17,
            headings: 144,
            safety: 2.0,
        }
    }
}

/// A risk function sampled on one cell: n × n positions (edges included) × K headings and
/// |v| = 0; shared by the conservative and the optimistic fits.
pub(crate) struct CellSample {
    /// Positions per axis.
    pub n: usize,
    /// Headings.
    pub k: usize,
    /// Position spacing along x, km.
    pub dx: f64,
    /// Position spacing along y, km.
    pub dy: f64,
    /// Heading spacing, radians.
    pub dth: f64,
    x0: f64,
    y0: f64,
    /// The cell's centre, km.
    centre: (f64, f64),
    /// f[(i·n + j)·(k+1) + h]: heading h < k, and h = k for |v| = 0.
    values: Vec<f64>,
}

impl CellSample {
    /// Samples f on the cell x_km × y_km.
    pub fn new<M: RiskModel + ?Sized>(
        model: &M,
        x_km: [f64; 2],
        y_km: [f64; 2],
        sampling: &Sampling,
    ) -> CellSample {
        let n = sampling.per_axis.max(2);
        let k = sampling.headings.max(4);
        let dx = (x_km[1] - x_km[0]) / (n - 1) as f64;
        let dy = (y_km[1] - y_km[0]) / (n - 1) as f64;
        let dth = std::f64::consts::TAU / k as f64;
        let dirs: Vec<(f64, f64)> = (0..k)
            .map(|j| {
                let th = dth * j as f64;
                (th.cos(), th.sin())
            })
            .collect();
        let mut values = vec![0.0; n * n * (k + 1)];
        for i in 0..n {
            for j in 0..n {
                let (x, y) = (x_km[0] + dx * i as f64, y_km[0] + dy * j as f64);
                let base = (i * n + j) * (k + 1);
                for (h, &(c, s)) in dirs.iter().enumerate() {
                    values[base + h] = model.value(x, y, c, s);
                }
                values[base + k] = model.value(x, y, 0.0, 0.0);
            }
        }
        CellSample {
            n,
            k,
            dx,
            dy,
            dth,
            x0: x_km[0],
            y0: y_km[0],
            centre: ((x_km[0] + x_km[1]) / 2.0, (y_km[0] + y_km[1]) / 2.0),
            values,
        }
    }

    /// The value at position (i, j) and heading h (h = k: at rest).
    pub fn at(&self, i: usize, j: usize, h: usize) -> f64 {
        self.values[(i * self.n + j) * (self.k + 1) + h]
    }

    /// The cell's centre in km.
    pub fn centre(&self) -> (f64, f64) {
        self.centre
    }

    /// Position (i, j) in km.
    pub fn pos(&self, i: usize, j: usize) -> (f64, f64) {
        (self.x0 + self.dx * i as f64, self.y0 + self.dy * j as f64)
    }

    /// Per position (i·n + j), the values over headings (and at rest) folded by `pick`
    /// (`f64::max`: the worst heading; `f64::min`: the best one).
    pub fn envelope(&self, pick: fn(f64, f64) -> f64, start: f64) -> Vec<f64> {
        let k = self.k;
        (0..self.n * self.n)
            .map(|ij| {
                self.values[ij * (k + 1)..(ij + 1) * (k + 1)]
                    .iter()
                    .copied()
                    .fold(start, pick)
            })
            .collect()
    }

    /// Least squares of a per-position envelope on (x − xc, y − yc, 1), velocity-free (the
    /// grid is symmetric about the cell's centre, so the normal equations are diagonal).
    pub fn least_squares(&self, envelope: &[f64]) -> Plane {
        let n = self.n;
        let (xc, yc) = self.centre;
        let (mut sxx, mut syy, mut sxh, mut syh, mut sh) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            for j in 0..n {
                let (x, y) = self.pos(i, j);
                let hv = envelope[i * n + j];
                let (u, w) = (x - xc, y - yc);
                sxx += u * u;
                syy += w * w;
                sxh += u * hv;
                syh += w * hv;
                sh += hv;
            }
        }
        let a = if sxx > 0.0 { sxh / sxx } else { 0.0 };
        let b = if syy > 0.0 { syh / syy } else { 0.0 };
        let mean = sh / (n * n) as f64;
        Plane {
            a,
            b,
            c: 0.0,
            d: 0.0,
            e: mean - a * xc - b * yc,
        }
    }
}

/// The conservative plane of one cell (module docs).
pub fn conservative<M: RiskModel + ?Sized>(
    model: &M,
    x_km: [f64; 2],
    y_km: [f64; 2],
    sampling: &Sampling,
) -> Plane {
    // A masked risk jumps at shadow edges, where no bound between samples holds: the plane
    // is fitted to a smooth model above it instead (terrain: the unmasked risk at the cell's
    // least height above each antenna; docs/terrain.md).
    if let Some(proxy) = model.upper_proxy(x_km, y_km) {
        return conservative(&proxy, x_km, y_km, sampling);
    }
    let sample = CellSample::new(model, x_km, y_km, sampling);
    let (n, k, dx, dy, dth) = (sample.n, sample.k, sample.dx, sample.dy, sample.dth);
    let at = |i: usize, j: usize, h: usize| sample.at(i, j, h);
    let envelope = sample.envelope(f64::max, f64::NEG_INFINITY);
    // Slopes between neighbouring samples.
    let (mut lx, mut ly, mut lth): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for i in 0..n {
        for j in 0..n {
            for h in 0..=k {
                let v = at(i, j, h);
                if i + 1 < n && dx > 0.0 {
                    lx = lx.max((at(i + 1, j, h) - v).abs() / dx);
                }
                if j + 1 < n && dy > 0.0 {
                    ly = ly.max((at(i, j + 1, h) - v).abs() / dy);
                }
                if h < k {
                    lth = lth.max((at(i, j, (h + 1) % k) - v).abs() / dth);
                }
            }
        }
    }
    let mut plane = sample.least_squares(&envelope);
    let (a, b) = (plane.a, plane.b);
    let worst = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| {
            let (x, y) = sample.pos(i, j);
            envelope[i * n + j] - plane.eval(x, y, 0.0, 0.0)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let between = sampling.safety * (lx * dx / 2.0 + ly * dy / 2.0 + lth * dth / 2.0)
        + a.abs() * dx / 2.0
        + b.abs() * dy / 2.0;
    plane.e += worst + between;
    plane
}

#[cfg(test)]
mod tests {
    use super::super::detection::{DetectionModel, RadarSite};
    use super::*;

    fn radar(h: f64) -> DetectionModel {
        DetectionModel {
            radars: vec![RadarSite {
                x_km: 0.3,
                y_km: -0.2,
                h_km: h,
                sigma: 1.0,
            }],
            axis_ratio: 0.5,
            terrain: None,
        }
    }

    /// A deterministic pseudo-random sequence in [0, 1) (xorshift), so the test needs no
    /// dependency and is the same on every run.
    fn uniform(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn never_below_d_on_a_dense_random_sample() {
        let mut state = 0x9e37_79b9_7f4a_7c15;
        for h in [0.5, 1.0, 2.0, 10.0] {
            let m = radar(h);
            for cell in [
                ([-0.5, 1.0], [-1.0, 0.5]),
                ([1.5, 3.0], [0.0, 1.5]),
                ([-6.0, -4.5], [4.5, 6.0]),
            ] {
                let p = conservative(&m, cell.0, cell.1, &Sampling::default());
                assert!(p.c.abs() < f64::MIN_POSITIVE && p.d.abs() < f64::MIN_POSITIVE);
                let mut tightest = f64::INFINITY;
                for _ in 0..20_000 {
                    let x = cell.0[0] + (cell.0[1] - cell.0[0]) * uniform(&mut state);
                    let y = cell.1[0] + (cell.1[1] - cell.1[0]) * uniform(&mut state);
                    let th = std::f64::consts::TAU * uniform(&mut state);
                    let speed = 0.05 * uniform(&mut state);
                    let (vx, vy) = (speed * th.cos(), speed * th.sin());
                    let d = m.d(x, y, vx, vy);
                    let dl = p.eval(x, y, vx, vy);
                    assert!(
                        dl >= d,
                        "h = {h}, cell {cell:?}: D_L {dl:e} < D {d:e} at ({x}, {y}, {th})"
                    );
                    tightest = tightest.min(dl / d - 1.0);
                }
                // Not absurdly loose either: somewhere the plane is within 60 % of D.
                assert!(tightest < 0.6, "h = {h}, cell {cell:?}: {tightest}");
            }
        }
    }

    #[test]
    fn a_plane_is_its_own_conservative_fit_up_to_the_slack() {
        struct Flat;
        impl RiskModel for Flat {
            fn value(&self, x: f64, y: f64, _: f64, _: f64) -> f64 {
                2.0 * x - y + 5.0
            }
        }
        let s = Sampling::default();
        let p = conservative(&Flat, [0.0, 1.6], [0.0, 1.6], &s);
        assert!((p.a - 2.0).abs() < 1e-12 && (p.b + 1.0).abs() < 1e-12);
        // Slack: safety·(2·0.05 + 1·0.05) + (2·0.05 + 1·0.05) = 0.45 for Δ = 0.1 km.
        assert!((p.e - 5.45).abs() < 1e-9, "{}", p.e);
    }
}
