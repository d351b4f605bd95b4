//! Detection risk: the exact function D ([`detection`]), probability-of-detection models
//! ([`radar_equation`], [`table`], combined in [`probability`]), and the piecewise-linear
//! approximation of any [`RiskModel`] over a grid of cells ([`fit`], [`conservative`],
//! [`RiskTable`]).

pub mod conservative;
pub mod detection;
pub mod fit;
pub mod heading;
pub mod masked;
pub mod optimistic;
pub mod probability;
pub mod radar_equation;
pub mod radial;
pub mod table;

pub use detection::{DetectionModel, RadarSite};
pub use fit::Plane;
pub use probability::{RiskFunction, RiskModel};

/// The names and units of what a scenario's risk model plans with, for every label that
/// shows it (summaries, plots): the ellipsoid's detection function D, whose exposure Σ D·Δt
/// is in D·s, or, with P_D models, the rate g/Δt with g = −ln(1 − p) per step, whose
/// exposure Σ g_t is dimensionless.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RiskQuantity {
    /// The rate's symbol: "D" or "g/Δt".
    pub symbol: &'static str,
    /// Its fitted planes' symbol: "D_L" or "g_L/Δt".
    pub fitted: &'static str,
    /// The exposure's unit after a number (" D·s"), empty where dimensionless.
    pub exposure_unit: &'static str,
    /// The exposure's unit for an axis label ("D·s", or "dimensionless").
    pub exposure_axis: &'static str,
}

impl RiskQuantity {
    /// The quantity of `s`: g/Δt when its radars have P_D models, else D.
    pub fn of(s: &Scenario) -> RiskQuantity {
        if s.detection.has_probability() {
            RiskQuantity {
                symbol: "g/Δt",
                fitted: "g_L/Δt",
                exposure_unit: "",
                exposure_axis: "Σ g_t, dimensionless",
            }
        } else {
            RiskQuantity {
                symbol: "D",
                fitted: "D_L",
                exposure_unit: " D·s",
                exposure_axis: "D·s",
            }
        }
    }
}

use crate::scenario::{CapOn, FitKind, Scenario};
use rayon::prelude::*;

/// True when the scenario's cap must be enforced on planes of its own
/// ([`RiskTable::guaranteed`]): it states a cap (`exposure_budget` or
/// `detection_probability_max`), `objective.cap_on = "guaranteed"`, and its fit is not the
/// conservative one (which never under-rates the risk, so its planes serve the cap too) — or
/// it is, but with heading sectors, whose fit folds the least sector constant into the plane
/// and may so lower it (`--fit conservative` on a scenario with `risk.heading_sectors`).
pub fn needs_guaranteed_planes(s: &Scenario) -> bool {
    probability::effective_exposure_budget(s).is_some()
        && s.objective.cap_on == CapOn::Guaranteed
        && (s.risk.fit != FitKind::Conservative || s.risk.heading_sectors.is_some())
}

/// Why an optimistic table cannot be built: validation refuses such scenarios when they are
/// read (`risk.fit = "optimistic"` with tabulated RCS or P_D).
const NOT_PROVABLE: &str = "the optimistic fit needs a risk function with a proven lower bound (no tables); \
     scenario validation refuses the others";

/// One cell of the risk grid and its plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// [x_lo, x_hi] in km.
    pub x_km: [f64; 2],
    /// [y_lo, y_hi] in km.
    pub y_km: [f64; 2],
    /// The fitted plane.
    pub plane: Plane,
}

impl Cell {
    /// True when (x, y) lies in the closed cell, with `slack_km` to spare.
    pub fn contains(&self, x_km: f64, y_km: f64, slack_km: f64) -> bool {
        x_km >= self.x_km[0] - slack_km
            && x_km <= self.x_km[1] + slack_km
            && y_km >= self.y_km[0] - slack_km
            && y_km <= self.y_km[1] + slack_km
    }
}

/// Cell i's list of planes in a per-cell table of them (empty where there is none).
fn listed(per_cell: &Option<Vec<Vec<Plane>>>, i: usize) -> &[Plane] {
    per_cell.as_ref().map_or(&[][..], |l| &l[i][..])
}

