//! Limits and repeatability: the time limit is honoured within a small margin, a run that
//! stops at it says so (with its gap, and a verified trajectory when it has one), and the
//! same scenario gives the same trajectory twice.

use std::time::Instant;

use uavmilp::{PlanOptions, PlanStatus, Scenario, plan};

fn low_altitude_hard() -> Scenario {
    let mut s = Scenario::from_file(std::path::Path::new("scenarios/paper-low-altitude.toml"))
        .expect("valid");
    s.objective.mu_risk = 200.0;
    s
}

#[test]
fn the_time_limit_is_honoured_and_reported() {
    let s = low_altitude_hard();
    for limit in [0.5, 2.0] {
        let options = PlanOptions {
            time_limit_s: Some(limit),
            ..PlanOptions::default()
        };
        let start = Instant::now();
        let r = plan(&s, &options).unwrap();
        let elapsed = start.elapsed().as_secs_f64();
        // The limit bounds the search; fitting and the analysis come before it (the build time,
        // most of a second in a debug build), and reading back takes milliseconds.
        assert!(
            elapsed < limit + r.build_time_s + 0.5,
            "limit {limit} s, build {:.3} s, took {elapsed:.3} s",
            r.build_time_s
        );
        assert_eq!(
            r.status,
            PlanStatus::TimeLimit,
            "this scenario takes far longer than {limit} s"
        );
        if r.trajectory.is_some() {
            assert!(r.has_verified_trajectory(), "{:?}", r.verification);
            let gap = r.mip_gap.expect("a trajectory at a limit has a gap");
            assert!(gap > 0.0, "not proven optimal, so the gap is open");
            assert!(r.best_bound.unwrap() <= r.objective.unwrap());
        }
    }
}

#[test]
fn the_same_scenario_gives_the_same_trajectory() {
    let mut s = Scenario::paper_fig6();
    s.objective.mu_risk = 2.7e4;
    let a = plan(&s, &PlanOptions::default()).unwrap();
    let b = plan(&s, &PlanOptions::default()).unwrap();
    assert_eq!(a.status, PlanStatus::Optimal);
    // Bit for bit: one thread and a fixed seed.
    let bits = |r: &uavmilp::Report| -> Vec<u64> {
        r.trajectory
            .as_ref()
            .unwrap()
            .states
            .iter()
            .flat_map(|st| {
                [
                    st.position_km[0],
                    st.position_km[1],
                    st.velocity_kms[0],
                    st.velocity_kms[1],
                ]
            })
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.objective.map(f64::to_bits), b.objective.map(f64::to_bits));
}
