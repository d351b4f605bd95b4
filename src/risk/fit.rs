//! Plane fits of D per cell (Eqn 11): D_L = a·x + b·y + c·vx + d·vy + e, x and y in km,
//! velocity in km/s.
//!
//! - **least-squares** (canonical, docs/model.md): the cell's 3×3 points x ∈ {lo, mid, hi},
//!   y ∈ {lo, mid, hi}, each with the 8 headings 0°, 45°, …, 315° at speed v_max; 72 samples.
//!   The headings come in opposite pairs and D is even in v, so c = d = 0 (up to rounding).
//! - **five-point** (the paper's "selecting five points over the hyper-surface of D"):
//!   interpolation through [`FIVE_POINTS`], with the sample speed a parameter.

use super::probability::RiskModel;

/// One hyperplane D_L(x, y, vx, vy).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Plane {
    /// ∂D_L/∂x per km.
    pub a: f64,
    /// ∂D_L/∂y per km.
    pub b: f64,
    /// ∂D_L/∂vx per km/s.
    pub c: f64,
    /// ∂D_L/∂vy per km/s.
    pub d: f64,
    /// Constant term.
    pub e: f64,
}

impl Plane {
    /// D_L at a position (km) and velocity (km/s).
    pub fn eval(&self, x_km: f64, y_km: f64, vx_kms: f64, vy_kms: f64) -> f64 {
        self.a * x_km + self.b * y_km + self.c * vx_kms + self.d * vy_kms + self.e
    }

    /// The largest value over a box of positions and |vx|, |vy| ≤ v_bound_kms.
    pub fn max_over(&self, x_km: [f64; 2], y_km: [f64; 2], v_bound_kms: f64) -> f64 {
        let ax = (self.a * x_km[0]).max(self.a * x_km[1]);
        let by = (self.b * y_km[0]).max(self.b * y_km[1]);
        ax + by + (self.c.abs() + self.d.abs()) * v_bound_kms + self.e
    }
}

impl Plane {
    /// The smallest value over a box of positions and |vx|, |vy| ≤ v_bound_kms.
    pub fn min_over(&self, x_km: [f64; 2], y_km: [f64; 2], v_bound_kms: f64) -> f64 {
        let ax = (self.a * x_km[0]).min(self.a * x_km[1]);
        let by = (self.b * y_km[0]).min(self.b * y_km[1]);
        ax + by - (self.c.abs() + self.d.abs()) * v_bound_kms + self.e
    }
}

/// The default sample points of the five-point fit, in the cell's unit square (0 = lo,
/// 1 = hi) with a heading in degrees. This design is symmetric under the reflection
/// (x, y, vx, vy) → (y, x, −vy, −vx), so its planes have a = b and c = −d on a cell symmetric
/// about the diagonal, as the paper's do; flown at 0.75 km/h it reproduces the paper's plane
/// for cell [0, 1]² at h = 10 km within 1 % (a = b = −2.2565e-6, c = −d = −6.98e-7 per km/h,
/// e = 1.0052e-4 against −2.2468e-6, −6.911e-7, 1.00138e-4). It was the best of the 3 834
/// symmetric designs on the 3 × 3 grid × 8 headings (`benches/five_point_search.py`). A
/// scenario can give its own points (`risk.five_points`), which must be affinely independent.
pub const FIVE_POINTS: [[f64; 3]; 5] = [
    [0.5, 0.5, 135.0],
    [0.0, 0.0, 0.0],
    [0.0, 0.0, 270.0],
    [1.0, 0.5, 45.0],
    [0.5, 1.0, 225.0],
];

/// A sample of D: position (km), velocity (km/s), value.
type Sample = ([f64; 4], f64);

/// The canonical least-squares fit on one cell.
pub fn least_squares<M: RiskModel + ?Sized>(
    model: &M,
    x_km: [f64; 2],
    y_km: [f64; 2],
    v_max_kms: f64,
) -> Plane {
    let mut samples: Vec<Sample> = Vec::with_capacity(72);
    for fx in [0.0, 0.5, 1.0] {
        for fy in [0.0, 0.5, 1.0] {
            for k in 0..8 {
                let th = (45.0 * f64::from(k)).to_radians();
                let (x, y) = (lerp(x_km, fx), lerp(y_km, fy));
                let (vx, vy) = (v_max_kms * th.cos(), v_max_kms * th.sin());
                samples.push(([x, y, vx, vy], model.value(x, y, vx, vy)));
            }
        }
    }
    let mut plane = fit_samples(&samples, x_km, y_km, v_max_kms);
    // The headings come in opposite pairs and D(v) = D(−v): the velocity terms are exactly
    // zero, and what the arithmetic leaves is rounding. Zero them so that the model can drop
    // the velocity copies.
    let scale = samples.iter().map(|(_, d)| d.abs()).fold(0.0, f64::max);
    for coef in [&mut plane.c, &mut plane.d] {
        if coef.abs() * v_max_kms <= 1e-9 * scale {
            *coef = 0.0;
        }
    }
    plane
}

