//! The trade-off where it is real (low altitude): the weight sweep is monotone and the
//! ε-constraint front is monotone, holds both extremes and finds a point no weight finds.

use uavmilp::observe::Quiet;
use uavmilp::tradeoff::{FrontError, front, sweep};
use uavmilp::{PlanOptions, PlanStatus, Scenario};

fn low_altitude() -> Scenario {
    Scenario::from_file(std::path::Path::new("tests/data/low-altitude-small.toml")).expect("valid")
}

fn options() -> PlanOptions {
    PlanOptions {
        time_limit_s: Some(120.0),
        ..PlanOptions::default()
    }
}

#[test]
fn more_weight_on_risk_never_arrives_earlier_nor_flies_more_exposed() {
    let s = low_altitude();
    let points = sweep(&s, &[0.0, 10.0, 30.0], &options(), &Quiet).unwrap();
    for p in &points {
        assert_eq!(p.report.status, PlanStatus::Optimal, "μ2 = {}", p.parameter);
        assert!(p.report.has_verified_trajectory());
    }
    for w in points.windows(2) {
        let (a, b) = (&w[0].report, &w[1].report);
        let (ea, eb) = (a.exposure.unwrap(), b.exposure.unwrap());
        assert!(
            a.arrival_step() <= b.arrival_step(),
            "arrival must not decrease"
        );
        // Optimality alone guarantees the linearised exposure does not increase.
        assert!(eb.exposure_linear <= ea.exposure_linear + 1e-9);
        // The true exposure is not guaranteed by the model (the fit is off by up to ~100 %
        // at this altitude), but on this scenario it falls too.
        assert!(
            eb.exposure_true <= ea.exposure_true + 1e-9,
            "true exposure rose: {} → {}",
            ea.exposure_true,
            eb.exposure_true
        );
    }
    let (first, last) = (&points[0].report, &points[2].report);
    assert!(
        last.arrival_step() > first.arrival_step(),
        "the trade-off is real: risk buys time"
    );
}

#[test]
fn the_front_is_monotone_and_spans_both_extremes() {
    let s = low_altitude();
    let front = front(&s, 2, &options(), &Quiet).unwrap();
    assert!(front.is_complete(), "{:?}", front.notes);
    let pts = front.points;
    assert!(pts.len() >= 3, "{} points", pts.len());
    for w in pts.windows(2) {
        assert!(w[0].arrival_time_s < w[1].arrival_time_s);
        assert!(
            w[1].exposure_linear < w[0].exposure_linear,
            "more time must buy less exposure"
        );
    }
    // The extremes: the fastest arrival (as with μ2 = 0) and the least exposure of all.
    let fastest = sweep(&s, &[0.0], &options(), &Quiet).unwrap();
    assert!((pts[0].arrival_time_s - fastest[0].report.arrival_time_s().unwrap()).abs() < 1e-9);
    assert!(pts.first().unwrap().supported && pts.last().unwrap().supported);
    for p in &pts {
        assert!(p.report.has_verified_trajectory());
    }
}

/// Regression (#16): the least-exposure extreme was fed back as a budget equal to itself and
/// the re-solve was infeasible by round-off, so `uavmilp front` on the built-in scenario failed.
#[test]
fn the_front_of_the_paper_scenario_survives_its_own_least_exposure_extreme() {
    let s = Scenario::paper_fig6();
    let front = front(&s, 1, &options(), &Quiet).unwrap();
    assert!(front.is_complete(), "{:?}", front.notes);
    assert!(!front.points.is_empty());
    for p in &front.points {
        assert_eq!(p.report.status, PlanStatus::Optimal);
        assert!(p.report.has_verified_trajectory());
    }
}

/// Regression (#16): a limit at an extreme gave "no front" and nothing else. Now the points
/// found come back, each a verified trajectory with its status, and every solve that did not
/// end optimal is named in a note.
#[test]
fn a_time_limit_costs_points_not_the_front() {
    let s = Scenario::from_file(std::path::Path::new("scenarios/paper-low-altitude.toml"))
        .expect("valid");
    let tight = PlanOptions {
        time_limit_s: Some(0.3),
        ..PlanOptions::default()
    };
    match front(&s, 2, &tight, &Quiet) {
        Ok(front) => {
            for p in &front.points {
                assert!(p.report.has_verified_trajectory());
            }
            let unproven = front
                .points
                .iter()
                .filter(|p| p.report.status != PlanStatus::Optimal)
                .count();
            assert!(
                front.notes.len() >= unproven,
                "every point not proven optimal has its note: {:?}",
                front.notes
            );
            assert!(!front.is_complete(), "0.3 s cannot prove this front");
        }
        Err(FrontError::NoPoint { notes }) => {
            assert!(notes.iter().any(|n| n.contains("time limit")), "{notes:?}");
        }
        Err(e) => panic!("{e}"),
    }
}
