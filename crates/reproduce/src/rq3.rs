//! RQ3: the paper's table "Computational times and model sizes for RQ3" row by row beside ours
//! measured the same way where it can run here, then our own method (results/RQ3.md and RQ3.svg).

use super::PartResult;
use super::claims::{Facts, Rq3Fact};
use super::common::*;
use super::paper::{self, RQ3_AGENTS, RQ3_TABLE, RQ3_TASKS, Rq3Row};
use orchestrate::checker::Composition;
use orchestrate::checker::native::NativeChecker;
use orchestrate::error::{Error, Result};
use orchestrate::generate::{Generation, generate};
use orchestrate::mission::Mission;
use orchestrate::model::RetryModel;
use orchestrate::model::prism::Stopped;
use orchestrate::planner::Engine;
use orchestrate::report::svg::{Panel, Series, chart_svg};
use orchestrate::search::SearchConfig;
use orchestrate::search::{Evaluator, SearchKind};
use orchestrate::workers::planner::PlannerWorker;
use orchestrate::workers::storm::StormChecker;
use std::fmt::Write;
use std::time::{Duration, Instant};

struct Config {
    /// Generated missions per task row (seeds 1..n).
    missions: usize,
    /// Of those, the first n also get NSGA-II with Storm per agent.
    storm_missions: usize,
    planner_timeout: Duration,
    /// Storm builds a task row's product up to this many states (closed form), an agent row's up to
    /// the second.
    build_limit: u128,
    agent_build_limit: u128,
    /// Repetitions on the single mission of each agent row, and whether ENHSP-opt plans them.
    agent_runs: usize,
    agent_enhsp: bool,
    /// Our method beyond the paper's grid: (tasks, agents) rows and missions a row.
    beyond: &'static [(usize, usize)],
    beyond_missions: usize,
}

/// The paper's planner's column: ENHSP-opt on the first `missions` of each task row, each within
/// `timeout`.
#[derive(Clone, Copy)]
struct EnhspConfig {
    /// The first `rows` task rows.
    rows: usize,
    missions: usize,
    timeout: Duration,
}

impl EnhspConfig {
    fn new(quick: bool) -> EnhspConfig {
        if quick {
            EnhspConfig { rows: 1, missions: 1, timeout: Duration::from_secs(60) }
        } else {
            EnhspConfig { rows: RQ3_TASKS.len(), missions: 10, timeout: Duration::from_secs(300) }
        }
    }
}

/// One ENHSP-opt solve of the column: its seconds and its plan's size, or why none (a time-out).
type EnhspRun = std::result::Result<(f64, Size), String>;

/// The column runs in a thread of its own, with its own worker, beside the other parts: its
/// time-outs (300 s each) would otherwise double the reproduction's length. Its times share the
/// machine's cores with theirs, which the tables say.
pub struct EnhspColumn {
    config: EnhspConfig,
    thread: std::thread::JoinHandle<Result<Vec<Vec<EnhspRun>>>>,
}

impl EnhspColumn {
    pub fn start(quick: bool, say: &Say) -> EnhspColumn {
        let config = EnhspConfig::new(quick);
        let say = say.clone();
        let thread = std::thread::spawn(move || {
            let mut enhsp = warm_planner(Engine::EnhspOpt)?;
            let mut rows = Vec::new();
            for (k, p) in RQ3_TASKS.iter().enumerate() {
                let mut row = Vec::new();
                for seed in (1..=config.missions as u64).filter(|_| k < config.rows) {
                    let mission = generated(p.tasks, 4, seed)?;
                    let run = match solve(&mut enhsp, &mission, Engine::EnhspOpt, config.timeout) {
                        Ok(s) => Ok((s.solve_seconds, size(&RetryModel::new(&mission, &s.plan)?))),
                        Err(e @ (Error::Timeout { .. } | Error::Planner(_))) => Err(e.to_string()),
                        Err(e) => return Err(e),
                    };
                    say.line(format!(
                        "RQ3 enhsp-opt column: {} tasks, mission {seed}: {}",
                        p.tasks,
                        run.as_ref().map_or_else(|e| e.clone(), |(t, _)| format!("{t:.1} s"))
                    ));
                    row.push(run);
                }
                rows.push(row);
            }
            Ok(rows)
        });
        EnhspColumn { config, thread }
    }

