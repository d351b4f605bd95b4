//! Lower bounds on the exposure from the cheapest paths over a grid of the free space, and
//! the valid inequalities they give a model with a fixed arrival step.
//!
//! On the grid of [`FreeSpace`] (cells blocked where they lie inside an obstacle), give each
//! cell the cost Δt·max(0, least plane value on it at any velocity of the polygon): a
//! trajectory's e_k is at least the cost of the cell it is in at step k, and consecutive
//! samples lie in cells one hop apart — one displacement of the hop polygon, Δt times the
//! speed polygon (`analysis/hop_kernel.rs`, which also makes the programmes cheap enough for
//! about 32 cells per step length: each hop may gain up to a cell's width over the true
//! step, so fine cells are what make the bound tight). The first hop, from the start point,
//! is half of it shifted by v₀·Δt/2, and every forward step stays in the reachable set
//! ([`super::reach::Reach`]: the axes' intervals and the bands along the polygon's other
//! face normals, without which a diagonal course could start up to √2 times too fast).
//! Two dynamic programmes over the grid:
//!
//! - F_k(c): the cheapest k-step path from the start's cell to c (costs of steps 1..k);
//! - H_m(c): the cheapest m-step continuation from c into a cell meeting the target box
//!   (costs of the m steps after c).
//!
//! For arrival at t*, min over target cells of F_{t*} bounds the exposure from below
//! ([`PathBounds::by_arrival`]), and so does F_k(c) + H_{t*−k}(c) for a trajectory in c at
//! step k. With the model's cell binaries δ_{k,i} (exactly one is 1 at step k) that gives,
//! for every step k, the inequality
//!
//!   Σ_t e_t ≥ Σ_i LB_{k,i}·δ_{k,i},  LB_{k,i} = min over grid cells c meeting cell i of F_k(c) + H_{t*−k}(c),
//!
//! which every feasible point satisfies, so the optimum is unchanged; and a cell with no
//! such path (LB = ∞) cannot be used at step k, so its δ is fixed to 0. The LP relaxation
//! of the cell selection mixes cells fractionally and sees little of the exposure a route
//! must pick up on its way past the radars; these rows put that back. The grid ignores the
//! acceleration limit and the start velocity, which only makes the bounds lower.
//! `model/path_cuts.rs` adds the inequalities to a model.
//!
//! **Waypoints.** A mission with W ordered waypoints runs both programmes over W + 1 layers,
//! layer w holding the paths that have visited the first w of them: a path in a cell meeting
//! waypoint w's box at a step k ≥ 1 may move from layer w to w + 1 there (the model's visits
//! are at steps 1..t*, in order, several at one step allowed). F_k^w(c) is then the cheapest
//! k-step path into c with w waypoints visited (visits at c counted), H_m^w(c) the cheapest
//! continuation from c that visits the other W − w and arrives; the floors take layer W at the
//! target and min over w of F + H through a cell. Without the layers a route had to pay only
//! for the straight line past the radar and not for its detour to a waypoint near it
//! (`scenarios/heading-low-altitude.toml`: a root bound 62 % below the optimum).
//!
//! **Exact floors.** Where the table carries the exact risk function
//! ([`RiskTable::floor_risk`]: the certificate's optimistic rounds), a cell costs the larger of
//! that and Δt times a proven lower bound of the exact risk over the cell at every heading and
//! speed and at rest. The floors then bound the exact exposure of every exact-feasible
//! trajectory, not the planes' exposure (which may be less): what a relaxation of the exact
//! problem needs, and tighter at low altitude, where the optimistic planes lie well below the
//! risk across most of a cell. [`PathBounds::above_planes`] tells a model to let its exposure
//! columns rise to them.
//!
//! **Corridors.** A search with an incumbent wants only the points better than it: per
//! arrival t, trajectories of exposure below a cutoff. Such a trajectory is, at every step
//! k, in a cell where F_k + H_{t−k} is below that cutoff — on the benchmark scenarios
//! measured, 0.07–3.3 % of the grid's (cell, step) pairs. [`PathBounds::finer_within`] runs both
//! programmes on a grid twice as fine through those cells only (the fine cells meeting
//! them, +∞ elsewhere), so the finer floors cost about what the coarse ones did; they
//! bound every trajectory below its cutoff and say nothing of the others, which is all the
//! search's pruning and path inequalities ask. Each step's table is kept over the box of
//! its finite values only ([`StepTable`]), a few % of the grid in a corridor.

use super::free_space::{FreeSpace, span};
use super::hop_kernel::{HopKernel, box_meets_polygon, hop_set};
use super::reach::Reach;
use crate::risk::{RiskTable, optimistic};
use crate::scenario::Scenario;

/// How fine a grid the programmes may take: the work (grid cells × steps; each cell and step
/// costs two dilations by the hop set, about 4·(cells per step length) operations each) and
/// memory (cells × (steps + 1) values per table, two tables of f64) they may use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridLimits {
    work: f64,
    table: f64,
}

impl GridLimits {
    /// The bounds every search starts with: a fraction of a second on the paper scenario
    /// (16 cells per step length there).
    pub const QUICK: GridLimits = GridLimits {
        work: 3.0e6,
        table: 6.0e6,
    };
    /// The finer bounds a hard search moves to (`crate::search`): about five times the
    /// work (32 cells per step length on the paper's geometry, under a second), for bounds
    /// that gain 1–4 % on the low-altitude scenarios, where each step's model then
    /// starts that much closer to its optimum and fixes more cells to 0.
    pub const FINE: GridLimits = GridLimits {
        work: 1.5e7,
        table: 1.5e7,
    };
}

/// Largest number of grid cells per axis (the work and memory limits bind first).
const MAX_PATH_CELLS_PER_AXIS: usize = 2048;

/// The two dynamic programmes of a scenario.
#[derive(Debug, Clone)]
pub struct PathBounds {
    /// Grid cells per step length.
    cells_per_step: f64,
    /// F_k^w(c), k = 0..=T, at index w·n + c (n grid cells, one layer per waypoint count).
    forward: Vec<StepTable>,
    /// H_m^w(c), m = 0..=T, laid out as `forward`.
    to_go: Vec<StepTable>,
    /// Grid cells per layer.
    grid_cells: usize,
    /// The grid's column and row breaks (km), for a finer grid's corridor.
    x_breaks: Vec<f64>,
    y_breaks: Vec<f64>,
    /// Per risk cell, the grid cells that meet it.
    grid_cells_of: Vec<Vec<usize>>,
    /// Per arrival step, min F over the target's cells in the last layer (∞: no path).
    arrival_floor: Vec<f64>,
    /// Whether the costs took the exact risk's bound where it is higher than the planes'
    /// ([`RiskTable::floor_risk`]): the floors may then ask more of a step than its planes
    /// charge ([`PathBounds::above_planes`]).
    above_planes: bool,
}

