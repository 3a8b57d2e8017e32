//! RQ3: the paper's table "Computational times and model sizes for RQ3" row by row beside ours
//! measured the same way where it can run here, then our own method (results/RQ3.md and RQ3.svg).

use crate::common::*;
use crate::paper::{self, RQ3_AGENTS, RQ3_TABLE, RQ3_TASKS, Rq3Row};
use orchestrate::checker::Composition;
use orchestrate::checker::native::NativeChecker;
use orchestrate::checker::storm::StormChecker;
use orchestrate::generate::{Generation, generate};
use orchestrate::model::RetryModel;
use orchestrate::model::prism::Stopped;
use orchestrate::planner::{Engine, PlannerWorker};
use orchestrate::report::svg::{Panel, Series, chart_svg};
use orchestrate::search::SearchConfig;
use orchestrate::search::{Evaluator, SearchKind};
use orchestrate::spec::Mission;
use std::fmt::Write;
use std::time::{Duration, Instant};

struct Config {
    /// Generated missions per task row (seeds 1..n).
    missions: usize,
    /// Of those, the first n also get NSGA-II with Storm per agent, and the first m ENHSP-opt.
    storm_missions: usize,
    enhsp_missions: usize,
    enhsp_timeout: Duration,
    planner_timeout: Duration,
    /// Storm builds a task row's product up to this many states (closed form), an agent row's up to
    /// the second.
    build_limit: u128,
    agent_build_limit: u128,
    /// Repetitions on the single mission of each agent row, and whether ENHSP-opt plans them.
    agent_runs: usize,
    agent_enhsp: bool,
}

impl Config {
    fn new(quick: bool) -> Config {
        if quick {
            Config {
                missions: 1,
                storm_missions: 0,
                enhsp_missions: 0,
                enhsp_timeout: Duration::from_secs(60),
                planner_timeout: Duration::from_secs(300),
                build_limit: 200_000,
                agent_build_limit: 200_000,
                agent_runs: 1,
                agent_enhsp: false,
            }
        } else {
            Config {
                missions: paper::RUNS,
                storm_missions: 5,
                enhsp_missions: 2,
                enhsp_timeout: Duration::from_secs(60),
                planner_timeout: Duration::from_secs(300),
                build_limit: 2_000_000,
                agent_build_limit: crate::BUILD_LIMIT,
                agent_runs: 2,
                agent_enhsp: true,
            }
        }
    }
}

/// What one task row measured, mission by mission.
#[derive(Default)]
struct Row {
    solved: usize,
    planner: Vec<f64>,
    enhsp: Vec<f64>,
    enhsp_tried: usize,
    states: Vec<f64>,
    built: usize,
    transitions: Vec<f64>,
    paper_transitions: Vec<f64>,
    projected: Vec<f64>,
    storm_ga: Vec<f64>,
    native_ga: Vec<f64>,
    exact: Vec<f64>,
    exact_points: Vec<f64>,
    exact_given_up: usize,
    storm_refused: usize,
}

fn exact_front(model: &RetryModel, p_succ: f64) -> Option<(f64, usize)> {
    let config = SearchConfig { search: SearchKind::Exact, ..SearchConfig::default() };
    let start = Instant::now();
    let (set, _, _) = orchestrate::search::synthesis::run(
        model,
        &mut NativeChecker,
        &config,
        p_succ,
        &orchestrate::progress::Progress::default(),
    )
    .ok()?;
    Some((start.elapsed().as_secs_f64(), set.solutions.len()))
}