/// True when five sample points (unit-square position, heading in degrees) determine a plane:
/// the 5 × 5 interpolation system is regular.
pub fn five_points_are_independent(points: &[[f64; 3]; 5]) -> bool {
    let mut m = [[0.0; 5]; 5];
    for (row, &[fx, fy, deg]) in m.iter_mut().zip(points) {
        let th = f64::to_radians(deg);
        *row = [fx - 0.5, fy - 0.5, th.cos(), th.sin(), 1.0];
    }
    solve5(m, [0.0; 5]).is_some()
}

/// The five-point interpolation on one cell through `points`, flown at `speed_kms`.
pub fn five_point<M: RiskModel + ?Sized>(
    model: &M,
    x_km: [f64; 2],
    y_km: [f64; 2],
    speed_kms: f64,
    points: &[[f64; 3]; 5],
) -> Plane {
    let samples: Vec<Sample> = points
        .iter()
        .map(|&[fx, fy, deg]| {
            let th = f64::to_radians(deg);
            let (x, y) = (lerp(x_km, fx), lerp(y_km, fy));
            let (vx, vy) = (speed_kms * th.cos(), speed_kms * th.sin());
            ([x, y, vx, vy], model.value(x, y, vx, vy))
        })
        .collect();
    fit_samples(&samples, x_km, y_km, speed_kms)
}

fn lerp(r: [f64; 2], f: f64) -> f64 {
    r[0] + (r[1] - r[0]) * f
}

/// Least squares of D on (x, y, vx, vy, 1); exact interpolation when there are five samples.
/// The regressors are centred on the cell and scaled to about ±1 so that the normal
/// equations stay well conditioned whatever the units.
pub(crate) fn fit_samples(samples: &[Sample], x_km: [f64; 2], y_km: [f64; 2], speed: f64) -> Plane {
    let (xc, yc) = ((x_km[0] + x_km[1]) / 2.0, (y_km[0] + y_km[1]) / 2.0);
    let (hx, hy) = ((x_km[1] - x_km[0]) / 2.0, (y_km[1] - y_km[0]) / 2.0);
    let scale_d = samples
        .iter()
        .map(|(_, d)| d.abs())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let row = |p: &[f64; 4]| {
        [
            (p[0] - xc) / hx,
            (p[1] - yc) / hy,
            p[2] / speed,
            p[3] / speed,
            1.0,
        ]
    };
    let mut normal = [[0.0; 5]; 5];
    let mut rhs = [0.0; 5];
    for (p, d) in samples {
        let r = row(p);
        for i in 0..5 {
            rhs[i] += r[i] * d / scale_d;
            for j in 0..5 {
                normal[i][j] += r[i] * r[j];
            }
        }
    }
    let alpha = solve5(normal, rhs).expect("the sample design spans (x, y, vx, vy, 1)");
    let (a, b) = (alpha[0] * scale_d / hx, alpha[1] * scale_d / hy);
    Plane {
        a,
        b,
        c: alpha[2] * scale_d / speed,
        d: alpha[3] * scale_d / speed,
        e: alpha[4] * scale_d - a * xc - b * yc,
    }
}