    fn join(self) -> Result<(EnhspConfig, Vec<Vec<EnhspRun>>)> {
        let rows =
            self.thread.join().map_err(|_| Error::Internal("the ENHSP-opt column's thread panicked".into()))??;
        Ok((self.config, rows))
    }
}

/// The mission of a row: `orchestrate generate --tasks N --agents A --seed S`.
fn generated(tasks: usize, agents: usize, seed: u64) -> Result<Mission> {
    let g = Generation { tasks, agents, seed, ..Generation::default() };
    Mission::from_spec(&format!("g{tasks}x{agents}s{seed}"), &generate(&g)?)
}

impl Config {
    fn new(quick: bool) -> Config {
        if quick {
            Config {
                missions: 1,
                storm_missions: 0,
                planner_timeout: Duration::from_secs(300),
                build_limit: 200_000,
                agent_build_limit: 200_000,
                agent_runs: 1,
                agent_enhsp: false,
                beyond: &[(16, 6)],
                beyond_missions: 1,
            }
        } else {
            Config {
                missions: paper::RUNS,
                storm_missions: 5,
                planner_timeout: Duration::from_secs(300),
                build_limit: 2_000_000,
                agent_build_limit: super::BUILD_LIMIT,
                agent_runs: 10,
                agent_enhsp: true,
                beyond: &[(16, 4), (16, 6), (20, 6), (24, 6), (30, 6)],
                beyond_missions: 10,
            }
        }
    }
}

/// What one task row measured, mission by mission.
#[derive(Default)]
struct Row {
    solved: usize,
    planner: Vec<f64>,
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

/// The exact front's seconds and points, or None where it passed its budget.
fn exact_front(model: &RetryModel, p_succ: f64) -> Result<Option<(f64, usize)>> {
    let config = SearchConfig { search: SearchKind::Exact, ..SearchConfig::default() };
    let start = Instant::now();
    match orchestrate::search::synthesis::run(
        model,
        &mut NativeChecker,
        &config,
        p_succ,
        &Default::default(),
        &orchestrate::workers::clock::monotonic(),
    ) {
        Ok((set, _, _)) => Ok(Some((start.elapsed().as_secs_f64(), set.solutions.len()))),
        Err(e) if e.to_string().contains("the exact front was given up") => Ok(None),
        Err(e) => Err(e),
    }
}

fn task_row(
    c: &Config,
    planner: &mut PlannerWorker,
    tasks: usize,
    agents: usize,
    (missions, storm_missions): (usize, usize),
    say: &Say,
) -> Result<Row> {
    let mut row = Row::default();
    let mut storm = StormChecker::new(2, Duration::from_secs(600))?;
    for seed in 1..=missions as u64 {
        let mission = generated(tasks, agents, seed)?;
        let p_succ = mission.requirements.mission_probability_of_success;
        let start = Instant::now();
        let plan = match plan_default(planner, &mission, c.planner_timeout) {
            Ok((plan, _, seconds)) => {
                row.planner.push(seconds);
                plan
            }
            Err(Error::Timeout { .. }) => continue,
            Err(e) => return Err(e),
        };
        row.solved += 1;
        let t_planned = start.elapsed().as_secs_f64();
        let model = RetryModel::new(&mission, &plan)?;
        let sz = size(&model);
        let built = storm_monolithic(&model, Stopped::SelfLoop, c.build_limit)?;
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
        )?;
        row.native_ga.push(native.seconds);
        if (seed as usize) <= storm_missions {
            warm_up(&model, &mut storm, Composition::PerAgent)?;
            match nsga2_run(
                &mut Evaluator::new(&model, &mut storm, Composition::PerAgent),
                p_succ,
                paper::RQ3_POPULATION,
                1,
            ) {
                Ok(run) => row.storm_ga.push(run.seconds),
                // Storm refuses an agent's chain above 10^7 states (an agent with many tasks of 10
                // attempts): counted and shown, never a result.
                Err(Error::TooLarge(_) | Error::CheckerRefused(_)) => row.storm_refused += 1,
                Err(e) => return Err(e),
            }
        }
        let t_storm = start.elapsed().as_secs_f64();
        match exact_front(&model, p_succ)? {
            Some((t, n)) => {
                row.exact.push(t);
                row.exact_points.push(n as f64);
            }
            None => row.exact_given_up += 1,
        }
        say.line(format!(
            "RQ3 {tasks} x {agents}, mission {seed}: planned {:.1} s, built {:.1} s, Storm NSGA-II {:.1} s, exact {:.1} s ({} states)",
            t_planned,
            t_built - t_planned,
            t_storm - t_built,
            start.elapsed().as_secs_f64() - t_storm,
            sz.states
        ));
    }
    Ok(row)
}

