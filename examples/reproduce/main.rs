//! Reproduces the paper's evaluation tables (run by scripts/reproduce.sh): results/RQ1.md, RQ2.md and
//! RQ3.md, with the paper's numbers beside ours. `--quick` runs fewer missions and runs (CI).

use orchestrate::adapt::{AdaptConfig, Adaptation, parse_events};
use orchestrate::baseline::{BaselineConfig, BaselineStatus, run_baseline};
use orchestrate::checker::native::{NativeChecker, agent_size, product_size};
use orchestrate::checker::storm::StormChecker;
use orchestrate::checker::{Checker, Composition};
use orchestrate::generate::{Generation, generate};
use orchestrate::model::RetryModel;
use orchestrate::pipeline::{self, SearchConfig};
use orchestrate::plan::Plan;
use orchestrate::planner::Engine;
use orchestrate::report::compare::{mixture_boundary, mixtures_weakly_dominate};
use orchestrate::search::front::{hypervolume, reference_cost};
use orchestrate::search::nsga2::Nsga2Config;
use orchestrate::search::{ParetoSet, SearchKind};
use orchestrate::spec::Mission;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 { xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (m, var.sqrt())
}

/// Geometric mean and geometric standard deviation (as the paper reports RQ3).
fn geo_mean_sd(xs: &[f64]) -> (f64, f64) {
    let logs: Vec<f64> = xs.iter().map(|x| x.max(1e-12).ln()).collect();
    let (m, sd) = mean_sd(&logs);
    (m.exp(), sd.exp())
}

fn plan(mission: &Mission, engine: Engine, timeout: Duration) -> orchestrate::Result<(Plan, f64)> {
    let dir = tempfile::tempdir().map_err(|e| orchestrate::Error::io("tempdir", e))?;
    let pddl = orchestrate::pddl::render_pddl(mission)?;
    let start = Instant::now();
    let plan = orchestrate::planner::solve(&pddl, dir.path(), engine, timeout)?.plan;
    Ok((plan, start.elapsed().as_secs_f64()))
}

/// Sizes of the per-agent and the monolithic DTMC with every bound at its maximum.
fn sizes(model: &RetryModel) -> ((u64, u64), (u128, u128)) {
    let max = model.max_attempts();
    let per: Vec<_> = model.agents.iter().map(|a| agent_size(a, &max[a.genes.clone()])).collect();
    let sum = per.iter().fold((0, 0), |(s, t), a| (s + a.states, t + a.transitions));
    (sum, product_size(&per))
}

fn search(
    model: &RetryModel,
    checker: &mut dyn Checker,
    search: SearchKind,
    nsga2: Nsga2Config,
    p_succ: f64,
) -> (ParetoSet, f64) {
    let config = SearchConfig { search, nsga2, composition: Composition::PerAgent, ..SearchConfig::default() };
    let start = Instant::now();
    let (set, _, _) = pipeline::search(model, checker, &config, p_succ).expect("search");
    (set, start.elapsed().as_secs_f64())
}

/// Means of a reference timing file's "N seconds" or tab-separated last-column values.
fn reference_mean(file: &str) -> Option<f64> {
    let text = std::fs::read_to_string(root().join("../shared/reference/timings").join(file)).ok()?;
    let values: Vec<f64> = text
        .lines()
        .filter_map(|l| {
            let l = l.trim();
            if let Some(rest) = l.strip_prefix("Execution Time:") {
                return rest.trim().trim_end_matches(" seconds").parse().ok();
            }
            if l.starts_with("Run") {
                return l.split(':').nth(1)?.trim().trim_end_matches(" seconds").parse().ok();
            }
            l.split('\t').next_back()?.trim().parse().ok()
        })
        .collect();
    (!values.is_empty()).then(|| mean_sd(&values).0)
}