/// Gaussian elimination with partial pivoting; `None` when singular.
fn solve5(mut m: [[f64; 5]; 5], mut rhs: [f64; 5]) -> Option<[f64; 5]> {
    for col in 0..5 {
        let pivot = (col..5).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[pivot][col].abs() < 1e-12 {
            return None;
        }
        m.swap(col, pivot);
        rhs.swap(col, pivot);
        for r in col + 1..5 {
            let f = m[r][col] / m[col][col];
            let pivot_row = m[col];
            for (k, value) in m[r].iter_mut().enumerate().skip(col) {
                *value -= f * pivot_row[k];
            }
            rhs[r] -= f * rhs[col];
        }
    }
    let mut x = [0.0; 5];
    for r in (0..5).rev() {
        let s: f64 = (r + 1..5).map(|k| m[r][k] * x[k]).sum();
        x[r] = (rhs[r] - s) / m[r][r];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::super::detection::{DetectionModel, RadarSite};
    use super::*;

    fn paper_radar() -> DetectionModel {
        DetectionModel {
            radars: vec![RadarSite {
                x_km: 0.0,
                y_km: 0.0,
                h_km: 10.0,
                sigma: 1.0,
            }],
            axis_ratio: 0.5,
            terrain: None,
        }
    }

    const V_MAX_KMS: f64 = 144.0 / 3600.0;

    #[test]
    fn least_squares_on_unit_cell_is_near_the_papers_plane() {
        let p = least_squares(&paper_radar(), [0.0, 1.0], [0.0, 1.0], V_MAX_KMS);
        // The paper: a = b = −2.246831e-6, e = 1.001382e-4.
        let (ratio_a, ratio_b, ratio_e) =
            (p.a / -2.246831e-6, p.b / -2.246831e-6, p.e / 1.001382e-4);
        assert!(
            (0.8..1.2).contains(&ratio_a),
            "a = {:e} (ratio {ratio_a})",
            p.a
        );
        assert!(
            (0.8..1.2).contains(&ratio_b),
            "b = {:e} (ratio {ratio_b})",
            p.b
        );
        assert!(
            (0.99..1.01).contains(&ratio_e),
            "e = {:e} (ratio {ratio_e})",
            p.e
        );
        assert!(
            (p.a - p.b).abs() < 1e-12 * p.a.abs(),
            "symmetric cell: a = b"
        );
        // D is even in v and the headings come in opposite pairs: no velocity terms.
        assert!(p.c == 0.0 && p.d == 0.0, "c = {:e}, d = {:e}", p.c, p.d);
    }

    #[test]
    fn five_point_interpolates_its_samples() {
        let m = paper_radar();
        let (xs, ys, speed) = ([0.5, 2.0], [-1.0, 0.0], V_MAX_KMS);
        let p = five_point(&m, xs, ys, speed, &FIVE_POINTS);
        for &[fx, fy, deg] in &FIVE_POINTS {
            let th = f64::to_radians(deg);
            let (x, y) = (lerp(xs, fx), lerp(ys, fy));
            let (vx, vy) = (speed * th.cos(), speed * th.sin());
            let exact = m.d(x, y, vx, vy);
            assert!((p.eval(x, y, vx, vy) - exact).abs() < 1e-9 * exact);
        }
    }

    #[test]
    fn the_default_five_points_at_three_quarters_of_a_km_per_hour_give_the_papers_plane() {
        let p = five_point(
            &paper_radar(),
            [0.0, 1.0],
            [0.0, 1.0],
            0.75 / 3600.0,
            &FIVE_POINTS,
        );
        let per_kmh = 1.0 / 3600.0;
        for (got, paper) in [
            (p.a, -2.246831e-6),
            (p.b, -2.246831e-6),
            (p.c * per_kmh, -6.910890e-7),
            (p.d * per_kmh, 6.910890e-7),
            (p.e, 1.001382e-4),
        ] {
            assert!(
                (got / paper - 1.0).abs() < 0.015,
                "{got:e} vs the paper's {paper:e}"
            );
        }
        assert!(five_points_are_independent(&FIVE_POINTS));
        let mut singular = FIVE_POINTS;
        singular[4] = singular[3];
        assert!(!five_points_are_independent(&singular));
    }

    #[test]
    fn a_plane_is_fitted_exactly() {
        // Least squares recovers a function that is itself a plane: check the algebra and
        // the back-substitution of the centring.
        let samples: Vec<Sample> = (0..20)
            .map(|i| {
                let f = f64::from(i);
                let p = [
                    3.0 + (f * 0.37).sin(),
                    -2.0 + (f * 0.71).cos(),
                    0.01 * (f * 1.3).sin(),
                    0.02 * (f * 0.4).cos(),
                ];
                (p, 2.0 * p[0] - 3.0 * p[1] + 5.0 * p[2] + 7.0 * p[3] + 11.0)
            })
            .collect();
        let pl = fit_samples(&samples, [2.0, 4.0], [-3.0, -1.0], 0.04);
        for (got, want) in [
            (pl.a, 2.0),
            (pl.b, -3.0),
            (pl.c, 5.0),
            (pl.d, 7.0),
            (pl.e, 11.0),
        ] {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
    }

    #[test]
    fn max_over_box_takes_the_worst_corner() {
        let p = Plane {
            a: -1.0,
            b: 2.0,
            c: 0.5,
            d: -0.25,
            e: 3.0,
        };
        let m = p.max_over([1.0, 2.0], [0.0, 1.0], 4.0);
        assert!((m - (-1.0 + 2.0 + 0.75 * 4.0 + 3.0)).abs() < 1e-12);
    }
}
