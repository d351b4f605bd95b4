//! Terrain (issue #15): the ground under the vehicle and between it and the radars.
//!
//! # The height model
//!
//! A DEM ([`dem::Dem`], WGS-84 longitude/latitude nodes, bilinear) is resampled once, when the
//! scenario is read, onto a regular grid of the scenario's own km frame ([`HeightGrid`]): node
//! spacing half the DEM's (in km at the `[geo]` origin), each node the DEM's bilinear height
//! at that node's latitude and longitude (`geo::LocalFrame::to_geodetic`). Every height this
//! crate uses afterwards — the vehicle's altitude, line of sight, the verifier's clearance —
//! is the bilinear height of that km grid, so the planner and the verifier see one surface.
//! [`Terrain::resample_error_m`] reports how far it lies from the DEM's own bilinear surface
//! at the km cells' centres.
//!
//! # Line of sight
//!
//! Radar i's antenna stands `mast_m` above the ground at the radar, at height Z_a above mean
//! sea level. Over an Earth of effective radius k·R (k = `terrain.refraction_k`, 4/3 by
//! default, for standard atmospheric refraction; R = 6371.0088 km) heights along the ground
//! path at distance s from the radar fall by s²/(2kR) below the radar's tangent plane. The
//! vehicle at ground distance d and height Z_v sees the antenna when
//!
//! ```text
//! g(t) = Z_a + t·(Z_v − d²/2kR − Z_a) − Z(t) + (t·d)²/2kR > 0   for every t in [0, 1],
//! ```
//!
//! Z(t) the ground height at the point a fraction t along the path. Along a straight line the
//! bilinear Z is a quadratic in t inside each grid cell, so g is a quadratic per cell; the
//! test walks every cell the path crosses and takes each quadratic's exact minimum. The radar
//! horizon is included: over flat ground the last visible distance is √(2kR·h_a) + √(2kR·h_v)
//! (tested). Slant ranges in the detection functions stay the flat ones, √(ρ² + h²).
//!
//! # Altitude
//!
//! `vehicle.altitude_mode = "fixed"`: the vehicle flies at `origin_alt_m + 1000·altitude_km`
//! above mean sea level (validation asks for `terrain.clearance_m` over the highest ground of
//! the region). `"agl"`: terrain following — at each position p the altitude is
//! `clearance_m` over the highest ground node within reach L of p, L the longest leg one step
//! can fly (|v| ≤ v_max / cos(π/N) and the acceleration term). Every leg then lies within L of
//! both its ends, and its altitude, linear between the two, clears every point of the ground
//! under it by `clearance_m`: the clearance holds along the legs, not only at the samples.
//! `"layers"`: the MILP chooses one of `altitude_layers_m` per step, one layer up or down at
//! most from one step to the next; a step in a box may use a layer only when it clears by
//! `clearance_m` the highest ground within reach L of the box ([`Terrain::layer_floor_m`]).
//! Each leg is at most L long and lies within L of both its ends, and its altitude, linear
//! between the two steps' layers, is at least the lower of the two, which clears the ground
//! within L of its own step: the clearance holds along every leg.

pub mod dem;

use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};

pub use dem::{Dem, DemError, Missing};

/// Mean Earth radius (IUGG R1), km.
pub const EARTH_RADIUS_KM: f64 = 6371.0088;

/// Most quarterings of a box in [`Terrain::box_visible`]'s proof.
pub const VISIBILITY_DEPTH: usize = 10;

/// Most sight lines one [`Terrain::box_visible`] proof draws.
pub const VISIBILITY_EVALS: usize = 20_000;

/// Largest number of nodes of the km grid a scenario may ask for.
pub const MAX_GRID_NODES: usize = 6_000_000;

/// Heights on a regular grid of the scenario's km frame, bilinear between nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightGrid {
    /// x of node column 0, km.
    pub x0_km: f64,
    /// y of node row 0, km.
    pub y0_km: f64,
    /// Node spacing along x, km.
    pub dx_km: f64,
    /// Node spacing along y, km.
    pub dy_km: f64,
    /// Node columns.
    pub nx: usize,
    /// Node rows.
    pub ny: usize,
    /// Heights above mean sea level, m, index i + nx·j.
    pub z_m: Vec<f64>,
}

impl HeightGrid {
    fn cell_of(&self, x: f64, y: f64) -> (usize, usize, f64, f64) {
        let fx = ((x - self.x0_km) / self.dx_km).clamp(0.0, (self.nx - 1) as f64);
        let fy = ((y - self.y0_km) / self.dy_km).clamp(0.0, (self.ny - 1) as f64);
        let i = (fx.floor() as usize).min(self.nx - 2);
        let j = (fy.floor() as usize).min(self.ny - 2);
        (i, j, fx - i as f64, fy - j as f64)
    }

