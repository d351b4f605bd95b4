//! The observer of long work: each driver reports every iteration it runs, once started and
//! once finished, numbered as its result numbers them, and observing changes no result.

use std::sync::Mutex;

use uavmilp::observe::{Observer, Quiet, Solved, plan_observed};
use uavmilp::receding::{self, Iteration, RecedingOptions};
use uavmilp::refine::{RefineOptions, Round, refine};
use uavmilp::tradeoff::{Point, sweep};
use uavmilp::{PlanOptions, PlanStatus, Scenario, plan};

use crate::common::{radar_with_waypoint, scenario};

/// One event as an observer saw it.
#[derive(Debug, Clone, PartialEq)]
enum Event {
    Started(usize),
    Improved(usize),
    Finished(usize),
}

/// Every event, in order, and each finished iteration's detail as `keep` sees it.
struct Record<D, T> {
    events: Mutex<Vec<Event>>,
    details: Mutex<Vec<(usize, T)>>,
    keep: fn(&D) -> T,
}

impl<D, T: Send> Record<D, T> {
    fn new(keep: fn(&D) -> T) -> Record<D, T> {
        Record {
            events: Mutex::new(Vec::new()),
            details: Mutex::new(Vec::new()),
            keep,
        }
    }

    fn events(&self) -> Vec<Event> {
        self.events.lock().unwrap().clone()
    }

    fn details(self) -> Vec<(usize, T)> {
        let mut d = self.details.into_inner().unwrap();
        d.sort_by_key(|(index, _)| *index);
        d
    }
}

impl<D, T: Send> Observer<D> for Record<D, T> {
    fn started(&self, index: usize) {
        self.events.lock().unwrap().push(Event::Started(index));
    }
    fn improved(&self, index: usize) {
        self.events.lock().unwrap().push(Event::Improved(index));
    }
    fn finished(&self, index: usize, detail: &D) {
        self.events.lock().unwrap().push(Event::Finished(index));
        self.details
            .lock()
            .unwrap()
            .push((index, (self.keep)(detail)));
    }
}

/// Iterations 0..n each started once, then finished once, with nothing of theirs between
/// (`improved` aside) when `sequential`.
fn assert_well_formed(events: &[Event], n: usize, sequential: bool) {
    for k in 0..n {
        let at = |e: Event| events.iter().position(|x| *x == e);
        let (s, f) = (at(Event::Started(k)), at(Event::Finished(k)));
        assert!(
            s.is_some() && f.is_some() && s < f,
            "iteration {k}: {events:?}"
        );
        let count = |e: Event| events.iter().filter(|x| **x == e).count();
        assert_eq!(count(Event::Started(k)), 1, "{events:?}");
        assert_eq!(count(Event::Finished(k)), 1, "{events:?}");
    }
    let others = |e: &Event| match e {
        Event::Started(k) | Event::Improved(k) | Event::Finished(k) => *k >= n,
    };
    assert!(!events.iter().any(others), "{events:?}");
    if sequential {
        let order: Vec<Event> = events
            .iter()
            .filter(|e| !matches!(e, Event::Improved(_)))
            .cloned()
            .collect();
        let expected: Vec<Event> = (0..n)
            .flat_map(|k| [Event::Started(k), Event::Finished(k)])
            .collect();
        assert_eq!(order, expected);
    }
}

fn fast_paper() -> Scenario {
    let mut s = Scenario::paper_fig6();
    s.objective.mu_risk = 0.0;
    s
}

#[test]
fn a_plan_reports_each_milp_and_its_improvements_and_gives_the_same_report() {
    let s = scenario(&radar_with_waypoint(10.0, None));
    let options = PlanOptions::default();
    let record = Record::new(|d: &Solved| (d.improved, d.result.outcome.incumbent().is_some()));
    let observed = plan_observed(&s, &options, &record).unwrap();
    let plain = plan(&s, &options).unwrap();
    assert_eq!(observed.status, PlanStatus::Optimal);
    assert_eq!(observed.objective, plain.objective);
    assert_eq!(
        observed.trajectory.as_ref().map(|t| &t.states),
        plain.trajectory.as_ref().map(|t| &t.states)
    );
    let events = record.events();
    let details = record.details();
    assert!(!details.is_empty());
    assert_well_formed(&events, details.len(), true);
    // An optimum was found, so some MILP improved on nothing; every improvement is a solve
    // with an incumbent, reported between its start and its end.
    assert!(details.iter().any(|(_, (improved, _))| *improved));
    for (k, (improved, has_incumbent)) in &details {
        assert!(!improved || *has_incumbent);
        assert_eq!(events.contains(&Event::Improved(*k)), *improved);
    }
}

#[test]
fn a_sweep_reports_each_weight_once_in_the_order_of_the_weights() {
    let s = fast_paper();
    let weights = [0.0, 1.0e3, 2.0e3];
    let record = Record::new(|p: &Point| p.parameter);
    let points = sweep(&s, &weights, &PlanOptions::default(), &record).unwrap();
    assert_well_formed(&record.events(), weights.len(), false);
    let seen: Vec<(usize, f64)> = record.details();
    let expected: Vec<(usize, f64)> = points.iter().map(|p| p.parameter).enumerate().collect();
    assert_eq!(seen, expected);
}

#[test]
fn a_refinement_reports_each_round() {
    let s = fast_paper();
    let record = Record::new(|r: &Round| r.cells);
    let r = refine(
        &s,
        &PlanOptions::default(),
        &RefineOptions::new(0.3),
        &record,
    )
    .unwrap();
    assert_well_formed(&record.events(), r.rounds.len(), true);
    let seen: Vec<[usize; 2]> = record.details().into_iter().map(|(_, c)| c).collect();
    let rounds: Vec<[usize; 2]> = r.rounds.iter().map(|r| r.cells).collect();
    assert_eq!(seen, rounds);
}

#[test]
fn a_receding_run_reports_each_replan_and_the_steps_add_up() {
    let s = Scenario::from_file(std::path::Path::new(
        "benches/scenarios/richards-how-3.toml",
    ))
    .unwrap();
    let opts = RecedingOptions {
        horizon_steps: 8,
        execute_steps: 2,
        cost_to_go: true,
    };
    let record = Record::new(|i: &Iteration| i.steps_flown);
    let run = receding::plan_receding(&s, &opts, &PlanOptions::default(), &record).unwrap();
    assert_well_formed(&record.events(), run.iterations.len(), true);
    let flown: Vec<usize> = record.details().into_iter().map(|(_, f)| f).collect();
    let expected: Vec<usize> = run.iterations.iter().map(|i| i.steps_flown).collect();
    assert_eq!(flown, expected);
    let quiet = receding::plan_receding(&s, &opts, &PlanOptions::default(), &Quiet).unwrap();
    assert_eq!(quiet.report.objective, run.report.objective);
}
