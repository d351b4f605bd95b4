//! Arbitrary bytes → a small scenario with bounded parameters → validate → fit the risk table
//! → the pre-solve checks (free-space grid, grid-path bounds) → build the canonical, the paper
//! and the strengthened models, the latter with the grid-path inequalities (no solving).
//! Every column bound, row bound, coefficient and cost must be non-NaN, finite where it must
//! be, and lower ≤ upper; every exposure bound finite and ≥ 0.

#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use uavmilp::analysis::Analysis;
use uavmilp::model::{self, BuildOptions, Milp};
use uavmilp::risk::{DetectionModel, RiskTable};
use uavmilp::scenario::{
    FitKind, Formulation, Mission, ModelOptions, Objective, Obstacle, Radar, Region, Risk,
    Scenario, SolverSettings, Time, Vehicle, Waypoint, validate,
};

/// A number in [lo, hi] from one byte-derived u16.
fn span(u: &mut Unstructured<'_>, lo: f64, hi: f64) -> arbitrary::Result<f64> {
    let k: u16 = u.arbitrary()?;
    Ok(lo + (hi - lo) * f64::from(k) / f64::from(u16::MAX))
}

fn point(u: &mut Unstructured<'_>, x: [f64; 2], y: [f64; 2]) -> arbitrary::Result<[f64; 2]> {
    Ok([span(u, x[0], x[1])?, span(u, y[0], y[1])?])
}

fn range_in(u: &mut Unstructured<'_>, r: [f64; 2]) -> arbitrary::Result<[f64; 2]> {
    let a = span(u, r[0], r[1])?;
    let b = span(u, r[0], r[1])?;
    Ok([a.min(b), a.max(b)])
}

fn breaks(u: &mut Unstructured<'_>, r: [f64; 2], cells: u32) -> arbitrary::Result<Vec<f64>> {
    let mut inner: Vec<f64> = (1..cells)
        .map(|_| span(u, r[0], r[1]))
        .collect::<arbitrary::Result<_>>()?;
    inner.sort_by(f64::total_cmp);
    let mut b = vec![r[0] - span(u, 0.0, 1.0)?];
    b.extend(inner);
    b.push(r[1] + span(u, 0.0, 1.0)?);
    Ok(b)
}

fn scenario(u: &mut Unstructured<'_>) -> arbitrary::Result<Scenario> {
    let half_x = span(u, 0.5, 20.0)?;
    let half_y = span(u, 0.5, 20.0)?;
    let cx = span(u, -50.0, 50.0)?;
    let cy = span(u, -50.0, 50.0)?;
    let region = Region {
        x_km: [cx - half_x, cx + half_x],
        y_km: [cy - half_y, cy + half_y],
    };
    let v_max_kmh = span(u, 10.0, 2000.0)?;
    let vehicle = Vehicle {
        v_max_kmh,
        u_max_ms2: span(u, 0.05, 50.0)?,
        polygon_sides: u.int_in_range(3..=32)?,
        altitude_km: span(u, 0.1, 20.0)?,
        rcs_axis_ratio: span(u, 0.05, 2.0)?,
        limit_polygon: Default::default(),
    };
    let obstacles = (0..u.int_in_range(0..=2)?)
        .map(|_| {
            Ok(Obstacle {
                x_km: range_in(u, region.x_km)?,
                y_km: range_in(u, region.y_km)?,
            })
        })
        .collect::<arbitrary::Result<_>>()?;
    let radars = (0..u.int_in_range(0..=2)?)
        .map(|_| {
            Ok(Radar {
                position_km: point(u, [cx - 40.0, cx + 40.0], [cy - 40.0, cy + 40.0])?,
                sigma: span(u, 1e-3, 1e3)?,
                elevation_km: span(u, -1.0, 0.05)?,
            })
        })
        .collect::<arbitrary::Result<_>>()?;
    let waypoints = (0..u.int_in_range(0..=2)?)
        .map(|_| {
            Ok(Waypoint {
                position_km: point(u, region.x_km, region.y_km)?,
                tolerance_km: span(u, 0.0, 0.5)?,
            })
        })
        .collect::<arbitrary::Result<_>>()?;
    let speed = span(u, 0.0, 1.0)? * v_max_kmh * (std::f64::consts::PI / 3.0).cos();
    let heading = span(u, 0.0, std::f64::consts::TAU)?;
    let mission = Mission {
        start_km: point(u, region.x_km, region.y_km)?,
        start_velocity_kmh: [speed * heading.cos(), speed * heading.sin()],
        target_km: point(u, region.x_km, region.y_km)?,
        target_tolerance_km: if u.arbitrary()? {
            0.0
        } else {
            span(u, 0.0, 1.0)?
        },
        waypoints,
    };
    let cells = [u.int_in_range(1..=3)?, u.int_in_range(1..=3)?];
    let explicit: bool = u.arbitrary()?;
    let (x_breaks_km, y_breaks_km) = if explicit {
        (
            Some(breaks(u, region.x_km, cells[0])?),
            Some(breaks(u, region.y_km, cells[1])?),
        )
    } else {
        (None, None)
    };
    let fit = if u.arbitrary()? {
        FitKind::LeastSquares
    } else {
        FitKind::FivePoint
    };
    let five_point_speed_kmh = if u.arbitrary()? {
        Some(span(u, 1.0, v_max_kmh)?)
    } else {
        None
    };
    let objective = Objective {
        mu_time: span(u, 0.0, 10.0)?,
        mu_risk: if u.arbitrary()? {
            0.0
        } else {
            span(u, 0.0, 1e5)?
        },
        exposure_budget: if u.arbitrary()? {
            Some(span(u, 0.0, 1.0)?)
        } else {
            None
        },
        detection_probability_max: None,
    };
    Ok(Scenario {
        name: Some("fuzz".into()),
        vehicle,
        time: Time {
            dt_s: span(u, 0.5, 60.0)?,
            horizon_steps: u.int_in_range(1..=8)?,
        },
        mission,
        region,
        obstacles,
        radars,
        detection: Default::default(),
        risk: Risk {
            cells,
            x_breaks_km,
            y_breaks_km,
            fit,
            five_point_speed_kmh,
            five_points: None,
            heading_sectors: None,
            radial_wedges: None,
        },
        objective,
        solver: SolverSettings::default(),
        model: ModelOptions {
            formulation: Formulation::default(),
            interstep_avoidance: u.arbitrary()?,
        },
        geo: None,
        receding: None,
    })
}