/// The grid of cells and planes; cell i = ix + nx·iy (x cells first).
#[derive(Debug, Clone, PartialEq)]
pub struct RiskTable {
    /// x breakpoints in km.
    pub x_breaks_km: Vec<f64>,
    /// y breakpoints in km.
    pub y_breaks_km: Vec<f64>,
    /// The cells, x index fastest.
    pub cells: Vec<Cell>,
    /// Heading sectors (`risk.heading_sectors`), where the scenario asks for them.
    pub heading: Option<heading::HeadingOffsets>,
    /// Per cell, the conservative plane ([`conservative`]: never below the exact risk at any
    /// position of the cell, heading or speed) the cap is enforced on, where the scenario
    /// states a cap with `objective.cap_on = "guaranteed"` and its own fit may under-rate
    /// the risk; `None` otherwise (no cap, `cap_on = "fit"`, or the fit is already
    /// conservative, when the cells' own planes serve both).
    pub guaranteed: Option<Vec<Plane>>,
    /// Per cell, extra planes on or below the exact risk ([`optimistic::extra_planes`]), where
    /// the fit is the optimistic one without heading sectors: the MILP's exposure is at least
    /// each of them too (rows, no binaries), so D_L is the largest of the cell's planes.
    pub lower_planes: Option<Vec<Vec<Plane>>>,
    /// Per cell, heading cuts ([`optimistic::heading_cut`]): planes with velocity terms on or
    /// below the exact risk over the cell and every velocity the vehicle can fly, added by the
    /// certificate where its lower-bound trajectories flew across the radial direction. The
    /// MILP's exposure is at least each of them (one row per slot, [`RiskTable::extra_rows`]).
    /// `None` (or empty lists) otherwise.
    pub heading_cuts: Option<Vec<Vec<Plane>>>,
    /// With `vehicle.altitude_mode = "layers"`: per altitude layer, the table fitted to the
    /// masked risk at that layer's altitude (same cells; `Scenario::at_layer`). The cells'
    /// own planes are then those of the lowest layer, and [`RiskTable::min_over`] and
    /// [`RiskTable::max_over`] bound every layer's. `None` otherwise.
    pub layers: Option<Vec<RiskTable>>,
    /// The radial lower bound round the scenario's one radar (`risk.radial_wedges`,
    /// [`radial`]): the MILP's exposure is at least it too, so D_L is the larger of the
    /// cell's planes and it. `None` otherwise.
    pub radial: Option<radial::RadialBound>,
    /// The exact risk function, where the grid-path floors ([`crate::analysis`]) may charge
    /// each grid cell its proven least value (any heading, at rest included) when that lies
    /// above the planes' least value there: set by the certificate's rounds
    /// ([`crate::plan::PlanOptions::exact_floors`]), whose MILP must only be a relaxation of
    /// the exact problem, not of its own planes. `None` otherwise.
    pub floor_risk: Option<RiskFunction>,
    /// Planes on or below [`RiskTable::floor_risk`] over the target box and every velocity the
    /// vehicle can fly ([`optimistic::box_planes`]), which the arrival step's exposure of a
    /// fixed-arrival model must also meet: set with `floor_risk`, empty otherwise.
    pub arrival_planes: Vec<Plane>,
    /// Per waypoint, planes on or below [`RiskTable::floor_risk`] over its visit box and
    /// every velocity ([`optimistic::box_planes`]), which the exposure of the step that visits
    /// it must also meet: set with `floor_risk`, empty otherwise.
    pub waypoint_planes: Vec<Vec<Plane>>,
}

impl RiskTable {
    /// Fits every cell of a (validated) scenario with the scenario's fit.
    pub fn from_scenario<M: RiskModel + Sync + ?Sized>(s: &Scenario, model: &M) -> RiskTable {
        RiskTable::from_scenario_reusing(s, model, None)
    }