/// The waypoint layers of the programmes: per waypoint, the grid cells meeting its box.
struct Layers {
    grid_cells: usize,
    visits: Vec<Vec<usize>>,
}

impl Layers {
    /// One layer per count of waypoints visited; none beyond the first if a waypoint's box
    /// meets no grid cell (it lies in the region, so that does not happen; ignoring the
    /// waypoints then keeps the bounds valid).
    fn of(space: &FreeSpace, s: &Scenario) -> Layers {
        // 1 mm of slack, as for the reachable boxes: the solver holds the visit rows to its
        // feasibility tolerance.
        let visits: Vec<Vec<usize>> = s
            .mission
            .waypoints
            .iter()
            .map(|wp| space.cells_meeting(wp.position_km, wp.tolerance_km + 1e-6))
            .collect();
        let visits = if visits.iter().any(Vec::is_empty) {
            Vec::new()
        } else {
            visits
        };
        Layers {
            grid_cells: space.blocked.len(),
            visits,
        }
    }

    fn count(&self) -> usize {
        self.visits.len() + 1
    }

    /// Forward: a path in a cell meeting waypoint w's box may visit it there, so layer w + 1
    /// takes layer w's value where smaller (in increasing w: several visits at one step).
    fn visit_forward(&self, values: &mut [f64]) {
        let n = self.grid_cells;
        for (w, cells) in self.visits.iter().enumerate() {
            for &c in cells {
                values[(w + 1) * n + c] = values[(w + 1) * n + c].min(values[w * n + c]);
            }
        }
    }

    /// Backward: the continuation with w visited may visit waypoint w in the cell it is
    /// in and go on as with w + 1 (in decreasing w).
    fn visit_backward(&self, values: &mut [f64]) {
        let n = self.grid_cells;
        for (w, cells) in self.visits.iter().enumerate().rev() {
            for &c in cells {
                values[w * n + c] = values[w * n + c].min(values[(w + 1) * n + c]);
            }
        }
    }
}

impl PathBounds {
    /// The bounds of a validated scenario, on a grid as fine as `limits` allow (up to 32
    /// cells per step length, coarser for long missions); `None` when even the coarsest
    /// grid would exceed them (long horizons over large regions), where the search then
    /// goes without. `reach` is the scenario's [`Reach::of`].
    pub fn of(
        s: &Scenario,
        table: &RiskTable,
        reach: &Reach,
        limits: GridLimits,
    ) -> Option<PathBounds> {
        PathBounds::resolution(s, limits).map(|per_step| {
            let space = FreeSpace::with_resolution(s, per_step, MAX_PATH_CELLS_PER_AXIS);
            PathBounds::on(space, per_step, s, table, reach, None)
        })
    }

    /// The grid cells per step length [`PathBounds::of`] takes within `limits` (`None`: even
    /// the coarsest grid exceeds them), counted without building a grid: the finer ones can
    /// be millions of cells.
    pub fn resolution(s: &Scenario, limits: GridLimits) -> Option<f64> {
        let steps = f64::from(s.time.horizon_steps.max(1));
        let layers = (s.mission.waypoints.len() + 1) as f64;
        [
            32.0, 24.0, 16.0, 12.0, 8.0, 6.0, 4.0, 3.0, 2.0, 1.0, 0.5, 0.25,
        ]
        .into_iter()
        .find(|&per_step| {
            let (nx, ny) = FreeSpace::cells_per_axis(s, per_step, MAX_PATH_CELLS_PER_AXIS);
            let cells = (nx * ny) as f64 * layers;
            cells * steps <= limits.work && cells * (steps + 1.0) <= limits.table
        })
    }

    /// Grid cells per step length (finer: tighter bounds).
    pub fn cells_per_step(&self) -> f64 {
        self.cells_per_step
    }

    /// The bounds on a grid twice as fine as this one's, for the trajectories that arrive
    /// at some step t with a linearised exposure at most `below[t]` (D·s; a missing entry:
    /// none wanted), which is all a search with an incumbent asks of its floors: the
    /// programmes run only through the corridor of this grid's cells where F + H is at
    /// most some arrival's cutoff ([`Corridor`]), a few % of the grid on the low-altitude
    /// scenarios, so the finer grid costs about what this one did. For such a trajectory
    /// every floor (by arrival, through a cell) is at or below its exposure, as on a full
    /// grid; for any other trajectory they say nothing, and an arrival with no path (`None`)
    /// has no trajectory below its cutoff. `None` when the finer grid would exceed
    /// [`CORRIDOR_WORK`] or be no finer.
    pub fn finer_within(
        &self,
        s: &Scenario,
        table: &RiskTable,
        reach: &Reach,
        below: &[f64],
    ) -> Option<PathBounds> {
        let per_step = 2.0 * self.cells_per_step;
        let (nx, ny) = FreeSpace::cells_per_axis(s, per_step, MAX_PATH_CELLS_PER_AXIS);
        let layers = (s.mission.waypoints.len() + 1) as f64;
        let steps = f64::from(s.time.horizon_steps.max(1));
        let finer = nx * ny > self.grid_cells;
        if !finer || (nx * ny) as f64 * layers * steps > CORRIDOR_WORK {
            return None;
        }
        let space = FreeSpace::with_resolution(s, per_step, MAX_PATH_CELLS_PER_AXIS);
        let corridor = Corridor::of(self, below, &space);
        // A loose cutoff (an incumbent far from the optimum) leaves a wide corridor, whose
        // dilations on the finer grid cost several times this grid's.
        let cell_steps = self.grid_cells * self.forward[0].layers * self.forward.len();
        if corridor.forward_cells as f64 > MAX_CORRIDOR_SHARE * cell_steps as f64 {
            return None;
        }
        let mut finer = PathBounds::on(space, per_step, s, table, reach, Some(&corridor));
        // The corridor is the union over the arrivals: an arrival with no trajectory wanted
        // (its cutoff below this grid's floor) can still find paths in the others' part.
        for (t, floor) in finer.arrival_floor.iter_mut().enumerate() {
            if !below
                .get(t)
                .is_some_and(|&cut| cut >= self.arrival_floor[t])
            {
                *floor = f64::INFINITY;
            }
        }
        Some(finer)
    }

