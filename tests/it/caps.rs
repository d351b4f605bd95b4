//! A cap the user states holds in truth (issue #19): by default the budget row sums
//! conservative planes, so the exact P_detect of the plan is within the cap; with
//! `objective.cap_on = "fit"` the least-squares fit under-rates the risk and the plan breaks
//! the cap, which the verifier reports as a warning, and as a failure under the default.

use std::path::Path;

use crate::common::{radar_with_waypoint, scenario};
use uavmilp::scenario::{CapOn, FitKind, Formulation};
use uavmilp::verify::{ViolationKind, verify};
use uavmilp::{PlanOptions, PlanStatus, Report, Scenario, plan};

fn optimal(s: &Scenario, formulation: Formulation, what: &str) -> Report {
    let r = plan(
        s,
        &PlanOptions {
            time_limit_s: Some(120.0),
            formulation: Some(formulation),
            ..PlanOptions::default()
        },
    )
    .expect("planning runs");
    assert_eq!(r.status, PlanStatus::Optimal, "{what}: {:?}", r.message);
    r
}

#[test]
fn the_default_keeps_the_cap_in_truth_where_the_fit_broke_it() {
    let mut guaranteed =
        Scenario::from_file(Path::new("scenarios/radar-probability.toml")).expect("valid scenario");
    // With μ2 = 0 every trajectory of the earliest arrival under the cap is optimal, and
    // which one the solver returns moves with the model (at the file's 5 % the reachable
    // bands of 2026-12-22 led it to one within the cap in truth): at 4 % the fit's cap lets
    // every such plan fly far closer than the exact P_detect allows.
    guaranteed.objective.detection_probability_max = Some(0.04);
    let p_max = guaranteed.objective.detection_probability_max.unwrap();
    assert_eq!(guaranteed.objective.cap_on, CapOn::Guaranteed);
    let mut on_fit = guaranteed.clone();
    on_fit.objective.cap_on = CapOn::Fit;

    // Yesterday's default: passed, yet the exact P_detect is above the cap (kept as a warning).
    let r = optimal(&on_fit, Formulation::Decomposed, "cap on the fit");
    let v = r.verification.as_ref().unwrap();
    let p_fit = v.detection_probability.unwrap();
    assert!(p_fit > p_max, "P_detect {p_fit} vs cap {p_max}");
    assert!(v.passed);
    assert_eq!(v.cap_excess.as_ref().unwrap().kind, ViolationKind::Cap);
    // The same trajectory judged under the default: FAILED, kind cap.
    let judged = verify(&guaranteed, r.trajectory.as_ref().unwrap());
    assert!(!judged.passed);
    assert!(
        judged
            .violations
            .iter()
            .any(|x| x.kind == ViolationKind::Cap && x.message.contains("P_detect")),
        "{:?}",
        judged.violations
    );

    // The default: the cap holds in truth and the verifier passes.
    let r = optimal(&guaranteed, Formulation::Decomposed, "cap guaranteed");
    let v = r.verification.as_ref().unwrap();
    let p = v.detection_probability.unwrap();
    assert!(p <= p_max, "P_detect {p} vs cap {p_max}");
    assert!(v.passed && v.cap_excess.is_none(), "{:?}", v.violations);
}

#[test]
fn every_formulation_keeps_the_guaranteed_cap_and_finds_the_same_optimum() {
    // A budget between the least and the fastest route's conservative exposure, so that it
    // binds but can be kept.
    let conservative = |budget: Option<f64>, mu_risk: f64| {
        let mut s = scenario(&radar_with_waypoint(mu_risk, budget));
        s.risk.fit = FitKind::Conservative;
        s
    };
    let fastest = optimal(&conservative(None, 0.0), Formulation::Decomposed, "fastest");
    let calm = optimal(&conservative(None, 1e4), Formulation::Decomposed, "calm");
    let (e_fast, e_calm) = (
        fastest.exposure.unwrap().exposure_linear,
        calm.exposure.unwrap().exposure_linear,
    );
    assert!(e_calm < e_fast, "{e_calm} < {e_fast}");
    let budget = 0.5 * (e_calm + e_fast);
    let s = scenario(&radar_with_waypoint(0.0, Some(budget)));
    assert_eq!(s.risk.fit, FitKind::LeastSquares);
    let mut objectives = Vec::new();
    for formulation in [
        Formulation::Decomposed,
        Formulation::Canonical,
        Formulation::Paper,
    ] {
        let r = optimal(&s, formulation, &format!("{formulation:?}"));
        let v = r.verification.as_ref().unwrap();
        assert!(v.passed, "{formulation:?}: {:?}", v.violations);
        assert!(
            v.exposure_true <= budget,
            "{formulation:?}: true {} vs cap {budget}",
            v.exposure_true
        );
        objectives.push(r.objective.unwrap());
    }
    for j in &objectives {
        assert!(
            (j - objectives[0]).abs() <= 1e-6 * objectives[0].abs(),
            "{objectives:?}"
        );
    }
    // The cap on the guaranteed planes is no looser than on the fit: never faster.
    let mut on_fit = s.clone();
    on_fit.objective.cap_on = CapOn::Fit;
    let fit = optimal(&on_fit, Formulation::Decomposed, "on the fit");
    assert!(fit.objective.unwrap() <= objectives[0] * (1.0 + 1e-9));
}

#[test]
fn a_conservative_fit_with_heading_sectors_still_keeps_the_cap() {
    // The sectors' fit folds the least sector constant into each plane and may lower it, so
    // the conservative fit's own planes no longer bound the risk: the cap needs planes of
    // its own (before, this plan had P_detect 12.8 % against the 5 % cap).
    let mut s = Scenario::from_file(Path::new("scenarios/radar-heading.toml")).unwrap();
    assert!(s.risk.heading_sectors.is_some());
    s.risk.fit = FitKind::Conservative;
    let r = optimal(&s, Formulation::Decomposed, "conservative with sectors");
    let v = r.verification.as_ref().unwrap();
    let p = v.detection_probability.unwrap();
    assert!(
        p <= s.objective.detection_probability_max.unwrap(),
        "P_detect {p}"
    );
    assert!(v.passed, "{:?}", v.violations);
}