fn rq1(quick: bool, out: &mut String) {
    let runs = if quick { 2 } else { 30 };
    let specs = [
        ("M1", "m1", "planner-problem2.txt", "fullmdp-prism-Model1times.txt"),
        ("M2", "m2", "planner-problem1.txt", "fullmdp-prism-Model2times.txt"),
        ("M3", "m3", "planner-problem3.txt", ""),
        ("M4", "vineyard", "planner-problem4.txt", ""),
    ];
    writeln!(out, "# RQ1: effectiveness against the full-MDP baseline\n").unwrap();
    writeln!(out, "NSGA-II: population 30, 150 evaluations, {runs} runs (seeds 1..{runs}), per-agent composition. Baseline: Storm multi-objective, Pmax[F success] and Rmin[F done], 10^6-state limit{}.\n", if quick { " (10^5 in --quick)" } else { "" }).unwrap();
    writeln!(out, "| model | full MDP states | transitions | time s | \\|PS\\| | our DTMC states (per agent / monolithic) | transitions (per agent / monolithic) | planner s | search s Storm NSGA-II mean (SD) | \\|PS\\| Storm NSGA-II mean (SD) | search s native NSGA-II | exact front s | \\|PF\\| exact | paper: planner s | paper: full-MDP PRISM s |").unwrap();
    writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|").unwrap();
    let mut comparisons = String::new();
    for (label, name, planner_ref, mdp_ref) in specs {
        let mission = Mission::load(&root().join(format!("specs/{name}.json"))).unwrap();
        let p_succ = mission.requirements.mission_probability_of_success;
        let config = BaselineConfig {
            max_states: if quick { 100_000 } else { 1_000_000 },
            timeout: Duration::from_secs(if quick { 60 } else { 600 }),
            bounded_cost: None,
        };
        let base = run_baseline(&mission, &config).expect("baseline");
        let (plan, planner_s) = plan(&mission, Engine::EnhspOpt, Duration::from_secs(300)).expect("plan");
        let model = RetryModel::new(&mission, &plan).unwrap();
        let ((ps, pt), (ms, mt)) = sizes(&model);
        let mut storm = StormChecker::new(2, Duration::from_secs(300)).unwrap();
        let (mut times, mut counts) = (Vec::new(), Vec::new());
        let mut last = None;
        for seed in 1..=runs {
            let (set, s) =
                search(&model, &mut storm, SearchKind::Nsga2, Nsga2Config { seed, ..Nsga2Config::default() }, p_succ);
            times.push(s);
            counts.push(set.feasible().count() as f64);
            last = Some(set);
        }
        let mut native = NativeChecker;
        let (_, native_s) = search(&model, &mut native, SearchKind::Nsga2, Nsga2Config::default(), p_succ);
        let (exact, exact_s) = search(&model, &mut native, SearchKind::Exact, Nsga2Config::default(), p_succ);
        let (tm, tsd) = mean_sd(&times);
        let (cm, csd) = mean_sd(&counts);
        let status = match base.status {
            BaselineStatus::Solved => format!("{:.2}", base.seconds),
            _ => serde_json::to_value(base.status).unwrap().as_str().unwrap_or("").to_string(),
        };
        let opt = |x: Option<u64>| x.map_or("-".to_string(), |v| v.to_string());
        let paper = |f: &str| {
            if f.is_empty() { "-".to_string() } else { reference_mean(f).map_or("-".into(), |v| format!("{v:.2}")) }
        };
        writeln!(
            out,
            "| {label} | {} | {} | {status} | {} | {ps} / {ms} | {pt} / {mt} | {planner_s:.2} | {tm:.2} ({tsd:.2}) | {cm:.1} ({csd:.1}) | {native_s:.4} | {exact_s:.4} | {} | {} | {} |",
            opt(base.states), opt(base.transitions), base.points.len(), exact.solutions.len(), paper(planner_ref), paper(mdp_ref)
        )
        .unwrap();
        if base.status == BaselineStatus::Solved {
            let curve: Vec<(f64, f64)> =
                base.points.iter().map(|p| (p.probability_of_success, p.expected_cost)).collect();
            let ours: Vec<(f64, f64)> =
                exact.solutions.iter().map(|s| (s.probability_of_success, s.expected_cost)).collect();
            let ga: Vec<(f64, f64)> =
                last.unwrap().solutions.iter().map(|s| (s.probability_of_success, s.expected_cost)).collect();
            let all: Vec<(f64, f64)> = curve.iter().chain(&ours).copied().collect();
            let e_ref = reference_cost(&all, p_succ);
            writeln!(
                comparisons,
                "| {label} | {:.9} | {:.9} | {:.9} | {} | {} |",
                hypervolume(&mixture_boundary(&curve), p_succ, e_ref),
                hypervolume(&ours, p_succ, e_ref),
                hypervolume(&ga, p_succ, e_ref),
                mixtures_weakly_dominate(&curve, &ours),
                mixtures_weakly_dominate(&curve, &ga)
            )
            .unwrap();
        }
    }
    writeln!(out, "\nThe paper's RQ1 text: M1's full MDP has 35,081 states and 172,714 transitions, our hybrid DTMC 14 states and 17 transitions; M3 and M4 could not be checked as full MDPs. Our baseline MDP is far smaller (it tracks only the task in hand and its counter, chooses the bound with the first attempt, and stops once every task is done), so it also solves M3; M4 still exceeds the state limit.\n").unwrap();
    writeln!(out, "## Baseline curve against our fronts\n").unwrap();
    writeln!(out, "Storm's multi-objective engine optimises over randomised schedulers, so its curve is the convex boundary through the vertices it reports; a point of ours is dominated when some mix of two vertices reaches its P for no more cost. Hypervolume: reference P = p_succ, E = the largest feasible cost of both + 1.\n").unwrap();
    writeln!(out, "| model | HV baseline | HV exact front (our plan) | HV NSGA-II (last run) | baseline weakly dominates exact | baseline weakly dominates NSGA-II |").unwrap();
    writeln!(out, "|---|---:|---:|---:|---|---|").unwrap();
    out.push_str(&comparisons);
}

