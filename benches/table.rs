//! The benchmark table (run by scripts/bench.sh): every number on one machine, in one run, printed as
//! markdown. Not a test: nothing here asserts a time.

use orchestrate::checker::native::{NativeChecker, agent_size, product_size};
use orchestrate::checker::{Checker, CheckerKind, Composition, Query, Scope};
use orchestrate::generate::{Generation, generate};
use orchestrate::mission::Mission;
use orchestrate::model::RetryModel;
use orchestrate::pipeline;
use orchestrate::plan::Plan;
use orchestrate::planner::PlannerConfig;
use orchestrate::search::SearchConfig;
use orchestrate::search::exact;
use orchestrate::search::nsga2::Nsga2Config;
use orchestrate::search::{Evaluator, SearchKind};
use orchestrate::session::Session;
use orchestrate::workers::storm::StormChecker;
use std::path::Path;
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn storm() -> StormChecker {
    StormChecker::new(2, Duration::from_secs(600)).unwrap()
}

/// Mean seconds of `f` over `n` calls.
fn mean(n: usize, mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    for _ in 0..n {
        f();
    }
    start.elapsed().as_secs_f64() / n as f64
}

/// A run folder holding the vineyard spec and the paper's Example 3 plan (the plan EvoChecker used).
fn example3_run(dir: &Path) -> std::path::PathBuf {
    let run = dir.join("example3");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::copy(root().join("specs/vineyard.json"), run.join("spec.json")).unwrap();
    std::fs::copy(root().join("tests/fixtures/example3-plan.json"), run.join("plan.json")).unwrap();
    run
}

fn per_evaluation(model: &RetryModel) {
    let vectors: Vec<Vec<u32>> = (0..200u32)
        .map(|k| model.genes.iter().enumerate().map(|(i, g)| 1 + (k * 7 + i as u32 * 3) % g.max_attempts).collect())
        .collect();
    // Native: a fresh evaluator per batch so nothing is cached.
    let mut native = NativeChecker;
    let rounds = 2000;
    let native_s = mean(rounds, || {
        Evaluator::new(model, &mut native, Composition::PerAgent).evaluate(&vectors).unwrap();
    }) / vectors.len() as f64;
    let mut s = storm();
    let storm_s = mean(1, || {
        Evaluator::new(model, &mut s, Composition::PerAgent).evaluate(&vectors).unwrap();
    }) / vectors.len() as f64;
    let threes: Vec<u32> = model.genes.iter().map(|g| g.max_attempts.min(3)).collect();
    let mut m = storm();
    let query = Query { scope: Scope::Mission, attempts: threes.clone() };
    let mono = m.check(model, std::slice::from_ref(&query)).unwrap();
    let mono_s = mean(3, || {
        m.check(model, std::slice::from_ref(&query)).unwrap();
    });
    println!("| checker | per evaluation | ratio to native |");
    println!("|---|---:|---:|");
    println!("| native, per agent | {:.3} µs | 1 |", native_s * 1e6);
    println!("| Storm, per agent (2 workers, no cache) | {:.3} ms | {:.0} |", storm_s * 1e3, storm_s / native_s);
    println!(
        "| Storm, monolithic, bounds at 3 ({} states, {} transitions) | {:.3} s | {:.0} |",
        mono[0].states,
        mono[0].transitions,
        mono_s,
        mono_s / native_s
    );
    println!();
}

fn s4_seconds(out: &Path) -> f64 {
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    run["stages"]["S4"]["seconds"].as_f64().unwrap()
}

fn end_to_end(dir: &Path, run: &Path) {
    println!("| S3-S4 on the Example 3 plan | S4 seconds |");
    println!("|---|---:|");
    let paper = Nsga2Config { population: 25, evaluations: 200, seed: 1 };
    for (checker, search, nsga2, label) in [
        (CheckerKind::Storm, SearchKind::Nsga2, paper, "NSGA-II 25x200, Storm per agent (EvoChecker: 13.3 s)"),
        (CheckerKind::Native, SearchKind::Nsga2, paper, "NSGA-II 25x200, native"),
        (CheckerKind::Storm, SearchKind::Nsga2, Nsga2Config::default(), "NSGA-II 30x150, Storm per agent"),
        (CheckerKind::Native, SearchKind::Exact, paper, "exact front, native"),
        (CheckerKind::Storm, SearchKind::Exact, paper, "exact front, verified by Storm per agent"),
    ] {
        let config = SearchConfig { checker, search, nsga2, ..SearchConfig::default() };
        let out = dir.join(format!("{checker:?}-{search:?}-{}", config.nsga2.population));
        pipeline::synthesize(run, &out, &config, &mut Session::default()).unwrap();
        println!("| {label} | {:.3} |", s4_seconds(&out));
    }
    println!();
    println!("| `run` end to end on specs/vineyard.json (S0-S4, the default planner) | whole run s | S2 s | S4 s |");
    println!("|---|---:|---:|---:|");
    for (checker, search) in [
        (CheckerKind::Storm, SearchKind::Nsga2),
        (CheckerKind::Native, SearchKind::Nsga2),
        (CheckerKind::Storm, SearchKind::Exact),
        (CheckerKind::Native, SearchKind::Exact),
    ] {
        let out = dir.join(format!("run-{checker:?}-{search:?}"));
        let config = SearchConfig { checker, search, ..SearchConfig::default() };
        let start = Instant::now();
        pipeline::run(
            root().join("specs/vineyard.json"),
            &out,
            &PlannerConfig::default(),
            &config,
            &mut Session::default(),
        )
        .unwrap();
        let whole = start.elapsed().as_secs_f64();
        let run: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        println!(
            "| {checker:?}, {search:?} | {whole:.3} | {:.3} | {:.3} |",
            run["stages"]["S2"]["seconds"].as_f64().unwrap(),
            s4_seconds(&out)
        );
    }
    println!();
}