    /// The bilinear height at (x, y) km (clamped to the grid's edge outside it).
    pub fn at(&self, x_km: f64, y_km: f64) -> f64 {
        let (i, j, tx, ty) = self.cell_of(x_km, y_km);
        let z = |a: usize, b: usize| self.z_m[a + self.nx * b];
        (1.0 - ty) * ((1.0 - tx) * z(i, j) + tx * z(i + 1, j))
            + ty * ((1.0 - tx) * z(i, j + 1) + tx * z(i + 1, j + 1))
    }

    /// Range of node indices [lo, hi] of the cells that meet [a, b] along one axis.
    fn span(a: f64, b: f64, o: f64, d: f64, n: usize) -> (usize, usize) {
        let lo = ((a - o) / d).floor().clamp(0.0, (n - 1) as f64) as usize;
        let hi = ((b - o) / d).floor().clamp(0.0, (n - 2) as f64) as usize + 1;
        (lo.min(hi), hi)
    }

    /// [min, max] of the nodes of every cell that meets the box: bounds of the bilinear
    /// surface over the box (a bilinear cell lies between its nodes).
    pub fn node_range(&self, x_km: [f64; 2], y_km: [f64; 2]) -> [f64; 2] {
        let (i0, i1) = Self::span(x_km[0], x_km[1], self.x0_km, self.dx_km, self.nx);
        let (j0, j1) = Self::span(y_km[0], y_km[1], self.y0_km, self.dy_km, self.ny);
        let mut r = [f64::INFINITY, f64::NEG_INFINITY];
        for j in j0..=j1 {
            for &z in &self.z_m[i0 + self.nx * j..=i1 + self.nx * j] {
                r = [r[0].min(z), r[1].max(z)];
            }
        }
        r
    }

    /// x of node column i, km.
    pub fn x_km(&self, i: usize) -> f64 {
        self.x0_km + self.dx_km * i as f64
    }

    /// y of node row j, km.
    pub fn y_km(&self, j: usize) -> f64 {
        self.y0_km + self.dy_km * j as f64
    }
}

/// A radar antenna on the terrain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Antenna {
    /// Ground position x, km.
    pub x_km: f64,
    /// Ground position y, km.
    pub y_km: f64,
    /// Ground height at the radar above mean sea level, m.
    pub ground_m: f64,
    /// Antenna height above mean sea level (ground + mast), m.
    pub msl_m: f64,
}

/// How the vehicle's altitude follows from its position.
#[derive(Debug, Clone, PartialEq)]
pub enum Flight {
    /// One altitude above mean sea level, m.
    Fixed {
        /// Altitude above mean sea level, m.
        msl_m: f64,
    },
    /// Terrain following: clearance over the highest node within reach (module docs).
    Agl {
        /// Clearance over the ground, m.
        clearance_m: f64,
        /// The longest leg of one step, km.
        reach_km: f64,
        /// Per node (i, j): the highest node of the block of `window` nodes from (i, j).
        block_max_m: Vec<f64>,
        /// Block size in nodes (x, y).
        window: (usize, usize),
    },
    /// Altitude layers (`altitude_mode = "layers"`): the MILP chooses one per step, so the
    /// altitude is a property of the trajectory (`Trajectory::alt_m`), not of the position.
    /// Where one altitude must stand for every layer (the plots' viewsheds, a risk function
    /// asked without a step), it is the lowest layer; [`Terrain::at_altitude`] gives the
    /// terrain flown at one layer.
    Layers {
        /// The layers, m above mean sea level, strictly increasing.
        alt_m: Vec<f64>,
        /// The longest leg of one step, km (the reach of the clearance rule).
        reach_km: f64,
    },
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// (terrain id, radar, x bits, y bits, altitude bits).
type SightKey = (u64, usize, u64, u64, u64);

thread_local! {
    /// Line-of-sight answers by position: the fits and the plots ask at one position for
    /// many headings.
    static SIGHT_MEMO: RefCell<HashMap<SightKey, bool>> = RefCell::new(HashMap::new());
}

/// The loaded terrain of a scenario.
#[derive(Debug, Clone)]
pub struct Terrain {
    /// The heights on the scenario's km grid.
    pub grid: HeightGrid,
    /// k·R, km.
    pub effective_radius_km: f64,
    /// One antenna per radar, in the scenario's order.
    pub antennas: Vec<Antenna>,
    /// The vehicle's altitude rule.
    pub flight: Flight,
    /// The clearance asked for (`terrain.clearance_m`), m.
    pub clearance_m: f64,
    /// The DEM file as read.
    pub source: String,
    /// Largest |km grid − DEM bilinear| seen at the km cells' centres, m.
    pub resample_error_m: f64,
    id: u64,
    /// With terrain following: per node, the highest node of the block of
    /// [`Terrain::inner_window`] nodes from it (built when a visibility proof first asks).
    inner_max: std::sync::Arc<std::sync::OnceLock<Vec<f64>>>,
}

impl PartialEq for Terrain {
    fn eq(&self, o: &Terrain) -> bool {
        self.grid == o.grid
            && self.effective_radius_km == o.effective_radius_km
            && self.antennas == o.antennas
            && self.flight == o.flight
            && self.clearance_m == o.clearance_m
            && self.source == o.source
    }
}

impl Terrain {
    /// A terrain from its parts; `flight` as [`Flight::Fixed`] or an `Agl` whose block
    /// maxima are computed here from `clearance_m` and `reach_km`.
    pub fn new(
        grid: HeightGrid,
        refraction_k: f64,
        antennas: Vec<Antenna>,
        flight: Flight,
        clearance_m: f64,
        source: String,
        resample_error_m: f64,
    ) -> Terrain {
        let flight = match flight {
            Flight::Agl {
                clearance_m,
                reach_km,
                ..
            } => {
                let wx = (2.0 * reach_km / grid.dx_km).ceil() as usize + 2;
                let wy = (2.0 * reach_km / grid.dy_km).ceil() as usize + 2;
                Flight::Agl {
                    clearance_m,
                    reach_km,
                    block_max_m: block_max(&grid, wx, wy),
                    window: (wx, wy),
                }
            }
            f => f,
        };
        Terrain {
            grid,
            effective_radius_km: refraction_k * EARTH_RADIUS_KM,
            antennas,
            flight,
            clearance_m,
            source,
            resample_error_m,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            inner_max: Default::default(),
        }
    }

