//! RQ3: the paper's table "Computational times and model sizes for RQ3" row by row beside ours
//! measured the same way where it can run here, then our own method (results/RQ3.md and RQ3.svg).
//!
//! `measure` (with `task_row`, `same_way_tasks` and `agent_row`) measures the rows into typed rows,
//! the figure's curves and the facts; `render` (with the `*_table` functions) turns them into RQ3.md,
//! `figure` into RQ3.svg.

use super::PartResult;
use super::claims::{Facts, Rq3Fact};
use super::common::*;
use super::paper::{self, RQ3_AGENTS, RQ3_TABLE, RQ3_TASKS, Rq3Row};
use super::table::{Align, Row, Table};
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

/// The vineyard's tasks: the agent rows' missions.
const VINEYARD_TASKS: usize = 10;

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

/// What one task row measured with the default planner, mission by mission.
#[derive(Debug, Clone, Default)]
struct TaskMeasures {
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

// ---------------------------------------------------------------------------------------------
// Typed rows: what each table's line holds, and its cells.

/// A line of "The paper's table, like for like": the paper's printed row, or ours measured the
/// same way (a task row, an agent row, or an agent row not run in --quick).
#[derive(Debug, Clone)]
enum LikeForLikeRow {
    Paper { row: Rq3Row, missions: usize },
    Tasks(SameWayTasks),
    Agents(SameWayAgents),
    AgentsNotRun { agents: usize },
}

/// A task row the paper's way: ENHSP-opt's column, the projection of a monolithic search and the
/// sizes of both planners' plans.
#[derive(Debug, Clone)]
struct SameWayTasks {
    tasks: usize,
    agents: usize,
    missions: usize,
    /// ENHSP-opt: the missions tried, the seconds of those solved, every mission's seconds with a
    /// time-out counted at `limit`, and the solved plans' states and transitions (paper's form).
    enhsp_tried: usize,
    enhsp_seconds: Vec<f64>,
    enhsp_censored: Vec<f64>,
    limit: f64,
    enhsp_states: Vec<f64>,
    enhsp_transitions: Vec<f64>,
    /// The projections of the missions whose product Storm built, of those the default planner solved.
    projected: Vec<f64>,
    built: usize,
    solved: usize,
    /// The default planner's (cpsat's) plans: states and transitions (paper's form).
    states: Vec<f64>,
    paper_transitions: Vec<f64>,
}

/// The vineyard with some agents, the paper's way: ENHSP-opt's plan, its projection and its size.
#[derive(Debug, Clone)]
struct SameWayAgents {
    agents: usize,
    plan_agents: Vec<String>,
    enhsp_seconds: Vec<f64>,
    /// Storm's build and check of the product (None: beyond the limit), and its closed form.
    built: Option<Built>,
    size: Size,
}

impl Row for LikeForLikeRow {
    fn cells(&self) -> Vec<String> {
        match self {
            LikeForLikeRow::Paper { row: p, missions } => {
                let mut cells = vec![
                    p.tasks.to_string(),
                    p.agents.to_string(),
                    format!("paper ({RQ3_TABLE}, row {} x {})", p.tasks, p.agents),
                    missions.to_string(),
                ];
                cells.extend(p.printed.iter().map(|c| c.to_string()));
                cells
            }
            LikeForLikeRow::Tasks(r) => r.cells(),
            LikeForLikeRow::Agents(r) => r.cells(),
            LikeForLikeRow::AgentsNotRun { agents } => vec![
                VINEYARD_TASKS.to_string(),
                agents.to_string(),
                "ours, same way".into(),
                "1".into(),
                "not run in --quick".into(),
                "-".into(),
                "-".into(),
                "-".into(),
            ],
        }
    }
}

impl Row for SameWayTasks {
    fn cells(&self) -> Vec<String> {
        vec![
            self.tasks.to_string(),
            self.agents.to_string(),
            "ours, same way".into(),
            format!("{} (enhsp-opt: first {})", self.missions, self.enhsp_tried),
            format!(
                "enhsp-opt: solved {}/{}; solved: {}; time-outs at {:.0} s: {}",
                self.enhsp_seconds.len(),
                self.enhsp_tried,
                median_text(&self.enhsp_seconds, seconds),
                self.limit,
                median_text(&self.enhsp_censored, seconds),
            ),
            format!(
                "projection, monolithic Storm, one check x {}: {} ({}/{} built: the smallest)",
                paper::EVALUATIONS,
                median_text(&self.projected, seconds),
                self.built,
                self.solved,
            ),
            format!(
                "enhsp-opt's plans: {}; cpsat's plans: {}",
                median_text(&self.enhsp_states, count),
                median_text(&self.states, count)
            ),
            format!(
                "enhsp-opt's plans: {}; cpsat's plans: {} (paper's form)",
                median_text(&self.enhsp_transitions, count),
                median_text(&self.paper_transitions, count)
            ),
        ]
    }
}

impl Row for SameWayAgents {
    fn cells(&self) -> Vec<String> {
        let (built, size) = (self.built, &self.size);
        vec![
            VINEYARD_TASKS.to_string(),
            self.agents.to_string(),
            format!("ours, same way (enhsp-opt plan of {})", self.plan_agents.join(", ")),
            "1".into(),
            mean_sd_text(&self.enhsp_seconds, 2),
            built.map_or("-".into(), |b| {
                format!(
                    "projection: {:.2} min (one check of {} s x {})",
                    b.seconds * paper::EVALUATIONS as f64 / 60.0,
                    seconds(b.seconds),
                    paper::EVALUATIONS
                )
            }),
            built.map_or(format!("formula: {}", count(size.states as f64)), |b| thousands(b.states as u128)),
            format!(
                "{} (ours: {})",
                thousands(size.paper_transitions),
                built.map_or(format!("formula: {}", count(size.transitions as f64)), |b| thousands(
                    b.transitions as u128
                ))
            ),
        ]
    }
}

fn like_for_like_table<'a>(rows: impl IntoIterator<Item = &'a LikeForLikeRow>) -> Table {
    use Align::{Left, Right};
    Table::new(&[
        ("tasks", Right),
        ("agents", Right),
        ("row", Left),
        ("missions", Right),
        ("planner s", Right),
        ("verif. & search s", Right),
        ("states", Right),
        ("transitions", Right),
    ])
    .rows(rows)
}

