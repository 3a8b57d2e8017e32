//! The whole pipeline with the real ENHSP and the real Storm.

use crate::common::*;
use orchestrate::assert_near;
use orchestrate::checker::{CheckerKind, Composition};
use orchestrate::model::RetryModel;
use orchestrate::pipeline;
use orchestrate::plan::{Plan, Step};
use orchestrate::planner::{Engine, PlannerConfig};
use orchestrate::record::attempts_of;
use orchestrate::search::Evaluator;
use orchestrate::search::{Preference, SearchConfig};
use orchestrate::session::Session;
use orchestrate::workers::storm::StormChecker;
use std::collections::{BTreeMap, HashMap};
use std::time::Duration;

fn storm() -> StormChecker {
    StormChecker::new(2, Duration::from_secs(120)).unwrap()
}

/// Checks C1-C5 by hand, independently of Plan::replay.
fn assert_plan_respects_the_spec(plan: &Plan, mission: &orchestrate::mission::Mission) {
    let mut at: HashMap<&str, &str> = mission.agents.iter().map(|a| (a.id.as_str(), a.location.as_str())).collect();
    let mut left_start: std::collections::BTreeSet<&str> = Default::default();
    let mut done: BTreeMap<&str, usize> = BTreeMap::new();
    for a in &plan.actions {
        match &a.step {
            Step::Move { from, to } => {
                assert_eq!(at[a.agent.as_str()], from, "move from where the agent is");
                assert!(
                    mission.paths.iter().any(|p| (&p.from == from && &p.to == to) || (&p.to == from && &p.from == to))
                );
                at.insert(&a.agent, to);
                left_start.insert(&a.agent);
            }
            Step::Do { task, location } => {
                let t = mission.task(task).unwrap();
                assert_eq!(&t.location, location);
                assert_eq!(at[a.agent.as_str()], location);
                let c = mission.capability(&a.agent, task).unwrap();
                assert!(c.probability_of_success >= mission.requirements.min_assignment_probability);
                *done.entry(task).or_default() += 1;
            }
        }
        // No two deployed agents on one location.
        let mut seen = std::collections::HashSet::new();
        for agent in &left_start {
            assert!(seen.insert(at[agent]), "two agents on {} after action {}", at[agent], a.index);
        }
    }
    assert_eq!(done.len(), mission.tasks.len());
    assert!(done.values().all(|&n| n == 1));
}

#[test]
#[ignore = "heavy: the vineyard's whole pipeline with Storm, then S3-S4 again (~11 s)"]
fn vineyard_run_is_verified_replayable_and_reproducible() {
    let mut session = Session::default();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("vineyard");
    let config = SearchConfig::default();
    let outcome = pipeline::run(spec("vineyard"), &out, &PlannerConfig::default(), &config, &mut session).unwrap();
    let mission = mission("vineyard");
    let plan = orchestrate::files::read_json::<orchestrate::plan::Plan>(&out.join("plan.json")).unwrap();
    assert_plan_respects_the_spec(&plan, &mission);
    // The optimal plan travels 8 units, as the paper's (its allocation may differ).
    let travel: f64 = plan
        .actions
        .iter()
        .filter_map(|a| match &a.step {
            Step::Move { from, to } => mission.distance(from, to),
            _ => None,
        })
        .sum();
    assert_eq!(travel, 8.0);

    let report = orchestrate::files::read_report(&out.join("pareto.json")).unwrap();
    assert_eq!(report, outcome.report);
    assert!(!report.solutions.is_empty());
    let mut vectors = Vec::new();
    let mut seen_infeasible = false;
    for s in &report.solutions {
        let (p, e) = closed_form(&mission, &plan, &s.max_attempts);
        assert_near!(s.probability_of_success, p, 1e-9, "P {} vs {p}", s.probability_of_success);
        assert_near!(s.expected_cost, e, 1e-9, "E {} vs {e}", s.expected_cost);
        assert_eq!(s.feasible, s.probability_of_success >= 0.95);
        seen_infeasible |= !s.feasible;
        assert!(!(seen_infeasible && s.feasible), "feasible solutions come first");
        vectors.push(s.max_attempts.clone());
    }
    let n = vectors.len();
    vectors.sort();
    vectors.dedup();
    assert_eq!(vectors.len(), n, "no duplicates");
    let deployed = &report.solutions[report.deployed.unwrap()];
    assert!(deployed.feasible);
    assert!(report.solutions.iter().filter(|s| s.feasible).all(|s| s.expected_cost >= deployed.expected_cost));

    // Same seed, same pareto.json: S3-S4 again from the run's files.
    let again = dir.path().join("again");
    pipeline::synthesize(&out, &again, &config, &mut session).unwrap();
    let text = |d: &std::path::Path| std::fs::read_to_string(d.join("pareto.json")).unwrap();
    assert_eq!(text(&out), text(&again));
    // The mission keeps its name across runs (run.json records it).
    assert!(again.join("vineyard_NSGAII_Front").exists());
    for file in [
        "routing.json",
        "planner.log",
        "plan.txt",
        "model.pm",
        "model.props",
        "vineyard_NSGAII_Front",
        "vineyard_NSGAII_Set",
        "run.json",
    ] {
        assert!(out.join(file).exists(), "{file}");
    }
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    // The paper's 150, and the largest bounds and 4 greedy vectors that join the front.
    assert_eq!(run["stages"]["S4"]["evaluations"], 155);
    assert_eq!(run["seed"], 1);
    assert!(run["versions"]["stormpy"] == "2.0.0");
}

