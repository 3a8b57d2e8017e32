//! The planner table (run by scripts/bench.sh --planners): per engine, the engine's own solve time, the
//! worker's overhead, the engines' peak memory, the plan's travel and whether it is proven optimal, on
//! generated missions; then A3's latency on the vineyard with a warm worker. Not a test: nothing here
//! asserts a time. Each cell is solved cost-only (the paper's problem), in a fresh worker. First, S2 at
//! fleet scale: the default engine on the missions of the fleet-scale targets (`--fleet`: that alone).

use orchestrate::adapt::{AdaptConfig, parse_events};
use orchestrate::generate::{Generation, generate};
use orchestrate::mission::Mission;
use orchestrate::mission::{ConstraintsSpec, Spec};
use orchestrate::pipeline;
use orchestrate::planner::{Engine, PlannerConfig, plan_mission};
use orchestrate::search::SearchConfig;
use orchestrate::session::Session;
use orchestrate::stages::Stages;
use orchestrate::workers::planner::PlannerWorker;
use std::collections::HashSet;
use std::path::Path;
use std::time::{Duration, Instant};

#[path = "../tests/common/fleet.rs"]
mod fleet;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// (tasks, agents) of the generated missions, seed 1, the vineyard's 3x3 grid.
const MISSIONS: [(usize, usize); 11] =
    [(8, 2), (8, 4), (10, 4), (12, 2), (12, 4), (12, 6), (16, 5), (20, 4), (25, 5), (30, 6), (30, 2)];

fn planners(limit: Duration) {
    println!(
        "Cost-only (the paper's problem), seed 1, a limit of {} s a solve; an engine that timed out on a mission is skipped on the larger ones with as many agents or more.\n",
        limit.as_secs()
    );
    println!("| tasks | agents | engine | solve s | overhead s | engine peak MB | travel | proven optimal |");
    println!("|---:|---:|---|---:|---:|---:|---:|---|");
    let mut timed_out: HashSet<(Engine, usize, usize)> = HashSet::new();
    for (tasks, agents) in MISSIONS {
        let g = Generation { tasks, agents, ..Generation::default() };
        let mission = Mission::from_spec(&format!("g{tasks}x{agents}"), &generate(&g).unwrap()).unwrap();
        for engine in [Engine::SymkOpt, Engine::EnhspOpt, Engine::Enhsp] {
            let row = format!("| {tasks} | {agents} | {engine} |");
            if timed_out.iter().any(|&(e, t, a)| e == engine && t <= tasks && a <= agents) {
                println!("{row} skipped | | | | |");
                continue;
            }
            let pddl = engine.cost_only_pddl(&mission).unwrap();
            match PlannerWorker::new().solve(&pddl, engine, limit) {
                Ok(s) => {
                    s.plan.replay(&mission).unwrap();
                    println!(
                        "{row} {:.2} | {:.2} | {} | {} | {} |",
                        s.solve_seconds,
                        s.overhead_seconds,
                        s.engine_peak_kb / 1024,
                        s.plan.travel(&mission),
                        if s.proven_optimal { "yes" } else { "no" }
                    );
                }
                Err(orchestrate::Error::Timeout { .. }) => {
                    timed_out.insert((engine, tasks, agents));
                    println!("{row} > {} | | | | |", limit.as_secs());
                }
                Err(e) => println!("{row} failed: {e} | | | | |"),
            }
        }
    }
    println!();
}

/// The RQ2 events on the paper's Example 3 plan: the A3 decision's latency, its planner warm (the
/// Adaptation keeps its worker) after a first A3 that started it.
fn a3_latency(dir: &Path) {
    let input = dir.join("example3");
    std::fs::create_dir_all(&input).unwrap();
    std::fs::copy(root().join("specs/vineyard.json"), input.join("spec.json")).unwrap();
    std::fs::copy(root().join("tests/fixtures/example3-plan.json"), input.join("plan.json")).unwrap();
    let run = dir.join("example3-run");
    pipeline::synthesize(&input, &run, &SearchConfig::default(), &mut Session::default()).unwrap();
    let events = parse_events(&std::fs::read_to_string(root().join("specs/vineyard-rq2-events.json")).unwrap())
        .unwrap()
        .concat();
    println!("| A3 on the vineyard (RQ2 events, Example 3 plan, native checker) | engine | latency ms |");
    println!("|---|---|---:|");
    for engine in [Engine::Auto, Engine::EnhspOpt] {
        let mut config = AdaptConfig::default();
        config.planner.engine = engine;
        let adaptation = orchestrate::monitor::knowledge(&run, config).unwrap();
        // The first pass starts the session's worker; the second re-runs the same events from the
        // same knowledge on the same session, its worker warm.
        let mut session = Session::default();
        let cold: Vec<_> =
            events.iter().scan(adaptation.clone(), |a, e| Some(a.apply(e, &mut session).unwrap())).collect();
        let warm: Vec<_> =
            events.iter().scan(adaptation.clone(), |a, e| Some(a.apply(e, &mut session).unwrap())).collect();
        for (label, decisions) in [("first A3 (worker starts)", cold), ("A3, warm worker", warm)] {
            for d in decisions.iter().filter(|d| d.stages.contains(&orchestrate::stages::Stage::S1)) {
                println!("| {label}, t = {} | {} | {:.0} |", d.time, engine.resolve(), d.latency_ms);
            }
        }
    }
    println!();
}