/// The paper's RQ2 scenario on its Example 3 plan, deployed with Plan A (two attempts of t1l4).
fn rq2(quick: bool, out: &mut String) {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("example3");
    std::fs::create_dir(&input).unwrap();
    std::fs::copy(root().join("specs/vineyard.json"), input.join("spec.json")).unwrap();
    std::fs::copy(root().join("tests/fixtures/example3-plan.json"), input.join("plan.json")).unwrap();
    let run = dir.path().join("run");
    let synthesis = pipeline::synthesize(&input, &run, &SearchConfig::default()).expect("synthesize");
    let report = synthesis.report;
    let plan_a = (0..report.solutions.len())
        .filter(|&i| report.solutions[i].feasible && report.solutions[i].max_attempts["worker2"]["t1l4"] == 2)
        .min_by(|&i, &j| report.solutions[i].expected_cost.total_cmp(&report.solutions[j].expected_cost))
        .expect("Plan A");
    let events =
        parse_events(&std::fs::read_to_string(root().join("specs/vineyard-rq2-events.json")).unwrap()).unwrap();
    let repeats = if quick { 1 } else { 5 };
    let mut latencies = vec![Vec::new(); events.len()];
    let mut decisions = Vec::new();
    for _ in 0..repeats {
        let mut adaptation =
            Adaptation::open(&run, AdaptConfig { deploy: Some(plan_a), ..AdaptConfig::default() }).unwrap();
        decisions = events.iter().map(|e| adaptation.apply(e).unwrap()).collect();
        for (l, d) in latencies.iter_mut().zip(&decisions) {
            l.push(d.latency_ms);
        }
    }
    let paper = [
        "N/A (a retry is anticipated)",
        "A1 (Plan B: more retries of t1l4)",
        "N/A (all plans meet 0.8)",
        "A2 (re-synthesis from S3)",
        "A3 (re-plan from S0)",
    ];
    writeln!(out, "# RQ2: adaptation on the vineyard\n").unwrap();
    writeln!(out, "The paper's Example 3 plan, its Pareto set synthesised by S3-S4 (Storm, NSGA-II 30x150), deployed with Plan A (the cheapest feasible plan with two attempts of t1l4); events from specs/vineyard-rq2-events.json; A2 and A3 use the native checker; latency is the mean of {repeats} repetition(s).\n").unwrap();
    writeln!(out, "| time | change | paper | ours | stages re-run | P[success] | E[cost] | latency ms |").unwrap();
    writeln!(out, "|---:|---|---|---|---|---:|---:|---:|").unwrap();
    for ((d, l), p) in decisions.iter().zip(&latencies).zip(paper) {
        let v = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.6}"));
        writeln!(
            out,
            "| {} | {} | {p} | {} | {} | {} | {} | {:.3} |",
            d.time,
            d.change,
            serde_json::to_value(d.decision).unwrap().as_str().unwrap_or(""),
            if d.stages.is_empty() { "-".into() } else { d.stages.join(", ") },
            v(d.probability_of_success),
            v(d.expected_cost),
            mean_sd(l).0
        )
        .unwrap();
    }
    writeln!(out, "\nThe paper places C4 and C3 at times 11 and 13; on our schedule (one time unit per attempt, agents in parallel, occupancy respected) worker2 starts t3l9 at time 10, after which neither change could touch it, so the events come at 8 and 10.").unwrap();
}