/// Per-agent and monolithic composition agree on a plan, for the given vectors.
fn assert_compositions_agree(model: &RetryModel, vectors: &[Vec<u32>]) {
    let mut per_agent = storm();
    let mut monolithic = storm();
    let a = Evaluator::new(model, &mut per_agent, Composition::PerAgent).evaluate(vectors).unwrap();
    let b = Evaluator::new(model, &mut monolithic, Composition::Monolithic).evaluate(vectors).unwrap();
    for (x, y) in a.iter().zip(&b) {
        assert_near!(x.probability_of_success, y.probability_of_success, 1e-9, "{x:?} {y:?}");
        assert_near!(x.expected_cost, y.expected_cost, 1e-9, "{x:?} {y:?}");
    }
}

#[test]
#[ignore = "heavy: ENHSP-opt plans m1-m3, Storm checks them per agent and monolithic (~8 s)"]
fn per_agent_and_monolithic_agree() {
    for name in ["m1", "m2", "m3"] {
        let mission = mission(name);
        let pddl = orchestrate::pddl::render_pddl(&mission).unwrap();
        let plan =
            orchestrate::workers::planner::solve(&pddl, Engine::EnhspOpt, Duration::from_secs(120)).unwrap().plan;
        plan.replay(&mission).unwrap();
        let model = RetryModel::new(&mission, &plan).unwrap();
        let max = model.max_attempts();
        let ones = vec![1; max.len()];
        let mid: Vec<u32> = max.iter().map(|m| m.div_ceil(2)).collect();
        assert_compositions_agree(&model, &[ones, mid, max]);
    }
    // The vineyard with every bound at 1 (the monolithic product is small then).
    let mission = mission("vineyard");
    let model = RetryModel::new(&mission, &example3()).unwrap();
    assert_compositions_agree(&model, &[vec![1; model.genes.len()]]);
}

/// Reads an EvoChecker Front or Set file: rows of numbers after a header (and a blank line).
fn rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn the_published_front_is_reproduced_by_storm_on_the_published_plan() {
    let (front, set) = (reference("evochecker_Front"), reference("evochecker_Set"));
    let mission = mission("vineyard");
    let model = RetryModel::new(&mission, &example3()).unwrap();
    let header = std::fs::read_to_string(&set).unwrap();
    let names: Vec<String> = (0..model.genes.len()).map(|g| model.gene_name(g)).collect();
    assert_eq!(header.lines().next().unwrap().split_whitespace().collect::<Vec<_>>(), names);
    let vectors: Vec<Vec<u32>> = rows(&set).iter().map(|r| r.iter().map(|&x| x as u32).collect()).collect();
    let mut checker = storm();
    let ours = Evaluator::new(&model, &mut checker, Composition::PerAgent).evaluate(&vectors).unwrap();
    let theirs = rows(&front);
    assert_eq!(ours.len(), theirs.len());
    for (o, t) in ours.iter().zip(&theirs) {
        assert_near!(o.probability_of_success, t[0], 0.0005 + 1e-12, "P {o:?} vs {t:?}");
        assert_near!(o.expected_cost, t[1], 0.0005 + 1e-12, "E {o:?} vs {t:?}");
    }
}

