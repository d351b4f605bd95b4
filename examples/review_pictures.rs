//! Writes the pictures for a person to look at: the paper scenario's trajectories at μ2 = 0
//! and at its own μ2 (PNG and SVG) and its risk maps, into the folder given as the first
//! argument, else `PLOT_CHECK_DIR`, else /tmp/plot-check. A few seconds in release:
//!
//! ```text
//! cargo run --release --example review_pictures -- /tmp/plot-check
//! ```

use std::path::PathBuf;

use uavmilp::output::plot::{Track, plot_risk_maps, plot_trajectories};
use uavmilp::{PlanOptions, Scenario, plan};

fn main() -> Result<(), uavmilp::Error> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .or_else(|| std::env::var("PLOT_CHECK_DIR").ok())
            .unwrap_or_else(|| "/tmp/plot-check".to_string()),
    );
    std::fs::create_dir_all(&dir).map_err(|e| uavmilp::Error::Output {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    let paper = Scenario::paper_fig6();
    let mut fastest = paper.clone();
    fastest.objective.mu_risk = 0.0;
    let fast = plan(&fastest, &PlanOptions::default())?;
    let risky = plan(&paper, &PlanOptions::default())?;
    let tracks = [
        Track {
            label: "μ2 = 0".into(),
            report: &fast,
        },
        Track {
            label: format!("μ2 = {:.1e}", paper.objective.mu_risk),
            report: &risky,
        },
    ];
    plot_trajectories(&paper, &tracks, &dir.join("paper-both.png"))?;
    plot_trajectories(&paper, &tracks[1..], &dir.join("paper-risk.png"))?;
    plot_trajectories(&paper, &tracks[1..], &dir.join("paper-risk.svg"))?;
    for path in plot_risk_maps(&paper, &dir, "png")? {
        println!("wrote {}", path.display());
    }
    println!("wrote the trajectories in {}", dir.display());
    Ok(())
}
