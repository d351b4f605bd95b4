//! Plans a scenario with altitude layers (`vehicle.altitude_mode = "layers"`) three times over
//! the same terrain — with its layers, at one fixed level (its highest layer), and following
//! the terrain at `clearance_m` (`"agl"`) — and verifies each plan over that terrain: the
//! verifier gives each one's true masked exposure (each step at its own altitude) and least
//! clearance.
//! The layers plan starts from the fixed plan (a MIP start: flying the highest layer
//! throughout is a point of the layers model where that layer clears every cell, so the
//! layers plan is never worse than it); with `cold` as a fourth argument it is also planned
//! without that start.
//! `cargo run --release --example layers_compare [SCENARIO.toml] [TIME_LIMIT_S] [OUT.png|-] [cold]`
//! (default `scenarios/terrain/jacksboro-layers.toml`, 300 s; the picture shows the plans).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use uavmilp::output::plot::{self, Track};
use uavmilp::scenario::AltitudeMode;
use uavmilp::terrain::{EARTH_RADIUS_KM, Flight, Terrain};
use uavmilp::{PlanOptions, Scenario, plan, verify};

/// The scenario following the terrain instead: the same ground, antennas and reach.
fn agl(s: &Scenario) -> Scenario {
    let t = s
        .terrain
        .as_ref()
        .and_then(|t| t.loaded.clone())
        .expect("a loaded terrain");
    let Flight::Layers { reach_km, .. } = &t.flight else {
        panic!("a scenario with altitude layers");
    };
    let following = Terrain::new(
        t.grid.clone(),
        t.effective_radius_km / EARTH_RADIUS_KM,
        t.antennas.clone(),
        Flight::Agl {
            clearance_m: t.clearance_m,
            reach_km: *reach_km,
            block_max_m: Vec::new(),
            window: (0, 0),
        },
        t.clearance_m,
        t.source.clone(),
        t.resample_error_m,
    );
    let mut out = s.clone();
    out.vehicle.altitude_mode = AltitudeMode::Agl;
    out.vehicle.altitude_layers_m = None;
    out.vehicle.climb_rate_ms = None;
    out.vehicle.descent_rate_ms = None;
    if let Some(t) = out.terrain.as_mut() {
        t.loaded = Some(Arc::new(following));
    }
    out
}

fn main() -> Result<(), uavmilp::Error> {
    let mut args = std::env::args_os().skip(1);
    let path = args.next().map_or_else(
        || PathBuf::from("scenarios/terrain/jacksboro-layers.toml"),
        PathBuf::from,
    );
    let limit: f64 = args
        .next()
        .and_then(|s| s.to_str().and_then(|s| s.parse().ok()))
        .unwrap_or(300.0);
    let out = args
        .next()
        .map(PathBuf::from)
        .filter(|p| p.as_os_str() != "-");
    let cold = args.next().is_some_and(|a| a == "cold");
    let layered = Scenario::from_file(&path)?;
    let layers = layered
        .vehicle
        .altitude_layers_m
        .clone()
        .expect("a scenario with altitude layers");
    let top = layers[layers.len() - 1];
    let t = layered
        .terrain
        .as_ref()
        .and_then(|t| t.loaded.clone())
        .unwrap();
    let highest = t.grid.node_range(layered.region.x_km, layered.region.y_km)[1];
    println!(
        "layers {layers:?} m; the fixed level is the highest, {top} m (the region's highest ground {highest:.1} m + clearance {} m = {:.1} m)",
        t.clearance_m,
        highest + t.clearance_m
    );
    let fixed = layered.at_altitude(top);
    let following = agl(&layered);
    let options = PlanOptions {
        time_limit_s: Some(limit),
        ..PlanOptions::default()
    };
    let mut runs = vec![("fixed", &fixed), ("layers", &layered), ("agl", &following)];
    if cold {
        runs.insert(2, ("layers-cold", &layered));
    }
    let mut reports: Vec<(&str, uavmilp::Report)> = Vec::new();
    for (label, s) in runs {
        let clock = Instant::now();
        let start = reports
            .iter()
            .find(|(l, _)| *l == "fixed")
            .and_then(|(_, r)| r.trajectory.clone())
            .filter(|_| label == "layers");
        let report = plan(
            s,
            &PlanOptions {
                start,
                ..options.clone()
            },
        )?;
        let wall = clock.elapsed().as_secs_f64();
        let Some(tr) = &report.trajectory else {
            println!(
                "{label}: {:?}, no trajectory ({:?})",
                report.status, report.message
            );
            continue;
        };
        // Each plan's own scenario: the same terrain, each step at the plan's own altitude.
        let v = verify::verify(s, tr);
        let c = v.terrain.as_ref().expect("terrain figures");
        println!(
            "{label:7} status {:?}, arrival {} s, objective {:.3}, gap {:.2} %, binaries {}, solve {:.1} s (wall {:.1} s); \
             true masked exposure {:.4e} D·s, least clearance {:.1} m, masked {:?}, verifier {}{}",
            report.status,
            report.arrival_time_s().unwrap_or(f64::NAN),
            report.objective.unwrap_or(f64::NAN),
            100.0 * report.mip_gap.unwrap_or(f64::NAN),
            report.model.binaries,
            report.solve_time_s,
            wall,
            v.exposure_true,
            c.least_clearance_m,
            c.masked_share
                .iter()
                .map(|m| format!("{:.0} %", 100.0 * m))
                .collect::<Vec<_>>(),
            if v.passed { "passed" } else { "FAILED" },
            if c.layers.is_empty() {
                String::new()
            } else {
                format!(
                    "; layers per step {:?}",
                    c.layers
                        .iter()
                        .map(|k| k.unwrap_or(usize::MAX))
                        .collect::<Vec<_>>()
                )
            }
        );
        // For the figure, drawn over the layers scenario: each plan at its own altitudes.
        let mut report = report;
        if let Some(tr) = report.trajectory.as_mut() {
            tr.alt_m = Some(c.alt_m.clone());
        }
        reports.push((label, report));
    }
    if let Some(out) = out {
        let tracks: Vec<Track> = reports
            .iter()
            .map(|(label, r)| Track {
                label: label.to_string(),
                report: r,
            })
            .collect();
        plot::plot_trajectories(&layered, &tracks, &out)?;
    }
    Ok(())
}