fn rq3(quick: bool, out: &mut String) {
    let missions = if quick { 1 } else { 30 };
    writeln!(out, "# RQ3: efficiency as tasks and agents grow\n").unwrap();
    writeln!(out, "{missions} generated missions per row (`orchestrate generate`, seeds 1..{missions}); planner `enhsp` (ENHSP's satisficing search: the optimal one takes minutes on 12-13 tasks) with a 120 s limit; NSGA-II population 100 (as the paper's RQ3), 150 evaluations, native checker; sizes are the monolithic DTMC at maximum bounds, computed analytically. Geometric mean (geometric SD).\n").unwrap();
    writeln!(out, "| tasks | agents | solved | planner s | NSGA-II s | exact front s | states | transitions | paper: planner s | paper: states |").unwrap();
    writeln!(out, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|").unwrap();
    let paper = [
        ((10, 4), "3.71", "1.89e7"),
        ((11, 4), "14.11", "1.86e8"),
        ((12, 4), "16.02", "8.44e8"),
        ((13, 4), "32.43", "6.84e9"),
        ((10, 2), "0.53", "1,872,856"),
        ((10, 6), "9.39", "1,872,856"),
    ];
    for (tasks, agents) in [(10, 4), (11, 4), (12, 4), (13, 4), (10, 2), (10, 6)] {
        let (mut planner, mut ga, mut exact_t, mut states, mut transitions) = (vec![], vec![], vec![], vec![], vec![]);
        for seed in 1..=missions as u64 {
            let g = Generation { tasks, agents, seed, width: 3, height: 3 };
            let mission = Mission::from_spec(&format!("g{tasks}x{agents}s{seed}"), &generate(&g).unwrap()).unwrap();
            let Ok((plan, planner_s)) = plan(&mission, Engine::Enhsp, Duration::from_secs(120)) else { continue };
            let model = RetryModel::new(&mission, &plan).unwrap();
            let mut native = NativeChecker;
            let p_succ = mission.requirements.mission_probability_of_success;
            let (_, ga_s) = search(
                &model,
                &mut native,
                SearchKind::Nsga2,
                Nsga2Config { population: 100, ..Nsga2Config::default() },
                p_succ,
            );
            let (_, exact_s) = search(&model, &mut native, SearchKind::Exact, Nsga2Config::default(), p_succ);
            let (_, (s, t)) = sizes(&model);
            planner.push(planner_s);
            ga.push(ga_s);
            exact_t.push(exact_s);
            states.push(s as f64);
            transitions.push(t as f64);
        }
        let f = |xs: &[f64], p: usize| {
            if xs.is_empty() {
                return "-".to_string();
            }
            let (m, sd) = geo_mean_sd(xs);
            format!("{m:.p$} ({sd:.2})")
        };
        let (_, pp, pst) = paper.iter().find(|(k, _, _)| *k == (tasks, agents)).unwrap();
        writeln!(
            out,
            "| {tasks} | {agents} | {}/{missions} | {} | {} | {} | {} | {} | {pp} | {pst} |",
            planner.len(),
            f(&planner, 2),
            f(&ga, 4),
            f(&exact_t, 5),
            f(&states, 0),
            f(&transitions, 0)
        )
        .unwrap();
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    // The committed tables come from full runs; a quick run (CI) writes beside the build instead.
    let results = if quick { root().join("target/reproduce-quick") } else { root().join("results") };
    std::fs::create_dir_all(&results).unwrap();
    let header = format!(
        "Produced by `scripts/reproduce.sh{}` on {} cores, {} ({}).\n\n",
        if quick { " --quick" } else { "" },
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        std::env::consts::ARCH,
        std::env::var("REPRODUCE_MACHINE").unwrap_or_else(|_| "this machine".into())
    );
    let write = |name: &str, body: String| {
        let path: &Path = &results.join(name);
        std::fs::write(path, format!("{header}{body}")).unwrap();
        eprintln!("wrote {}", path.display());
    };
    let mut rq1_text = String::new();
    rq1(quick, &mut rq1_text);
    write("RQ1.md", rq1_text);
    let mut rq2_text = String::new();
    rq2(quick, &mut rq2_text);
    write("RQ2.md", rq2_text);
    let mut rq3_text = String::new();
    rq3(quick, &mut rq3_text);
    write("RQ3.md", rq3_text);
}