#[test]
#[ignore = "heavy: the exact front by Storm and natively (~3 s)"]
fn synthesize_with_each_checker_agrees_on_the_exact_front() {
    let mut session = Session::default();
    // One plan, two checkers, the exact search: the same front to 1e-9.
    let dir = tempfile::tempdir().unwrap();
    let mission = mission("m3");
    let pddl = orchestrate::pddl::render_pddl(&mission).unwrap();
    let plan = orchestrate::workers::planner::solve(&pddl, Engine::EnhspOpt, Duration::from_secs(120)).unwrap().plan;
    let run = run_folder(dir.path(), "m3", &plan);
    let mut reports = Vec::new();
    for checker in [CheckerKind::Native, CheckerKind::Storm] {
        let config =
            SearchConfig { checker, search: orchestrate::search::SearchKind::Exact, ..SearchConfig::default() };
        let out = dir.path().join(format!("{checker:?}"));
        reports.push(pipeline::synthesize(&run, &out, &config, &mut session).unwrap().report);
    }
    let model = RetryModel::new(&mission, &plan).unwrap();
    assert_eq!(reports[0].solutions.len(), reports[1].solutions.len());
    for (a, b) in reports[0].solutions.iter().zip(&reports[1].solutions) {
        assert_eq!(attempts_of(&model, a).unwrap(), attempts_of(&model, b).unwrap());
        assert_near!(a.probability_of_success, b.probability_of_success, 1e-9);
        assert_near!(a.expected_cost, b.expected_cost, 1e-9);
    }
}

#[test]
fn each_preference_deploys_the_feasible_solution_it_names() {
    // The vineyard's exact front on Example 3's plan: cost deploys the least E, probability the most
    // likely, makespan the soonest worst case (every attempt of its bounds, by the plan's schedule).
    let mut session = Session::default();
    let dir = tempfile::tempdir().unwrap();
    let mission = mission("vineyard");
    let plan = example3();
    let run = run_folder(dir.path(), "vineyard", &plan);
    let p_succ = mission.requirements.mission_probability_of_success;
    let mut deployed = Vec::new();
    for preference in [Preference::Cost, Preference::Probability, Preference::Makespan] {
        let config = SearchConfig {
            checker: CheckerKind::Native,
            search: orchestrate::search::SearchKind::Exact,
            preference,
            ..SearchConfig::default()
        };
        let out = dir.path().join(format!("{preference:?}"));
        let report = pipeline::synthesize(&run, &out, &config, &mut session).unwrap().report;
        let feasible: Vec<(usize, &orchestrate::record::ReportedSolution)> =
            report.solutions.iter().enumerate().filter(|(_, s)| s.probability_of_success >= p_succ).collect();
        let worst = |s: &orchestrate::record::ReportedSolution| {
            let w = orchestrate::plan::schedule::Schedule::worst_case(&mission, &plan, &s.max_attempts).makespan;
            assert_eq!(s.makespan.unwrap().worst_case, w);
            w
        };
        let best = |key: &dyn Fn(&orchestrate::record::ReportedSolution) -> (f64, f64)| {
            feasible.iter().min_by(|a, b| key(a.1).partial_cmp(&key(b.1)).unwrap()).unwrap().0
        };
        let expected = match preference {
            Preference::Cost => best(&|s| (s.expected_cost, -s.probability_of_success)),
            Preference::Probability => best(&|s| (-s.probability_of_success, s.expected_cost)),
            Preference::Makespan => best(&|s| (worst(s), s.expected_cost)),
        };
        assert_eq!(report.deployed, Some(expected), "{preference:?}");
        deployed.push(worst(&report.solutions[expected]));
    }
    // The most likely plan allows more attempts, so its worst case is later.
    assert!(deployed[1] > deployed[2], "{deployed:?}");
}