    fn on(
        space: FreeSpace,
        cells_per_step: f64,
        s: &Scenario,
        table: &RiskTable,
        reach: &Reach,
        corridor: Option<&Corridor>,
    ) -> PathBounds {
        let horizon = s.time.horizon_steps as usize;
        let cost = cell_costs(&space, s, table);
        let kernel = HopKernel::covering(&hop_set(
            &hop_polygon(s),
            space.x_breaks[1] - space.x_breaks[0],
            space.y_breaks[1] - space.y_breaks[0],
        ));
        let n = space.blocked.len();
        let layers = Layers::of(&space, s);
        let goal = space.cells_meeting(s.mission.target_km, s.mission.target_tolerance_km);
        let mut is_goal = vec![false; n];
        for &c in &goal {
            is_goal[c] = true;
        }
        // The two programmes are independent: one thread each.
        let (forward, to_go) = rayon::join(
            || forward_from_start(&space, s, reach, &kernel, &cost, &layers, corridor),
            || backward_from_target(&space, &kernel, &cost, &is_goal, horizon, &layers, corridor),
        );
        let grid_cells_of = table
            .cells
            .iter()
            .map(|cell| space.cells_in_box(cell.x_km, cell.y_km))
            .collect();
        let last = (layers.count() - 1) * n;
        let arrival_floor = forward
            .iter()
            .map(|f| {
                goal.iter()
                    .map(|&c| f.get(last + c))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        PathBounds {
            cells_per_step,
            forward,
            to_go,
            grid_cells: n,
            x_breaks: space.x_breaks,
            y_breaks: space.y_breaks,
            grid_cells_of,
            arrival_floor,
            above_planes: table.floor_risk.is_some(),
        }
    }

    /// True when the floors come from the exact risk where it lies above the planes
    /// ([`RiskTable::floor_risk`]): they bound the exact exposure, which a step's planes may
    /// under-charge, so a model taking them must let each step's exposure column rise above
    /// its planes' largest value.
    pub fn above_planes(&self) -> bool {
        self.above_planes
    }

    /// Per step t = 0..=T, a lower bound on the linearised exposure Σ_{k=1..t} e_k of every
    /// trajectory that arrives at step t, or `None` where no hop path of t steps reaches
    /// the target box.
    pub fn by_arrival(&self) -> Vec<Option<f64>> {
        self.arrival_floor
            .iter()
            .map(|&best| best.is_finite().then_some(best))
            .collect()
    }

    /// LB_{k,i}: the least exposure of a trajectory that is in risk cell i at step k and
    /// arrives at step `arrival` (∞ where none can): F_k + H_{t*−k} through the cell, and
    /// never less than the bound of the arrival step itself (the forward programme's
    /// reachable boxes, which H does not see, can make that one the larger).
    pub fn through_cell(&self, cell: usize, step: usize, arrival: usize) -> f64 {
        if step > arrival || arrival >= self.forward.len() {
            return f64::INFINITY;
        }
        let (f, h) = (&self.forward[step], &self.to_go[arrival - step]);
        let n = self.grid_cells;
        let through = (0..f.layers)
            .flat_map(|w| self.grid_cells_of[cell].iter().map(move |&c| w * n + c))
            .map(|i| f.get(i) + h.get(i))
            .fold(f64::INFINITY, f64::min);
        through.max(self.arrival_floor[arrival])
    }
}

/// F_k^w(c), k = 0..=T: the cheapest k-step hop path from the start's cells to c that has
/// visited w waypoints.
fn forward_from_start(
    space: &FreeSpace,
    s: &Scenario,
    reach: &Reach,
    kernel: &HopKernel,
    cost: &[f64],
    layers: &Layers,
    corridor: Option<&Corridor>,
) -> Vec<StepTable> {
    let horizon = s.time.horizon_steps as usize;
    let (n, nx, ny) = (space.blocked.len(), space.nx(), space.ny());
    // F: forward from the start. A blocked cell gets a value (an arrival may end there)
    // but is not left again. The first hop is (v_0 + v_1)·Δt/2 with v_1 in the speed
    // polygon: the polygon halved and shifted by v_0·Δt/2 (from rest, half a step), taken
    // from the start point itself. Every step's cells also meet the reachable set.
    // The cells meeting step k's reachable set, with 1 mm of slack: the solver holds the
    // model's bounds to its feasibility tolerance.
    // Asked only where a path arrives: on a fine grid most cells have none.
    let in_reach = |k: usize, c: usize| -> bool {
        let slack = 1e-6;
        let (i, j) = (c % nx, c / nx);
        let x = [space.x_breaks[i], space.x_breaks[i + 1]];
        let y = [space.y_breaks[j], space.y_breaks[j + 1]];
        reach.meets_box(k, x, y, slack)
    };
    let mut forward = Vec::with_capacity(horizon + 1);
    // Layer 0 only at the start: the model's visits are at steps 1..t*.
    let mut here = vec![f64::INFINITY; n * layers.count()];
    for c in space.cells_meeting(s.mission.start_km, 0.0) {
        here[c] = 0.0;
    }
    if let Some(corridor) = corridor {
        corridor.keep(&corridor.forward[0], &mut here);
    }
    forward.push(StepTable::of(&here, nx, n));
    let v0 = s.mission.start_velocity_kms();
    let (dt, start) = (s.time.dt_s, s.mission.start_km);
    let first_hop: Vec<(f64, f64)> = hop_polygon(s)
        .into_iter()
        .map(|(x, y)| {
            (
                start[0] + (v0[0] * dt + x) / 2.0,
                start[1] + (v0[1] * dt + y) / 2.0,
            )
        })
        .collect();
    // The cells the first sample can lie in.
    let first_cells: Vec<bool> = (0..n)
        .map(|c| {
            let (i, j) = (c % nx, c / nx);
            let cell_x = [space.x_breaks[i], space.x_breaks[i + 1]];
            let cell_y = [space.y_breaks[j], space.y_breaks[j + 1]];
            box_meets_polygon(cell_x, cell_y, &first_hop)
        })
        .collect();
    for k in 1..=horizon {
        let mut next = Vec::with_capacity(here.len());
        for (w, layer) in here.chunks(n).enumerate() {
            let moved = if k == 1 {
                // From the start point, which only layer 0 holds.
                let at_start = if w == 0 { 0.0 } else { f64::INFINITY };
                first_cells
                    .iter()
                    .map(|&first| if first { at_start } else { f64::INFINITY })
                    .collect()
            } else {
                kernel.dilate(layer, nx, ny)
            };
            next.extend(
                moved
                    .into_iter()
                    .zip(cost)
                    .enumerate()
                    .map(|(c, (v, cost))| {
                        if v.is_finite() && in_reach(k, c) {
                            v + cost
                        } else {
                            f64::INFINITY
                        }
                    }),
            );
        }
        layers.visit_forward(&mut next);
        if let Some(corridor) = corridor {
            corridor.keep(&corridor.forward[k], &mut next);
        }
        forward.push(StepTable::of(&next, nx, n));
        for (c, v) in next.iter_mut().enumerate() {
            if space.blocked[c % n] {
                *v = f64::INFINITY;
            }
        }
        here = next;
    }
    forward
}

/// H_m^w(c), m = 0..=T: the cheapest m-step continuation from c, with w waypoints visited,
/// that visits the others and ends in a target cell.
fn backward_from_target(
    space: &FreeSpace,
    kernel: &HopKernel,
    cost: &[f64],
    is_goal: &[bool],
    horizon: usize,
    layers: &Layers,
    corridor: Option<&Corridor>,
) -> Vec<StepTable> {
    let (n, nx, ny) = (space.blocked.len(), space.nx(), space.ny());
    let last = layers.count() - 1;
    // H: backward from the target. H_m^w(c) = min over a move c → c' of cost(c') +
    // H_{m−1}^w(c') with the visits possible at c', where c' is a target cell for m = 1 and
    // a free cell otherwise.
    let mut to_go = Vec::with_capacity(horizon + 1);
    let mut zero = vec![f64::INFINITY; n * layers.count()];
    for c in (0..n).filter(|&c| is_goal[c]) {
        zero[last * n + c] = 0.0;
    }
    if let Some(corridor) = corridor {
        corridor.keep(&corridor.to_go[0], &mut zero);
    }
    to_go.push(StepTable::of(&zero, nx, n));
    let mut previous = zero;
    for m in 1..=horizon {
        layers.visit_backward(&mut previous);
        let mut next = Vec::with_capacity(previous.len());
        for layer in previous.chunks(n) {
            let mut arriving = vec![f64::INFINITY; n];
            for c in 0..n {
                let usable = if m == 1 {
                    is_goal[c]
                } else {
                    !space.blocked[c]
                };
                if usable && layer[c].is_finite() {
                    arriving[c] = cost[c] + layer[c];
                }
            }
            // The kernel is symmetric: the cells c' one hop after c are those one hop before.
            next.extend(kernel.dilate(&arriving, nx, ny));
        }
        if let Some(corridor) = corridor {
            corridor.keep(&corridor.to_go[m], &mut next);
        }
        to_go.push(StepTable::of(&next, nx, n));
        previous = next;
    }
    to_go
}

/// One step's table (F_k or H_m, every layer), kept over the box of grid cells that hold a
/// finite value in some layer, +∞ outside it: on a grid confined to a corridor
/// ([`PathBounds::finer_within`]) that box is a few % of the grid.
#[derive(Debug, Clone)]
struct StepTable {
    /// The box's grid columns [i0, i1) and rows [j0, j1) (empty: no finite value).
    columns: (usize, usize),
    rows: (usize, usize),
    /// Grid cells per row and per layer, and the layers.
    nx: usize,
    n: usize,
    layers: usize,
    /// Layer by layer, the box row by row.
    values: Vec<f64>,
}

impl StepTable {
    /// The table of `values` (index w·n + c) on a grid of `nx` columns and `n` cells.
    fn of(values: &[f64], nx: usize, n: usize) -> StepTable {
        let layers = values.len() / n;
        let (mut columns, mut rows) = ((usize::MAX, 0), (usize::MAX, 0));
        for (index, v) in values.iter().enumerate() {
            if v.is_finite() {
                let c = index % n;
                let (i, j) = (c % nx, c / nx);
                columns = (columns.0.min(i), columns.1.max(i + 1));
                rows = (rows.0.min(j), rows.1.max(j + 1));
            }
        }
        if columns.0 >= columns.1 {
            (columns, rows) = ((0, 0), (0, 0));
        }
        let mut kept = Vec::with_capacity(layers * (rows.1 - rows.0) * (columns.1 - columns.0));
        for w in 0..layers {
            for j in rows.0..rows.1 {
                let row = w * n + j * nx;
                kept.extend_from_slice(&values[row + columns.0..row + columns.1]);
            }
        }
        StepTable {
            columns,
            rows,
            nx,
            n,
            layers,
            values: kept,
        }
    }

    /// The value at index w·n + c.
    fn get(&self, index: usize) -> f64 {
        let (w, c) = (index / self.n, index % self.n);
        let (i, j) = (c % self.nx, c / self.nx);
        let ((i0, i1), (j0, j1)) = (self.columns, self.rows);
        if i < i0 || i >= i1 || j < j0 || j >= j1 {
            return f64::INFINITY;
        }
        self.values[(w * (j1 - j0) + j - j0) * (i1 - i0) + i - i0]
    }
}

/// The most work (grid cells × layers × steps) a corridor's finer grid may take: its
/// programmes pass over every cell a few times per step (the corridor test, the tables'
/// boxes), though they dilate only inside the corridor.
pub const CORRIDOR_WORK: f64 = 5.0e7;

/// Per interval between the `fine` breaks, the first and last interval between the
/// `coarse` ones meeting it (all of them, should round-off leave one without: a wider
/// corridor stays valid).
fn meeting(coarse: &[f64], fine: &[f64]) -> Vec<(usize, usize)> {
    let last = coarse.len() - 2;
    fine.windows(2)
        .map(|w| span(coarse, w[0], w[1]).unwrap_or((0, last)))
        .collect()
}

/// The largest share of a grid's (cell, step) pairs that a corridor may hold for the finer
/// grid to be computed (a cutoff at the incumbent after 200 nodes holds 0.07–3.3 % of them
/// on the benchmark scenarios measured, 19–27 % where that incumbent is still 7–29 % above
/// its bound, when the finer grid costs about 4 s rather than under 1).
const MAX_CORRIDOR_SHARE: f64 = 0.125;

/// Where a trajectory can be whose exposure is at most its arrival's cutoff, from a coarser
/// grid's bounds: per step k from the start (and per m steps to go), the coarse cells, per
/// layer, through which F_k + H_{t−k} is at most the cutoff of some arrival t. Such a
/// trajectory is in one of them at every step (the coarse floor through the cell it is in
/// is at or below its exposure), so on a finer grid it stays in the fine cells meeting
/// them, and the programmes there lose none of its paths when they drop the others.
struct Corridor {
    /// The coarse (cell, step) pairs of `forward` that are in (per layer).
    forward_cells: usize,
    coarse_nx: usize,
    coarse_n: usize,
    /// Per k (per m), whether each coarse index w·n + c is in.
    forward: Vec<Vec<bool>>,
    to_go: Vec<Vec<bool>>,
    /// Per fine column (row), the coarse columns (rows) meeting it, first and last (their
    /// counts are the fine grid's).
    columns: Vec<(usize, usize)>,
    rows: Vec<(usize, usize)>,
}

impl Corridor {
    /// The corridor of `coarse` for the cutoffs `below` (per arrival step), on the grid `fine`.
    fn of(coarse: &PathBounds, below: &[f64], fine: &FreeSpace) -> Corridor {
        let horizon = coarse.forward.len() - 1;
        let (n, nx) = (coarse.grid_cells, coarse.x_breaks.len() - 1);
        let size = n * coarse.forward[0].layers;
        let (mut forward, mut to_go) = (
            vec![vec![false; size]; horizon + 1],
            vec![vec![false; size]; horizon + 1],
        );
        for (t, &cut) in below.iter().enumerate().take(horizon + 1) {
            // An arrival whose floor is above its cutoff has no trajectory wanted.
            if cut < coarse.arrival_floor[t] || cut.is_nan() {
                continue;
            }
            for k in 0..=t {
                let (f, h) = (&coarse.forward[k], &coarse.to_go[t - k]);
                let columns = f.columns.0.max(h.columns.0)..f.columns.1.min(h.columns.1);
                let rows = f.rows.0.max(h.rows.0)..f.rows.1.min(h.rows.1);
                for w in 0..f.layers {
                    for j in rows.clone() {
                        for i in columns.clone() {
                            let index = w * n + j * nx + i;
                            if f.get(index) + h.get(index) <= cut {
                                forward[k][index] = true;
                                to_go[t - k][index] = true;
                            }
                        }
                    }
                }
            }
        }
        let (columns, rows) = (
            meeting(&coarse.x_breaks, &fine.x_breaks),
            meeting(&coarse.y_breaks, &fine.y_breaks),
        );
        Corridor {
            forward_cells: forward.iter().flatten().filter(|&&inside| inside).count(),
            coarse_nx: nx,
            coarse_n: n,
            forward,
            to_go,
            columns,
            rows,
        }
    }

    /// Sets to +∞ the values of the fine grid (index w·n + c) outside the coarse cells
    /// `inside` holds.
    fn keep(&self, inside: &[bool], values: &mut [f64]) {
        let (fine_nx, fine_n) = (self.columns.len(), self.columns.len() * self.rows.len());
        for (index, v) in values.iter_mut().enumerate() {
            if v.is_finite() {
                let (w, c) = (index / fine_n, index % fine_n);
                let ((i0, i1), (j0, j1)) = (self.columns[c % fine_nx], self.rows[c / fine_nx]);
                let base = w * self.coarse_n;
                let within =
                    (j0..=j1).any(|j| (i0..=i1).any(|i| inside[base + j * self.coarse_nx + i]));
                if !within {
                    *v = f64::INFINITY;
                }
            }
        }
    }
}

/// The polygon of displacements one step can make: Δt times the speed polygon (apothem
/// v_max, vertices at 2π(k + ½)/N), widened by a relative 1e-5 so that a trajectory the
/// solver accepts within its feasibility tolerance still fits.
fn hop_polygon(s: &Scenario) -> Vec<(f64, f64)> {
    let sides = f64::from(s.vehicle.polygon_sides);
    let radius = s.time.dt_s * s.vehicle.v_component_bound_kms() * (1.0 + 1e-5);
    (0..s.vehicle.polygon_sides)
        .map(|k| {
            let a = std::f64::consts::TAU * (f64::from(k) + 0.5) / sides;
            (radius * a.cos(), radius * a.sin())
        })
        .collect()
}

/// Δt·max(0, least plane value) on every grid cell, over the risk cells it meets, or the
/// proven least value of the table's exact risk function on the cell where it has one and
/// that is higher ([`RiskTable::floor_risk`]).
fn cell_costs(space: &FreeSpace, s: &Scenario, table: &RiskTable) -> Vec<f64> {
    let dt = s.time.dt_s;
    let v_bar = s.vehicle.v_component_bound_kms();
    let (nx, ny) = (space.nx(), space.ny());
    let x_spans: Vec<_> = (0..nx)
        .map(|i| span(&table.x_breaks_km, space.x_breaks[i], space.x_breaks[i + 1]))
        .collect();
    let y_spans: Vec<_> = (0..ny)
        .map(|j| span(&table.y_breaks_km, space.y_breaks[j], space.y_breaks[j + 1]))
        .collect();
    let mut cost = vec![0.0; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            let (Some((i0, i1)), Some((j0, j1))) = (x_spans[i], y_spans[j]) else {
                continue;
            };
            let gx = [space.x_breaks[i], space.x_breaks[i + 1]];
            let gy = [space.y_breaks[j], space.y_breaks[j + 1]];
            let mut least = f64::INFINITY;
            for rj in j0..=j1 {
                for ri in i0..=i1 {
                    let i = rj * table.nx() + ri;
                    let c = &table.cells[i];
                    let x = [c.x_km[0].max(gx[0]), c.x_km[1].min(gx[1])];
                    let y = [c.y_km[0].max(gy[0]), c.y_km[1].min(gy[1])];
                    least = least.min(table.min_over(i, x, y, v_bar));
                }
            }
            if least.is_finite() {
                let exact = table
                    .floor_risk
                    .as_ref()
                    .and_then(|f| optimistic::lower_bound_at_any_velocity(f, gx, gy))
                    .unwrap_or(0.0);
                cost[j * nx + i] = dt * least.max(exact).max(0.0);
            }
        }
    }
    cost
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::risk::DetectionModel;

    fn table(s: &Scenario) -> RiskTable {
        RiskTable::from_scenario(s, &DetectionModel::from_scenario(s))
    }

    /// The paper scenario's optimum (μ2 = 2.7e4), planned once for all tests here.
    fn paper_optimum() -> &'static crate::Report {
        static REPORT: std::sync::OnceLock<crate::Report> = std::sync::OnceLock::new();
        REPORT.get_or_init(|| {
            crate::plan(&Scenario::paper_fig6(), &crate::PlanOptions::default()).expect("plans")
        })
    }