/// A task row of our method: its missions' medians.
#[derive(Debug, Clone)]
struct TaskRow {
    tasks: usize,
    agents: usize,
    missions: usize,
    measures: TaskMeasures,
}

impl Row for TaskRow {
    fn cells(&self) -> Vec<String> {
        let r = &self.measures;
        vec![
            self.tasks.to_string(),
            self.agents.to_string(),
            format!("{}/{}", r.solved, self.missions),
            median_text(&r.planner, seconds),
            format!(
                "{} (of {})",
                median_text(&r.storm_ga, seconds),
                if r.storm_refused > 0 {
                    format!(
                        "{}; {} refused: an agent's chain above 10^7 states",
                        r.storm_ga.len() + r.storm_refused,
                        r.storm_refused
                    )
                } else {
                    r.storm_ga.len().to_string()
                }
            ),
            median_text(&r.native_ga, seconds),
            if r.exact_given_up > 0 {
                format!("{} ({} given up at the budget)", median_text(&r.exact, seconds), r.exact_given_up)
            } else {
                median_text(&r.exact, seconds)
            },
            median_text(&r.exact_points, count),
            median_text(&r.states, count),
            median_text(&r.transitions, count),
        ]
    }
}

fn task_table<'a>(rows: impl IntoIterator<Item = &'a TaskRow>) -> Table {
    use Align::Right;
    Table::new(&[
        ("tasks", Right),
        ("agents", Right),
        ("solved", Right),
        ("planner s", Right),
        ("NSGA-II Storm per agent s", Right),
        ("NSGA-II native s", Right),
        ("exact front s", Right),
        ("|PF| exact", Right),
        ("states", Right),
        ("transitions", Right),
    ])
    .rows(rows)
}

/// An agent row of our method: the default planner's plan of the vineyard with some agents.
#[derive(Debug, Clone)]
struct AgentRow {
    agents: usize,
    engine: Engine,
    plan_agents: Vec<String>,
    planner_seconds: Vec<f64>,
    /// NSGA-II with Storm per agent, each run's seconds.
    ga_seconds: Vec<f64>,
    /// The exact front's seconds and points; None where it passed its budget.
    exact: Option<(f64, usize)>,
    size: Size,
}

