//! Locations that hold more than one agent (`capacity`), with the real engines: CP-SAT's plan, SymK's
//! on the classical encoding (counts of agents) and ENHSP-opt's on the numeric one (`agents_at` below
//! `capacity`) travel the same proven least, replay, and use the room the paper's rule does not give;
//! under that rule the same missions have no plan (proven) or finish later.

use crate::common;
use orchestrate::error::exit;
use orchestrate::mission::{Mission, Objective};
use orchestrate::plan::schedule::Schedule;
use orchestrate::planner::{Engine, KeptPlan, PlannerConfig, plan_mission};
use orchestrate::stages::Stages;
use orchestrate::workers::planner::PlannerWorker;

fn planned(mission: &Mission, config: PlannerConfig, planner: &mut PlannerWorker) -> orchestrate::Result<KeptPlan> {
    let stages = &mut Stages::new(Default::default(), orchestrate::workers::clock::monotonic());
    plan_mission(mission, &config, planner, stages).0
}

fn by(engine: Engine) -> PlannerConfig {
    PlannerConfig { engine, ..PlannerConfig::default() }
}

fn fixture(name: &str) -> Mission {
    orchestrate::files::read_mission(&common::root().join(format!("tests/fixtures/{name}.json"))).unwrap()
}

/// The mission with every location back to the paper's capacity of one.
fn one_per_location(mission: &Mission) -> Mission {
    let mut spec = mission.to_spec();
    for l in &mut spec.locations {
        l.capacity = None;
    }
    Mission::from_spec(&mission.name, &spec).unwrap()
}

#[test]
#[ignore = "heavy: cpsat, symk-opt and enhsp-opt on two missions with a bay, and on the same without it (~15 s)"]
fn every_engine_uses_a_bay_that_holds_two_and_finds_no_plan_without_it() {
    let mut planner = PlannerWorker::new();
    let bay = fixture("corridor-bay");
    for engine in [Engine::Cpsat, Engine::SymkOpt, Engine::EnhspOpt] {
        let kept = planned(&bay, by(engine), &mut planner).unwrap_or_else(|e| panic!("{engine}: {e}"));
        kept.plan.replay(&bay).unwrap_or_else(|e| panic!("{engine}: {e}"));
        // Each agent walks the corridor once (2 + 2), the least any plan travels; both on l2 at once.
        assert_eq!((kept.travel, kept.proven_optimal()), (4.0, true), "{engine}: {}", kept.plan.to_text());
        assert!(one_per_location(&bay).capacities.iter().all(|&c| c == 1));
        assert!(kept.plan.replay(&one_per_location(&bay)).is_err(), "{engine}: the plan needs the bay");
        // a and b cross on l2 in [0, 1] and [1, 2]: done at 3 (a move and an attempt a unit each).
        assert_eq!(Schedule::nominal(&bay, &kept.plan).makespan, 3.0, "{engine}: {}", kept.plan.to_text());
    }
    // Without the bay no order of moves lets them pass: proven, by cpsat's search and by SymK.
    let narrow = one_per_location(&bay);
    for engine in [Engine::Cpsat, Engine::SymkOpt] {
        match planned(&narrow, by(engine), &mut planner) {
            Err(e) => assert_eq!(e.exit_code(), exit::UNSOLVABLE, "{engine}: {e}"),
            Ok(k) => panic!("{engine}: a plan where none exists: {}", k.plan.to_text()),
        }
    }
    // The ward: the robots cross in the corridor; every engine travels the least 18 with the bay and
    // without it (one robot waits instead of stepping aside).
    let ward = fixture("ward-corridor");
    for mission in [ward.clone(), one_per_location(&ward)] {
        for engine in [Engine::Cpsat, Engine::SymkOpt, Engine::EnhspOpt] {
            let kept = planned(&mission, by(engine), &mut planner).unwrap_or_else(|e| panic!("{engine}: {e}"));
            kept.plan.replay(&mission).unwrap();
            assert_eq!((kept.travel, kept.proven_optimal()), (18.0, true), "{engine}");
        }
    }
}

#[test]
#[ignore = "heavy: cpsat's makespan objective on the ward with its bay and without it (~4 s)"]
fn the_wards_bay_lets_both_robots_finish_at_their_own_soonest() {
    let mut planner = PlannerWorker::new();
    let config =
        PlannerConfig { engine: Engine::Cpsat, objective: Some(Objective::Makespan), ..PlannerConfig::default() };
    let ward = fixture("ward-corridor");
    // Each robot alone: four moves and an attempt, a unit each; no plan finishes before 5.
    let bay = planned(&ward, config.clone(), &mut planner).unwrap();
    bay.plan.replay(&ward).unwrap();
    assert_eq!(Schedule::nominal(&ward, &bay.plan).makespan, 5.0, "{}", bay.plan.to_text());
    // Single file, one robot waits for the other (or steps aside): later, and the plan replays there.
    let narrow = one_per_location(&ward);
    let kept = planned(&narrow, config, &mut planner).unwrap();
    kept.plan.replay(&narrow).unwrap();
    let makespan = Schedule::nominal(&narrow, &kept.plan).makespan;
    assert!(makespan > 5.0, "{makespan}: {}", kept.plan.to_text());
}