    /// The bound by arrival step never exceeds the linearised exposure of a solved optimum,
    /// and is far above zero where every route passes the radar.
    #[test]
    fn the_arrival_bound_lies_below_the_optimum_and_near_it() {
        let s = Scenario::paper_fig6();
        let t = table(&s);
        let bounds = PathBounds::of(&s, &t, &Reach::of(&s), GridLimits::QUICK)
            .expect("a small grid")
            .by_arrival();
        let report = paper_optimum();
        let arrival = report.arrival_step().expect("a trajectory");
        let exposure = report.exposure.as_ref().unwrap().exposure_linear;
        let bound = bounds[arrival].expect("the optimum's arrival step is reachable");
        assert!(bound <= exposure * (1.0 + 1e-9), "{bound} > {exposure}");
        assert!(
            bound > 0.8 * exposure,
            "{bound} is a weak bound on {exposure}"
        );
        assert!(
            bounds[..5].iter().all(Option::is_none),
            "no arrival in 4 steps"
        );
    }

    /// The cell bounds at every step are at least the arrival bound, and F + H through the
    /// cell the optimum actually flies through never exceeds the optimum's exposure.
    #[test]
    fn cell_bounds_hold_along_the_optimal_trajectory() {
        let s = Scenario::paper_fig6();
        let t = table(&s);
        let paths =
            PathBounds::of(&s, &t, &Reach::of(&s), GridLimits::QUICK).expect("a small grid");
        let report = paper_optimum();
        let arrival = report.arrival_step().unwrap();
        let exposure = report.exposure.as_ref().unwrap().exposure_linear;
        let overall = paths.by_arrival()[arrival].unwrap();
        for k in 1..arrival {
            let cell = report.cells[k].expect("a cell per step");
            let lb = paths.through_cell(cell, k, arrival);
            assert!(lb >= overall - 1e-12, "step {k}: {lb} < {overall}");
            assert!(lb <= exposure * (1.0 + 1e-9), "step {k}: {lb} > {exposure}");
        }
    }