/// The vineyard's 10 tasks with `n` agents, workers and robots alternating as `orchestrate generate`
/// makes them (worker1, r1, worker2, r2, ...), all at l1; 4 is the vineyard itself.
fn vineyard_with(n: usize) -> Result<Mission> {
    let mut spec = load_spec(VINEYARD)?;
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
    Mission::from_spec(&format!("vineyard-{n}-agents"), &spec)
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

fn ours_row(out: &mut String, tasks: usize, agents: usize, missions: usize, r: &Row) {
    writeln!(
        out,
        "| {tasks} | {agents} | {}/{missions} | {} | {} (of {}) | {} | {} | {} | {} | {} |",
        r.solved,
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
}

pub fn run(quick: bool, say: &Say, enhsp_column: EnhspColumn) -> Result<PartResult> {
    let c = Config::new(quick);
    let mut facts = Facts::default();
    let mut planner = warm_planner(Engine::Cpsat)?;
    let mut same = String::new();
    let mut ours = String::new();
    let (mut total, mut built_total) = (0, 0);
    let mut curves: Vec<Curve> = Vec::new();
    let mut rows = Vec::new();
    for p in &RQ3_TASKS {
        let r = task_row(&c, &mut planner, p.tasks, 4, (c.missions, c.storm_missions), say)?;
        total += r.solved;
        built_total += r.built;
        ours_row(&mut ours, p.tasks, 4, c.missions, &r);
        rows.push(r);
    }
    say.line("RQ3: waiting for the enhsp-opt column");
    let (enhsp, enhsp_rows) = enhsp_column.join()?;
    let limit = enhsp.timeout.as_secs_f64();
    let mut enhsp_counts = Vec::new();
    for ((p, r), runs) in RQ3_TASKS.iter().zip(&rows).zip(&enhsp_rows) {
        let solved: Vec<&(f64, Size)> = runs.iter().filter_map(|r| r.as_ref().ok()).collect();
        let times: Vec<f64> = solved.iter().map(|(t, _)| *t).collect();
        let censored: Vec<f64> = runs.iter().map(|r| r.as_ref().map_or(limit, |(t, _)| *t)).collect();
        let states: Vec<f64> = solved.iter().map(|(_, z)| z.states as f64).collect();
        let transitions: Vec<f64> = solved.iter().map(|(_, z)| z.paper_transitions as f64).collect();
        enhsp_counts.push(format!("{}/{} at {} tasks", solved.len(), runs.len(), p.tasks));
        paper_row(&mut same, p, &paper::RUNS.to_string());
        writeln!(
            same,
            "| {} | 4 | ours, same way | {} (enhsp-opt: first {}) | enhsp-opt: solved {}/{}; solved: {}; time-outs at {limit:.0} s: {} | projection, monolithic Storm, one check x {}: {} ({}/{} built: the smallest) | enhsp-opt's plans: {}; cpsat's plans: {} | enhsp-opt's plans: {}; cpsat's plans: {} (paper's form) |",
            p.tasks,
            c.missions,
            runs.len(),
            solved.len(),
            runs.len(),
            median_text(&times, seconds),
            median_text(&censored, seconds),
            paper::EVALUATIONS,
            median_text(&r.projected, seconds),
            r.built,
            r.solved,
            median_text(&states, count),
            median_text(&r.states, count),
            median_text(&transitions, count),
            median_text(&r.paper_transitions, count),
        )
        .unwrap();
        curves.push(Curve {
            tasks: p.tasks,
            states: [p.states.mean, med(&r.states)],
            transitions: [p.transitions.mean, med(&r.paper_transitions), med(&r.transitions)],
            planner: [p.planner.mean, med(&censored), med(&r.planner)],
            search: [p.search_seconds.mean, med(&r.projected), med(&r.storm_ga), med(&r.exact)],
        });
        facts.rq3.push(Rq3Fact {
            tasks: p.tasks,
            agents: 4,
            states: med(&r.states),
            enhsp_solved: (solved.len(), runs.len()),
            enhsp_censored_median: (!censored.is_empty()).then(|| median(&censored)),
            default_planner: med(&r.planner),
            exact_front: med(&r.exact),
        });
    }

    // Beyond the paper's grid: our method only.
    let mut beyond = String::new();
    for &(tasks, agents) in c.beyond {
        // No Storm column here: a search over one agent's chain of 16-30 tasks takes minutes with
        // Storm; the native checker's values are exact (tests/checking/storm.rs) and it runs on every mission.
        let r = task_row(&c, &mut planner, tasks, agents, (c.beyond_missions, 0), say)?;
        ours_row(&mut beyond, tasks, agents, c.beyond_missions, &r);
        facts.rq3.push(Rq3Fact {
            tasks,
            agents,
            states: med(&r.states),
            enhsp_solved: (0, 0),
            enhsp_censored_median: None,
            default_planner: med(&r.planner),
            exact_front: med(&r.exact),
        });
    }

    // The agent rows: one mission each, as the paper.
    let mut same_agents = String::new();
    let mut ours_agents = String::new();
    let mut enhsp_agents = if c.agent_enhsp { Some(warm_planner(Engine::EnhspOpt)?) } else { None };
    for p in &RQ3_AGENTS {
        let mission = vineyard_with(p.agents)?;
        let p_succ = mission.requirements.mission_probability_of_success;
        say.line(format!("RQ3 the vineyard with {} agents", p.agents));
        paper_row(&mut same_agents, p, "1");
        if let Some(enhsp) = enhsp_agents.as_mut() {
            let solved = (0..c.agent_runs)
                .map(|_| solve(enhsp, &mission, Engine::EnhspOpt, c.planner_timeout))
                .collect::<Result<Vec<_>>>()?;
            let enhsp_s: Vec<f64> = solved.iter().map(|s| s.solve_seconds).collect();
            facts.rq3_agents.push((p.agents, mean_sd(&enhsp_s).0));
            let plan = &solved[0].plan;
            let model = RetryModel::new(&mission, plan)?;
            let sz = size(&model);
            let built = storm_monolithic(&model, Stopped::SelfLoop, c.agent_build_limit)?;
            writeln!(
                same_agents,
                "| 10 | {} | ours, same way (enhsp-opt plan of {}) | 1 | {} | {} | {} | {} (ours: {}) |",
                p.agents,
                plan.agents().join(", "),
                mean_sd_text(&enhsp_s, 2),
                built.map_or("-".into(), |b| format!(
                    "projection: {:.2} min (one check of {} s x {})",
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
        let (plan, engine, auto_s) = plan_default_runs(&mut planner, &mission, c.agent_runs, c.planner_timeout)?;
        let model = RetryModel::new(&mission, &plan)?;
        let sz = size(&model);
        let mut storm = StormChecker::new(2, Duration::from_secs(600))?;
        warm_up(&model, &mut storm, Composition::PerAgent)?;
        let ga = (1..=c.agent_runs as u64)
            .map(|seed| {
                let mut evaluator = Evaluator::new(&model, &mut storm, Composition::PerAgent);
                nsga2_run(&mut evaluator, p_succ, paper::RQ3_POPULATION, seed).map(|r| r.seconds)
            })
            .collect::<Result<Vec<f64>>>()?;
        let exact = exact_front(&model, p_succ)?;
        writeln!(
            ours_agents,
            "| 10 | {} | {engine} ({}) | {} | {} | {} | {} | {} | {} |",
            p.agents,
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
    writeln!(out, "- **The paper's planner column:** ENHSP's optimal search (`enhsp-opt`, the paper's planner) on the first {} missions of each task row, each within {} s: solved {}. The cell gives the solved count, the median of the solved, and the median with each time-out counted as {} s (a lower bound of the true median where any timed out). The column ran in a thread of its own beside the other parts of the reproduction, so its times (and theirs) shared the machine's cores. The agent rows ran it {} times each{}.", enhsp.missions, enhsp.timeout.as_secs(), enhsp_counts.join(", "), enhsp.timeout.as_secs(), c.agent_runs, if c.agent_enhsp { "" } else { " (not in --quick)" }).unwrap();
    writeln!(out, "- **The paper's search column:** its monolithic search (EvoChecker over PRISM, {:.0} s a mission at 13 tasks) cannot run here. The cell is a projection, not a search: Storm built the product of each mission's plan at maximum bounds where it has at most {} states ({} of {} missions, and so the smallest of each row: a selection biased low), checked it once, and the time is that check's x {} evaluations (the paper's budget); every evaluation checks a product no larger, so each projection bounds its mission's search from above. Beyond the limit the sizes are the closed form's, which Storm matches wherever it builds (tests/checking/storm.rs).", RQ3_TASKS[3].search_seconds.mean, count(c.build_limit as f64), built_total, total, paper::EVALUATIONS).unwrap();
    writeln!(out, "- **Plans and sizes:** the paper's sizes are those of its planner's plans; ours are given for ENHSP-opt's plans (the missions it solved) and for the default planner's (cpsat's, least travel as ENHSP-opt's, every mission): plans of equal travel may allocate differently and differ in size several times over. Transitions are counted in the paper's form (no command for a stopped agent), ours in the next table.").unwrap();
    writeln!(out, "- **Spreads:** the paper gives its SD in absolute units (the header's); ours is the geometric SD, a factor (x2.0: most missions within half and twice the median).\n").unwrap();
    writeln!(out, "| tasks | agents | row | missions | planner s | verif. & search s | states | transitions |")
        .unwrap();
    writeln!(out, "|---:|---:|---|---:|---:|---:|---:|---:|").unwrap();
    out.push_str(&same);
    out.push_str(&same_agents);
    writeln!(out, "\nThe paper's cells are as printed, with their header's units; its agent rows give verification and search in minutes.\n").unwrap();
    writeln!(out, "## Our method\n").unwrap();
    writeln!(out, "The default planner (`auto`: cpsat on these missions), cost-only, its whole S1-S2 procedure timed; NSGA-II with population {} and {} evaluations, per agent, with Storm (on the first {} missions of a row; on all three agent rows) and with the native checker; the exact front (native, budget 10^6 points or 300 s). Median (geometric SD) over the row's missions; agent rows mean (SD) over {} runs. Sizes in our form.\n", paper::RQ3_POPULATION, paper::EVALUATIONS, c.storm_missions, c.agent_runs).unwrap();
    writeln!(out, "| tasks | agents | solved | planner s | NSGA-II Storm per agent s | NSGA-II native s | exact front s | \\|PF\\| exact | states | transitions |").unwrap();
    writeln!(out, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|").unwrap();
    out.push_str(&ours);
    writeln!(out, "\n| tasks | agents | plan | planner s | NSGA-II Storm per agent s | exact front s | \\|PF\\| exact | states | transitions |").unwrap();
    writeln!(out, "|---:|---:|---|---:|---:|---:|---:|---:|---:|").unwrap();
    out.push_str(&ours_agents);
    if !beyond.is_empty() {
        writeln!(out, "\n## Our method beyond the paper's grid\n").unwrap();
        writeln!(out, "The same measures, but NSGA-II with the native checker only (with Storm, a search over one agent's chain of 16-30 tasks takes minutes; the native checker's values are exact), on {} missions a row from `orchestrate generate --tasks N --agents A --seed 1..{}` (the vineyard's grid, agents at l1), past the paper's largest mission (13 tasks x 4 agents). The paper's planner is not run here: it solved few of the 13-task missions within {} s.\n", c.beyond_missions, c.beyond_missions, enhsp.timeout.as_secs()).unwrap();
        writeln!(out, "| tasks | agents | solved | planner s | NSGA-II Storm per agent s | NSGA-II native s | exact front s | \\|PF\\| exact | states | transitions |").unwrap();
        writeln!(out, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|").unwrap();
        out.push_str(&beyond);
    }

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
        panel(
            "c) numerical planner",
            "seconds",
            &["paper", "ours, same way (enhsp-opt, time-outs at the limit)", "ours (auto: cpsat)"],
            &|c| c.planner.to_vec(),
        ),
        panel(
            "d) verification and search",
            "seconds",
            &[
                "paper",
                "projection: one monolithic Storm check x 150 (the missions that build)",
                "ours (NSGA-II, Storm per agent)",
                "ours (exact front)",
            ],
            &|c| c.search.to_vec(),
        ),
    ];
    let svg = chart_svg("rq3", "RQ3: growth with the number of tasks (medians; log axes)", &panels, 2);
    Ok(PartResult { text: out, svg, facts })
}
