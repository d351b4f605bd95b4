//! A planned trajectory: the states from the start to the arrival step and the controls
//! between them, in the internal units (km, s).

use serde::{Deserialize, Serialize};

/// Position and velocity at one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Position (x, y) in km.
    pub position_km: [f64; 2],
    /// Velocity (vx, vy) in km/s.
    pub velocity_kms: [f64; 2],
}

/// States r_t, v_t for t = 0..=arrival and controls u_t for t = 0..arrival.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Step length Δt in seconds.
    pub dt_s: f64,
    /// States from the start (t = 0) to the arrival step.
    pub states: Vec<State>,
    /// Controls (ux, uy) in km/s², one fewer than the states.
    pub controls_kms2: Vec<[f64; 2]>,
    /// Per state, the altitude above mean sea level in m where the plan chose it
    /// (`vehicle.altitude_mode = "layers"`: the layer of each step); `None` where the
    /// altitude follows from the position (fixed level, terrain following).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alt_m: Option<Vec<f64>>,
}

impl Trajectory {
    /// The arrival step: the index of the last state.
    pub fn arrival_step(&self) -> usize {
        self.states.len().saturating_sub(1)
    }

    /// Arrival time in seconds.
    pub fn arrival_time_s(&self) -> f64 {
        self.arrival_step() as f64 * self.dt_s
    }
}