    /// The reachable bands (the speed polygon's diagonal normals) never lower a floor, lift
    /// those of the paper's cells near its diagonal start (which the boxes let a course reach
    /// √2 times too fast), and stay below the optimum's exposure.
    #[test]
    fn the_bands_lift_the_floors_of_a_diagonal_course() {
        let s = Scenario::paper_fig6();
        let t = table(&s);
        let reach = Reach::of(&s);
        let boxes = Reach {
            bands: Vec::new(),
            ..reach.clone()
        };
        let with = PathBounds::of(&s, &t, &reach, GridLimits::QUICK).expect("a small grid");
        let without = PathBounds::of(&s, &t, &boxes, GridLimits::QUICK).expect("a small grid");
        let report = paper_optimum();
        let arrival = report.arrival_step().unwrap();
        for (k, (a, b)) in with
            .by_arrival()
            .iter()
            .zip(without.by_arrival())
            .enumerate()
        {
            match (a, b) {
                (Some(a), Some(b)) => assert!(a >= &(b - 1e-12), "step {k}: {a} < {b}"),
                (Some(_), None) => panic!("step {k}: the bands made a step reachable"),
                _ => {}
            }
        }
        let mut lifted = 0;
        for k in 1..arrival {
            for cell in 0..t.cells.len() {
                let (a, b) = (
                    with.through_cell(cell, k, arrival),
                    without.through_cell(cell, k, arrival),
                );
                assert!(a >= b - 1e-12, "step {k}, cell {cell}: {a} < {b}");
                if a > b * 1.05 {
                    lifted += 1;
                }
            }
        }
        assert!(
            lifted >= 5,
            "the bands lift only {lifted} cell floors by 5 %"
        );
        assert_floors_hold_along(&with, report);
    }