fn generated() {
    println!("| tasks | agents | seed | planner s | exact front s | front points | monolithic states at max bounds |");
    println!("|---:|---:|---:|---:|---:|---:|---:|");
    for tasks in 10..=13 {
        for seed in 1..=5 {
            let g = Generation { tasks, seed, ..Generation::default() };
            let mission = Mission::from_spec(&format!("g{tasks}-{seed}"), &generate(&g).unwrap()).unwrap();
            let pddl = orchestrate::pddl::render_pddl(&mission).unwrap();
            let start = Instant::now();
            let engine = orchestrate::planner::Engine::Enhsp;
            let plan: Plan = match orchestrate::workers::planner::solve(&pddl, engine, Duration::from_secs(120)) {
                Ok(s) => s.plan,
                Err(e) => {
                    println!("| {tasks} | 4 | {seed} | {e} | | | |");
                    continue;
                }
            };
            let planner_s = start.elapsed().as_secs_f64();
            let model = RetryModel::new(&mission, &plan).unwrap();
            let front_s = mean(5, || {
                let _ = exact::pareto_front(&model, exact::SEARCH_BUDGET, &orchestrate::workers::clock::monotonic());
            });
            let points =
                match exact::pareto_front(&model, exact::SEARCH_BUDGET, &orchestrate::workers::clock::monotonic()) {
                    Ok(front) => front.solutions.len().to_string(),
                    Err(e) => format!("skipped: {e}"),
                };
            let max = model.max_attempts();
            let sizes: Vec<_> = model.agents.iter().map(|a| agent_size(a, &max[a.genes.clone()])).collect();
            let (states, _) = product_size(&sizes);
            println!("| {tasks} | 4 | {seed} | {planner_s:.2} | {front_s:.4} | {points} | {:.3e} |", states as f64);
        }
    }
    println!();
}

/// Missions past the paper's scale through the binary, as a user runs them: the run must stay bounded
/// (the exact front of run.json is skipped past its budget). Peak memory is the largest process of the
/// run (orchestrate, a Storm worker or ENHSP's JVM), from the kernel's accounting of that run.
fn large(dir: &Path) {
    println!("| generated mission | checker | whole run s | S2 s | S4 s | exact front for run.json | peak RSS MB |");
    println!("|---|---|---:|---:|---:|---|---:|");
    for (tasks, agents) in [(30, 6)] {
        let g = Generation { tasks, agents, ..Generation::default() };
        let spec = dir.join(format!("g{tasks}x{agents}.json"));
        std::fs::write(&spec, orchestrate::record::to_json(&generate(&g).unwrap()).unwrap()).unwrap();
        for checker in ["native", "storm"] {
            let out = dir.join(format!("large-{tasks}-{checker}"));
            let start = Instant::now();
            #[allow(clippy::zombie_processes)] // reaped by wait4 below
            let child = std::process::Command::new(env!("CARGO_BIN_EXE_orchestrate"))
                .args(["run", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap()])
                .args(["--planner", "enhsp", "--checker", checker])
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap();
            // wait4 (not Child::wait) reports this run alone: the largest of orchestrate and the descendants it waited for.
            let (mut status, mut usage) = (0, unsafe { std::mem::zeroed::<libc::rusage>() });
            // SAFETY: waits for our own child, filling the two values it is given.
            unsafe {
                libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage);
            }
            let whole = start.elapsed().as_secs_f64();
            let peak_kb = usage.ru_maxrss;
            if !(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0) {
                println!(
                    "| {tasks} tasks, {agents} agents, seed 1 | {checker} | {whole:.1} | failed: {status} | | | |"
                );
                continue;
            }
            let run: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
            println!(
                "| {tasks} tasks, {agents} agents, seed 1 | {checker} | {whole:.1} | {:.1} | {:.1} | {} | {} |",
                run["stages"]["S2"]["seconds"].as_f64().unwrap(),
                s4_seconds(&out),
                run["quality"]["exact_front"].as_str().unwrap_or("-"),
                peak_kb / 1024
            );
        }
    }
    println!();
}

fn main() {
    let dir = tempfile::tempdir().unwrap();
    let run = example3_run(dir.path());
    let mission = orchestrate::files::read_mission(&run.join("spec.json")).unwrap();
    let model = RetryModel::new(
        &mission,
        &orchestrate::files::read_json::<orchestrate::plan::Plan>(&run.join("plan.json")).unwrap(),
    )
    .unwrap();
    println!("## Per evaluation, vineyard (Example 3 plan)\n");
    per_evaluation(&model);
    println!("## S4 and end to end\n");
    end_to_end(dir.path(), &run);
    if std::env::args().any(|a| a == "--quick") {
        return;
    }
    println!("## Exact front of generated missions (4 agents; plans by ENHSP's satisficing search)\n");
    generated();
    println!("## Past the paper's scale: `run` on a generated mission (ENHSP's satisficing search)\n");
    large(dir.path());
}