impl Row for AgentRow {
    fn cells(&self) -> Vec<String> {
        vec![
            VINEYARD_TASKS.to_string(),
            self.agents.to_string(),
            format!("{} ({})", self.engine, self.plan_agents.join(", ")),
            mean_sd_text(&self.planner_seconds, 2),
            mean_sd_text(&self.ga_seconds, 2),
            self.exact.map_or("given up".into(), |(t, _)| seconds(t)),
            self.exact.map_or("-".into(), |(_, n)| n.to_string()),
            count(self.size.states as f64),
            count(self.size.transitions as f64),
        ]
    }
}

fn agent_table<'a>(rows: impl IntoIterator<Item = &'a AgentRow>) -> Table {
    use Align::{Left, Right};
    Table::new(&[
        ("tasks", Right),
        ("agents", Right),
        ("plan", Left),
        ("planner s", Right),
        ("NSGA-II Storm per agent s", Right),
        ("exact front s", Right),
        ("|PF| exact", Right),
        ("states", Right),
        ("transitions", Right),
    ])
    .rows(rows)
}

// ---------------------------------------------------------------------------------------------
// Measuring.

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
) -> Result<TaskMeasures> {
    let mut row = TaskMeasures::default();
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

/// What RQ3 measured: the rows of each table, the figure's curves and the facts.
struct Measured {
    like_for_like: Vec<LikeForLikeRow>,
    ours: Vec<TaskRow>,
    ours_agents: Vec<AgentRow>,
    beyond: Vec<TaskRow>,
    /// The ENHSP-opt column as it ran.
    enhsp: EnhspConfig,
    curves: Vec<Curve>,
    facts: Facts,
}

pub fn run(quick: bool, say: &Say, enhsp_column: EnhspColumn) -> Result<PartResult> {
    let c = Config::new(quick);
    let m = measure(&c, say, enhsp_column)?;
    let text = render(&c, &m);
    let svg = figure(&m.curves);
    Ok(PartResult { text, svg, facts: m.facts })
}

fn measure(c: &Config, say: &Say, enhsp_column: EnhspColumn) -> Result<Measured> {
    let mut facts = Facts::default();
    let mut planner = warm_planner(Engine::Cpsat)?;
    let mut ours = Vec::new();
    for p in &RQ3_TASKS {
        let measures = task_row(c, &mut planner, p.tasks, 4, (c.missions, c.storm_missions), say)?;
        ours.push(TaskRow { tasks: p.tasks, agents: 4, missions: c.missions, measures });
    }
    say.line("RQ3: waiting for the enhsp-opt column");
    let (enhsp, enhsp_rows) = enhsp_column.join()?;
    let mut like_for_like = Vec::new();
    let mut curves = Vec::new();
    for ((p, r), runs) in RQ3_TASKS.iter().zip(&ours).zip(&enhsp_rows) {
        let (row, curve, fact) = same_way_tasks(c, p, &r.measures, runs, enhsp.timeout.as_secs_f64());
        like_for_like.push(LikeForLikeRow::Paper { row: *p, missions: paper::RUNS });
        like_for_like.push(LikeForLikeRow::Tasks(row));
        curves.push(curve);
        facts.rq3.push(fact);
    }

    // Beyond the paper's grid: our method only.
    let mut beyond = Vec::new();
    for &(tasks, agents) in c.beyond {
        // No Storm column here: a search over one agent's chain of 16-30 tasks takes minutes with
        // Storm; the native checker's values are exact (tests/checking/storm.rs) and it runs on every mission.
        let r = task_row(c, &mut planner, tasks, agents, (c.beyond_missions, 0), say)?;
        facts.rq3.push(Rq3Fact {
            tasks,
            agents,
            states: med(&r.states),
            enhsp_solved: (0, 0),
            enhsp_censored_median: None,
            default_planner: med(&r.planner),
            exact_front: med(&r.exact),
        });
        beyond.push(TaskRow { tasks, agents, missions: c.beyond_missions, measures: r });
    }

    // The agent rows: one mission each, as the paper.
    let mut ours_agents = Vec::new();
    let mut enhsp_agents = if c.agent_enhsp { Some(warm_planner(Engine::EnhspOpt)?) } else { None };
    for p in &RQ3_AGENTS {
        let (same_way, row) = agent_row(c, &mut planner, enhsp_agents.as_mut(), p, say)?;
        if let LikeForLikeRow::Agents(r) = &same_way {
            facts.rq3_agents.push((p.agents, mean_sd(&r.enhsp_seconds).0));
        }
        like_for_like.push(LikeForLikeRow::Paper { row: *p, missions: 1 });
        like_for_like.push(same_way);
        ours_agents.push(row);
    }
    Ok(Measured { like_for_like, ours, ours_agents, beyond, enhsp, curves, facts })
}

/// A task row the paper's way: the ENHSP-opt column's runs beside the default planner's measures;
/// with the row's curve for the figure and its fact.
fn same_way_tasks(
    c: &Config,
    p: &Rq3Row,
    r: &TaskMeasures,
    runs: &[EnhspRun],
    limit: f64,
) -> (SameWayTasks, Curve, Rq3Fact) {
    let solved: Vec<&(f64, Size)> = runs.iter().filter_map(|r| r.as_ref().ok()).collect();
    let censored: Vec<f64> = runs.iter().map(|r| r.as_ref().map_or(limit, |(t, _)| *t)).collect();
    let row = SameWayTasks {
        tasks: p.tasks,
        agents: 4,
        missions: c.missions,
        enhsp_tried: runs.len(),
        enhsp_seconds: solved.iter().map(|(t, _)| *t).collect(),
        enhsp_censored: censored.clone(),
        limit,
        enhsp_states: solved.iter().map(|(_, z)| z.states as f64).collect(),
        enhsp_transitions: solved.iter().map(|(_, z)| z.paper_transitions as f64).collect(),
        projected: r.projected.clone(),
        built: r.built,
        solved: r.solved,
        states: r.states.clone(),
        paper_transitions: r.paper_transitions.clone(),
    };
    let curve = Curve {
        tasks: p.tasks,
        states: [p.states.mean, med(&r.states)],
        transitions: [p.transitions.mean, med(&r.paper_transitions), med(&r.transitions)],
        planner: [p.planner.mean, med(&censored), med(&r.planner)],
        search: [p.search_seconds.mean, med(&r.projected), med(&r.storm_ga), med(&r.exact)],
    };
    let fact = Rq3Fact {
        tasks: p.tasks,
        agents: 4,
        states: med(&r.states),
        enhsp_solved: (solved.len(), runs.len()),
        enhsp_censored_median: (!censored.is_empty()).then(|| median(&censored)),
        default_planner: med(&r.planner),
        exact_front: med(&r.exact),
    };
    (row, curve, fact)
}

/// One agent row: the paper's way (ENHSP-opt, where it runs) and ours (the default planner, NSGA-II
/// with Storm per agent, the exact front).
fn agent_row(
    c: &Config,
    planner: &mut PlannerWorker,
    enhsp: Option<&mut PlannerWorker>,
    p: &Rq3Row,
    say: &Say,
) -> Result<(LikeForLikeRow, AgentRow)> {
    let mission = vineyard_with(p.agents)?;
    let p_succ = mission.requirements.mission_probability_of_success;
    say.line(format!("RQ3 the vineyard with {} agents", p.agents));
    let same_way = match enhsp {
        Some(enhsp) => {
            let solved = (0..c.agent_runs)
                .map(|_| solve(enhsp, &mission, Engine::EnhspOpt, c.planner_timeout))
                .collect::<Result<Vec<_>>>()?;
            let plan = &solved[0].plan;
            let model = RetryModel::new(&mission, plan)?;
            LikeForLikeRow::Agents(SameWayAgents {
                agents: p.agents,
                plan_agents: plan.agents().iter().map(|a| a.to_string()).collect(),
                enhsp_seconds: solved.iter().map(|s| s.solve_seconds).collect(),
                built: storm_monolithic(&model, Stopped::SelfLoop, c.agent_build_limit)?,
                size: size(&model),
            })
        }
        None => LikeForLikeRow::AgentsNotRun { agents: p.agents },
    };
    let (plan, engine, auto_s) = plan_default_runs(planner, &mission, c.agent_runs, c.planner_timeout)?;
    let model = RetryModel::new(&mission, &plan)?;
    let mut storm = StormChecker::new(2, Duration::from_secs(600))?;
    warm_up(&model, &mut storm, Composition::PerAgent)?;
    let ga = (1..=c.agent_runs as u64)
        .map(|seed| {
            let mut evaluator = Evaluator::new(&model, &mut storm, Composition::PerAgent);
            nsga2_run(&mut evaluator, p_succ, paper::RQ3_POPULATION, seed).map(|r| r.seconds)
        })
        .collect::<Result<Vec<f64>>>()?;
    let row = AgentRow {
        agents: p.agents,
        engine,
        plan_agents: plan.agents().iter().map(|a| a.to_string()).collect(),
        planner_seconds: auto_s,
        ga_seconds: ga,
        exact: exact_front(&model, p_succ)?,
        size: size(&model),
    };
    Ok((same_way, row))
}

// ---------------------------------------------------------------------------------------------
// Rendering.

/// RQ3.md's text (after the stamp).
fn render(c: &Config, m: &Measured) -> String {
    let enhsp = &m.enhsp;
    let enhsp_counts: Vec<String> = m
        .like_for_like
        .iter()
        .filter_map(|r| match r {
            LikeForLikeRow::Tasks(r) => {
                Some(format!("{}/{} at {} tasks", r.enhsp_seconds.len(), r.enhsp_tried, r.tasks))
            }
            _ => None,
        })
        .collect();
    let total: usize = m.ours.iter().map(|r| r.measures.solved).sum();
    let built_total: usize = m.ours.iter().map(|r| r.measures.built).sum();
    let mut out = String::new();
    writeln!(out, "# RQ3: efficiency as tasks and agents grow\n").unwrap();
    writeln!(out, "![growth](RQ3.svg)\n\n[RQ3.svg](RQ3.svg): as the paper's figure, a) states, b) transitions, c) planner time and d) verification and search time for 10-13 tasks and 4 agents, the paper's and ours, on log axes (medians).\n").unwrap();
    writeln!(out, "## The paper's table, like for like\n").unwrap();
    writeln!(out, "Task rows: {} missions a row from `orchestrate generate --tasks N --agents 4 --seed 1..{}` (the vineyard's grid and agent types, tasks at random locations, agents at l1), as the paper's 30. The statistic is the paper's, the geometric median (in one dimension the median) with the geometric SD as a factor. Agent rows: the vineyard's 10 tasks with 2, 4 and 6 agents, one mission each as the paper, repeated {} times (mean (SD)).\n", c.missions, c.missions, c.agent_runs).unwrap();
    writeln!(out, "- **The paper's planner column:** ENHSP's optimal search (`enhsp-opt`, the paper's planner) on the first {} missions of each task row, each within {} s: solved {}. The cell gives the solved count, the median of the solved, and the median with each time-out counted as {} s (a lower bound of the true median where any timed out). The column ran in a thread of its own beside the other parts of the reproduction, so its times (and theirs) shared the machine's cores. The agent rows ran it {} times each{}.", enhsp.missions, enhsp.timeout.as_secs(), enhsp_counts.join(", "), enhsp.timeout.as_secs(), c.agent_runs, if c.agent_enhsp { "" } else { " (not in --quick)" }).unwrap();
    writeln!(out, "- **The paper's search column:** its monolithic search (EvoChecker over PRISM, {:.0} s a mission at 13 tasks) cannot run here. The cell is a projection, not a search: Storm built the product of each mission's plan at maximum bounds where it has at most {} states ({} of {} missions, and so the smallest of each row: a selection biased low), checked it once, and the time is that check's x {} evaluations (the paper's budget); every evaluation checks a product no larger, so each projection bounds its mission's search from above. Beyond the limit the sizes are the closed form's, which Storm matches wherever it builds (tests/checking/storm.rs).", RQ3_TASKS[3].search_seconds.mean, count(c.build_limit as f64), built_total, total, paper::EVALUATIONS).unwrap();
    writeln!(out, "- **Plans and sizes:** the paper's sizes are those of its planner's plans; ours are given for ENHSP-opt's plans (the missions it solved) and for the default planner's (cpsat's, least travel as ENHSP-opt's, every mission): plans of equal travel may allocate differently and differ in size several times over. Transitions are counted in the paper's form (no command for a stopped agent), ours in the next table.").unwrap();
    writeln!(out, "- **Spreads:** the paper gives its SD in absolute units (the header's); ours is the geometric SD, a factor (x2.0: most missions within half and twice the median).\n").unwrap();
    out.push_str(&like_for_like_table(&m.like_for_like).render());
    writeln!(out, "\nThe paper's cells are as printed, with their header's units; its agent rows give verification and search in minutes.\n").unwrap();
    writeln!(out, "## Our method\n").unwrap();
    writeln!(out, "The default planner (`auto`: cpsat on these missions), cost-only, its whole S1-S2 procedure timed; NSGA-II with population {} and {} evaluations, per agent, with Storm (on the first {} missions of a row; on all three agent rows) and with the native checker; the exact front (native, budget 10^6 points or 300 s). Median (geometric SD) over the row's missions; agent rows mean (SD) over {} runs. Sizes in our form.\n", paper::RQ3_POPULATION, paper::EVALUATIONS, c.storm_missions, c.agent_runs).unwrap();
    out.push_str(&task_table(&m.ours).render());
    writeln!(out).unwrap();
    out.push_str(&agent_table(&m.ours_agents).render());
    if !m.beyond.is_empty() {
        writeln!(out, "\n## Our method beyond the paper's grid\n").unwrap();
        writeln!(out, "The same measures, but NSGA-II with the native checker only (with Storm, a search over one agent's chain of 16-30 tasks takes minutes; the native checker's values are exact), on {} missions a row from `orchestrate generate --tasks N --agents A --seed 1..{}` (the vineyard's grid, agents at l1), past the paper's largest mission (13 tasks x 4 agents). The paper's planner is not run here: it solved few of the 13-task missions within {} s.\n", c.beyond_missions, c.beyond_missions, enhsp.timeout.as_secs()).unwrap();
        out.push_str(&task_table(&m.beyond).render());
    }
    out
}

/// RQ3.svg: states, transitions, planner and search time against tasks, the paper's and ours.
fn figure(curves: &[Curve]) -> String {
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
    chart_svg("rq3", "RQ3: growth with the number of tasks (medians; log axes)", &panels, 2)
}

#[cfg(test)]
mod tests {
    //! Hand-made rows against the lines the code before the typed rows printed for the same values
    //! (results of `orchestrate reproduce --quick`, and its format strings for the full run's cases).
    use super::*;

    fn same_way(tasks: usize, enhsp: &[f64], enhsp_size: (&[f64], &[f64]), cpsat: (f64, f64)) -> SameWayTasks {
        SameWayTasks {
            tasks,
            agents: 4,
            missions: 1,
            enhsp_tried: enhsp.len(),
            enhsp_seconds: enhsp.to_vec(),
            enhsp_censored: enhsp.to_vec(),
            limit: 60.0,
            enhsp_states: enhsp_size.0.to_vec(),
            enhsp_transitions: enhsp_size.1.to_vec(),
            projected: Vec::new(),
            built: 0,
            solved: 1,
            states: vec![cpsat.0],
            paper_transitions: vec![cpsat.1],
        }
    }

    #[test]
    fn the_like_for_like_table_prints_the_papers_rows_and_ours_as_before() {
        let built = Built { states: 1_825_976, transitions: 4_706_646, seconds: 0.5 };
        let agents = |built| SameWayAgents {
            agents: 4,
            plan_agents: vec!["worker1".into(), "r1".into()],
            enhsp_seconds: vec![2.0, 2.2],
            built,
            size: Size { states: 1_825_976, transitions: 4_706_646, paper_transitions: 3_822_145, all_stopped: 400 },
        };
        let rows = [
            LikeForLikeRow::Paper { row: RQ3_TASKS[0], missions: paper::RUNS },
            LikeForLikeRow::Tasks(same_way(10, &[43.57], (&[6.72e7], &[2.62e8]), (6_405_546.0, 1.37e7))),
            LikeForLikeRow::Tasks(same_way(11, &[], (&[], &[]), (2.98e7, 8.99e7))),
            LikeForLikeRow::Paper { row: RQ3_AGENTS[0], missions: 1 },
            LikeForLikeRow::AgentsNotRun { agents: 2 },
            LikeForLikeRow::Agents(agents(Some(built))),
            LikeForLikeRow::Agents(agents(None)),
        ];
        assert_eq!(
            like_for_like_table(&rows).render(),
            "| tasks | agents | row | missions | planner s | verif. & search s | states | transitions |\n\
             |---:|---:|---|---:|---:|---:|---:|---:|\n\
             | 10 | 4 | paper (Table \"Computational times and model sizes for RQ3\" (table:RQ2), row 10 x 4) | 30 | 3.71 (11.85) | 4,760.4 (0.06 x 10^4) | 1.89 x 10^7 (0.43 x 10^9) | 0.06 x 10^9 (0.15 x 10^10) |\n\
             | 10 | 4 | ours, same way | 1 (enhsp-opt: first 1) | enhsp-opt: solved 1/1; solved: 43.57 (n = 1); time-outs at 60 s: 43.57 (n = 1) | projection, monolithic Storm, one check x 150: - (0/1 built: the smallest) | enhsp-opt's plans: 6.72e7 (n = 1); cpsat's plans: 6,405,546 (n = 1) | enhsp-opt's plans: 2.62e8 (n = 1); cpsat's plans: 1.37e7 (n = 1) (paper's form) |\n\
             | 11 | 4 | ours, same way | 1 (enhsp-opt: first 0) | enhsp-opt: solved 0/0; solved: -; time-outs at 60 s: - | projection, monolithic Storm, one check x 150: - (0/1 built: the smallest) | enhsp-opt's plans: -; cpsat's plans: 2.98e7 (n = 1) | enhsp-opt's plans: -; cpsat's plans: 8.99e7 (n = 1) (paper's form) |\n\
             | 10 | 2 | paper (Table \"Computational times and model sizes for RQ3\" (table:RQ2), row 10 x 2) | 1 | 0.53 (0.04) | 7.54 (11.65) min | 1,872,856 | 3,915,885 |\n\
             | 10 | 2 | ours, same way | 1 | not run in --quick | - | - | - |\n\
             | 10 | 4 | ours, same way (enhsp-opt plan of worker1, r1) | 1 | 2.10 (0.14) | projection: 1.25 min (one check of 0.500 s x 150) | 1,825,976 | 3,822,145 (ours: 4,706,646) |\n\
             | 10 | 4 | ours, same way (enhsp-opt plan of worker1, r1) | 1 | 2.10 (0.14) | - | formula: 1,825,976 | 3,822,145 (ours: formula: 4,706,646) |\n"
        );
    }

    #[test]
    fn our_task_and_agent_rows_print_as_before() {
        let quick = TaskMeasures {
            solved: 1,
            planner: vec![0.00824],
            states: vec![6_405_546.0],
            transitions: vec![1.68e7],
            native_ga: vec![0.00048],
            exact: vec![0.0018],
            exact_points: vec![148.0],
            ..TaskMeasures::default()
        };
        // A Storm refusal and exact fronts given up, as the full run may meet them.
        let refused = TaskMeasures {
            solved: 3,
            storm_ga: vec![1.0, 3.0],
            storm_refused: 1,
            exact: vec![0.5],
            exact_given_up: 2,
            ..quick.clone()
        };
        let rows = [
            TaskRow { tasks: 10, agents: 4, missions: 1, measures: quick },
            TaskRow { tasks: 30, agents: 6, missions: 3, measures: refused },
        ];
        assert_eq!(
            task_table(&rows).render(),
            "| tasks | agents | solved | planner s | NSGA-II Storm per agent s | NSGA-II native s | exact front s | \\|PF\\| exact | states | transitions |\n\
             |---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n\
             | 10 | 4 | 1/1 | 0.00824 (n = 1) | - (of 0) | 0.00048 (n = 1) | 0.00180 (n = 1) | 148 (n = 1) | 6,405,546 (n = 1) | 1.68e7 (n = 1) |\n\
             | 30 | 6 | 3/3 | 0.00824 (n = 1) | 2.00 (x2.17) (of 3; 1 refused: an agent's chain above 10^7 states) | 0.00048 (n = 1) | 0.500 (n = 1) (2 given up at the budget) | 148 (n = 1) | 6,405,546 (n = 1) | 1.68e7 (n = 1) |\n"
        );
        let agent = |exact| AgentRow {
            agents: 2,
            engine: Engine::Cpsat,
            plan_agents: vec!["worker1".into(), "r1".into()],
            planner_seconds: vec![0.01],
            ga_seconds: vec![3.35],
            exact,
            size: Size { states: 1_825_976, transitions: 4_706_646, paper_transitions: 3_822_145, all_stopped: 400 },
        };
        assert_eq!(
            agent_table(&[agent(Some((0.00094, 98))), agent(None)]).render(),
            "| tasks | agents | plan | planner s | NSGA-II Storm per agent s | exact front s | \\|PF\\| exact | states | transitions |\n\
             |---:|---:|---|---:|---:|---:|---:|---:|---:|\n\
             | 10 | 2 | cpsat (worker1, r1) | 0.01 (n = 1) | 3.35 (n = 1) | 0.00094 | 98 | 1,825,976 | 4,706,646 |\n\
             | 10 | 2 | cpsat (worker1, r1) | 0.01 (n = 1) | 3.35 (n = 1) | given up | - | 1,825,976 | 4,706,646 |\n"
        );
    }
}