fn task_row(c: &Config, enhsp: &mut PlannerWorker, planner: &mut PlannerWorker, tasks: usize) -> Row {
    let mut row = Row::default();
    let mut storm = StormChecker::new(2, Duration::from_secs(600)).unwrap();
    for seed in 1..=c.missions as u64 {
        let g = Generation { tasks, seed, ..Generation::default() };
        let mission = Mission::from_spec(&format!("g{tasks}x4s{seed}"), &generate(&g).unwrap()).unwrap();
        let p_succ = mission.requirements.mission_probability_of_success;
        eprintln!("RQ3 {tasks} tasks, mission {seed}");
        let start = Instant::now();
        if (seed as usize) <= c.enhsp_missions {
            row.enhsp_tried += 1;
            if let Ok(s) = solve(enhsp, &mission, Engine::EnhspOpt, c.enhsp_timeout) {
                row.enhsp.push(s.solve_seconds);
            }
        }
        let Ok(s) = solve(planner, &mission, Engine::SymkOpt, c.planner_timeout) else { continue };
        row.solved += 1;
        row.planner.push(s.solve_seconds);
        let t_planned = start.elapsed().as_secs_f64();
        let model = RetryModel::new(&mission, &s.plan).unwrap();
        let sz = size(&model);
        let built = storm_monolithic(&model, Stopped::SelfLoop, c.build_limit);
        row.states.push(built.map_or(sz.states as f64, |b| b.states as f64));
        row.transitions.push(built.map_or(sz.transitions as f64, |b| b.transitions as f64));
        row.paper_transitions.push(sz.paper_transitions as f64);
        if let Some(b) = built {
            row.built += 1;
            row.projected.push(b.seconds * paper::EVALUATIONS as f64);
        }
        let t_built = start.elapsed().as_secs_f64();
        let native = nsga2_run(
            &mut Evaluator::new(&model, &mut NativeChecker, Composition::PerAgent),
            p_succ,
            paper::RQ3_POPULATION,
            1,
        )
        .expect("native NSGA-II");
        row.native_ga.push(native.seconds);
        if (seed as usize) <= c.storm_missions {
            // Storm refuses an agent's chain above 10^7 states (an agent with many tasks of 10 attempts).
            warm_up(&model, &mut storm, Composition::PerAgent);
            match nsga2_run(
                &mut Evaluator::new(&model, &mut storm, Composition::PerAgent),
                p_succ,
                paper::RQ3_POPULATION,
                1,
            ) {
                Ok(run) => row.storm_ga.push(run.seconds),
                Err(_) => row.storm_refused += 1,
            }
        }
        let t_storm = start.elapsed().as_secs_f64();
        match exact_front(&model, p_succ) {
            Some((t, n)) => {
                row.exact.push(t);
                row.exact_points.push(n as f64);
            }
            None => row.exact_given_up += 1,
        }
        eprintln!(
            "  planned {:.1} s, built {:.1} s, Storm NSGA-II {:.1} s, exact {:.1} s ({} states)",
            t_planned,
            t_built - t_planned,
            t_storm - t_built,
            start.elapsed().as_secs_f64() - t_storm,
            sz.states
        );
    }
    row
}

/// The vineyard's 10 tasks with `n` agents, workers and robots alternating as `orchestrate generate`
/// makes them (worker1, r1, worker2, r2, ...), all at l1; 4 is the vineyard itself.
fn vineyard_with(n: usize) -> Mission {
    let mut spec = load_spec("vineyard");
    if n != 4 {
        let worker = spec.agents.iter().find(|a| a.kind == "worker").unwrap().clone();
        let robot = spec.agents.iter().find(|a| a.kind == "robot").unwrap().clone();
        spec.agents = (0..n)
            .map(|i| {
                let mut a = if i % 2 == 0 { worker.clone() } else { robot.clone() };
                a.id = if i % 2 == 0 { format!("worker{}", i / 2 + 1) } else { format!("r{}", i / 2 + 1) };
                a
            })
            .collect();
    }
    Mission::from_spec(&format!("vineyard-{n}-agents"), &spec).unwrap()
}

fn paper_row(out: &mut String, p: &Rq3Row, missions: &str) {
    writeln!(
        out,
        "| {} | {} | paper ({RQ3_TABLE}, row {} x {}) | {missions} | {} | {} | {} | {} |",
        p.tasks, p.agents, p.tasks, p.agents, p.printed[0], p.printed[1], p.printed[2], p.printed[3]
    )
    .unwrap();
}