    /// As [`RiskTable::from_scenario`], taking the planes of every cell whose box is exactly
    /// one of `earlier`'s cells — a table fitted with the same fit on the same risk function,
    /// e.g. the previous certificate round's (its unsplit cells) — instead of proving them
    /// again. Only the optimistic fit without heading sectors reuses (its proofs are the
    /// costly fit; sector offsets are folded into the planes, so those are refitted).
    pub fn from_scenario_reusing<M: RiskModel + Sync + ?Sized>(
        s: &Scenario,
        model: &M,
        earlier: Option<&RiskTable>,
    ) -> RiskTable {
        let reusable = s.risk.fit == FitKind::Optimistic && s.risk.heading_sectors.is_none();
        let earlier = earlier.filter(|_| reusable);
        let key = |x: [f64; 2], y: [f64; 2]| [x[0], x[1], y[0], y[1]].map(f64::to_bits);
        let known: std::collections::HashMap<[u64; 4], usize> =
            earlier.map_or_else(Default::default, |t| {
                t.cells
                    .iter()
                    .enumerate()
                    .map(|(i, c)| (key(c.x_km, c.y_km), i))
                    .collect()
            });
        let earlier_cell = |x: [f64; 2], y: [f64; 2]| {
            let i = *known.get(&key(x, y))?;
            earlier.map(|t| (t, i))
        };
        let v_max = s.vehicle.v_max_kms();
        let five_point_speed = s
            .risk
            .five_point_speed_kmh
            .map_or(v_max, |kmh| kmh / 3600.0);
        let points = s.risk.five_points.unwrap_or(fit::FIVE_POINTS);
        let (xs, ys) = (s.x_breaks_km(), s.y_breaks_km());
        // The proofs' tolerance floor, from the whole risk box (the same for every grid).
        let floor_tol = if s.risk.fit == FitKind::Optimistic {
            let (bx, by) = ([xs[0], xs[xs.len() - 1]], [ys[0], ys[ys.len() - 1]]);
            optimistic::REGION_REL_TOL * optimistic::region_scale(model, bx, by)
        } else {
            0.0
        };
        // With terrain the optimistic planes are fitted to each cell's lower proxy
        // (`masked`: the masked risk has no proven bound of its own), proven once per cell.
        let proxies: std::collections::HashMap<[u64; 4], masked::LowerProxy> =
            if s.risk.fit == FitKind::Optimistic && s.terrain.is_some() {
                ys.windows(2)
                    .flat_map(|y| xs.windows(2).map(move |x| ([x[0], x[1]], [y[0], y[1]])))
                    .filter(|&(x, y)| earlier_cell(x, y).is_none())
                    .collect::<Vec<_>>()
                    .par_iter()
                    .filter_map(|&(x, y)| Some((key(x, y), model.lower_proxy(x, y)?)))
                    .collect()
            } else {
                Default::default()
            };
        let optimistic_plane = |x: [f64; 2], y: [f64; 2]| match proxies.get(&key(x, y)) {
            Some(p) => optimistic::optimistic(p, x, y, floor_tol),
            None => optimistic::optimistic(model, x, y, floor_tol),
        };
        let extra = |x: [f64; 2], y: [f64; 2], plane: &Plane| match proxies.get(&key(x, y)) {
            Some(p) => optimistic::extra_planes(p, x, y, plane, floor_tol),
            None => optimistic::extra_planes(model, x, y, plane, floor_tol),
        };
        let fit = |x: [f64; 2], y: [f64; 2]| match s.risk.fit {
            FitKind::LeastSquares => fit::least_squares(model, x, y, v_max),
            FitKind::FivePoint => fit::five_point(model, x, y, five_point_speed, &points),
            FitKind::Conservative => {
                conservative::conservative(model, x, y, &conservative::Sampling::default())
            }
            FitKind::Optimistic => match earlier_cell(x, y) {
                Some((t, i)) => t.cells[i].plane,
                None => optimistic_plane(x, y).expect(NOT_PROVABLE),
            },
        };
        // Cells are fitted on both cores (the optimistic proofs are the costly fit), in the
        // order RiskTable::build takes them: row by row from the south.
        let boxes: Vec<([f64; 2], [f64; 2])> = ys
            .windows(2)
            .flat_map(|y| xs.windows(2).map(move |x| ([x[0], x[1]], [y[0], y[1]])))
            .collect();
        let planes: Vec<Plane> = boxes.par_iter().map(|&(x, y)| fit(x, y)).collect();
        let mut fitted = planes.into_iter();
        let mut table = RiskTable::build(xs, ys, |_, _| {
            fitted.next().expect("one plane per cell, in build's order")
        });
        if needs_guaranteed_planes(s) {
            table.guaranteed = Some(
                table
                    .cells
                    .iter()
                    .map(|c| {
                        conservative::conservative(
                            model,
                            c.x_km,
                            c.y_km,
                            &conservative::Sampling::default(),
                        )
                    })
                    .collect(),
            );
        }
        if s.risk.fit == FitKind::Optimistic {
            // One proof per cell and plane, the bulk of the fit: both cores. With heading
            // sectors too: each extra plane is proven below f at every heading, so the model's
            // exposure, the larger of the sector's plane and every extra plane, stays a lower
            // bound (the sectors alone, on shared slopes, gave far lower bounds than these).
            table.lower_planes = Some(
                table
                    .cells
                    .par_iter()
                    .map(|c| {
                        let reused = earlier_cell(c.x_km, c.y_km)
                            .and_then(|(t, i)| Some(t.lower_planes.as_ref()?[i].clone()));
                        reused
                            .unwrap_or_else(|| extra(c.x_km, c.y_km, &c.plane).expect(NOT_PROVABLE))
                    })
                    .collect(),
            );
        }
        // Heading cuts are proven on a cell of the earlier grid and every velocity: they hold
        // on each cell inside it (refinement only adds breakpoints).
        if let Some(t) = earlier.filter(|t| t.heading_cut_slots() > 0) {
            let cuts: Vec<Vec<Plane>> = table
                .cells
                .iter()
                .map(|c| {
                    let centre = ((c.x_km[0] + c.x_km[1]) / 2.0, (c.y_km[0] + c.y_km[1]) / 2.0);
                    t.cell_at(centre.0, centre.1)
                        .filter(|&j| {
                            let o = &t.cells[j];
                            o.x_km[0] <= c.x_km[0]
                                && c.x_km[1] <= o.x_km[1]
                                && o.y_km[0] <= c.y_km[0]
                                && c.y_km[1] <= o.y_km[1]
                        })
                        .and_then(|j| Some(t.heading_cuts.as_ref()?[j].clone()))
                        .unwrap_or_default()
                })
                .collect();
            table.heading_cuts = Some(cuts);
        }
        if let Some(n) = s.layer_count() {
            // One table per layer, each on the masked risk at its own altitude.
            table.layers = Some(
                (0..n)
                    .into_par_iter()
                    .map(|k| {
                        let at = s.at_layer(k);
                        RiskTable::from_scenario(&at, &RiskFunction::from_scenario(&at))
                    })
                    .collect(),
            );
        }
        if let (Some(k), FitKind::Optimistic, None) =
            (s.risk.radial_wedges, s.risk.fit, radial::refusal(s))
        {
            let radar = &s.radars[0];
            // Same wedges, radar and risk box: the same bound (bit for bit).
            let bits = |v: [f64; 2]| v.map(f64::to_bits);
            let same_box = |t: &&RiskTable| {
                let (a, b) = (t.bounds_km(), table.bounds_km());
                bits(a.0) == bits(b.0) && bits(a.1) == bits(b.1)
            };
            let earlier_bound = earlier
                .filter(same_box)
                .and_then(|t| t.radial.clone())
                .filter(|r| r.wedges == k as usize && bits(r.radar_km) == bits(radar.position_km));
            table.radial = Some(earlier_bound.unwrap_or_else(|| {
                radial::RadialBound::fit(
                    model,
                    radar.position_km,
                    table.bounds_km(),
                    k as usize,
                    floor_tol,
                )
                .expect(NOT_PROVABLE)
            }));
        }
        if let Some(k) = s.risk.heading_sectors {
            table.heading = Some(if s.risk.fit == FitKind::Optimistic {
                optimistic::sector_offsets(model, &mut table.cells, k as usize, v_max, floor_tol)
                    .expect(NOT_PROVABLE)
            } else {
                heading::HeadingOffsets::fit(model, &mut table.cells, k as usize, v_max)
            });
        }
        table
    }