    /// The ground height at (x, y) km, m above mean sea level.
    pub fn ground_m(&self, x_km: f64, y_km: f64) -> f64 {
        self.grid.at(x_km, y_km)
    }

    /// The vehicle's altitude above mean sea level at (x, y) km, m.
    pub fn vehicle_msl_m(&self, x_km: f64, y_km: f64) -> f64 {
        match &self.flight {
            Flight::Fixed { msl_m } => *msl_m,
            Flight::Agl {
                clearance_m,
                reach_km,
                block_max_m,
                ..
            } => {
                let g = &self.grid;
                let (i, _) = HeightGrid::span(x_km - reach_km, x_km, g.x0_km, g.dx_km, g.nx);
                let (j, _) = HeightGrid::span(y_km - reach_km, y_km, g.y0_km, g.dy_km, g.ny);
                clearance_m + block_max_m[i + g.nx * j]
            }
            Flight::Layers { alt_m, .. } => alt_m[0],
        }
    }

    /// This terrain flown at one altitude above mean sea level (a layer's risk, its fit and
    /// its exact exposure): the same ground and antennas, [`Flight::Fixed`] at `msl_m`.
    pub fn at_altitude(&self, msl_m: f64) -> Terrain {
        Terrain {
            flight: Flight::Fixed { msl_m },
            ..self.clone()
        }
    }

    /// The highest ground within `reach_km` of a box of positions, m: the highest node of
    /// every grid cell that meets the box grown by the reach (a bilinear cell lies below its
    /// highest node). A leg of at most `reach_km` from a point of the box stays under it.
    pub fn highest_within_m(&self, x_km: [f64; 2], y_km: [f64; 2], reach_km: f64) -> f64 {
        self.grid.node_range(
            [x_km[0] - reach_km, x_km[1] + reach_km],
            [y_km[0] - reach_km, y_km[1] + reach_km],
        )[1]
    }

    /// With [`Flight::Layers`]: the lowest altitude a step anywhere in the box may fly at,
    /// m — `clearance_m` over the highest ground within one step's reach of it. A layer at or
    /// above it clears, at the step and along both legs that meet it (module docs); `None`
    /// with another flight rule.
    pub fn layer_floor_m(&self, x_km: [f64; 2], y_km: [f64; 2]) -> Option<f64> {
        match &self.flight {
            Flight::Layers { reach_km, .. } => {
                Some(self.clearance_m + self.highest_within_m(x_km, y_km, *reach_km))
            }
            _ => None,
        }
    }

    /// The layers, m above mean sea level, with [`Flight::Layers`] (empty otherwise).
    pub fn layers_m(&self) -> &[f64] {
        match &self.flight {
            Flight::Layers { alt_m, .. } => alt_m,
            _ => &[],
        }
    }

    /// Bounds [lo, hi] of the vehicle's altitude over a box of positions, m.
    pub fn vehicle_msl_range_m(&self, x_km: [f64; 2], y_km: [f64; 2]) -> [f64; 2] {
        match &self.flight {
            Flight::Fixed { msl_m } => [*msl_m, *msl_m],
            Flight::Agl {
                clearance_m,
                reach_km,
                ..
            } => {
                let lo = self.grid.node_range(x_km, y_km)[0];
                let l = reach_km + self.grid.dx_km.max(self.grid.dy_km);
                let hi = self
                    .grid
                    .node_range([x_km[0] - l, x_km[1] + l], [y_km[0] - l, y_km[1] + l])[1];
                [clearance_m + lo, clearance_m + hi]
            }
            Flight::Layers { alt_m, .. } => [alt_m[0], alt_m[alt_m.len() - 1]],
        }
    }