    /// From rest the first step covers at most half a step length (v_1·Δt/2), so a target
    /// 0.8 L away cannot be reached in one step; flying at v_max towards it, it can.
    #[test]
    fn the_first_hop_is_half_a_step_from_rest() {
        let mut s = Scenario::paper_fig6();
        s.obstacles.clear();
        let step = s.time.dt_s * s.vehicle.v_max_kms();
        let [x0, y0] = s.mission.start_km;
        let tol = s.mission.target_tolerance_km;
        s.mission.target_km = [x0 + 0.8 * step + tol, y0];
        s.mission.start_velocity_kmh = [0.0, 0.0];
        let t = table(&s);
        let from_rest = PathBounds::of(&s, &t, &Reach::of(&s), GridLimits::QUICK)
            .expect("a small grid")
            .by_arrival();
        assert!(from_rest[1].is_none(), "{:?}", &from_rest[..3]);
        assert!(from_rest[2].is_some());
        s.mission.start_velocity_kmh = [s.vehicle.v_max_kmh, 0.0];
        let flying = PathBounds::of(&s, &t, &Reach::of(&s), GridLimits::QUICK)
            .expect("a small grid")
            .by_arrival();
        assert!(flying[1].is_some(), "{:?}", &flying[..3]);
    }

    /// The paper geometry at 1.5 km, μ2 = 100: the finer grid's floors lie between the quick
    /// grid's and the exposure of the optimum proven at step 17 (J = 524.789886 = 340 s +
    /// 100·E, docs/results.md), and the arrival bound is markedly tighter there.
    #[test]
    fn the_finer_grid_gives_higher_floors_that_stay_below_the_optimum() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("benches/scenarios/low-1500m-mu100.toml");
        let s = Scenario::from_file(&path).expect("the bench scenario reads");
        let t = table(&s);
        let reach = Reach::of(&s);
        let quick = PathBounds::of(&s, &t, &reach, GridLimits::QUICK).expect("a grid");
        let fine = PathBounds::of(&s, &t, &reach, GridLimits::FINE).expect("a grid");
        assert!(fine.cells_per_step() > quick.cells_per_step());
        let optimum_exposure = (524.789886 - 340.0) / 100.0;
        let (q, f) = (
            quick.by_arrival()[17].unwrap(),
            fine.by_arrival()[17].unwrap(),
        );
        assert!(
            f <= optimum_exposure,
            "{f} above the optimum's {optimum_exposure}"
        );
        assert!(f > q + 0.03, "fine {f} against quick {q}");
    }

    /// The corridor of a cutoff just above the paper optimum's exposure at its arrival (the
    /// narrowest that must still hold it), 5 % above it at the other arrivals, and
    /// just below the coarse floor one step later (no trajectory wanted there): on the grid
    /// twice as fine, the floors stay at or below the exposure along the optimum, never
    /// below the full finer grid's (the corridor only drops paths), above the coarse grid's
    /// at the optimum's arrival, and the arrival with no trajectory wanted has no path.
    #[test]
    fn a_corridor_keeps_the_floors_of_the_trajectories_below_its_cutoff() {
        let s = Scenario::paper_fig6();
        let t = table(&s);
        let reach = Reach::of(&s);
        let report = paper_optimum();
        let arrival = report.arrival_step().expect("a trajectory");
        let exposure = report.exposure.as_ref().unwrap().exposure_linear;
        let coarse = PathBounds::of(&s, &t, &reach, GridLimits::QUICK).expect("a grid");
        let coarse_floors = coarse.by_arrival();
        let later = coarse_floors[arrival + 1].expect("a later arrival has a path");
        let below: Vec<f64> = (0..coarse_floors.len())
            .map(|u| match u {
                _ if u == arrival => exposure * (1.0 + 1e-9),
                _ if u == arrival + 1 => later * (1.0 - 1e-9),
                _ => 1.05 * exposure,
            })
            .collect();
        let finer = coarse
            .finer_within(&s, &t, &reach, &below)
            .expect("a finer grid within the limits");
        assert!((finer.cells_per_step() - 2.0 * coarse.cells_per_step()).abs() < 1e-12);
        assert_eq!(assert_floors_hold_along(&finer, report), arrival);
        assert_eq!(finer.by_arrival()[arrival + 1], None);
        let (f, c) = (
            finer.by_arrival()[arrival].unwrap(),
            coarse_floors[arrival].unwrap(),
        );
        assert!(f > c, "corridor floor {f} against the coarse {c}");
        let space = FreeSpace::with_resolution(&s, finer.cells_per_step(), MAX_PATH_CELLS_PER_AXIS);
        let full = PathBounds::on(space, finer.cells_per_step(), &s, &t, &reach, None);
        for (u, (corridor, full)) in finer.by_arrival().iter().zip(full.by_arrival()).enumerate() {
            if let Some(corridor) = corridor {
                let full = full.expect("a corridor path is a path of the full grid");
                assert!(*corridor >= full, "arrival {u}: {corridor} < {full}");
            }
        }
        for k in 1..arrival {
            let cell = report.cells[k].expect("a cell per step");
            let (corridor, full) = (
                finer.through_cell(cell, k, arrival),
                full.through_cell(cell, k, arrival),
            );
            assert!(corridor >= full, "step {k}: {corridor} < {full}");
        }
    }

    /// Cutoffs below every coarse floor leave no corridor: no arrival has a path.
    #[test]
    fn cutoffs_below_every_floor_leave_no_path() {
        let s = Scenario::paper_fig6();
        let t = table(&s);
        let reach = Reach::of(&s);
        let coarse = PathBounds::of(&s, &t, &reach, GridLimits::QUICK).expect("a grid");
        let below: Vec<f64> = coarse
            .by_arrival()
            .iter()
            .map(|f| f.map_or(0.0, |f| f * (1.0 - 1e-6)))
            .collect();
        let finer = coarse
            .finer_within(&s, &t, &reach, &below)
            .expect("a finer grid");
        assert!(finer.by_arrival().iter().all(Option::is_none));
    }

    /// A step's table kept over the box of its finite values reads back every value.
    #[test]
    fn a_step_table_reads_back_its_values() {
        let (nx, n) = (5, 20);
        let mut values = vec![f64::INFINITY; 2 * n];
        values[7] = 1.0; // layer 0, (2, 1)
        values[n + 13] = 2.5; // layer 1, (3, 2)
        values[n + 6] = 0.0; // layer 1, (1, 1)
        let table = StepTable::of(&values, nx, n);
        assert_eq!((table.columns, table.rows), ((1, 4), (1, 3)));
        assert_eq!(table.values.len(), 2 * 3 * 2);
        for (i, v) in values.iter().enumerate() {
            assert_eq!(table.get(i).to_bits(), v.to_bits(), "index {i}");
        }
        let empty = StepTable::of(&vec![f64::INFINITY; n], nx, n);
        assert!(empty.values.is_empty());
        assert!((0..n).all(|i| empty.get(i) == f64::INFINITY));
    }

    /// The floor of a planned optimum's arrival step, and the floor through every cell it
    /// flies, lie at or below its linearised exposure. Returns the arrival step.
    fn assert_floors_hold_along(paths: &PathBounds, report: &crate::Report) -> usize {
        let arrival = report.arrival_step().expect("a trajectory");
        let exposure = report.exposure.as_ref().unwrap().exposure_linear;
        let floor = paths.by_arrival()[arrival].expect("the optimum's arrival has a path");
        assert!(floor <= exposure * (1.0 + 1e-9), "{floor} > {exposure}");
        for k in 1..arrival {
            let cell = report.cells[k].expect("a cell per step");
            let lb = paths.through_cell(cell, k, arrival);
            assert!(lb <= exposure * (1.0 + 1e-9), "step {k}: {lb} > {exposure}");
        }
        arrival
    }

    /// The first arrival step with a hop path.
    fn earliest_arrival(paths: &PathBounds) -> Option<usize> {
        paths.by_arrival().iter().position(Option::is_some)
    }

    /// A waypoint off the direct route (the paper scenario with one at (−3, 2) km, ±0.1 km):
    /// the layered floors are never above the optimum's exposure (by arrival and through
    /// every cell it flies), never below the floors that ignore the waypoint, and the
    /// detour shows: the earliest arrival with a path comes later.
    #[test]
    fn waypoint_floors_hold_along_the_optimum_and_see_the_detour() {
        let mut s = Scenario::paper_fig6();
        s.mission.waypoints = vec![crate::scenario::Waypoint {
            position_km: [-3.0, 2.0],
            tolerance_km: 0.1,
        }];
        let t = table(&s);
        let paths =
            PathBounds::of(&s, &t, &Reach::of(&s), GridLimits::QUICK).expect("a small grid");
        let mut direct = s.clone();
        direct.mission.waypoints.clear();
        let ignoring = PathBounds::of(&direct, &t, &Reach::of(&direct), GridLimits::QUICK)
            .expect("a small grid");
        let report = crate::plan(&s, &crate::PlanOptions::default()).expect("plans");
        let arrival = assert_floors_hold_along(&paths, &report);
        for k in 1..arrival {
            let cell = report.cells[k].expect("a cell per step");
            let lb = paths.through_cell(cell, k, arrival);
            assert!(lb >= ignoring.through_cell(cell, k, arrival) - 1e-12);
        }
        let (with, without) = (
            earliest_arrival(&paths).unwrap(),
            earliest_arrival(&ignoring).unwrap(),
        );
        assert!(with > without, "earliest arrival {with} against {without}");
        assert!(with <= arrival);
    }

    /// Two waypoints, visited in order: the floors hold along the optimum of the order
    /// (−3, 2) then (2, 3) km, and they know the order — the reverse order, a longer route
    /// through the same two points, has its earliest arrival later.
    #[test]
    fn waypoint_floors_follow_the_order_of_the_visits() {
        let waypoint = |x: f64, y: f64| crate::scenario::Waypoint {
            position_km: [x, y],
            tolerance_km: 0.1,
        };
        let mut s = Scenario::paper_fig6();
        s.mission.waypoints = vec![waypoint(-3.0, 2.0), waypoint(2.0, 3.0)];
        let t = table(&s);
        let paths =
            PathBounds::of(&s, &t, &Reach::of(&s), GridLimits::QUICK).expect("a small grid");
        let report = crate::plan(&s, &crate::PlanOptions::default()).expect("plans");
        assert_floors_hold_along(&paths, &report);
        let mut reversed = s.clone();
        reversed.mission.waypoints.reverse();
        let back = PathBounds::of(&reversed, &t, &Reach::of(&reversed), GridLimits::QUICK)
            .expect("a small grid");
        let (forward, backward) = (
            earliest_arrival(&paths).unwrap(),
            earliest_arrival(&back).unwrap_or(usize::MAX),
        );
        assert!(
            forward < backward,
            "earliest arrival {forward} against {backward} reversed"
        );
    }

    /// A long horizon over a large region would need more than the memory limit even on the
    /// coarsest grid: no bounds then, rather than gigabytes of tables.
    #[test]
    fn too_large_a_grid_gives_no_bounds() {
        let mut s = Scenario::paper_fig6();
        s.time.horizon_steps = 2000;
        s.region.x_km = [-1000.0, 1000.0];
        s.region.y_km = [-1000.0, 1000.0];
        assert!(PathBounds::of(&s, &table(&s), &Reach::of(&s), GridLimits::QUICK).is_none());
        // The paper scenario itself fits.
        let p = Scenario::paper_fig6();
        assert!(PathBounds::of(&p, &table(&p), &Reach::of(&p), GridLimits::QUICK).is_some());
    }

    /// With the exact risk as the floors' function, every grid cell's cost lies at or below
    /// Δt·D at random positions of the cell, headings and speeds (at rest included), never
    /// below the planes' cost, and close to the sampled least value; the floors rise with it.
    #[test]
    fn exact_floor_costs_stay_below_the_risk_in_their_cells_and_lift_the_floors() {
        let mut s = Scenario::paper_fig6();
        s.vehicle.altitude_km = 1.5;
        let model = DetectionModel::from_scenario(&s);
        // Planes at zero lie below D everywhere: the costs are then the exact bound's alone.
        let zero = RiskTable::build(s.x_breaks_km(), s.y_breaks_km(), |_, _| {
            crate::risk::fit::Plane::default()
        });
        let with_risk = RiskTable {
            floor_risk: Some(crate::risk::RiskFunction::Ellipsoid(model.clone())),
            ..zero.clone()
        };
        let space = FreeSpace::with_resolution(&s, 4.0, MAX_PATH_CELLS_PER_AXIS);
        let planes_only = cell_costs(&space, &s, &zero);
        let exact = cell_costs(&space, &s, &with_risk);
        let (nx, dt, v_max) = (space.nx(), s.time.dt_s, s.vehicle.v_max_kms());
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut tight = 0;
        for (c, (&cost, &below)) in exact.iter().zip(&planes_only).enumerate() {
            assert!(cost >= below, "cell {c}: {cost} < {below}");
            let (i, j) = (c % nx, c / nx);
            let (x, y) = (&space.x_breaks[i..=i + 1], &space.y_breaks[j..=j + 1]);
            let mut least = f64::INFINITY;
            for k in 0..64 {
                let px = x[0] + (x[1] - x[0]) * uniform();
                let py = y[0] + (y[1] - y[0]) * uniform();
                let speed = if k == 0 { 0.0 } else { v_max * uniform() };
                let heading = std::f64::consts::TAU * uniform();
                let d = model.d(px, py, speed * heading.cos(), speed * heading.sin());
                assert!(
                    cost <= dt * d,
                    "cell {c}: cost {cost} above Δt·D = {}",
                    dt * d
                );
                least = least.min(dt * d);
            }
            if cost >= 0.8 * least {
                tight += 1;
            }
        }
        assert!(
            tight * 10 >= 9 * exact.len(),
            "{tight} of {} cells near the samples",
            exact.len()
        );
        let reach = Reach::of(&s);
        let floors = |t: &RiskTable| PathBounds::of(&s, t, &reach, GridLimits::QUICK).unwrap();
        let (low, high) = (floors(&zero), floors(&with_risk));
        let (low_floors, high_floors) = (low.by_arrival(), high.by_arrival());
        assert!(low_floors.iter().flatten().all(|&f| f == 0.0));
        assert!(
            high_floors.iter().flatten().all(|&f| f > 0.0),
            "{high_floors:?}"
        );
        assert!(high.above_planes() && !low.above_planes());
    }
}