/// A mission of the fleet kind (agents apart, distances 1-3, each agent its own capabilities) whose
/// p_succ is 0.995 of the best any allocation reaches, so that the least-travel allocation misses it.
fn binding(tasks: usize, agents: usize, width: usize, height: usize) -> Mission {
    let g = Generation {
        tasks,
        agents,
        width,
        height,
        apart: true,
        max_distance: 3,
        varied: true,
        ..Generation::default()
    };
    let spec = generate(&g).unwrap();
    let best = orchestrate::mission::psucc::best_reachable(&Mission::from_spec("b", &spec).unwrap()).probability;
    let spec = Spec {
        constraints: ConstraintsSpec { mission_probability_of_success: best * 0.995, ..spec.constraints },
        ..spec
    };
    Mission::from_spec(&format!("{tasks}x{agents} apart, p_succ binding"), &spec).unwrap()
}

/// S2 as `run` does it (p_succ-aware, the default engine), each mission in a fresh worker: the wall time
/// includes the worker's start.
fn fleet() {
    let generated = |tasks, agents, width, height| {
        let g = Generation { tasks, agents, width, height, ..Generation::default() };
        Mission::from_spec(
            &format!("generate --tasks {tasks} --agents {agents} --grid {width}x{height}"),
            &generate(&g).unwrap(),
        )
        .unwrap()
    };
    let missions = [
        orchestrate::files::read_mission(&root().join("specs/vineyard.json")).unwrap(),
        binding(16, 5, 4, 4),
        binding(20, 6, 5, 4),
        binding(24, 6, 5, 5),
        generated(30, 6, 3, 3),
        generated(50, 10, 5, 5),
        generated(100, 20, 8, 8),
    ];
    println!(
        "| mission | engine | S2 wall s | solves s | solves | travel | lower bound | gap | proven optimal | peak MB |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---|---:|");
    for mission in &missions {
        let mut planner = PlannerWorker::new();
        let start = Instant::now();
        let (planned, _) = plan_mission(
            mission,
            &PlannerConfig::default(),
            &mut planner,
            &mut Stages::new(Default::default(), orchestrate::workers::clock::monotonic()),
        );
        let wall = start.elapsed().as_secs_f64();
        match planned {
            Ok(p) => {
                p.plan.replay(mission).unwrap();
                let r = p.record();
                let peak = r.solves.iter().map(|s| s.engine_peak_kb).max().unwrap_or(0) as f64 / 1024.0;
                println!(
                    "| {} | {} | {wall:.3} | {:.3} | {} | {} | {} | {} | {} | {peak:.0} |",
                    mission.name,
                    r.engine,
                    r.solve_seconds,
                    r.solves.len(),
                    r.travel,
                    r.lower_bound,
                    r.gap,
                    r.proven_optimal
                );
            }
            Err(e) => println!("| {} | | {wall:.3} | {e} | | | | | | |", mission.name),
        }
    }
    println!();
}

/// Decentralised adaptation on the 30 x 6 fleet: 20 adaptive executions (seeds 0-19), each failure
/// decided with `--decentralised`; the latency of the decisions the agents made alone and of the
/// mission's, median, 95th percentile and largest.
fn decentralised(dir: &Path) {
    let run = fleet::likely_fleet_run(dir);
    let mut session = Session::default();
    let config = AdaptConfig { decentralised: true, ..AdaptConfig::default() };
    let knowledge = orchestrate::monitor::knowledge(&run, config).unwrap();
    let (mut local, mut mission) = (Vec::new(), Vec::new());
    for seed in 0..20 {
        orchestrate::simulate::observed(&knowledge, seed, &mut session, &mut |_, d| {
            let into = if d.decided_by.is_some() { &mut local } else { &mut mission };
            into.push(d.latency_ms);
        })
        .unwrap();
    }
    println!("| 30 x 6 fleet, 20 failure streams | decisions | median ms | 95th percentile ms | largest ms |");
    println!("|---|---:|---:|---:|---:|");
    for (label, mut ms) in [("by an agent alone", local), ("by the mission", mission)] {
        ms.sort_by(f64::total_cmp);
        let at = |q: f64| ms.get(((ms.len() as f64 - 1.0) * q).round() as usize).copied().unwrap_or(f64::NAN);
        println!("| {label} | {} | {:.3} | {:.3} | {:.3} |", ms.len(), at(0.5), at(0.95), at(1.0));
    }
    println!();
}

fn main() {
    let dir = tempfile::tempdir().unwrap();
    if std::env::args().any(|a| a == "--decentralised") {
        println!("## Decentralised adaptation\n");
        decentralised(dir.path());
        return;
    }
    println!("## S2 at fleet scale\n");
    fleet();
    if std::env::args().any(|a| a == "--fleet") {
        return;
    }
    println!("## Planners on generated missions\n");
    planners(Duration::from_secs(120));
    println!("## A3 latency\n");
    a3_latency(dir.path());
}