/// Every number in the MILP is sane.
fn check(milp: &Milp, what: &str) {
    for c in &milp.columns {
        assert!(
            !c.lower.is_nan() && !c.upper.is_nan(),
            "{what}: column {} has a NaN bound [{}, {}]",
            c.name,
            c.lower,
            c.upper
        );
        assert!(
            c.lower != f64::INFINITY && c.upper != f64::NEG_INFINITY,
            "{what}: column {} has an impossible infinite bound [{}, {}]",
            c.name,
            c.lower,
            c.upper
        );
        assert!(
            c.lower <= c.upper,
            "{what}: column {} has lower > upper: [{}, {}]",
            c.name,
            c.lower,
            c.upper
        );
        assert!(
            c.cost.is_finite(),
            "{what}: column {} cost {}",
            c.name,
            c.cost
        );
        if c.integer {
            assert!(
                c.lower.is_finite() && c.upper.is_finite(),
                "{what}: integer column {} unbounded [{}, {}]",
                c.name,
                c.lower,
                c.upper
            );
        }
    }
    for r in &milp.rows {
        assert!(
            !r.lower.is_nan() && !r.upper.is_nan(),
            "{what}: row {} has a NaN bound [{}, {}]",
            r.name,
            r.lower,
            r.upper
        );
        assert!(
            r.lower != f64::INFINITY && r.upper != f64::NEG_INFINITY,
            "{what}: row {} has an impossible infinite bound [{}, {}]",
            r.name,
            r.lower,
            r.upper
        );
        assert!(
            r.lower <= r.upper,
            "{what}: row {} has lower > upper: [{}, {}]",
            r.name,
            r.lower,
            r.upper
        );
        for (v, a) in &r.terms {
            assert!(
                a.is_finite(),
                "{what}: row {} coefficient {a} on column {}",
                r.name,
                v.0
            );
            assert!(
                v.0 < milp.columns.len(),
                "{what}: row {} uses column {} of {}",
                r.name,
                v.0,
                milp.columns.len()
            );
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let Ok(s) = scenario(&mut u) else { return };
    if validate(&s).is_err() {
        return;
    }
    if std::env::var_os("UAVMILP_FUZZ_SHOW").is_some() {
        // To turn a crash into a regression test: the scenario this input maps to.
        eprintln!("{s:#?}");
    }
    let detection = DetectionModel::from_scenario(&s);
    let table = RiskTable::from_scenario(&s, &detection);
    for cell in &table.cells {
        let p = cell.plane;
        assert!(
            [p.a, p.b, p.c, p.d, p.e].iter().all(|c| c.is_finite()),
            "non-finite plane {p:?} on cell {cell:?}"
        );
    }
    let analysis = Analysis::of(&s, &table);
    let _ = analysis.obvious_infeasibility();
    let _ = analysis.earliest_arrival();
    let floors = analysis
        .exposure_floor_by_arrival()
        .expect("fuzz scenarios are small");
    for (t, e) in floors.iter().enumerate() {
        if let Some(e) = e {
            assert!(e.is_finite() && *e >= 0.0, "exposure bound {e} at arrival {t}");
        }
    }
    check(&model::build(&s, &table).milp, "canonical");
    check(&model::build_paper(&s, &table).milp, "paper");
    // A strengthened build may prove the model infeasible instead; that is not a defect.
    let arrivals = std::iter::once(None).chain((1..=s.time.horizon_steps as usize).map(Some));
    for t in arrivals {
        if let Ok(mut built) = model::build_from(&analysis, BuildOptions::strengthened(t)) {
            check(&built.milp, &format!("strengthened({t:?})"));
            if let Some(t) = t {
                model::add_path_cuts(&mut built, &analysis, t, None);
                check(&built.milp, &format!("strengthened({t}) with path cuts"));
            }
        }
    }
});
