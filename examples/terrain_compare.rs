//! Plans a terrain scenario twice — with its DEM (masked risk, its altitude mode) and as the
//! flat-earth scenario of the paper (no `[terrain]`, one flight level `vehicle.altitude_km`
//! over the radars' ground) — and flies both plans over the terrain: the verifier of the
//! terrain scenario gives each plan's true masked exposure and its least clearance.
//! `cargo run --release --example terrain_compare [SCENARIO.toml] [TIME_LIMIT_S] [OUT.png]`
//! (default `scenarios/terrain/jacksboro.toml`, 300 s; the picture shows both plans).

use std::path::PathBuf;
use std::time::Instant;

use uavmilp::output::plot::{self, Track};
use uavmilp::scenario::AltitudeMode;
use uavmilp::{PlanOptions, Scenario, plan, verify};

fn main() -> Result<(), uavmilp::Error> {
    let mut args = std::env::args_os().skip(1);
    let path = args.next().map_or_else(
        || PathBuf::from("scenarios/terrain/jacksboro.toml"),
        PathBuf::from,
    );
    let limit: f64 = args
        .next()
        .and_then(|s| s.to_str().and_then(|s| s.parse().ok()))
        .unwrap_or(300.0);
    let out = args.next().map(PathBuf::from);
    let terrain = Scenario::from_file(&path)?;
    let mut flat = terrain.clone();
    flat.terrain = None;
    flat.vehicle.altitude_mode = AltitudeMode::Fixed;
    for r in &mut flat.radars {
        r.mast_m = None;
    }
    flat.revalidate("the flat-earth scenario")?;
    let options = PlanOptions {
        time_limit_s: Some(limit),
        ..PlanOptions::default()
    };
    let mut reports = Vec::new();
    for (label, s) in [("masked", &terrain), ("flat-earth", &flat)] {
        let clock = Instant::now();
        let report = plan(s, &options)?;
        let wall = clock.elapsed().as_secs_f64();
        let Some(tr) = &report.trajectory else {
            println!("{label}: {:?}, no trajectory", report.status);
            continue;
        };
        let over_terrain = verify::verify(&terrain, tr);
        let t = over_terrain.terrain.as_ref().expect("terrain figures");
        println!(
            "{label:10}  status {:?}, arrival {} s, objective {:.3}, solve {:.1} s (wall {:.1} s); \
             over the terrain: true masked exposure {:.4e} D·s, least clearance {:.1} m, masked {:?}, verifier {}",
            report.status,
            report.arrival_time_s().unwrap_or(f64::NAN),
            report.objective.unwrap_or(f64::NAN),
            report.solve_time_s,
            wall,
            over_terrain.exposure_true,
            t.least_clearance_m,
            t.masked_share
                .iter()
                .map(|m| format!("{:.0} %", 100.0 * m))
                .collect::<Vec<_>>(),
            if over_terrain.passed {
                "passed"
            } else {
                "FAILED"
            },
        );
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
        plot::plot_trajectories(&terrain, &tracks, &out)?;
    }
    Ok(())
}
