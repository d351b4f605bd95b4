//! The verifier's terrain checks (issue #15): the clearance over the ground at every sample
//! and along every leg, and how often each radar's view is masked.
//!
//! The vehicle's altitude at a sample is the one its altitude mode gives at that position
//! ([`crate::terrain::Terrain::vehicle_msl_m`]); along a leg it is linear between the two
//! samples, over the straight segment between them. The ground is sampled along each leg at a
//! quarter of the height grid's spacing (finer than the DEM, whose nodes are twice as far
//! apart), and the clearance must be at least `terrain.clearance_m` (1 mm slack).

use serde::Serialize;

use crate::scenario::Scenario;
use crate::trajectory::Trajectory;

/// Slack on the clearance, m.
const CLEARANCE_TOL_M: f64 = 1e-3;

/// What the terrain checks found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TerrainCheck {
    /// The least clearance over the ground at any sample or along any leg, m.
    pub least_clearance_m: f64,
    /// The step whose leg (t−1 → t; 0: the start) holds it.
    pub least_clearance_step: usize,
    /// The clearance asked for, m.
    pub clearance_m: f64,
    /// Per radar, the share of steps 1..=arrival at which the ground masks the vehicle.
    pub masked_share: Vec<f64>,
    /// Per step 0..=arrival, the vehicle's altitude above mean sea level, m.
    pub alt_m: Vec<f64>,
    /// Per step, the ground height under the vehicle, m.
    pub ground_m: Vec<f64>,
}

/// The terrain checks; `None` without `[terrain]`. The violations are the legs whose
/// clearance falls short, as (step, message).
pub fn check(s: &Scenario, tr: &Trajectory) -> Option<(TerrainCheck, Vec<(usize, String)>)> {
    let t = s.terrain.as_ref()?.loaded.as_ref()?;
    let alt_m: Vec<f64> = tr
        .states
        .iter()
        .map(|st| t.vehicle_msl_m(st.position_km[0], st.position_km[1]))
        .collect();
    let ground_m: Vec<f64> = tr
        .states
        .iter()
        .map(|st| t.ground_m(st.position_km[0], st.position_km[1]))
        .collect();
    let step_km = 0.25 * t.grid.dx_km.min(t.grid.dy_km);
    let mut least = (f64::INFINITY, 0);
    let mut short = Vec::new();
    for (k, st) in tr.states.iter().enumerate() {
        let leg_least = if k == 0 {
            alt_m[0] - ground_m[0]
        } else {
            let (a, b) = (tr.states[k - 1].position_km, st.position_km);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            let n = ((len / step_km).ceil() as usize).max(1);
            (0..=n)
                .map(|i| {
                    let f = i as f64 / n as f64;
                    let z = alt_m[k - 1] + f * (alt_m[k] - alt_m[k - 1]);
                    z - t.ground_m(a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
                })
                .fold(f64::INFINITY, f64::min)
        };
        if leg_least < least.0 {
            least = (leg_least, k);
        }
        if leg_least < t.clearance_m - CLEARANCE_TOL_M {
            short.push((
                k,
                format!(
                    "terrain: {} {k} clears the ground by {leg_least:.2} m, below terrain.clearance_m = {} m",
                    if k == 0 { "the start, step" } else { "the leg to step" },
                    t.clearance_m
                ),
            ));
        }
    }
    let steps = tr.states.len().saturating_sub(1).max(1);
    let masked_share = (0..t.antennas.len())
        .map(|r| {
            tr.states
                .iter()
                .zip(&alt_m)
                .skip(1)
                .filter(|(st, z)| !t.visible(r, st.position_km[0], st.position_km[1], **z))
                .count() as f64
                / steps as f64
        })
        .collect();
    Some((
        TerrainCheck {
            least_clearance_m: least.0,
            least_clearance_step: least.1,
            clearance_m: t.clearance_m,
            masked_share,
            alt_m,
            ground_m,
        },
        short,
    ))
}
