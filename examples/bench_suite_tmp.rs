//! Throwaway: runs the whole benchmark suite and writes benches/results.{md,json}.
use uavmilp::Scenario;
use uavmilp::bench::{self, BenchOptions};

fn main() {
    let limit: f64 = std::env::args().nth(1).map_or(60.0, |a| a.parse().unwrap());
    let files = bench::scenario_files("benches/scenarios".as_ref()).unwrap();
    let scenarios: Vec<Scenario> = files.iter().map(|f| Scenario::from_file(f).unwrap()).collect();
    let options = BenchOptions {
        time_limit_s: limit,
        ..BenchOptions::default()
    };
    let rows = bench::run(&scenarios, &options, |line| eprintln!("{line}"));
    std::fs::write("benches/results.md", bench::markdown(&rows, &options)).unwrap();
    std::fs::write("benches/results.json", bench::json(&rows)).unwrap();
    let issues = bench::check_agreement(&rows);
    for i in &issues {
        eprintln!("DISAGREEMENT: {i}");
    }
    std::process::exit(i32::from(!issues.is_empty()));
}