    /// D_L of cell i at a state: its plane, plus the heading sector's offset where the table
    /// has sectors (the least offset among the choices that hold v, as the MILP would choose;
    /// see [`heading`] for the choice "at rest"), and at least each of its extra lower planes
    /// ([`RiskTable::lower_planes`]) and heading cuts ([`RiskTable::heading_cuts`]).
    pub fn value(&self, i: usize, x_km: f64, y_km: f64, vx_kms: f64, vy_kms: f64) -> f64 {
        // The sector's offset lifts the cell's own plane only; the extra planes hold as they
        // are (the model's exposure rows do the same).
        let offset = self
            .heading
            .as_ref()
            .map_or(0.0, |h| h.offset(i, vx_kms, vy_kms));
        let own = self.cells[i].plane.eval(x_km, y_km, vx_kms, vy_kms) + offset;
        let radial = self.radial.as_ref().map_or(own, |r| r.value(x_km, y_km));
        self.planes_of(i).skip(1).fold(own.max(radial), |m, p| {
            m.max(p.eval(x_km, y_km, vx_kms, vy_kms))
        })
    }

    /// How many extra lower planes every cell has ([`RiskTable::lower_planes`]; each cell has
    /// the same number, a cell without its own repeating its plane).
    pub fn lower_plane_count(&self) -> usize {
        self.lower_planes
            .as_ref()
            .map_or(0, |l| l.iter().map(Vec::len).min().unwrap_or(0))
    }