    /// Height of the vehicle at (x, y) above radar i's antenna, km, where the antenna sees
    /// it; `None` where the ground masks it.
    pub fn sight(&self, radar: usize, x_km: f64, y_km: f64) -> Option<f64> {
        let z = self.vehicle_msl_m(x_km, y_km);
        self.visible(radar, x_km, y_km, z)
            .then(|| (z - self.antennas[radar].msl_m) / 1000.0)
    }

    /// True when radar i's antenna sees a point at (x, y) km, `z_msl_m` above mean sea level
    /// (module docs: line of sight over the km grid with the effective Earth radius).
    pub fn visible(&self, radar: usize, x_km: f64, y_km: f64, z_msl_m: f64) -> bool {
        let key = (
            self.id,
            radar,
            x_km.to_bits(),
            y_km.to_bits(),
            z_msl_m.to_bits(),
        );
        if let Some(v) = SIGHT_MEMO.with(|m| m.borrow().get(&key).copied()) {
            return v;
        }
        let v = self.line_of_sight(&self.antennas[radar], x_km, y_km, z_msl_m);
        SIGHT_MEMO.with(|m| {
            let mut m = m.borrow_mut();
            if m.len() > 500_000 {
                m.clear();
            }
            m.insert(key, v);
        });
        v
    }

    /// The least g(t) of the module docs over the path (m): > 0 when visible.
    pub fn sight_margin_m(&self, a: &Antenna, x_km: f64, y_km: f64, z_msl_m: f64) -> f64 {
        let g = &self.grid;
        let (ax, ay) = (a.x_km, a.y_km);
        let (ex, ey) = (x_km - ax, y_km - ay);
        let d = ex.hypot(ey);
        let kr2 = 2.0 * self.effective_radius_km;
        let end = z_msl_m - 1000.0 * d * d / kr2;
        let f = |t: f64| {
            let s = t * d;
            a.msl_m + t * (end - a.msl_m) - g.at(ax + t * ex, ay + t * ey) + 1000.0 * s * s / kr2
        };
        let mut ts = vec![0.0, 1.0];
        let mut crossings = |o: f64, step: f64, from: f64, delta: f64| {
            if delta.abs() < 1e-15 {
                return;
            }
            let (lo, hi) = (from.min(from + delta), from.max(from + delta));
            let k0 = ((lo - o) / step).ceil() as i64;
            let k1 = ((hi - o) / step).floor() as i64;
            for k in k0..=k1 {
                let t = (o + step * k as f64 - from) / delta;
                if t > 0.0 && t < 1.0 {
                    ts.push(t);
                }
            }
        };
        crossings(g.x0_km, g.dx_km, ax, ex);
        crossings(g.y0_km, g.dy_km, ay, ey);
        ts.sort_by(f64::total_cmp);
        let mut least = f64::INFINITY;
        let mut g0 = f(0.0);
        least = least.min(g0);
        for w in ts.windows(2) {
            let (t0, t1) = (w[0], w[1]);
            if t1 - t0 <= 0.0 {
                continue;
            }
            let gm = f(0.5 * (t0 + t1));
            let g1 = f(t1);
            // The quadratic through (0, g0), (½, gm), (1, g1) and its least value on [0, 1].
            let b = 4.0 * gm - 3.0 * g0 - g1;
            let c = 2.0 * (g1 + g0) - 4.0 * gm;
            let mut m = g0.min(g1);
            if c > 0.0 {
                let tau = -b / (2.0 * c);
                if tau > 0.0 && tau < 1.0 {
                    m = m.min(g0 + b * tau + c * tau * tau);
                }
            }
            least = least.min(m);
            g0 = g1;
        }
        least
    }

    fn line_of_sight(&self, a: &Antenna, x_km: f64, y_km: f64, z_msl_m: f64) -> bool {
        self.sight_margin_m(a, x_km, y_km, z_msl_m) > 0.0
    }

