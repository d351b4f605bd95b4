//! `uavmilp front`: the Pareto front of arrival time against exposure, as a table, JSON and
//! pictures of the front and its trajectories.

use std::process::ExitCode;

use uavmilp::output::json;
use uavmilp::output::plot::{self, Track};
use uavmilp::tradeoff;

use super::args::{FrontArgs, load};
use super::outputs::{self, Kind, Outputs, say, sayln, tellln};
use super::progress;

/// The most budgets `--points` takes: a front of 100 points costs 200 solves already.
const MAX_POINTS: usize = 100;

pub(crate) fn run(args: FrontArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.solver.apply(
        load(args.scenario.as_deref())?,
        args.scenario.as_deref(),
        &[],
    )?;
    super::args::refuse_receding(&scenario, "front")?;
    let options = args.solver.options()?;
    anyhow::ensure!(
        args.points <= MAX_POINTS,
        "--points {}: expected at most {MAX_POINTS} budgets (each costs two solves)",
        args.points
    );
    let mut outputs = Outputs::default();
    outputs.add("--plot", args.plot.as_ref(), Kind::Picture);
    outputs.add(
        "--plot-trajectories",
        args.plot_trajectories.as_ref(),
        Kind::Picture,
    );
    outputs.add("--json", args.json.as_ref(), Kind::Text);
    outputs.check()?;
    let bar = progress::Counter::new(args.points + 2, "front");
    let front = match tradeoff::front(&scenario, args.points, &options, &bar) {
        Ok(front) => front,
        Err(e) => {
            bar.finish();
            tellln!("uavmilp: no front: {e}");
            return Ok(ExitCode::from(super::EXIT_NO_TRAJECTORY));
        }
    };
    bar.finish();
    for note in &front.notes {
        eprintln!("uavmilp: front incomplete: {note}");
    }
    let points = front.points;
    let rows: Vec<tradeoff::Row> = points
        .iter()
        .map(|p| tradeoff::Row::of(p.budget, &p.report, Some(p.supported)))
        .collect();
    say!("{}", tradeoff::table("budget ε", &rows));
    if let Some(caps) = tradeoff::caps_line(&scenario, true) {
        sayln!("{caps}");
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
        let axis = uavmilp::risk::RiskQuantity::of(&scenario).exposure_axis;
        files.push((
            path.clone(),
            plot::render_front_of(&title, axis, &marks, path)?,
        ));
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
    outputs::write(files)?;
    Ok(ExitCode::SUCCESS)
}