    /// How many exposure rows beyond the cell's own plane the model gives each step: one per
    /// extra lower plane and one per heading-cut slot (the most cuts any cell has).
    pub fn extra_rows(&self) -> usize {
        self.lower_plane_count() + self.heading_cut_slots()
    }

    /// How many heading cuts the table has, over all cells ([`RiskTable::heading_cuts`]).
    pub fn heading_cut_count(&self) -> usize {
        self.heading_cuts
            .as_ref()
            .map_or(0, |c| c.iter().map(Vec::len).sum())
    }

    /// The most heading cuts any cell has ([`RiskTable::heading_cuts`]).
    pub fn heading_cut_slots(&self) -> usize {
        self.heading_cuts
            .as_ref()
            .map_or(0, |c| c.iter().map(Vec::len).max().unwrap_or(0))
    }

    /// Cell i's plane in extra row k (`k < extra_rows()`): its k-th extra lower plane, then its
    /// heading cuts; a cell with fewer cuts than the slots repeats its own plane (a row that
    /// adds nothing), so that every row spans all cells as the cell choice needs.
    pub fn extra_row_plane(&self, i: usize, k: usize) -> Plane {
        let lower = self.lower_plane_count();
        if k < lower {
            return self.lower_planes.as_ref().expect("counted")[i][k];
        }
        self.heading_cuts
            .as_ref()
            .and_then(|c| c[i].get(k - lower))
            .copied()
            .unwrap_or(self.cells[i].plane)
    }

    /// True when one of cell i's planes has velocity terms (the model then gives the cell's
    /// copies a velocity).
    pub fn has_velocity_terms(&self, i: usize) -> bool {
        self.planes_of(i).any(|p| p.c != 0.0 || p.d != 0.0)
    }

    /// Cell i's plane, its extra lower planes and its heading cuts, if any.
    pub fn planes_of(&self, i: usize) -> impl Iterator<Item = &Plane> {
        std::iter::once(&self.cells[i].plane)
            .chain(listed(&self.lower_planes, i))
            .chain(listed(&self.heading_cuts, i))
    }

    /// Adds a heading cut to cell i (keeping its newest [`optimistic::MAX_HEADING_CUTS`]).
    pub fn add_heading_cut(&mut self, i: usize, cut: Plane) {
        let n = self.cells.len();
        let cuts = &mut self.heading_cuts.get_or_insert_with(|| vec![Vec::new(); n])[i];
        cuts.push(cut);
        if cuts.len() > optimistic::MAX_HEADING_CUTS {
            cuts.remove(0);
        }
    }