    /// True when radar i's antenna is **proven** to see every position of the closed box at
    /// every altitude the vehicle may fly there (the lower proxy of the optimistic fit,
    /// `risk::masked`). False says only that no proof was found.
    ///
    /// # The argument
    ///
    /// g(t) of the module docs grows with the vehicle's height Z_v (it enters as t·Z_v,
    /// t ≥ 0), so a point seen at a height z̃(p) ≤ Z_v(p) is seen at Z_v(p). Take z̃(p) = the
    /// fixed level (fixed, and layers at their lowest layer, which is the altitude their risk
    /// function reads), or, with terrain following, `clearance_m` + the highest ground of
    /// the square of half-side `reach_km` around p (its altitude is `clearance_m` over the
    /// highest node of a block that holds every grid cell meeting that square, and a
    /// bilinear cell lies below its highest node). At a piece's centre the margin is taken
    /// at a lower bound of z̃ (`inner_max_m`: the highest node inside the square), which
    /// only lowers it. For two positions p, q with |p − q| ≤ δ, p_t = a + t·(p − a)
    /// and every t,
    ///
    /// ```text
    /// g_p(t) = Z_a + t·(z̃(p) − Z_a) − Z(p_t) − 1000·t(1 − t)·|p − a|²/2kR,
    /// |g_p(t) − g_q(t)| ≤ t·S_v·δ + t·S·δ + 1000·t(1 − t)·2·d_max·δ/2kR ≤ t·L·δ,
    /// L = S_v + S + 1000·d_max/kR   (m per km),
    /// ```
    ///
    /// with S the largest slope of the bilinear ground over the bounding box of the antenna
    /// and the box (each cell's gradient is a convex combination of its edges' differences,
    /// so |∇Z| ≤ √(S_x² + S_y²) with S_x, S_y the largest node differences over the
    /// spacing; |p_t − q_t| = t·|p − q| and every ray from the antenna to the box stays in
    /// that bounding box), S_v with terrain following the largest slope over the box grown
    /// by the reach (the highest ground of a square moved by δ changes by at most S_v·δ)
    /// and 0 otherwise, and d_max the farthest corner's distance. Hence g_q(t) ≥ g_p(t) − t·L·δ,
    /// which is g_p(t) with Z_v lowered by L·δ: when the sight margin from p's centre with
    /// the vehicle's height lowered by L·(half the box's diagonal) is positive, every point of
    /// the box is seen. Otherwise the box is quartered (down to [`VISIBILITY_DEPTH`] levels
    /// and at most [`VISIBILITY_EVALS`] sight lines); a centre not seen at z̃ itself ends the
    /// proof (false).
    pub fn box_visible(&self, radar: usize, x_km: [f64; 2], y_km: [f64; 2]) -> bool {
        let a = &self.antennas[radar];
        let bx = [x_km[0].min(a.x_km), x_km[1].max(a.x_km)];
        let by = [y_km[0].min(a.y_km), y_km[1].max(a.y_km)];
        let slope = self.largest_slope_m_per_km(bx, by);
        let d_max = [x_km[0], x_km[1]]
            .iter()
            .flat_map(|&x| [y_km[0], y_km[1]].map(move |y| (x - a.x_km).hypot(y - a.y_km)))
            .fold(0.0, f64::max);
        // (terrain following's reach, the level or the clearance), m.
        let (follows, level_m) = match &self.flight {
            Flight::Fixed { msl_m } => (None, *msl_m),
            Flight::Agl {
                clearance_m,
                reach_km,
                ..
            } => (Some(*reach_km), *clearance_m),
            Flight::Layers { alt_m, .. } => (None, alt_m[0]),
        };
        // S_v: z̃ = clearance + the highest ground of the reach square compares two squares
        // within the box grown by the reach.
        let slope_v = follows.map_or(0.0, |r| {
            self.largest_slope_m_per_km([x_km[0] - r, x_km[1] + r], [y_km[0] - r, y_km[1] + r])
        });
        let lip = slope + slope_v + 1000.0 * d_max / self.effective_radius_km;
        let margin = |x: f64, y: f64, lowered_m: f64| {
            let z = match follows {
                Some(r) => level_m + self.inner_max_m(x, y, r),
                None => level_m,
            };
            self.sight_margin_m(a, x, y, z - lowered_m)
        };
        let mut evals = 0;
        let mut stack = vec![(x_km, y_km, 0usize)];
        while let Some((bx, by, depth)) = stack.pop() {
            let (cx, cy) = ((bx[0] + bx[1]) / 2.0, (by[0] + by[1]) / 2.0);
            let half_diag = 0.5 * (bx[1] - bx[0]).hypot(by[1] - by[0]);
            evals += 1;
            if evals > VISIBILITY_EVALS {
                return false;
            }
            // 1 mm more against round-off in the heights.
            if margin(cx, cy, lip * half_diag + 1e-3) > 0.0 {
                continue;
            }
            evals += 1;
            if depth >= VISIBILITY_DEPTH || margin(cx, cy, 0.0) <= 0.0 {
                return false;
            }
            for sx in [[bx[0], cx], [cx, bx[1]]] {
                for sy in [[by[0], cy], [cy, by[1]]] {
                    stack.push((sx, sy, depth + 1));
                }
            }
        }
        true
    }

    /// Nodes per axis of the blocks of [`Terrain::inner_max_m`]: never more than the nodes
    /// inside the reach square (at least ⌊2·reach/spacing⌋ − 1 of them).
    fn inner_window(&self, reach_km: f64) -> (usize, usize) {
        let w = |d: f64| {
            ((2.0 * reach_km / d).floor() as usize)
                .saturating_sub(1)
                .max(1)
        };
        (w(self.grid.dx_km), w(self.grid.dy_km))
    }

