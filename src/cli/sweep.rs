//! `uavmilp sweep`: one solve per risk weight, in parallel, as a table, JSON and a picture
//! of the trajectories overlaid (the paper's Figure 6).

use std::process::ExitCode;

use uavmilp::output::json;
use uavmilp::output::plot::{self, Track};
use uavmilp::tradeoff;

use super::args::{SweepArgs, load};
use super::outputs::{self, Kind, Outputs, say, sayln};
use super::{exit_code, progress};

pub(crate) fn run(args: SweepArgs) -> anyhow::Result<ExitCode> {
    let scenario = args.solver.apply(
        load(args.scenario.as_deref())?,
        args.scenario.as_deref(),
        &[],
    )?;
    super::args::refuse_receding(&scenario, "sweep")?;
    for &mu in &args.mu_risk {
        anyhow::ensure!(
            mu.is_finite() && mu >= 0.0,
            "--mu-risk {mu}: expected finite weights ≥ 0"
        );
    }
    let options = args.solver.options()?;
    let mut outputs = Outputs::default();
    outputs.add("--plot", args.plot.as_ref(), Kind::Picture);
    outputs.add("--json", args.json.as_ref(), Kind::Text);
    outputs.check()?;
    let bar = progress::Counter::new(args.mu_risk.len(), "sweep");
    let points = tradeoff::sweep(&scenario, &args.mu_risk, &options, &bar)?;
    bar.finish();
    let rows: Vec<tradeoff::Row> = points
        .iter()
        .map(|p| tradeoff::Row::of(Some(p.parameter), &p.report, None))
        .collect();
    say!("{}", tradeoff::table("μ2", &rows));
    if let Some(caps) = tradeoff::caps_line(&scenario, false) {
        sayln!("{caps}");
    }
    let mut files = Vec::new();
    if let Some(path) = &args.json {
        let entries: Vec<serde_json::Value> = points
            .iter()
            .map(|p| serde_json::json!({"mu_risk": p.parameter, "report": json::JsonReport::of(&p.report)}))
            .collect();
        files.push((
            path.clone(),
            serde_json::to_string_pretty(&entries)?.into_bytes(),
        ));
    }
    if let Some(path) = &args.plot {
        let tracks: Vec<Track> = points
            .iter()
            .map(|p| Track {
                label: format!("μ2 = {}", p.parameter),
                report: &p.report,
            })
            .collect();
        files.push((
            path.clone(),
            plot::render_trajectories(&scenario, &tracks, path)?,
        ));
    }
    outputs::write(files)?;
    let all = points.iter().all(|p| p.report.has_verified_trajectory());
    Ok(exit_code(all))
}
