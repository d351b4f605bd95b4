//! The verifier's terrain checks (issue #15): the clearance over the ground at every sample
//! and along every leg, and how often each radar's view is masked.
//!
//! The vehicle's altitude at a sample is the one its altitude mode gives at that position
//! ([`crate::terrain::Terrain::vehicle_msl_m`]), or with altitude layers the trajectory's own
//! (`Trajectory::alt_m`), which must then be layers, one layer apart at most from step to
//! step and within the climb and descent rates; along a leg it is linear between the two
//! samples, over the straight segment between them. The ground is sampled along each leg at a
//! quarter of the height grid's spacing (finer than the DEM, whose nodes are twice as far
//! apart), and the clearance must be at least `terrain.clearance_m` (1 mm slack).

use serde::Serialize;

use super::ViolationKind;
use crate::scenario::Scenario;
use crate::trajectory::Trajectory;

/// Slack on the clearance, m.
const CLEARANCE_TOL_M: f64 = 1e-3;

/// A failed terrain check: its kind, its step and the message.
pub type Shortfall = (ViolationKind, usize, String);

/// How close an altitude must be to a layer to be that layer, m.
const LAYER_TOL_M: f64 = 1e-6;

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
    /// With altitude layers: per step, the index of its layer in `altitude_layers_m` (`None`
    /// where the altitude is no layer, a violation); empty otherwise.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub layers: Vec<Option<usize>>,
}

/// The terrain checks; `None` without `[terrain]`. The violations are the legs whose
/// clearance falls short and, with altitude layers, the altitudes that break the layer rules.
pub fn check(s: &Scenario, tr: &Trajectory) -> Option<(TerrainCheck, Vec<Shortfall>)> {
    let t = s.terrain.as_ref()?.loaded.as_ref()?;
    let mut short = Vec::new();
    let layered = s.layer_count().is_some();
    let alt_m: Vec<f64> = match tr.alt_m.as_ref().filter(|_| layered) {
        Some(alt) => alt.clone(),
        None => {
            if layered {
                short.push((
                    ViolationKind::Altitude,
                    0,
                    "terrain: the trajectory carries no per-step altitudes (alt_m), which altitude_mode = \"layers\" needs"
                        .to_string(),
                ));
            }
            tr.states
                .iter()
                .map(|st| t.vehicle_msl_m(st.position_km[0], st.position_km[1]))
                .collect()
        }
    };
    let layer_steps = if layered {
        layer_checks(s, t.layers_m(), &alt_m, tr.states.len(), &mut short)
    } else {
        Vec::new()
    };
    if alt_m.len() != tr.states.len() {
        return Some((
            TerrainCheck {
                least_clearance_m: f64::NAN,
                least_clearance_step: 0,
                clearance_m: t.clearance_m,
                masked_share: Vec::new(),
                alt_m,
                ground_m: Vec::new(),
                layers: layer_steps,
            },
            short,
        ));
    }
    let ground_m: Vec<f64> = tr
        .states
        .iter()
        .map(|st| t.ground_m(st.position_km[0], st.position_km[1]))
        .collect();
    let step_km = 0.25 * t.grid.dx_km.min(t.grid.dy_km);
    let mut least = (f64::INFINITY, 0);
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
                ViolationKind::Clearance,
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
            layers: layer_steps,
        },
        short,
    ))
}

/// With altitude layers: every altitude is one of the layers, one layer at most between
/// consecutive steps, and every change within `climb_rate_ms` / `descent_rate_ms`. Returns
/// the layer index per step (where the altitude is a layer).
fn layer_checks(
    s: &Scenario,
    layers: &[f64],
    alt_m: &[f64],
    states: usize,
    short: &mut Vec<Shortfall>,
) -> Vec<Option<usize>> {
    if alt_m.len() != states {
        short.push((
            ViolationKind::Altitude,
            0,
            format!(
                "terrain: the trajectory carries {} altitudes for {states} states",
                alt_m.len()
            ),
        ));
    }
    let index: Vec<Option<usize>> = alt_m
        .iter()
        .map(|&z| layers.iter().position(|&l| (l - z).abs() <= LAYER_TOL_M))
        .collect();
    for (k, (&z, i)) in alt_m.iter().zip(&index).enumerate() {
        if i.is_none() {
            short.push((
                ViolationKind::Altitude,
                k,
                format!("terrain: step {k} flies at {z} m, which is none of vehicle.altitude_layers_m = {layers:?}"),
            ));
        }
    }
    let dt = s.time.dt_s;
    let climb = s.vehicle.climb_rate_ms.unwrap_or(f64::INFINITY);
    let descent = s.vehicle.descent_rate_ms.unwrap_or(f64::INFINITY);
    for k in 1..alt_m.len() {
        if let (Some(a), Some(b)) = (index[k - 1], index[k])
            && a.abs_diff(b) > 1
        {
            short.push((
                ViolationKind::Altitude,
                k,
                format!("terrain: the leg to step {k} changes from layer {a} to layer {b}, more than one layer in a step"),
            ));
        }
        let rate = (alt_m[k] - alt_m[k - 1]) / dt;
        if rate > climb + LAYER_TOL_M / dt {
            short.push((
                ViolationKind::Altitude,
                k,
                format!("terrain: the leg to step {k} climbs at {rate:.3} m/s, above vehicle.climb_rate_ms = {climb}"),
            ));
        }
        if -rate > descent + LAYER_TOL_M / dt {
            short.push((
                ViolationKind::Altitude,
                k,
                format!("terrain: the leg to step {k} descends at {:.3} m/s, above vehicle.descent_rate_ms = {descent}", -rate),
            ));
        }
    }
    index
}