    /// A lower bound of the highest ground of the square of half-side `reach_km` around
    /// (x, y), m: the highest of the ground at (x, y) and of nodes inside the square (a block
    /// of [`Terrain::inner_window`] nodes from its first inside node, or all of them where
    /// fewer lie inside, at the grid's edge). Terrain following flies `clearance_m` over at
    /// least the square's highest ground ([`Terrain::box_visible`]).
    fn inner_max_m(&self, x_km: f64, y_km: f64, reach_km: f64) -> f64 {
        let g = &self.grid;
        let range = |c: f64, o: f64, d: f64, n: usize| {
            let lo = ((c - reach_km - o) / d).ceil().max(0.0);
            let hi = ((c + reach_km - o) / d).floor().min((n - 1) as f64);
            (lo as i64, hi as i64)
        };
        let (i0, i1) = range(x_km, g.x0_km, g.dx_km, g.nx);
        let (j0, j1) = range(y_km, g.y0_km, g.dy_km, g.ny);
        let mut best = g.at(x_km, y_km);
        if i0 > i1 || j0 > j1 {
            return best;
        }
        let (i0, i1, j0, j1) = (i0 as usize, i1 as usize, j0 as usize, j1 as usize);
        let (wx, wy) = self.inner_window(reach_km);
        if i1 - i0 + 1 >= wx && j1 - j0 + 1 >= wy {
            let table = self.inner_max.get_or_init(|| block_max(g, wx, wy));
            return best.max(table[i0 + g.nx * j0]);
        }
        for j in j0..=j1 {
            for &z in &g.z_m[i0 + g.nx * j..=i1 + g.nx * j] {
                best = best.max(z);
            }
        }
        best
    }

    /// √(S_x² + S_y²), S_x (S_y) the largest |node difference| along x (y) over the spacing,
    /// over the grid cells that meet the box: a bound of the bilinear ground's slope there,
    /// m per km.
    fn largest_slope_m_per_km(&self, x_km: [f64; 2], y_km: [f64; 2]) -> f64 {
        let g = &self.grid;
        let (i0, i1) = HeightGrid::span(x_km[0], x_km[1], g.x0_km, g.dx_km, g.nx);
        let (j0, j1) = HeightGrid::span(y_km[0], y_km[1], g.y0_km, g.dy_km, g.ny);
        let z = |i: usize, j: usize| g.z_m[i + g.nx * j];
        let (mut sx, mut sy) = (0.0_f64, 0.0_f64);
        for j in j0..=j1 {
            for i in i0..=i1 {
                if i < i1 {
                    sx = sx.max((z(i + 1, j) - z(i, j)).abs());
                }
                if j < j1 {
                    sy = sy.max((z(i, j + 1) - z(i, j)).abs());
                }
            }
        }
        (sx / g.dx_km).hypot(sy / g.dy_km)
    }