    /// The least D_L of cell i (without sector offsets) over a box of positions and
    /// |vx|, |vy| ≤ v_bound_kms: a lower bound, the largest of its planes' minima.
    pub fn min_over(&self, i: usize, x_km: [f64; 2], y_km: [f64; 2], v_bound_kms: f64) -> f64 {
        if let Some(layers) = &self.layers {
            // The least over the layers: whichever the step flies at.
            return layers
                .iter()
                .map(|t| t.min_over(i, x_km, y_km, v_bound_kms))
                .fold(f64::INFINITY, f64::min);
        }
        let radial = self
            .radial
            .as_ref()
            .map_or(f64::NEG_INFINITY, |r| r.min_over(x_km, y_km));
        self.planes_of(i)
            .map(|p| p.min_over(x_km, y_km, v_bound_kms))
            .fold(radial, f64::max)
    }

    /// The largest D_L of cell i (without sector offsets) over such a box: the largest of its
    /// planes' maxima.
    pub fn max_over(&self, i: usize, x_km: [f64; 2], y_km: [f64; 2], v_bound_kms: f64) -> f64 {
        if let Some(layers) = &self.layers {
            return layers
                .iter()
                .map(|t| t.max_over(i, x_km, y_km, v_bound_kms))
                .fold(f64::NEG_INFINITY, f64::max);
        }
        let radial = self
            .radial
            .as_ref()
            .map_or(f64::NEG_INFINITY, |r| r.max_over(x_km, y_km));
        self.planes_of(i)
            .map(|p| p.max_over(x_km, y_km, v_bound_kms))
            .fold(radial, f64::max)
    }

    /// A table from breakpoints and a fit per cell box.
    pub fn build(
        x_breaks_km: Vec<f64>,
        y_breaks_km: Vec<f64>,
        mut fit: impl FnMut([f64; 2], [f64; 2]) -> Plane,
    ) -> RiskTable {
        let mut cells = Vec::new();
        for y in y_breaks_km.windows(2) {
            for x in x_breaks_km.windows(2) {
                let (xb, yb) = ([x[0], x[1]], [y[0], y[1]]);
                cells.push(Cell {
                    x_km: xb,
                    y_km: yb,
                    plane: fit(xb, yb),
                });
            }
        }
        RiskTable {
            x_breaks_km,
            y_breaks_km,
            cells,
            heading: None,
            guaranteed: None,
            lower_planes: None,
            heading_cuts: None,
            layers: None,
            radial: None,
            floor_risk: None,
            arrival_planes: Vec::new(),
            waypoint_planes: Vec::new(),
        }
    }

    /// Number of cells along x.
    pub fn nx(&self) -> usize {
        self.x_breaks_km.len() - 1
    }

    /// Number of cells along y.
    pub fn ny(&self) -> usize {
        self.y_breaks_km.len() - 1
    }

    /// The box [x_lo, x_hi] × [y_lo, y_hi] the cells cover.
    pub fn bounds_km(&self) -> ([f64; 2], [f64; 2]) {
        let (x, y) = (&self.x_breaks_km, &self.y_breaks_km);
        ([x[0], x[x.len() - 1]], [y[0], y[y.len() - 1]])
    }

    /// The cell that holds (x, y): the lowest index among closed cells that hold it.
    pub fn cell_at(&self, x_km: f64, y_km: f64) -> Option<usize> {
        let ix = axis_index(&self.x_breaks_km, x_km)?;
        let iy = axis_index(&self.y_breaks_km, y_km)?;
        Some(ix + self.nx() * iy)
    }

    /// The cell holding each step's position, for a trajectory that no MILP chose cells for
    /// (stitched, polished): `None` at step 0, which is not counted, and outside the cells.
    pub fn cells_along(&self, trajectory: &crate::trajectory::Trajectory) -> Vec<Option<usize>> {
        trajectory
            .states
            .iter()
            .enumerate()
            .map(|(t, st)| {
                (t > 0)
                    .then(|| self.cell_at(st.position_km[0], st.position_km[1]))
                    .flatten()
            })
            .collect()
    }

    /// D_L at a point, with the cell that holds it; `None` outside the grid.
    pub fn eval(&self, x_km: f64, y_km: f64, vx_kms: f64, vy_kms: f64) -> Option<f64> {
        self.cell_at(x_km, y_km)
            .map(|i| self.value(i, x_km, y_km, vx_kms, vy_kms))
    }