#[test]
fn a_worst_case_deadline_keeps_only_bounds_that_meet_it_and_their_exact_front() {
    // The vineyard with at most two attempts a task (1,024 vectors) and Example 3's plan, done by 15
    // even when every attempt is used: the front of the bounds that meet it by brute force (closed-form
    // P and E, the schedule's worst case), against the exhaustive and exact searches (equal) and
    // NSGA-II (every plan meets it and lies on or under that front).
    let mut spec = mission("vineyard").to_spec();
    for a in &mut spec.agents {
        for c in &mut a.tasks {
            c.number_of_retries = c.number_of_retries.min(2);
        }
    }
    spec.constraints.worst_case_deadline = Some(15.0);
    let mission = orchestrate::mission::Mission::from_spec("vineyard", &spec).unwrap();
    let plan = example3();
    let dir = tempfile::tempdir().unwrap();
    let input = input_folder(
        &dir.path().join("input"),
        &serde_json::to_string(&spec).unwrap(),
        &serde_json::to_string(&plan).unwrap(),
    );
    let pairs: Vec<(String, String)> = plan.tasks().map(|(a, t)| (a.to_string(), t.to_string())).collect();
    let mut kept: Vec<(f64, f64)> = Vec::new();
    for code in 0..1u32 << pairs.len() {
        let mut bounds: BTreeMap<String, BTreeMap<String, u32>> = BTreeMap::new();
        for (k, (a, t)) in pairs.iter().enumerate() {
            let most = mission.capability(a, t).unwrap().max_attempts;
            bounds.entry(a.clone()).or_default().insert(t.clone(), (1 + (code >> k & 1)).min(most));
        }
        let worst = orchestrate::plan::schedule::Schedule::worst_case(&mission, &plan, &bounds).makespan;
        if worst <= 15.0 {
            kept.push(closed_form(&mission, &plan, &bounds));
        }
    }
    let dominated = |x: &(f64, f64), by: &(f64, f64)| {
        by.0 >= x.0 - 1e-12 && by.1 <= x.1 + 1e-9 && (by.0 > x.0 + 1e-12 || by.1 < x.1 - 1e-9)
    };
    let mut front: Vec<(f64, f64)> = kept.iter().filter(|x| !kept.iter().any(|y| dominated(x, y))).copied().collect();
    front.sort_by(|a, b| a.partial_cmp(b).unwrap());
    front.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-9);
    let mut session = Session::default();
    for search in [orchestrate::search::SearchKind::Exhaustive, orchestrate::search::SearchKind::Exact] {
        let config = SearchConfig { checker: CheckerKind::Native, search, ..SearchConfig::default() };
        let report =
            pipeline::synthesize(&input, &dir.path().join(format!("{search}")), &config, &mut session).unwrap().report;
        let mut got: Vec<(f64, f64)> =
            report.solutions.iter().map(|s| (s.probability_of_success, s.expected_cost)).collect();
        got.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(got.len(), front.len(), "{search}: {got:?} against {front:?}");
        for (g, f) in got.iter().zip(&front) {
            assert_near!(g.0, f.0, 1e-9);
            assert_near!(g.1, f.1, 1e-9);
        }
        assert!(report.solutions.iter().all(|s| s.makespan.unwrap().worst_case <= 15.0));
    }
    let config = SearchConfig { checker: CheckerKind::Native, ..SearchConfig::default() };
    let report = pipeline::synthesize(&input, &dir.path().join("nsga2"), &config, &mut session).unwrap().report;
    for s in &report.solutions {
        let worst = orchestrate::plan::schedule::Schedule::worst_case(&mission, &plan, &s.max_attempts).makespan;
        assert!(worst <= 15.0, "{s:?}");
        let x = (s.probability_of_success, s.expected_cost);
        assert!(front.iter().any(|f| dominated(&x, f) || ((f.0 - x.0).abs() < 1e-9 && (f.1 - x.1).abs() < 1e-9)));
    }
    // By the nominal makespan only a second attempt on the tasks with slack fits, short of P = 0.97
    // (0.9604 at best), which the largest bounds reach: exit 5 naming the deadline.
    spec.constraints.worst_case_deadline = Some(12.0);
    spec.constraints.mission_probability_of_success = 0.97;
    std::fs::write(input.join("spec.json"), serde_json::to_string(&spec).unwrap()).unwrap();
    let tight = dir.path().join("tight");
    let o = synthesize_native(&input, &tight);
    assert_eq!(o.status.code(), Some(orchestrate::error::exit::NO_FEASIBLE), "{}", stderr(&o));
    assert!(stderr(&o).contains("past the worst-case deadline 12, which binds"), "{}", stderr(&o));
    // Below the plan's nominal makespan (12), no bounds meet it: the plan is refused, saying so.
    spec.constraints.worst_case_deadline = Some(11.0);
    std::fs::write(input.join("spec.json"), serde_json::to_string(&spec).unwrap()).unwrap();
    let e = pipeline::synthesize(&input, &dir.path().join("late"), &config, &mut session).err().unwrap();
    assert_eq!(e.exit_code(), orchestrate::error::exit::INVALID);
    assert!(e.to_string().contains("its nominal makespan 12 is past the deadline 11"), "{e}");
}