    /// Bounds [lo, hi] of the vehicle's height above radar i's antenna over a box, km.
    pub fn height_range_km(&self, radar: usize, x_km: [f64; 2], y_km: [f64; 2]) -> [f64; 2] {
        let [lo, hi] = self.vehicle_msl_range_m(x_km, y_km);
        let a = self.antennas[radar].msl_m;
        [(lo - a) / 1000.0, (hi - a) / 1000.0]
    }
}

/// Per node (i, j), the highest node of the block i..i+wx, j..j+wy (clamped to the grid).
fn block_max(g: &HeightGrid, wx: usize, wy: usize) -> Vec<f64> {
    let (nx, ny) = (g.nx, g.ny);
    let mut rows = vec![f64::NEG_INFINITY; nx * ny];
    for j in 0..ny {
        let row = &g.z_m[nx * j..nx * (j + 1)];
        for i in 0..nx {
            rows[i + nx * j] = row[i..(i + wx).min(nx)]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
        }
    }
    let mut out = vec![f64::NEG_INFINITY; nx * ny];
    for j in 0..ny {
        for jj in j..(j + wy).min(ny) {
            for i in 0..nx {
                let v = rows[i + nx * jj];
                if v > out[i + nx * j] {
                    out[i + nx * j] = v;
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(nx: usize, ny: usize, dx: f64, z: impl Fn(f64, f64) -> f64) -> HeightGrid {
        let mut z_m = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                z_m.push(z(dx * i as f64, dx * j as f64));
            }
        }
        HeightGrid {
            x0_km: 0.0,
            y0_km: 0.0,
            dx_km: dx,
            dy_km: dx,
            nx,
            ny,
            z_m,
        }
    }

    fn antenna(z: f64) -> Antenna {
        Antenna {
            x_km: 0.0,
            y_km: 0.0,
            ground_m: 0.0,
            msl_m: z,
        }
    }

    #[test]
    fn radar_horizon_over_flat_ground_is_the_closed_form() {
        let grid = flat(1401, 3, 0.05, |_, _| 0.0);
        let t = Terrain::new(
            grid,
            4.0 / 3.0,
            vec![antenna(10.0)],
            Flight::Fixed { msl_m: 100.0 },
            0.0,
            "flat".into(),
            0.0,
        );
        let kr = 4.0 / 3.0 * EARTH_RADIUS_KM;
        let horizon = (2.0 * kr * 0.010).sqrt() + (2.0 * kr * 0.100).sqrt();
        assert!((horizon - 54.25).abs() < 0.05, "{horizon}");
        assert!(t.sight(0, 0.995 * horizon, 0.0).is_some());
        assert!(t.sight(0, 1.005 * horizon, 0.0).is_none());
        assert!(t.sight(0, 10.0, 0.05).is_some());
        // The margin at the horizon is zero to rounding.
        let m = t.sight_margin_m(&t.antennas[0], horizon, 0.0, 100.0);
        assert!(m.abs() < 1e-6, "{m}");
    }

    #[test]
    fn a_ridge_masks_the_ground_behind_it_and_not_above_it() {
        // A ridge 300 m high along x = 5 km, 0.4 km wide at the top.
        let grid = flat(201, 41, 0.05, |x, _| {
            if (x - 5.0).abs() <= 0.2 { 300.0 } else { 0.0 }
        });
        let fixed = |z| {
            Terrain::new(
                grid.clone(),
                4.0 / 3.0,
                vec![antenna(10.0)],
                Flight::Fixed { msl_m: z },
                0.0,
                "ridge".into(),
                0.0,
            )
        };
        let low = fixed(100.0);
        assert!(low.sight(0, 4.0, 1.0).is_some());
        assert!(low.sight(0, 6.0, 1.0).is_none());
        assert!(low.sight(0, 9.5, 1.0).is_none());
        // Straight line from 10 m at x = 0 to 400 m at 8 km is at 10 + 390·4.8/8 = 244 m at
        // the ridge's near edge: still below 300 m; at 1200 m it passes over.
        assert!(fixed(400.0).sight(0, 8.0, 1.0).is_none());
        assert!(fixed(1200.0).sight(0, 8.0, 1.0).is_some());
    }

    #[test]
    fn exact_line_of_sight_agrees_with_a_dense_sample_of_the_path() {
        let grid = flat(121, 97, 0.083, |x, y| {
            300.0 + 180.0 * (1.7 * x).sin() * (0.9 * y).cos() + 90.0 * (0.5 * x + 1.3 * y).sin()
        });
        let t = Terrain::new(
            grid.clone(),
            4.0 / 3.0,
            vec![Antenna {
                x_km: 4.1,
                y_km: 3.3,
                ground_m: grid.at(4.1, 3.3),
                msl_m: grid.at(4.1, 3.3) + 15.0,
            }],
            Flight::Fixed { msl_m: 700.0 },
            0.0,
            "waves".into(),
            0.0,
        );
        let a = t.antennas[0];
        let kr2 = 2.0 * t.effective_radius_km;
        let mut state = 12345_u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut seen, mut hidden) = (0, 0);
        for _ in 0..400 {
            let (x, y) = (0.2 + 9.5 * next(), 0.2 + 7.5 * next());
            let z = grid.at(x, y) + 5.0 + 400.0 * next();
            let exact = t.sight_margin_m(&a, x, y, z);
            let (ex, ey) = (x - a.x_km, y - a.y_km);
            let d = ex.hypot(ey);
            let n = 20_000;
            let sampled = (0..=n)
                .map(|k| {
                    let f = k as f64 / n as f64;
                    a.msl_m + f * (z - 1000.0 * d * d / kr2 - a.msl_m)
                        - grid.at(a.x_km + f * ex, a.y_km + f * ey)
                        + 1000.0 * (f * d) * (f * d) / kr2
                })
                .fold(f64::INFINITY, f64::min);
            // The exact minimum is never above a sample's, and a dense sample comes close.
            assert!(exact <= sampled + 1e-9, "{exact} > {sampled}");
            assert!(sampled - exact < 0.05, "{exact} vs {sampled} at ({x}, {y})");
            if exact > 0.0 { seen += 1 } else { hidden += 1 }
        }
        assert!(seen > 50 && hidden > 50, "{seen} seen, {hidden} hidden");
    }

    #[test]
    fn a_box_proven_visible_is_seen_at_every_dense_sample() {
        let grid = flat(121, 97, 0.083, |x, y| {
            300.0 + 180.0 * (1.7 * x).sin() * (0.9 * y).cos() + 90.0 * (0.5 * x + 1.3 * y).sin()
        });
        let a = Antenna {
            x_km: 4.1,
            y_km: 3.3,
            ground_m: grid.at(4.1, 3.3),
            msl_m: grid.at(4.1, 3.3) + 15.0,
        };
        for flight in [
            Flight::Fixed { msl_m: 700.0 },
            Flight::Agl {
                clearance_m: 80.0,
                reach_km: 0.3,
                block_max_m: Vec::new(),
                window: (0, 0),
            },
        ] {
            let t = Terrain::new(
                grid.clone(),
                4.0 / 3.0,
                vec![a],
                flight,
                80.0,
                "waves".into(),
                0.0,
            );
            let (mut proven, mut refused) = (0, 0);
            for bi in 0..12 {
                for bj in 0..10 {
                    let (x, y) = (
                        [0.5 + 0.75 * bi as f64, 1.25 + 0.75 * bi as f64],
                        [0.5 + 0.7 * bj as f64, 1.2 + 0.7 * bj as f64],
                    );
                    if !t.box_visible(0, x, y) {
                        refused += 1;
                        continue;
                    }
                    proven += 1;
                    for i in 0..=20 {
                        for j in 0..=20 {
                            let px = x[0] + (x[1] - x[0]) * i as f64 / 20.0;
                            let py = y[0] + (y[1] - y[0]) * j as f64 / 20.0;
                            assert!(
                                t.sight(0, px, py).is_some(),
                                "{:?}: ({px}, {py}) in a proven box is masked",
                                t.flight
                            );
                        }
                    }
                }
            }
            assert!(
                proven > 5 && refused > 5,
                "{proven} proven, {refused} refused"
            );
        }
    }

    #[test]
    fn a_layer_floor_is_the_highest_ground_within_reach_as_terrain_following_reads_it() {
        // One rule, two readings: terrain following's altitude at a point and the layer floor
        // of that point both clear every node of the point's reach square (the floor, reading
        // whole grid cells, may take one node row more where the square's edge falls on a
        // node), and the floor of a box is at least the floor of each of its points.
        let grid = flat(101, 101, 0.1, |x, y| {
            200.0 + 90.0 * (1.3 * x).sin() * (0.7 * y).cos()
        });
        let make = |flight| {
            Terrain::new(
                grid.clone(),
                4.0 / 3.0,
                vec![antenna(10.0)],
                flight,
                50.0,
                "waves".into(),
                0.0,
            )
        };
        let agl = make(Flight::Agl {
            clearance_m: 50.0,
            reach_km: 0.7,
            block_max_m: Vec::new(),
            window: (0, 0),
        });
        let layers = make(Flight::Layers {
            alt_m: vec![300.0, 400.0],
            reach_km: 0.7,
        });
        for &(x, y) in &[(2.0, 3.0), (5.55, 1.23), (9.0, 9.0), (4.04, 7.77)] {
            let floor = layers.layer_floor_m([x, x], [y, y]).unwrap();
            let following = agl.vehicle_msl_m(x, y);
            for j in 0..grid.ny {
                for i in 0..grid.nx {
                    let (nx, ny) = (grid.x_km(i), grid.y_km(j));
                    if (nx - x).abs() <= 0.7 && (ny - y).abs() <= 0.7 {
                        let z = grid.z_m[i + grid.nx * j] + 50.0;
                        assert!(z <= floor + 1e-9, "({x}, {y}): node {z} above {floor}");
                        assert!(
                            z <= following + 1e-9,
                            "({x}, {y}): node {z} above {following}"
                        );
                    }
                }
            }
        }
        let (bx, by) = ([3.0, 4.5], [2.0, 2.6]);
        let box_floor = layers.layer_floor_m(bx, by).unwrap();
        for &(x, y) in &[(3.0, 2.0), (3.7, 2.3), (4.5, 2.6)] {
            assert!(layers.layer_floor_m([x, x], [y, y]).unwrap() <= box_floor + 1e-9);
        }
        // Without layers there is no floor, and the layers stand at the lowest where one
        // altitude must stand for all.
        assert!(agl.layer_floor_m(bx, by).is_none());
        assert!((layers.vehicle_msl_m(1.0, 1.0) - 300.0).abs() < 1e-12);
        let [lo, hi] = layers.vehicle_msl_range_m(bx, by);
        assert!((lo - 300.0).abs() < 1e-12 && (hi - 400.0).abs() < 1e-12);
        assert_eq!(
            layers.at_altitude(400.0).flight,
            Flight::Fixed { msl_m: 400.0 }
        );
    }

    #[test]
    fn agl_altitude_clears_the_highest_node_within_reach() {
        let grid = flat(101, 101, 0.1, |x, y| 10.0 * x + y);
        let t = Terrain::new(
            grid,
            4.0 / 3.0,
            vec![antenna(10.0)],
            Flight::Agl {
                clearance_m: 50.0,
                reach_km: 0.5,
                block_max_m: Vec::new(),
                window: (0, 0),
            },
            50.0,
            "slope".into(),
            0.0,
        );
        for &(x, y) in &[(2.0, 3.0), (5.55, 1.23), (9.0, 9.0)] {
            let z = t.vehicle_msl_m(x, y);
            let want = 50.0 + 10.0 * (x + 0.5_f64).min(10.0) + (y + 0.5_f64).min(10.0);
            assert!(z >= want - 1e-9, "{x} {y}: {z} < {want}");
            // `box_visible` leans on the altitude being at least clearance + the highest
            // ground of the reach square, which its lower bound never exceeds.
            assert!(z >= 50.0 + t.inner_max_m(x, y, 0.5) - 1e-9);
            assert!(t.inner_max_m(x, y, 0.5) >= t.ground_m(x, y));
            assert!(z <= want + 10.0 * 0.2 + 0.2 + 1e-9, "{x} {y}: {z} ≫ {want}");
        }
    }
}