    /// Largest relative error |D_L − D| / D per cell and overall, on `per_axis`² positions
    /// per cell (edges included) × `headings` headings at speed `v_kms`.
    pub fn fit_error<M: RiskModel + ?Sized>(
        &self,
        model: &M,
        v_kms: f64,
        per_axis: usize,
        headings: usize,
    ) -> FitErrorReport {
        let per_cell: Vec<f64> = self
            .cells
            .iter()
            .enumerate()
            .map(|(index, cell)| {
                let mut worst: f64 = 0.0;
                for i in 0..per_axis {
                    for j in 0..per_axis {
                        let fx = i as f64 / (per_axis - 1).max(1) as f64;
                        let fy = j as f64 / (per_axis - 1).max(1) as f64;
                        let x = cell.x_km[0] + fx * (cell.x_km[1] - cell.x_km[0]);
                        let y = cell.y_km[0] + fy * (cell.y_km[1] - cell.y_km[0]);
                        for k in 0..headings {
                            let th = std::f64::consts::TAU * k as f64 / headings as f64;
                            let (vx, vy) = (v_kms * th.cos(), v_kms * th.sin());
                            let d = model.value(x, y, vx, vy);
                            if d > 0.0 {
                                let dl = self.value(index, x, y, vx, vy);
                                worst = worst.max((dl - d).abs() / d);
                            }
                        }
                    }
                }
                worst
            })
            .collect();
        let (worst_cell, max) =
            per_cell
                .iter()
                .copied()
                .enumerate()
                .fold(
                    (0, 0.0),
                    |best, (i, e)| if e > best.1 { (i, e) } else { best },
                );
        FitErrorReport {
            per_cell,
            max_rel_error: max,
            worst_cell,
        }
    }
}

/// Index of the interval of sorted breakpoints that holds v (closed; the lowest on a tie).
fn axis_index(breaks: &[f64], v: f64) -> Option<usize> {
    if v < breaks[0] || v > breaks[breaks.len() - 1] {
        return None;
    }
    let upper = breaks.partition_point(|&b| b < v);
    Some(upper.saturating_sub(1).min(breaks.len() - 2))
}

/// How far the planes are from D.
#[derive(Debug, Clone, PartialEq)]
pub struct FitErrorReport {
    /// Largest relative error in each cell.
    pub per_cell: Vec<f64>,
    /// Largest relative error over all cells.
    pub max_rel_error: f64,
    /// The cell where it occurs.
    pub worst_cell: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_indexed_x_first_and_closed() {
        let t = RiskTable::build(vec![0.0, 1.0, 2.0, 3.0], vec![0.0, 1.0, 2.0], |_, _| {
            Plane::default()
        });
        assert_eq!(t.cells.len(), 6);
        assert_eq!(t.cell_at(2.5, 0.5), Some(2));
        assert_eq!(t.cell_at(0.5, 1.5), Some(3));
        assert_eq!(
            t.cell_at(1.0, 1.0),
            Some(0),
            "a shared corner goes to the lowest cell"
        );
        assert_eq!(t.cell_at(3.0, 2.0), Some(5));
        assert_eq!(t.cell_at(3.0001, 1.0), None);
        let c = &t.cells[4];
        assert!((c.x_km[0] - 1.0).abs() < 1e-15 && (c.x_km[1] - 2.0).abs() < 1e-15);
        assert!((c.y_km[0] - 1.0).abs() < 1e-15 && (c.y_km[1] - 2.0).abs() < 1e-15);
    }

    #[test]
    fn paper_scenario_fit_error_is_reported_per_cell() {
        let s = Scenario::paper_fig6();
        let m = DetectionModel::from_scenario(&s);
        let t = RiskTable::from_scenario(&s, &m);
        let r = t.fit_error(&m, s.vehicle.v_max_kms(), 7, 16);
        assert_eq!(r.per_cell.len(), 64);
        // At 10 km the relative variation of D over a 1.5 km cell is a few percent, and the
        // heading-blind plane misses the ±(1 − b/a) aspect effect far from the radar.
        assert!(
            r.max_rel_error > 0.0 && r.max_rel_error < 0.5,
            "{}",
            r.max_rel_error
        );
        assert!(
            (r.per_cell[r.worst_cell] - r.max_rel_error).abs() < 1e-15,
            "worst cell carries the maximum"
        );
    }
}