/// The medians of one task row for the figure: per panel, the paper's value first, then ours.
struct Curve {
    tasks: usize,
    states: [f64; 2],
    transitions: [f64; 3],
    planner: [f64; 3],
    search: [f64; 4],
}

fn med(xs: &[f64]) -> f64 {
    if xs.is_empty() { f64::NAN } else { median(xs) }
}

pub fn run(quick: bool) -> (String, String) {
    let c = Config::new(quick);
    // ENHSP-opt's time-outs restart its worker: the default planner keeps a worker of its own.
    let (mut enhsp, mut planner) = (warm_planner(Engine::EnhspOpt), warm_planner(Engine::SymkOpt));
    let mut same = String::new();
    let mut ours = String::new();
    let mut enhsp_counts = Vec::new();
    let (mut total, mut built_total) = (0, 0);
    let mut curves: Vec<Curve> = Vec::new();
    for p in &RQ3_TASKS {
        let r = task_row(&c, &mut enhsp, &mut planner, p.tasks);
        total += r.solved;
        built_total += r.built;
        enhsp_counts.push(format!("{}/{} at {} tasks", r.enhsp.len(), r.enhsp_tried, p.tasks));
        paper_row(&mut same, p, &paper::RUNS.to_string());
        writeln!(
            same,
            "| {} | 4 | ours, same way | {} | enhsp-opt: {} ({}/{} solved) | monolithic Storm, one check x {}: {} ({}/{} built) | {} | {} (paper's form) |",
            p.tasks,
            c.missions,
            median_text(&r.enhsp, seconds),
            r.enhsp.len(),
            r.enhsp_tried,
            paper::EVALUATIONS,
            median_text(&r.projected, seconds),
            r.built,
            r.solved,
            median_text(&r.states, count),
            median_text(&r.paper_transitions, count),
        )
        .unwrap();
        writeln!(
            ours,
            "| {} | 4 | {}/{} | {} | {} (of {}) | {} | {} | {} | {} | {} |",
            p.tasks,
            r.solved,
            c.missions,
            median_text(&r.planner, seconds),
            median_text(&r.storm_ga, seconds),
            if r.storm_refused > 0 {
                format!(
                    "{}; {} refused: an agent's chain above 10^7 states",
                    r.storm_ga.len() + r.storm_refused,
                    r.storm_refused
                )
            } else {
                r.storm_ga.len().to_string()
            },
            median_text(&r.native_ga, seconds),
            if r.exact_given_up > 0 {
                format!("{} ({} given up at the budget)", median_text(&r.exact, seconds), r.exact_given_up)
            } else {
                median_text(&r.exact, seconds)
            },
            median_text(&r.exact_points, count),
            median_text(&r.states, count),
            median_text(&r.transitions, count),
        )
        .unwrap();
        curves.push(Curve {
            tasks: p.tasks,
            states: [p.states.mean, med(&r.states)],
            transitions: [p.transitions.mean, med(&r.paper_transitions), med(&r.transitions)],
            planner: [p.planner.mean, med(&r.enhsp), med(&r.planner)],
            search: [p.search_seconds.mean, med(&r.projected), med(&r.storm_ga), med(&r.exact)],
        });
    }

    // The agent rows: one mission each, as the paper.
    let mut same_agents = String::new();
    let mut ours_agents = String::new();
    for p in &RQ3_AGENTS {
        let mission = vineyard_with(p.agents);
        let p_succ = mission.requirements.mission_probability_of_success;
        eprintln!("RQ3 the vineyard with {} agents", p.agents);
        let runs = |planner: &mut PlannerWorker, engine: Engine| {
            let solved: Vec<_> = (0..c.agent_runs)
                .map(|_| solve(planner, &mission, engine, c.planner_timeout).expect("the vineyard plans"))
                .collect();
            let times: Vec<f64> = solved.iter().map(|s| s.solve_seconds).collect();
            (solved.into_iter().next().unwrap().plan, times)
        };
        paper_row(&mut same_agents, p, "1");
        if c.agent_enhsp {
            let (plan, enhsp_s) = runs(&mut enhsp, Engine::EnhspOpt);
            let model = RetryModel::new(&mission, &plan).unwrap();
            let sz = size(&model);
            let built = storm_monolithic(&model, Stopped::SelfLoop, c.agent_build_limit);
            writeln!(
                same_agents,
                "| 10 | {} | ours, same way (enhsp-opt plan of {}) | 1 | {} | {} | {} | {} (ours: {}) |",
                p.agents,
                plan.agents().join(", "),
                mean_sd_text(&enhsp_s, 2),
                built.map_or("-".into(), |b| format!(
                    "{:.2} min (one check of {} s x {})",
                    b.seconds * paper::EVALUATIONS as f64 / 60.0,
                    seconds(b.seconds),
                    paper::EVALUATIONS
                )),
                built.map_or(format!("formula: {}", count(sz.states as f64)), |b| thousands(b.states as u128)),
                thousands(sz.paper_transitions),
                built
                    .map_or(format!("formula: {}", count(sz.transitions as f64)), |b| thousands(b.transitions as u128)),
            )
            .unwrap();
        } else {
            writeln!(same_agents, "| 10 | {} | ours, same way | 1 | not run in --quick | - | - | - |", p.agents)
                .unwrap();
        }
        let (plan, auto_s) = runs(&mut planner, Engine::SymkOpt);
        let model = RetryModel::new(&mission, &plan).unwrap();
        let sz = size(&model);
        let mut storm = StormChecker::new(2, Duration::from_secs(600)).unwrap();
        warm_up(&model, &mut storm, Composition::PerAgent);
        let ga: Vec<f64> = (1..=c.agent_runs as u64)
            .map(|seed| {
                nsga2_run(
                    &mut Evaluator::new(&model, &mut storm, Composition::PerAgent),
                    p_succ,
                    paper::RQ3_POPULATION,
                    seed,
                )
                .expect("Storm per agent on the vineyard")
                .seconds
            })
            .collect();
        let exact = exact_front(&model, p_succ);
        writeln!(
            ours_agents,
            "| 10 | {} | {} ({}) | {} | {} | {} | {} | {} | {} |",
            p.agents,
            Engine::SymkOpt.resolve(&mission),
            plan.agents().join(", "),
            mean_sd_text(&auto_s, 2),
            mean_sd_text(&ga, 2),
            exact.map_or("given up".into(), |(t, _)| seconds(t)),
            exact.map_or("-".into(), |(_, n)| n.to_string()),
            count(sz.states as f64),
            count(sz.transitions as f64),
        )
        .unwrap();
    }

    let mut out = String::new();
    writeln!(out, "# RQ3: efficiency as tasks and agents grow\n").unwrap();
    writeln!(out, "![growth](RQ3.svg)\n\n[RQ3.svg](RQ3.svg): as the paper's figure, a) states, b) transitions, c) planner time and d) verification and search time for 10-13 tasks and 4 agents, the paper's and ours, on log axes (medians).\n").unwrap();
    writeln!(out, "## The paper's table, like for like\n").unwrap();
    writeln!(out, "Task rows: {} missions a row from `orchestrate generate --tasks N --agents 4 --seed 1..{}` (the vineyard's grid and agent types, tasks at random locations, agents at l1), as the paper's 30. The statistic is the paper's, the geometric median (in one dimension the median) with the geometric SD as a factor. Agent rows: the vineyard's 10 tasks with 2, 4 and 6 agents, one mission each as the paper, repeated {} times (mean (SD)).\n", c.missions, c.missions, c.agent_runs).unwrap();
    writeln!(out, "- **What ran of the paper's planner column:** ENHSP's optimal search (`enhsp-opt`, the paper's planner) ran on the first {} missions of each task row with a {} s limit, and solved {}{}; {}.", c.enhsp_missions, c.enhsp_timeout.as_secs(), enhsp_counts.join(", "), if c.enhsp_missions == 0 { " (not run in --quick)" } else { "" }, if c.agent_enhsp { format!("the agent rows ran it {} times each, limit {} s", c.agent_runs, c.planner_timeout.as_secs()) } else { "the agent rows did not run it (--quick)".into() }).unwrap();
    writeln!(out, "- **What ran of the paper's search column:** its monolithic search (EvoChecker over PRISM, {:.0} s a mission at 13 tasks) cannot run here; Storm built the product of each mission's plan at maximum bounds up to {} states ({} of {} missions; {} for the agent rows' single missions), one timed check each, and the column gives that check's time x {} evaluations (the paper's budget), a bound from above, as every evaluation checks a product no larger; beyond the limit the sizes are the closed form's, which Storm matches wherever it builds (tests/checkers.rs).", RQ3_TASKS[3].search_seconds.mean, count(c.build_limit as f64), built_total, total, count(c.agent_build_limit as f64), paper::EVALUATIONS).unwrap();
    writeln!(out, "- **Plans:** the sizes are those of the default planner's plans (SymK's optimal search, least travel as ENHSP-opt's) for every mission, as ENHSP-opt ran on only {} of them; transitions are counted in the paper's form (no command for a stopped agent), ours beside them in the next table.\n", c.enhsp_missions * RQ3_TASKS.len()).unwrap();
    writeln!(out, "| tasks | agents | row | missions | planner s | verif. & search s | states | transitions |")
        .unwrap();
    writeln!(out, "|---:|---:|---|---:|---:|---:|---:|---:|").unwrap();
    out.push_str(&same);
    out.push_str(&same_agents);
    writeln!(out, "\nThe paper's cells are as printed, with their header's units; its agent rows give verification and search in minutes.\n").unwrap();
    writeln!(out, "## Our method\n").unwrap();
    writeln!(out, "The default planner (`auto`), cost-only; NSGA-II with population {} and {} evaluations, per agent, with Storm (on the first {} missions of a row; on all three agent rows) and with the native checker; the exact front (native, budget 10^6 points or 300 s). Median (geometric SD) over the row's missions; agent rows mean (SD) over {} runs. Sizes in our form.\n", paper::RQ3_POPULATION, paper::EVALUATIONS, c.storm_missions, c.agent_runs).unwrap();
    writeln!(out, "| tasks | agents | solved | planner s | NSGA-II Storm per agent s | NSGA-II native s | exact front s | \\|PF\\| exact | states | transitions |").unwrap();
    writeln!(out, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|").unwrap();
    out.push_str(&ours);
    writeln!(out, "\n| tasks | agents | plan | planner s | NSGA-II Storm per agent s | exact front s | \\|PF\\| exact | states | transitions |").unwrap();
    writeln!(out, "|---:|---:|---|---:|---:|---:|---:|---:|---:|").unwrap();
    out.push_str(&ours_agents);

    let panel = |title: &str, y: &str, names: &[&str], pick: &dyn Fn(&Curve) -> Vec<f64>| Panel {
        title: title.into(),
        x_title: "tasks (4 agents)".into(),
        y_title: y.into(),
        x_log: false,
        y_log: true,
        series: names
            .iter()
            .enumerate()
            .map(|(k, name)| Series {
                name: name.to_string(),
                points: curves.iter().map(|c| (c.tasks as f64, pick(c)[k])).collect(),
                line: true,
            })
            .collect(),
    };
    let panels = vec![
        panel("a) DTMC states", "states", &["paper", "ours"], &|c| c.states.to_vec()),
        panel(
            "b) DTMC transitions",
            "transitions",
            &["paper", "ours, same way (paper's form)", "ours (our form)"],
            &|c| c.transitions.to_vec(),
        ),
        panel("c) numerical planner", "seconds", &["paper", "ours, same way (enhsp-opt)", "ours (auto)"], &|c| {
            c.planner.to_vec()
        }),
        panel(
            "d) verification and search",
            "seconds",
            &[
                "paper",
                "ours, same way (one monolithic Storm check x 150, missions that fit)",
                "ours (NSGA-II, Storm per agent)",
                "ours (exact front)",
            ],
            &|c| c.search.to_vec(),
        ),
    ];
    let svg = chart_svg("rq3", "RQ3: growth with the number of tasks (medians; log axes)", &panels, 2);
    (out, svg)
}
