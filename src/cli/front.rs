//! `uavmilp front`: the Pareto front of arrival time against exposure, as a table, JSON and
//! pictures of the front and its trajectories.

use std::process::ExitCode;

use anyhow::Context;

use uavmilp::output::plot::{self, Track};
use uavmilp::output::{self, json};
use uavmilp::tradeoff;

use super::args::{FrontArgs, load};
use super::progress;

pub(crate) fn run(args: FrontArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.solver.apply(load(args.scenario.as_deref())?);
    let options = args.solver.options()?;
    for (flag, path) in [
        ("--plot", &args.plot),
        ("--plot-trajectories", &args.plot_trajectories),
    ] {
        if let Some(path) = path {
            plot::check_picture_path(path).context(flag)?;
        }
    }
    let bar = progress::Counter::new(args.points + 2, "front");
    let points = match tradeoff::front(&scenario, args.points, &options, &bar) {
        Ok(points) => points,
        Err(e) => {
            bar.finish();
            eprintln!("uavmilp: no front: {e}");
            return Ok(ExitCode::from(super::EXIT_NO_TRAJECTORY));
        }
    };
    bar.finish();
    let rows: Vec<tradeoff::Row> = points
        .iter()
        .map(|p| tradeoff::Row::of(p.budget, &p.report, Some(p.supported)))
        .collect();
    print!("{}", tradeoff::table("budget ε", &rows));
    if let Some(caps) = tradeoff::caps_line(&scenario, true) {
        println!("{caps}");
    }
    let mut files = Vec::new();
    if let Some(path) = &args.json {
        let entries: Vec<serde_json::Value> = points
            .iter()
            .map(|p| {
                serde_json::json!({
                    "budget": p.budget,
                    "arrival_time_s": p.arrival_time_s,
                    "exposure_linear": p.exposure_linear,
                    "exposure_true": p.exposure_true,
                    "supported": p.supported,
                    "report": json::JsonReport::of(&p.report),
                })
            })
            .collect();
        files.push((
            path.clone(),
            serde_json::to_string_pretty(&entries)?.into_bytes(),
        ));
    }
    if let Some(path) = &args.plot {
        let marks: Vec<plot::FrontMark> = points
            .iter()
            .map(|p| plot::FrontMark {
                arrival_time_s: p.arrival_time_s,
                exposure_linear: p.exposure_linear,
                exposure_true: p.exposure_true,
                supported: p.supported,
            })
            .collect();
        let title = format!("{}: time vs exposure", scenario.display_name());
        files.push((path.clone(), plot::render_front(&title, &marks, path)?));
    }
    if let Some(path) = &args.plot_trajectories {
        let tracks: Vec<Track> = points
            .iter()
            .map(|p| Track {
                label: format!("t = {} s", p.arrival_time_s),
                report: &p.report,
            })
            .collect();
        files.push((
            path.clone(),
            plot::render_trajectories(&scenario, &tracks, path)?,
        ));
    }
    output::write_all_atomic(&files)?;
    Ok(ExitCode::SUCCESS)
}
