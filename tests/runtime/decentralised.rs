//! Decentralised adaptation (`--decentralised`) on a fleet of 30 tasks and 6 agents planned by the
//! real cpsat: 20 executions whose failures go to the loop, every decision checked against the closed
//! form of the rest of the mission and p_succ; most are the agents' own.

use crate::common::*;
use orchestrate::adapt::{AdaptConfig, Adaptation, Decision, DecisionKind};
use orchestrate::session::Session;

/// P of the rest of the mission by the closed form: each task left succeeds within the attempts its
/// deployed bound leaves it, independently of the others.
fn closed_form_from_now(adaptation: &Adaptation) -> f64 {
    let m = adaptation.mission();
    let bounds = &adaptation.deployed().max_attempts;
    adaptation
        .state()
        .agents
        .iter()
        .flat_map(|a| a.tasks_left.iter().map(move |t| (a, t)))
        .map(|(a, t)| {
            let p = m.capability(&a.agent, t).unwrap().probability_of_success;
            let left = bounds[&a.agent][t] - a.failures.get(t).copied().unwrap_or(0);
            1.0 - (1.0 - p).powi(left as i32)
        })
        .product()
}

#[test]
#[ignore = "heavy: cpsat plans a 30 x 6 fleet, then 20 adaptive executions are decided (~10 s)"]
fn decentralised_decisions_keep_p_succ_on_20_failure_streams_and_most_are_the_agents_own() {
    let dir = tempfile::tempdir().unwrap();
    let run = crate::common::fleet::likely_fleet_run(dir.path());
    let mut session = Session::default();
    let config = AdaptConfig { decentralised: true, ..AdaptConfig::default() };
    let knowledge = orchestrate::monitor::knowledge(&run, config).unwrap();
    let p_succ = knowledge.mission().requirements.mission_probability_of_success;
    let (mut decisions, mut local, mut changed) = (0, 0, 0);
    for seed in 0..20 {
        let mut check = |a: &Adaptation, d: &Decision| {
            decisions += 1;
            if d.decision == DecisionKind::NoPlan {
                // The mission's own answer: nothing in the set, and no re-plan in a simulation.
                assert!(d.decided_by.is_none() && d.reason.is_some(), "{d:?}");
                return;
            }
            let p = d.probability_of_success.unwrap();
            assert!(p >= p_succ, "seed {seed}: {d:?}");
            orchestrate::assert_near!(p, closed_form_from_now(a), 1e-12, "seed {seed}: {d:?}");
            if d.decided_by.is_some() {
                local += 1;
                changed += usize::from(d.decision == DecisionKind::A1);
                assert!(d.stages.is_empty(), "a local decision re-runs no stage: {d:?}");
            }
        };
        orchestrate::simulate::observed(&knowledge, seed, &mut session, &mut check).unwrap();
    }
    eprintln!("{decisions} decisions, {local} by an agent alone ({changed} of them new bounds)");
    assert!(decisions >= 20, "the streams hold {decisions} failures only");
    assert!(2 * local >= decisions, "{local} of {decisions} decided locally");
    assert!(changed > 0, "no agent had to change its bounds: the shares were never tested");
}

#[test]
fn an_agent_decides_on_its_own_failures_until_it_cannot_keep_its_share_and_the_mission_replans() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let mut session = Session::default();
    let mut adaptation =
        orchestrate::monitor::knowledge(&run, AdaptConfig { decentralised: true, ..AdaptConfig::default() }).unwrap();
    let p_succ = adaptation.mission().requirements.mission_probability_of_success;
    // worker2's t1l4 fails at 1, 2, 3 and 4: each time worker2 alone raises its bound, the others'
    // untouched; its fifth failure spends its last attempt, and the mission re-plans (A3).
    for t in 1..=5 {
        let failure = orchestrate::adapt::Event {
            time: f64::from(t),
            change: orchestrate::adapt::Change::TaskFailure { agent: "worker2".into(), task: "t1l4".into() },
        };
        let before = adaptation.deployed().max_attempts.clone();
        let d = adaptation.apply(&failure, &mut session).unwrap();
        let p = d.probability_of_success.unwrap();
        assert!(p >= p_succ, "{d:?}");
        orchestrate::assert_near!(p, closed_form_from_now(&adaptation), 1e-12, "{d:?}");
        let trigger = &d.why.as_ref().unwrap().trigger;
        if t < 5 {
            assert_eq!((d.decision, d.decided_by.as_deref()), (DecisionKind::A1, Some("worker2")), "{d:?}");
            assert!(trigger.starts_with("worker2's bounds are no longer consistent"), "{trigger}");
            let after = &adaptation.deployed().max_attempts;
            assert_eq!(after["worker2"]["t1l4"], t + 1, "one attempt more than it has failed");
            assert_eq!(after["r1"], before["r1"], "r1's bounds are r1's");
        } else {
            assert_eq!((d.decision, d.decided_by.as_deref()), (DecisionKind::A3, None), "{d:?}");
            assert!(trigger.contains("one of its tasks has no attempt left: escalated to the mission"), "{trigger}");
        }
    }
}
