//! RQ1: the paper's table "Hybrid approach compared to a full-MDP model", row by row beside ours
//! measured the same way, then our own method (results/RQ1.md and RQ1.svg).
//!
//! `measure_mission` (with `full_mdps`, `single_agent_plans`, `measure_same_way`, `measure_ours` and
//! `compare_fronts`) measures one model into typed rows, notes and its fact; `render` (with the
//! `*_table` functions and `Note::text`) turns the rows into RQ1.md, `figure` into RQ1.svg.

use super::PartResult;
use super::claims::{Facts, Rq1Fact};
use super::common::*;
use super::paper::{self, RQ1, RQ1_TABLE, Rq1Row};
use super::table::{Align, Row, Table};
use orchestrate::baseline::{BaselineConfig, run_baseline};
use orchestrate::checker::native::NativeChecker;
use orchestrate::checker::{Checker, Composition};
use orchestrate::error::Result;
use orchestrate::mission::Mission;
use orchestrate::model::RetryModel;
use orchestrate::model::prism::Stopped;
use orchestrate::plan::Plan;
use orchestrate::planner::Engine;
use orchestrate::record::BaselineStatus;
use orchestrate::report::compare::{mixture_boundary, mixtures_weakly_dominate};
use orchestrate::report::svg::{Panel, Series, chart_svg};
use orchestrate::search::front::{hypervolume, reference_cost};
use orchestrate::search::{Evaluator, ParetoSet, SearchConfig, SearchKind};
use orchestrate::workers::planner::PlannerWorker;
use orchestrate::workers::storm::StormChecker;
use std::fmt::Write;
use std::time::Duration;

struct Config {
    /// Repetitions of each planner solve and of each full-MDP check (mean and SD).
    planner_runs: usize,
    baseline_runs: usize,
    /// NSGA-II runs (seeds 1..n) per configuration.
    ga_runs: usize,
    /// Monolithic NSGA-II runs on the vineyard's plans (each evaluation builds a product of up to
    /// millions of states): the Example 3 plan and ours.
    m4_monolithic_runs: (usize, usize),
    /// Storm builds a monolithic model at most this large (closed-form states).
    build_limit: u128,
    baseline_max_states: u64,
    /// M4's full MDP with no state cap, under the paper's machine's memory (8 GB) and this time limit;
    /// None: not attempted (quick).
    m4_budget: Option<(u64, Duration)>,
}

impl Config {
    fn new(quick: bool) -> Config {
        if quick {
            Config {
                planner_runs: 1,
                baseline_runs: 1,
                ga_runs: 2,
                m4_monolithic_runs: (0, 0),
                build_limit: 200_000,
                baseline_max_states: 100_000,
                m4_budget: None,
            }
        } else {
            // 30 runs wherever the paper has 30 and a run takes under a minute. A monolithic run on
            // M4 takes more: the Example 3 plan's 66 s on one 2-core host, and 30 of them over 80
            // minutes on another; our enhsp-opt plan's longer still.
            Config {
                planner_runs: paper::RUNS,
                baseline_runs: paper::RUNS,
                ga_runs: paper::RUNS,
                m4_monolithic_runs: (10, 3),
                build_limit: super::BUILD_LIMIT,
                baseline_max_states: 1_000_000,
                m4_budget: Some((8 << 30, Duration::from_secs(1200))),
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Typed rows: what each table's line holds, and its cells.

/// The full MDP as a row gives it: its status, size, Storm's seconds and its vertices.
#[derive(Debug, Clone)]
struct FullMdp {
    status: BaselineStatus,
    states: Option<u64>,
    transitions: Option<u64>,
    /// Each run's seconds where it solved (none where it did not).
    seconds: Vec<f64>,
    /// The vertices of the front Storm reports.
    vertices: usize,
}

impl FullMdp {
    fn solved(&self) -> bool {
        self.status == BaselineStatus::Solved
    }

    /// The mean seconds where it solved.
    fn mean_seconds(&self) -> Option<f64> {
        self.solved().then(|| mean_sd(&self.seconds).0)
    }

    /// "mean (SD)" seconds where it solved, else its status.
    fn status_text(&self) -> String {
        match self.status {
            BaselineStatus::Solved => mean_sd_text(&self.seconds, 2),
            s => status_name(s),
        }
    }
}

/// A status as results files name it ("too large", "timeout", ...).
fn status_name(s: BaselineStatus) -> String {
    serde_json::to_value(s).unwrap().as_str().unwrap_or("").to_string()
}

/// NSGA-II runs as the rows give them, one value a run: seconds, Storm checks, |PS| and front points.
#[derive(Debug, Clone, Default)]
struct Runs {
    seconds: Vec<f64>,
    checks: Vec<f64>,
    plans: Vec<f64>,
    points: Vec<f64>,
}

impl Runs {
    fn of(runs: &[GaRun]) -> Runs {
        Runs {
            seconds: runs.iter().map(|r| r.seconds).collect(),
            checks: runs.iter().map(|r| r.checks as f64).collect(),
            plans: runs.iter().map(|r| r.plans as f64).collect(),
            points: runs.iter().map(|r| r.front.solutions.len() as f64).collect(),
        }
    }

    fn is_empty(&self) -> bool {
        self.seconds.is_empty()
    }
}

const NOT_RUN: &str = "not run in --quick";

/// A line of "The paper's table, like for like": the paper's printed row, or one of ours measured
/// the same way.
#[derive(Debug, Clone)]
enum LikeForLikeRow {
    Paper(Rq1Row),
    SameWay(Box<SameWayRow>),
}

/// One plan of a model measured as the paper measured its: the paper's full-MDP property, the DTMC
/// as Storm builds it, the paper's planner and EvoChecker's search.
#[derive(Debug, Clone)]
struct SameWayRow {
    model: &'static str,
    /// Which plan: ours, the paper's Example 3 plan or a fitted allocation.
    what: String,
    travel: f64,
    /// The full MDP under the paper's property.
    full_mdp: FullMdp,
    /// The DTMC at maximum bounds as Storm built it (None: beyond `build_limit`), and its closed form.
    built: Option<Built>,
    size: Size,
    build_limit: u128,
    /// Whether several agents interleave (the only case where the paper's form differs from ours).
    several: bool,
    /// The transitions of the paper's form as Storm built it, where it did.
    paper_form: Option<u64>,
    /// The paper's planner's seconds, for our plan.
    planner_seconds: Option<Vec<f64>>,
    /// NSGA-II with Storm on the whole product, and the same runs per agent.
    monolithic: Runs,
    per_agent: Runs,
}

impl SameWayRow {
    /// Whether Storm built the paper's printed size (the transitions in our form or the paper's).
    fn has_paper_size(&self, p: &Rq1Row) -> bool {
        let form = self.paper_form.map_or(self.size.paper_transitions, |t| t as u128);
        self.built.is_some_and(|b| {
            b.states == p.dtmc_states && (b.transitions == p.dtmc_transitions || form == p.dtmc_transitions as u128)
        })
    }

    fn transitions_text(&self) -> String {
        match (self.built, self.several) {
            (Some(b), false) => thousands(b.transitions as u128),
            (Some(b), true) => format!(
                "{} (paper's form: {}{})",
                thousands(b.transitions as u128),
                thousands(self.paper_form.map_or(self.size.paper_transitions, |t| t as u128)),
                if self.paper_form.is_some() { ", Storm-built" } else { ", formula" }
            ),
            (None, _) => format!(
                "formula: {} (paper's form: {})",
                count(self.size.transitions as f64),
                count(self.size.paper_transitions as f64)
            ),
        }
    }
}

/// "N" when Storm built it, else the closed form's count marked as such.
fn built_text(built: Option<u64>, formula: u128, limit: u128) -> String {
    match built {
        Some(n) => thousands(n as u128),
        None => format!("too large to build here (> {}; formula: {})", count(limit as f64), count(formula as f64)),
    }
}

impl Row for LikeForLikeRow {
    fn cells(&self) -> Vec<String> {
        match self {
            LikeForLikeRow::Paper(p) => vec![
                p.id.to_string(),
                format!("paper ({RQ1_TABLE}, row {})", p.id),
                format!("{} tasks, {} locations, retries {}, {}", p.tasks, p.locations, p.retries, p.agents),
                p.mdp_states.to_string(),
                p.mdp_transitions.to_string(),
                p.mdp_seconds.to_string(),
                p.mdp_ps.to_string(),
                thousands(p.dtmc_states as u128),
                thousands(p.dtmc_transitions as u128),
                format!("{:.2} ({:.2})", p.planner.mean, p.planner.sd),
                format!("{:.1} ({:.2})", p.search.mean, p.search.sd),
                "-".into(),
                format!("{:.2} ({:.2})", p.ps.mean, p.ps.sd),
            ],
            LikeForLikeRow::SameWay(r) => {
                let mdp = &r.full_mdp;
                let runs_text = |runs: &Runs, text: &dyn Fn(&Runs) -> String| {
                    if runs.is_empty() { NOT_RUN.to_string() } else { text(runs) }
                };
                vec![
                    r.model.to_string(),
                    "ours, same way".into(),
                    format!("{}, travel {}", r.what, r.travel),
                    mdp.states
                        .map_or_else(|| mdp.status_text(), |s| format!("{} (our encoding)", thousands(s as u128))),
                    mdp.transitions.map_or("-".into(), |s| thousands(s as u128)),
                    mdp.status_text(),
                    if mdp.solved() { mdp.vertices.to_string() } else { "-".into() },
                    built_text(r.built.map(|b| b.states), r.size.states, r.build_limit),
                    r.transitions_text(),
                    r.planner_seconds.as_ref().map_or("-".into(), |t| mean_sd_text(t, 2)),
                    runs_text(&r.monolithic, &|m| {
                        format!("{}; {:.1} Storm checks a run", mean_sd_text(&m.seconds, 2), mean_sd(&m.checks).0)
                    }),
                    runs_text(&r.per_agent, &|p| mean_sd_text(&p.seconds, 2)),
                    runs_text(&r.monolithic, &|m| mean_sd_text(&m.plans, 2)),
                ]
            }
        }
    }
}

fn like_for_like_table<'a>(rows: impl IntoIterator<Item = &'a LikeForLikeRow>) -> Table {
    use Align::{Left, Right};
    Table::new(&[
        ("model", Left),
        ("row", Left),
        ("problem / plan", Left),
        ("full MDP states", Right),
        ("full MDP transitions", Right),
        ("full MDP time s", Right),
        ("full MDP |PS|", Right),
        ("DTMC states*", Right),
        ("DTMC transitions*", Right),
        ("planner s", Right),
        ("verif. & search s (monolithic)", Right),
        ("same runs per agent s", Right),
        ("|PS|", Right),
    ])
    .rows(rows)
}

/// Our method on one model: the default planner, Storm per agent, the native checker, the exact
/// front and our full MDP.
#[derive(Debug, Clone)]
struct OurMethodRow {
    model: &'static str,
    engine: Engine,
    travel: f64,
    agents: Vec<String>,
    planner_seconds: Vec<f64>,
    /// Each agent's chain at maximum bounds as Storm builds it, summed.
    per_agent_states: u64,
    per_agent_transitions: u64,
    /// The product's states (closed form).
    monolithic_states: u128,
    /// NSGA-II with Storm per agent, and with the native checker.
    per_agent: Runs,
    native: Runs,
    exact_seconds: f64,
    /// The exact front's points and the attempt vectors they stand for.
    exact_points: usize,
    exact_vectors: u64,
    /// Our full MDP under our property.
    full_mdp: FullMdp,
}

impl OurMethodRow {
    /// The hybrid pipeline's mean seconds: a planner solve plus NSGA-II with Storm per agent.
    fn hybrid_seconds(&self) -> f64 {
        mean_sd(&self.planner_seconds).0 + mean_sd(&self.per_agent.seconds).0
    }
}

impl Row for OurMethodRow {
    fn cells(&self) -> Vec<String> {
        vec![
            self.model.to_string(),
            format!("{} (travel {}, {})", self.engine, self.travel, self.agents.join(", ")),
            mean_sd_text(&self.planner_seconds, 2),
            format!("{} / {}", thousands(self.per_agent_states as u128), thousands(self.per_agent_transitions as u128)),
            count(self.monolithic_states as f64),
            mean_sd_text(&self.per_agent.seconds, 3),
            mean_sd_text(&self.per_agent.plans, 2),
            mean_sd_text(&self.per_agent.points, 2),
            seconds(mean_sd(&self.native.seconds).0),
            seconds(self.exact_seconds),
            format!("{} ({})", self.exact_points, self.exact_vectors),
            match self.full_mdp.status {
                BaselineStatus::Solved => format!(
                    "{} states, {} s",
                    thousands(self.full_mdp.states.unwrap_or(0) as u128),
                    mean_sd_text(&self.full_mdp.seconds, 2)
                ),
                s => status_name(s),
            },
        ]
    }
}

fn our_method_table<'a>(rows: impl IntoIterator<Item = &'a OurMethodRow>) -> Table {
    use Align::{Left, Right};
    Table::new(&[
        ("model", Left),
        ("plan", Left),
        ("planner s", Right),
        ("DTMC per agent states / transitions", Right),
        ("monolithic states", Right),
        ("NSGA-II Storm per agent s", Right),
        ("|PS|", Right),
        ("front points", Right),
        ("NSGA-II native s (mean)", Right),
        ("exact front s", Right),
        ("|PF| exact (vectors)", Right),
        ("our full MDP", Right),
    ])
    .rows(rows)
}

/// One agent's least-travel plan with the others left out, and its chain as Storm builds it; None
/// where the agent cannot do every task alone.
#[derive(Debug, Clone)]
struct SingleAgentRow {
    model: &'static str,
    agent: String,
    chain: Option<Chain>,
}

#[derive(Debug, Clone, Copy)]
struct Chain {
    travel: f64,
    states: u64,
    transitions: u64,
}

impl Row for SingleAgentRow {
    fn cells(&self) -> Vec<String> {
        let (travel, states, transitions) = match self.chain {
            Some(c) => (c.travel.to_string(), thousands(c.states as u128), thousands(c.transitions as u128)),
            None => ("cannot do every task alone".into(), "-".into(), "-".into()),
        };
        vec![self.model.to_string(), self.agent.clone(), travel, states, transitions]
    }
}

fn single_agent_table<'a>(rows: impl IntoIterator<Item = &'a SingleAgentRow>) -> Table {
    use Align::{Left, Right};
    Table::new(&[("model", Left), ("agent", Left), ("travel", Right), ("states", Right), ("transitions", Right)])
        .rows(rows)
}

/// The full MDP's vertices against our fronts: hypervolumes and weak dominance, or the status of a
/// full MDP that did not solve.
#[derive(Debug, Clone)]
enum FrontsRow {
    Compared {
        model: &'static str,
        vertices: usize,
        hv_baseline: f64,
        hv_exact: f64,
        hv_ga: f64,
        dominates_exact: bool,
        dominates_ga: bool,
    },
    Unsolved {
        model: &'static str,
        status: BaselineStatus,
    },
}

impl FrontsRow {
    /// The exact front's hypervolume over the full MDP's, where that is positive.
    fn hv_ratio(&self) -> Option<f64> {
        match *self {
            FrontsRow::Compared { hv_baseline, hv_exact, .. } => (hv_baseline > 0.0).then(|| hv_exact / hv_baseline),
            FrontsRow::Unsolved { .. } => None,
        }
    }

    fn dominated(&self) -> Option<bool> {
        match *self {
            FrontsRow::Compared { dominates_exact, .. } => Some(dominates_exact),
            FrontsRow::Unsolved { .. } => None,
        }
    }
}

impl Row for FrontsRow {
    fn cells(&self) -> Vec<String> {
        match *self {
            FrontsRow::Compared { model, vertices, hv_baseline, hv_exact, hv_ga, dominates_exact, dominates_ga } => {
                vec![
                    model.to_string(),
                    vertices.to_string(),
                    format!("{hv_baseline:.9}"),
                    format!("{hv_exact:.9}"),
                    format!("{hv_ga:.9}"),
                    dominates_exact.to_string(),
                    dominates_ga.to_string(),
                ]
            }
            FrontsRow::Unsolved { model, status } => {
                let mut cells = vec![model.to_string(), status_name(status)];
                cells.extend(std::iter::repeat_n("-".to_string(), 5));
                cells
            }
        }
    }
}

fn fronts_table<'a>(rows: impl IntoIterator<Item = &'a FrontsRow>) -> Table {
    use Align::{Left, Right};
    Table::new(&[
        ("model", Left),
        ("baseline vertices", Right),
        ("HV baseline", Right),
        ("HV exact front (our plan)", Right),
        ("HV NSGA-II (last run)", Right),
        ("baseline weakly dominates exact", Left),
        ("baseline weakly dominates NSGA-II", Left),
    ])
    .rows(rows)
}

/// A paragraph below the paper's table, on what one model measured.
#[derive(Debug, Clone)]
enum Note {
    /// The paper's DTMC size is that of one agent's chain alone, not our plan's.
    OneAgentsSize {
        model: &'static str,
        paper: (u64, u64),
        agent: String,
        travel: f64,
        built: (u64, u64),
        ours_agents: Vec<String>,
        ours_travel: f64,
        ours: (u128, u128),
    },
    /// No single agent's chain has the paper's size.
    NoAgentsSize {
        model: &'static str,
        paper: (u64, u64),
    },
    /// Storm's build of the Example 3 plan in our form and the paper's.
    M4Transitions {
        built: (u64, u64),
        paper: (u64, u64),
        /// Product states where one agent has stopped and another not, and where all have.
        one_stopped: u64,
        all_stopped: u128,
        paper_form: u64,
    },
    M3Front {
        what: String,
        points: f64,
        plans: f64,
        runs: usize,
    },
    M1Probabilities {
        mdp_best: f64,
        engine: Engine,
        agents: Vec<String>,
        ours_best: f64,
    },
    M2Vectors {
        engine: Engine,
        vectors: u128,
        exact: usize,
        ps: Vec<f64>,
    },
}

impl Note {
    fn text(&self) -> String {
        match self {
            Note::OneAgentsSize { model, paper, agent, travel, built, ours_agents, ours_travel, ours } => format!(
                "**{}'s size.** The paper's {} states and {} transitions are those of {agent}'s chain alone: given the mission with {agent} only, ENHSP plans a route of travel {travel} and Storm builds {} states and {} transitions for it. With every agent, our enhsp-opt plan deploys {} (travel {}), whose chain has {} states and {} transitions. The cost-only planner minimises travel only, so between allocations of equal travel its tie-break decides: the paper's sizes are those of the allocation to {agent}, measured the same way in the table.",
                model,
                thousands(paper.0 as u128),
                thousands(paper.1 as u128),
                thousands(built.0 as u128),
                thousands(built.1 as u128),
                ours_agents.join(" and "),
                ours_travel,
                thousands(ours.0),
                thousands(ours.1),
            ),
            Note::NoAgentsSize { model, paper } => format!(
                "**{}'s size.** No single agent's plan has the paper's {} states and {} transitions.",
                model, paper.0, paper.1
            ),
            Note::M4Transitions { built, paper, one_stopped, all_stopped, paper_form } => {
                let equal = |x: u64, y: u64| if x == y { ", the paper's" } else { "" };
                format!(
                    "**M4's transitions.** Storm builds {} states for the product of the Example 3 plan at maximum bounds{}, and {} transitions where the paper prints {}: our model gives a stopped agent a self-loop command, so each of the {} product states where one agent has stopped and the other has not has one transition more. Written without that command (`Stopped::Deadlock`: only the {} states where both have stopped are deadlocks, which Storm closes with a self-loop), Storm builds {} transitions{}. P and E are the same in both forms (tests/checking/storm.rs builds both).",
                    thousands(built.0 as u128),
                    equal(built.0, paper.0),
                    thousands(built.1 as u128),
                    thousands(paper.1 as u128),
                    thousands(*one_stopped as u128),
                    thousands(*all_stopped),
                    thousands(*paper_form as u128),
                    equal(*paper_form, paper.1),
                )
            }
            Note::M3Front { what, points, plans, runs } => format!(
                "**M3's front ({what}).** The paper's RQ1 text gives {} front points and {} verified plans on average for M3; ours, same way: {:.2} points and {:.2} plans (means of {} runs).",
                paper::RQ1_M3_FRONT_POINTS,
                paper::RQ1_M3_PLANS,
                points,
                plans,
                runs
            ),
            Note::M1Probabilities { mdp_best, engine, agents, ours_best } => format!(
                "**M1's probabilities.** The paper's text: the full MDP's plans reach P = 0.99 (the human, whose P of success is 0.99) where the hybrid's robot plan reaches 0.97. Ours: the full MDP's largest P is {:.4} (the paper's property) and our {engine} plan ({}) reaches {:.4} at most.",
                mdp_best,
                agents.join(", "),
                ours_best,
            ),
            Note::M2Vectors { engine, vectors, exact, ps } => format!(
                "**M2's vectors.** The paper's text: the plan's 3^2 = 9 attempt vectors, of which 4 are non-dominated. Ours: our {engine} plan has {vectors} attempt vectors, of which {} are on the exact front (the paper's 4 is its |PS|; our |PS| is the distinct vectors of the final population's first front, {}).",
                exact,
                mean_sd_text(ps, 2),
            ),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Measuring.

/// The full-MDP baseline checked `runs` times: its status, size, Storm's times and its vertices.
struct Baseline {
    status: BaselineStatus,
    states: Option<u64>,
    transitions: Option<u64>,
    seconds: Vec<f64>,
    /// The last run's seconds, solved or not.
    last_seconds: f64,
    points: Vec<(f64, f64)>,
}

impl Baseline {
    fn row(&self) -> FullMdp {
        FullMdp {
            status: self.status,
            states: self.states,
            transitions: self.transitions,
            seconds: self.seconds.clone(),
            vertices: self.points.len(),
        }
    }
}

fn baseline(mission: &Mission, bounded_cost: Option<u32>, runs: usize, max_states: u64) -> Result<Baseline> {
    let config = BaselineConfig { max_states, timeout: Duration::from_secs(600), bounded_cost, memory_limit: None };
    baseline_with(mission, &config, runs)
}

fn baseline_with(mission: &Mission, config: &BaselineConfig, runs: usize) -> Result<Baseline> {
    let mut seconds = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        let r = run_baseline(mission, config, &Default::default())?;
        let solved = r.status == BaselineStatus::Solved;
        seconds.push(r.seconds);
        last = Some(r);
        if !solved {
            break; // too large or a timeout: once is enough
        }
    }
    let r = last.ok_or_else(|| orchestrate::Error::Internal("no baseline run".into()))?;
    Ok(Baseline {
        status: r.status,
        states: r.states,
        transitions: r.transitions,
        seconds: if r.status == BaselineStatus::Solved { seconds } else { Vec::new() },
        last_seconds: r.seconds,
        points: r.points.iter().map(|p| (p.probability_of_success, p.expected_cost)).collect(),
    })
}

/// NSGA-II runs (seeds 1..runs, the paper's budget) on one plan with a checker and a composition; a
/// fresh evaluator (and cache) per run, as EvoChecker starts each run afresh.
fn ga_runs(
    model: &RetryModel,
    checker: &mut dyn Checker,
    composition: Composition,
    runs: usize,
    p_succ: f64,
) -> Result<Vec<GaRun>> {
    if runs > 0 {
        warm_up(model, checker, composition)?;
    }
    (1..=runs as u64)
        .map(|seed| nsga2_run(&mut Evaluator::new(model, checker, composition), p_succ, paper::POPULATION, seed))
        .collect()
}

fn planner_times(
    planner: &mut PlannerWorker,
    mission: &Mission,
    engine: Engine,
    runs: usize,
) -> Result<(Plan, Engine, Vec<f64>)> {
    let mut out = Vec::new();
    let mut first = None;
    for _ in 0..runs.max(1) {
        let s = solve(planner, mission, engine, Duration::from_secs(600))?;
        out.push(s.solve_seconds);
        first.get_or_insert((s.plan, s.engine));
    }
    let (plan, engine) = first.expect("at least one solve");
    Ok((plan, engine, out))
}

/// What one model measured: its lines of each table, its notes, its figure's points and its fact.
struct MissionResult {
    like_for_like: Vec<LikeForLikeRow>,
    single: Vec<SingleAgentRow>,
    ours: OurMethodRow,
    fronts: FrontsRow,
    figure: FrontPoints,
    notes: Vec<Note>,
    fact: Rq1Fact,
    /// M4's full MDP without a state cap, where it ran: what happened.
    m4_full_mdp: Option<String>,
}

/// The points of one model's panel of the figure.
struct FrontPoints {
    model: &'static str,
    engine: Engine,
    full_mdp: FullMdp,
    /// The full MDP's vertices, (P, E).
    curve: Vec<(f64, f64)>,
    exact: Vec<(f64, f64)>,
    ga: Vec<(f64, f64)>,
}

pub fn run(quick: bool, say: &Say) -> Result<PartResult> {
    let c = Config::new(quick);
    let mut planner = warm_planner(Engine::EnhspOpt)?;
    solve(&mut planner, &mission(M1)?, Engine::SymkOpt, Duration::from_secs(300))?;
    let missions = [M1, M2, M3, VINEYARD]
        .into_iter()
        .zip(&RQ1)
        .map(|(input, p)| measure_mission(&c, &mut planner, input, p, say))
        .collect::<Result<Vec<_>>>()?;
    let text = render(&c, &missions);
    let svg = figure(&missions);
    let mut facts = Facts::default();
    for m in missions {
        facts.m4_full_mdp = m.m4_full_mdp.or(facts.m4_full_mdp);
        facts.rq1.push(m.fact);
    }
    Ok(PartResult { text, svg, facts })
}

/// A plan measured the paper's way: what it is, its planner's seconds (ours only) and its NSGA-II runs.
struct Candidate {
    what: String,
    plan: Plan,
    planner_seconds: Option<Vec<f64>>,
    runs: usize,
}

fn measure_mission(
    c: &Config,
    planner: &mut PlannerWorker,
    input: (&str, &str),
    p: &Rq1Row,
    say: &Say,
) -> Result<MissionResult> {
    let mission = mission(input)?;
    let p_succ = mission.requirements.mission_probability_of_success;
    let (paper_mdp, our_mdp, m4_full_mdp) = full_mdps(c, &mission, p, say)?;
    // S2 as the paper: ENHSP's optimal search on the paper's numeric domain, cost-only, timed in-process.
    say.line(format!("RQ1 {}: planner enhsp-opt x{}", p.id, c.planner_runs));
    let (enhsp_plan, _, enhsp_s) = planner_times(planner, &mission, Engine::EnhspOpt, c.planner_runs)?;
    let mut notes = Vec::new();
    let mut candidates = Vec::new();
    let mut single = Vec::new();
    if input.0 == "vineyard" {
        let example3: Plan = serde_json::from_str(EXAMPLE3_PLAN)?;
        candidates.push(Candidate {
            what: "the paper's Example 3 plan".into(),
            plan: example3,
            planner_seconds: None,
            runs: c.m4_monolithic_runs.0,
        });
    } else {
        let alone = single_agent_plans(c, planner, input, &mission, p, &enhsp_plan)?;
        single = alone.rows;
        notes.extend(alone.note);
        if let Some((agent, plan)) = alone.allocation {
            candidates.push(Candidate {
                what: format!("a fitted hypothesis: {agent} alone (the allocation whose chain has the paper's size)"),
                plan,
                planner_seconds: None,
                runs: c.ga_runs,
            });
        }
    }
    let runs = if input.0 == "vineyard" { c.m4_monolithic_runs.1 } else { c.ga_runs };
    candidates.push(Candidate {
        what: "our enhsp-opt plan".into(),
        plan: enhsp_plan,
        planner_seconds: Some(enhsp_s),
        runs,
    });

    let mut like_for_like = vec![LikeForLikeRow::Paper(*p)];
    for candidate in candidates {
        let row = measure_same_way(c, &mission, p, paper_mdp.row(), candidate, say)?;
        notes.extend(same_way_notes(&row, p));
        like_for_like.push(LikeForLikeRow::SameWay(Box::new(row)));
    }
    let ours = measure_ours(c, planner, &mission, p, our_mdp.row(), say)?;
    notes.extend(our_note(p, &paper_mdp, &ours));
    let fronts = compare_fronts(p.id, &our_mdp, &ours.exact_points(), &ours.ga, p_succ);
    let fact = rq1_fact(p, &like_for_like, &ours, &fronts);
    let figure = FrontPoints {
        model: p.id,
        engine: ours.row.engine,
        full_mdp: our_mdp.row(),
        curve: our_mdp.points.clone(),
        exact: ours.exact_points(),
        ga: ours.ga.clone(),
    };
    Ok(MissionResult { like_for_like, single, ours: ours.row, fronts, figure, notes, fact, m4_full_mdp })
}

/// What CLAIMS.md judges of one model, from its rows.
fn rq1_fact(p: &Rq1Row, like_for_like: &[LikeForLikeRow], ours: &OurMethod, fronts: &FrontsRow) -> Rq1Fact {
    let same_way: Vec<&SameWayRow> = like_for_like
        .iter()
        .filter_map(|r| match r {
            LikeForLikeRow::SameWay(r) => Some(r.as_ref()),
            LikeForLikeRow::Paper(_) => None,
        })
        .collect();
    Rq1Fact {
        model: p.id,
        hybrid_seconds: ours.row.hybrid_seconds(),
        mdp_seconds: ours.row.full_mdp.mean_seconds(),
        hv_ratio: fronts.hv_ratio(),
        dominated: fronts.dominated(),
        plans: ours.exact.solutions.len(),
        feasible: ours.exact.has_feasible(),
        sizes_match: (!same_way.is_empty()).then(|| same_way.iter().any(|r| r.has_paper_size(p))),
        ps: same_way.iter().find(|r| !r.monolithic.is_empty()).map(|r| mean_sd(&r.monolithic.plans).0),
        paper_ps: p.ps.mean,
    }
}

/// The full MDP under the paper's property and under ours; where our state cap stops the paper's,
/// it runs again as the paper's did (no cap, the paper's machine's memory), and what happened is
/// returned for CLAIMS.md.
fn full_mdps(c: &Config, mission: &Mission, p: &Rq1Row, say: &Say) -> Result<(Baseline, Baseline, Option<String>)> {
    say.line(format!("RQ1 {}: full MDP x{}", p.id, c.baseline_runs));
    let mut paper_mdp = baseline(mission, Some(paper::RQ1_COST_BOUND), c.baseline_runs, c.baseline_max_states)?;
    let our_mdp = baseline(mission, None, c.baseline_runs, c.baseline_max_states)?;
    let mut m4_full_mdp = None;
    if let (BaselineStatus::TooLarge, Some((memory, timeout))) = (paper_mdp.status, c.m4_budget) {
        say.line(format!(
            "RQ1 {}: full MDP without a state cap, within {} GiB and {} s",
            p.id,
            memory >> 30,
            timeout.as_secs()
        ));
        let config = BaselineConfig {
            max_states: orchestrate::baseline::MAX_STATES,
            timeout,
            bounded_cost: Some(paper::RQ1_COST_BOUND),
            memory_limit: Some(memory),
        };
        paper_mdp = baseline_with(mission, &config, 1)?;
        m4_full_mdp = Some(format!(
            "{} after {:.0} s (no state cap, {} GiB of address space for Storm, limit {} s)",
            status_name(paper_mdp.status),
            paper_mdp.last_seconds,
            memory >> 30,
            timeout.as_secs()
        ));
    }
    Ok((paper_mdp, our_mdp, m4_full_mdp))
}

/// Who could do it alone: each agent's own least-travel plan and its chain (explains M3's size); the
/// allocation whose chain has the paper's size where that is not our plan's, and the note saying so.
struct Alone {
    rows: Vec<SingleAgentRow>,
    allocation: Option<(String, Plan)>,
    note: Option<Note>,
}

fn single_agent_plans(
    c: &Config,
    planner: &mut PlannerWorker,
    input: (&str, &str),
    mission: &Mission,
    p: &Rq1Row,
    enhsp_plan: &Plan,
) -> Result<Alone> {
    let spec = load_spec(input)?;
    let mut rows = Vec::new();
    let mut matched = None;
    for agent in &spec.agents {
        let alone = with_agents(&format!("{}-{}", input.0, agent.id), &spec, |_, id| id == agent.id)?;
        let Ok(s) = solve(planner, &alone, Engine::EnhspOpt, Duration::from_secs(300)) else {
            rows.push(SingleAgentRow { model: p.id, agent: agent.id.clone(), chain: None });
            continue;
        };
        let model = RetryModel::new(mission, &s.plan)?;
        let Some(b) = storm_monolithic(&model, Stopped::SelfLoop, c.build_limit)? else { continue };
        let travel = s.plan.travel(mission);
        let chain = Chain { travel, states: b.states, transitions: b.transitions };
        rows.push(SingleAgentRow { model: p.id, agent: agent.id.clone(), chain: Some(chain) });
        if (b.states, b.transitions) == (p.dtmc_states, p.dtmc_transitions) {
            matched = Some((agent.id.clone(), travel, b, s.plan));
        }
    }
    let ours_size = size(&RetryModel::new(mission, enhsp_plan)?);
    let (allocation, note) = match matched {
        Some((agent, travel, b, plan)) if (b.states as u128) != ours_size.states => {
            let note = Note::OneAgentsSize {
                model: p.id,
                paper: (p.dtmc_states, p.dtmc_transitions),
                agent: agent.clone(),
                travel,
                built: (b.states, b.transitions),
                ours_agents: enhsp_plan.agents().iter().map(|a| a.to_string()).collect(),
                ours_travel: enhsp_plan.travel(mission),
                ours: (ours_size.states, ours_size.transitions),
            };
            (Some((agent, plan)), Some(note))
        }
        Some(_) => (None, None),
        None => (None, Some(Note::NoAgentsSize { model: p.id, paper: (p.dtmc_states, p.dtmc_transitions) })),
    };
    Ok(Alone { rows, allocation, note })
}

/// One plan measured the paper's way: the DTMC as Storm builds it (in our form and, for a plan of
/// several agents not ours, the paper's), and NSGA-II with Storm monolithic and per agent.
fn measure_same_way(
    c: &Config,
    mission: &Mission,
    p: &Rq1Row,
    full_mdp: FullMdp,
    candidate: Candidate,
    say: &Say,
) -> Result<SameWayRow> {
    let Candidate { what, plan, planner_seconds, runs } = candidate;
    let p_succ = mission.requirements.mission_probability_of_success;
    let model = RetryModel::new(mission, &plan)?;
    let sz = size(&model);
    say.line(format!("RQ1 {}: Storm builds the product of {what} ({} states)", p.id, sz.states));
    let built = storm_monolithic(&model, Stopped::SelfLoop, c.build_limit)?;
    let several = model.agents.len() > 1;
    // The paper's form differs only when several agents interleave; Storm builds it for the
    // Example 3 plan (the paper's own) and the closed form gives it otherwise.
    let paper_form = if several && planner_seconds.is_none() {
        storm_monolithic(&model, Stopped::Deadlock, c.build_limit)?.map(|b| b.transitions)
    } else {
        None
    };
    say.line(format!("RQ1 {}: NSGA-II x{runs} on {what}, Storm monolithic and per agent", p.id));
    let mut mono = StormChecker::new(2, Duration::from_secs(1200))?;
    let monolithic = Runs::of(&ga_runs(&model, &mut mono, Composition::Monolithic, runs, p_succ)?);
    let mut per = StormChecker::new(2, Duration::from_secs(600))?;
    let per_agent = Runs::of(&ga_runs(&model, &mut per, Composition::PerAgent, runs, p_succ)?);
    Ok(SameWayRow {
        model: p.id,
        travel: plan.travel(mission),
        what,
        full_mdp,
        built,
        size: sz,
        build_limit: c.build_limit,
        several,
        paper_form,
        planner_seconds,
        monolithic,
        per_agent,
    })
}

/// The notes a plan measured the paper's way calls for: M4's transitions in both forms, where Storm
/// built both; M3's front.
fn same_way_notes(r: &SameWayRow, p: &Rq1Row) -> Vec<Note> {
    let mut notes = Vec::new();
    if let (Some(b), Some(f)) = (r.built, r.paper_form) {
        notes.push(Note::M4Transitions {
            built: (b.states, b.transitions),
            paper: (p.dtmc_states, p.dtmc_transitions),
            one_stopped: b.transitions - f,
            all_stopped: r.size.all_stopped,
            paper_form: f,
        });
    }
    if p.id == "M3" {
        notes.push(Note::M3Front {
            what: r.what.clone(),
            points: mean_sd(&r.monolithic.points).0,
            plans: mean_sd(&r.monolithic.plans).0,
            runs: r.monolithic.seconds.len(),
        });
    }
    notes
}

/// Our method on one model, and what the notes and the figure need of it.
struct OurMethod {
    row: OurMethodRow,
    exact: ParetoSet,
    /// The last NSGA-II run's front (Storm per agent), (P, E).
    ga: Vec<(f64, f64)>,
    /// The plan's attempt vectors.
    vectors: u128,
}

impl OurMethod {
    fn exact_points(&self) -> Vec<(f64, f64)> {
        self.exact.solutions.iter().map(|s| (s.probability_of_success, s.expected_cost)).collect()
    }
}

/// Our method: the default planner, Storm per agent, the native checker, the exact front.
fn measure_ours(
    c: &Config,
    planner: &mut PlannerWorker,
    mission: &Mission,
    p: &Rq1Row,
    full_mdp: FullMdp,
    say: &Say,
) -> Result<OurMethod> {
    say.line(format!("RQ1 {}: our method", p.id));
    let p_succ = mission.requirements.mission_probability_of_success;
    let (plan, engine, auto_s) = plan_default_runs(planner, mission, c.planner_runs, Duration::from_secs(600))?;
    let model = RetryModel::new(mission, &plan)?;
    let sz = size(&model);
    let (ps, pt) = storm_per_agent(&model)?;
    let mut per = StormChecker::new(2, Duration::from_secs(600))?;
    let per_runs = ga_runs(&model, &mut per, Composition::PerAgent, c.ga_runs, p_succ)?;
    let native_runs = ga_runs(&model, &mut NativeChecker, Composition::PerAgent, c.ga_runs, p_succ)?;
    let exact_config = SearchConfig { search: SearchKind::Exact, ..SearchConfig::default() };
    let start = std::time::Instant::now();
    let (exact, _, _) = orchestrate::search::synthesis::run(
        &model,
        &mut NativeChecker,
        &exact_config,
        p_succ,
        &Default::default(),
        &orchestrate::workers::clock::monotonic(),
    )?;
    let exact_seconds = start.elapsed().as_secs_f64();
    let ga = per_runs
        .last()
        .map(|r| r.front.solutions.iter().map(|s| (s.probability_of_success, s.expected_cost)).collect())
        .unwrap_or_default();
    let row = OurMethodRow {
        model: p.id,
        engine,
        travel: plan.travel(mission),
        agents: plan.agents().iter().map(|a| a.to_string()).collect(),
        planner_seconds: auto_s,
        per_agent_states: ps,
        per_agent_transitions: pt,
        monolithic_states: sz.states,
        per_agent: Runs::of(&per_runs),
        native: Runs::of(&native_runs),
        exact_seconds,
        exact_points: exact.solutions.len(),
        exact_vectors: exact.merged.iter().sum(),
        full_mdp,
    };
    let vectors = model.genes.iter().map(|g| g.max_attempts as u128).product();
    Ok(OurMethod { row, exact, ga, vectors })
}

/// The note our method calls for on M1 (the probabilities) and M2 (the vectors).
fn our_note(p: &Rq1Row, paper_mdp: &Baseline, ours: &OurMethod) -> Option<Note> {
    let best_p = |xs: &[(f64, f64)]| xs.iter().map(|x| x.0).fold(f64::NAN, f64::max);
    let engine = ours.row.engine;
    match p.id {
        "M1" => Some(Note::M1Probabilities {
            mdp_best: best_p(&paper_mdp.points),
            engine,
            agents: ours.row.agents.clone(),
            ours_best: ours.exact.solutions.iter().map(|s| s.probability_of_success).fold(f64::NAN, f64::max),
        }),
        "M2" => Some(Note::M2Vectors {
            engine,
            vectors: ours.vectors,
            exact: ours.exact.solutions.len(),
            ps: ours.row.per_agent.plans.clone(),
        }),
        _ => None,
    }
}

/// Our full MDP's vertices (its mixtures) against our exact front and the last NSGA-II run's.
fn compare_fronts(
    model: &'static str,
    our_mdp: &Baseline,
    exact: &[(f64, f64)],
    ga: &[(f64, f64)],
    p_succ: f64,
) -> FrontsRow {
    if our_mdp.status != BaselineStatus::Solved {
        return FrontsRow::Unsolved { model, status: our_mdp.status };
    }
    let curve = &our_mdp.points;
    let all: Vec<(f64, f64)> = curve.iter().chain(exact).copied().collect();
    let e_ref = reference_cost(&all, p_succ);
    FrontsRow::Compared {
        model,
        vertices: curve.len(),
        hv_baseline: hypervolume(&mixture_boundary(curve), p_succ, e_ref),
        hv_exact: hypervolume(exact, p_succ, e_ref),
        hv_ga: hypervolume(ga, p_succ, e_ref),
        dominates_exact: mixtures_weakly_dominate(curve, exact),
        dominates_ga: mixtures_weakly_dominate(curve, ga),
    }
}

// ---------------------------------------------------------------------------------------------
// Rendering.

/// RQ1.md's text (after the stamp).
fn render(c: &Config, missions: &[MissionResult]) -> String {
    let mut out = render_like_for_like(c, missions);
    out.push_str(&render_our_method(c, missions));
    writeln!(out, "## Single-agent plans\n").unwrap();
    writeln!(out, "Each agent's least-travel plan with the other agents left out (enhsp-opt), and its chain as Storm builds it at maximum bounds.\n").unwrap();
    out.push_str(&single_agent_table(missions.iter().flat_map(|m| &m.single)).render());
    writeln!(out, "\n## Baseline vertices against our fronts\n").unwrap();
    writeln!(out, "Storm's multi-objective engine optimises over randomised schedulers, so its curve is the convex boundary through the vertices it reports; a point of ours is dominated when some mix of two vertices reaches its P for no more cost. Hypervolume: reference P = p_succ, E = the largest feasible cost of both + 1.\n").unwrap();
    out.push_str(&fronts_table(missions.iter().map(|m| &m.fronts)).render());
    out
}

/// The title, the figure and "The paper's table, like for like" with its notes.
fn render_like_for_like(c: &Config, missions: &[MissionResult]) -> String {
    let mut out = String::new();
    writeln!(out, "# RQ1: effectiveness against the full-MDP baseline\n").unwrap();
    writeln!(out, "![Pareto fronts](RQ1.svg)\n\n[RQ1.svg](RQ1.svg): per model, the full MDP's vertices (ours), the exact front of our plan and the last NSGA-II run, as the paper's figure of fronts.\n").unwrap();
    writeln!(out, "## The paper's table, like for like\n").unwrap();
    writeln!(out, "Each model has the paper's printed row, then ours measured the same way: the paper's full-MDP property (multi(Pmax=?[F \"success\"], R{{\"cost\"}}min=?[C<={}])) on our full MDP with Storm's multi-objective engine (runs: {}); the planner as the paper's, ENHSP's optimal search (`enhsp-opt`) on the paper's numeric domain, cost-only, its solve timed in-process (runs: {}); the DTMC at maximum bounds as Storm builds it; verification and search as EvoChecker's: NSGA-II with population {} and {} evaluations, each distinct attempt vector one Storm check of the whole product (the evaluator keeps each answer, so a vector met again is not checked again; the column gives the checks a run made) (runs: {}, seeds 1, 2, ...; {} and {} on the vineyard's two plans, whose products have millions of states and whose runs take minutes each), with the same runs checked per agent beside it, the Storm workers started before the clock; |PS| as the paper's: the distinct attempt vectors on the first front of the final population (EvoChecker's Set). Times are seconds, mean (SD).\n",
        paper::RQ1_COST_BOUND, c.baseline_runs, c.planner_runs, paper::POPULATION, paper::EVALUATIONS, c.ga_runs, c.m4_monolithic_runs.0, c.m4_monolithic_runs.1).unwrap();
    out.push_str(&like_for_like_table(missions.iter().flat_map(|m| &m.like_for_like)).render());
    writeln!(out, "\n\\* at maximum bounds. The paper's full MDP (PRISM) tracks more than ours: ours follows only the task an agent is attempting and its counter, chooses the bound with the first attempt and stops once every task is done, so its states and times measure a smaller model of the same mission (M3 fits in it; the paper's timed out). The paper's times are from its machine (Intel Core i5 at 2.40 GHz, 8 GB) and PRISM/EvoChecker; ours from Storm on this one.\n").unwrap();
    for n in missions.iter().flat_map(|m| &m.notes) {
        writeln!(out, "{}\n", n.text()).unwrap();
    }
    let logged: Vec<String> = paper::LOGGED_SEARCH_SECONDS.iter().map(|(m, s, f)| format!("{m} {s} s ({f})")).collect();
    let planner_logged: Vec<String> = paper::LOGGED_PLANNER_SECONDS.iter().map(|(m, s)| format!("{m} {s} s")).collect();
    writeln!(out, "**The paper's search times.** The authors' published logs (their artifact's timings, read by hand, not at run time) give EvoChecker's seconds per run as {}: the printed verification-and-search column is 60 times those means, with M3's and M4's values those of the other model's log. Their planner logs give {}; the printed M1 and M2 planner times are the other way round.\n", logged.join(", "), planner_logged.join(", ")).unwrap();
    writeln!(out, "**The full MDP's property.** The paper's text and our rows use R{{\"cost\"}}min=?[C<={}]; the authors' published full-MDP property file bounds the cost by C<=50 instead. Which one produced the printed row is not known; ours follows the text.\n", paper::RQ1_COST_BOUND).unwrap();
    writeln!(out, "**M3's agents.** The paper's M3 has 2 humans and 2 robots; specs/m3.json, made from the authors' published M3 problem, has one of each. The row \"a fitted hypothesis\" is the one allocation whose chain has the paper's printed size: a plan chosen because its size matches, not one the paper names.\n").unwrap();
    writeln!(out, "**|PS|.** The first front of a population of {} holds at most {} distinct vectors, so the paper's 47.80 (M3) and 39.93 (M4) cannot be EvoChecker's Set of one run at the stated population; ours are.\n", paper::POPULATION, paper::POPULATION).unwrap();
    out
}

/// "Our method": its table and the paragraph on the hybrid against our baseline.
fn render_our_method(c: &Config, missions: &[MissionResult]) -> String {
    let mut out = String::new();
    writeln!(out, "## Our method\n").unwrap();
    writeln!(out, "The default planner (`auto`: cpsat where distances scale to integers, as on these models; the plan column names the engine), cost-only as the paper; S4 per agent (exact: P is the product and E the sum of the agents' values), NSGA-II at the paper's budget ({} runs), with Storm and with the native checker; the exact front by dynamic programming (native). Sizes: each agent's chain at maximum bounds as Storm builds it (summed), and the product's (closed form). Our full MDP with our property, R{{\"cost\"}}min=?[F \"done\"].\n", c.ga_runs).unwrap();
    let rows: Vec<&OurMethodRow> = missions.iter().map(|m| &m.ours).collect();
    out.push_str(&our_method_table(rows.iter().copied()).render());
    writeln!(out).unwrap();
    out.push_str(&hybrid_paragraph(&rows, c.baseline_max_states));
    out
}

/// Where our hybrid pipeline is slower than our full-MDP baseline, faster, and where the baseline
/// did not solve; empty where it is nowhere slower.
fn hybrid_paragraph(rows: &[&OurMethodRow], baseline_max_states: u64) -> String {
    let wins: Vec<(&str, f64, Option<f64>, u64)> = rows
        .iter()
        .map(|r| (r.model, r.hybrid_seconds(), r.full_mdp.mean_seconds(), r.full_mdp.states.unwrap_or(0)))
        .collect();
    let per_agent_checks: Vec<f64> = rows.iter().flat_map(|r| r.per_agent.checks.iter().copied()).collect();
    let slower: Vec<String> = wins
        .iter()
        .filter_map(|(m, h, b, n)| {
            b.filter(|b| h > b).map(|b| {
                format!("{m} ({} s against {} s for {} states)", seconds(*h), seconds(b), thousands(*n as u128))
            })
        })
        .collect();
    let faster: Vec<String> = wins
        .iter()
        .filter_map(|(m, h, b, _)| {
            b.filter(|b| h <= b).map(|b| format!("{m} ({} s against {} s)", seconds(*h), seconds(b)))
        })
        .collect();
    let unsolved: Vec<&str> = wins.iter().filter(|(_, _, b, _)| b.is_none()).map(|(m, _, _, _)| *m).collect();
    let mut out = String::new();
    if !slower.is_empty() {
        writeln!(out, "**Hybrid against our baseline.** On {} our hybrid pipeline (planner solve plus NSGA-II with Storm per agent, means) is slower than our full-MDP baseline: our encoding keeps these MDPs small, and Storm's multi-objective engine solves each in one call, while the hybrid pays a planner solve and {:.0} Storm checks a run on average (each distinct per-agent query once: the evaluator keeps answers). {}The hybrid wins where the full MDP cannot be solved: {} (beyond {} states).\n",
            slower.join(", "),
            mean_sd(&per_agent_checks).0,
            if faster.is_empty() { String::new() } else { format!("It is faster on {}. ", faster.join(", ")) },
            if unsolved.is_empty() { "none here".into() } else { unsolved.join(", ") },
            thousands(baseline_max_states as u128)).unwrap();
    }
    out
}

/// RQ1.svg: per model, the full MDP's vertices, the exact front of our plan and the last NSGA-II run.
fn figure(missions: &[MissionResult]) -> String {
    let panels: Vec<Panel> = missions.iter().map(|m| panel(&m.figure)).collect();
    chart_svg("rq1", "RQ1: Pareto fronts, full MDP and ours", &panels, 2)
}

fn panel(f: &FrontPoints) -> Panel {
    let flip = |xs: &[(f64, f64)]| xs.iter().map(|&(p, e)| (e, p)).collect::<Vec<_>>();
    let mut series = Vec::new();
    if f.full_mdp.solved() {
        series.push(Series { name: "full MDP (Storm's vertices)".into(), points: flip(&f.curve), line: true });
    } else {
        // An empty series keeps the colours of the others as in every panel.
        series.push(Series {
            name: format!("full MDP ({})", f.full_mdp.status_text()),
            points: Vec::new(),
            line: true,
        });
    }
    series.push(Series { name: "exact front of our plan".into(), points: flip(&f.exact), line: false });
    series.push(Series { name: "NSGA-II, Storm per agent (last run)".into(), points: flip(&f.ga), line: false });
    Panel {
        title: format!("{} ({} plan)", f.model, f.engine),
        x_title: "E[cost]".into(),
        y_title: "P[success]".into(),
        x_log: false,
        y_log: false,
        series,
    }
}

#[cfg(test)]
mod tests {
    //! Hand-made rows against the lines the code before the typed rows printed for the same values
    //! (results of `orchestrate reproduce --quick`, and its format strings for the full run's cases).
    use super::*;

    fn runs(seconds: &[f64], checks: &[f64], plans: &[f64], points: &[f64]) -> Runs {
        Runs { seconds: seconds.to_vec(), checks: checks.to_vec(), plans: plans.to_vec(), points: points.to_vec() }
    }

    fn solved(states: u64, transitions: u64, seconds: &[f64], vertices: usize) -> FullMdp {
        FullMdp {
            status: BaselineStatus::Solved,
            states: Some(states),
            transitions: Some(transitions),
            seconds: seconds.to_vec(),
            vertices,
        }
    }

    fn too_large() -> FullMdp {
        FullMdp { status: BaselineStatus::TooLarge, states: None, transitions: None, seconds: Vec::new(), vertices: 0 }
    }

    fn size(states: u128, transitions: u128, paper_transitions: u128) -> Size {
        Size { states, transitions, paper_transitions, all_stopped: 400 }
    }

    fn example3(built: Option<Built>, paper_form: Option<u64>) -> SameWayRow {
        SameWayRow {
            model: "M4",
            what: "the paper's Example 3 plan".into(),
            travel: 8.0,
            full_mdp: too_large(),
            built,
            size: size(1_825_976, 4_706_646, 3_822_145),
            build_limit: 200_000,
            several: true,
            paper_form,
            planner_seconds: None,
            monolithic: Runs::default(),
            per_agent: Runs::default(),
        }
    }

    #[test]
    fn the_like_for_like_table_prints_the_papers_row_and_ours_as_before() {
        let ours = SameWayRow {
            model: "M1",
            what: "our enhsp-opt plan".into(),
            travel: 4.0,
            full_mdp: solved(2_506, 9_207, &[0.34], 3),
            built: Some(Built { states: 14, transitions: 17, seconds: 0.01 }),
            size: size(14, 17, 17),
            build_limit: 200_000,
            several: false,
            paper_form: None,
            planner_seconds: Some(vec![1.30]),
            monolithic: runs(&[0.03, 0.03], &[1.0, 1.0], &[1.0, 1.0], &[1.0, 1.0]),
            per_agent: runs(&[0.01, 0.01], &[1.0, 1.0], &[1.0, 1.0], &[1.0, 1.0]),
        };
        assert!(ours.has_paper_size(&RQ1[0]));
        let rows = [
            LikeForLikeRow::Paper(RQ1[0]),
            LikeForLikeRow::SameWay(Box::new(ours)),
            LikeForLikeRow::SameWay(Box::new(example3(None, None))),
        ];
        assert_eq!(
            like_for_like_table(&rows).render(),
            "| model | row | problem / plan | full MDP states | full MDP transitions | full MDP time s | full MDP \\|PS\\| | DTMC states* | DTMC transitions* | planner s | verif. & search s (monolithic) | same runs per agent s | \\|PS\\| |\n\
             |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n\
             | M1 | paper (Table \"Hybrid approach compared to a full-MDP model\" (table:fullMDP), row M1) | 3 tasks, 9 locations, retries 1, 1 human, 1 robot | 35,081 | 172,714 | 196.69 (85.38) | 3 | 14 | 17 | 0.29 (0.02) | 104.2 (1.85) | - | 1.00 (0.00) |\n\
             | M1 | ours, same way | our enhsp-opt plan, travel 4 | 2,506 (our encoding) | 9,207 | 0.34 (n = 1) | 3 | 14 | 17 | 1.30 (n = 1) | 0.03 (0.00); 1.0 Storm checks a run | 0.01 (0.00) | 1.00 (0.00) |\n\
             | M4 | ours, same way | the paper's Example 3 plan, travel 8 | too large | - | too large | - | too large to build here (> 200,000; formula: 1,825,976) | formula: 4,706,646 (paper's form: 3,822,145) | - | not run in --quick | not run in --quick | not run in --quick |\n"
        );
    }

    #[test]
    fn a_built_product_of_several_agents_gives_the_papers_form_storm_built_or_by_formula() {
        let built = Some(Built { states: 1_825_976, transitions: 4_706_646, seconds: 0.5 });
        let storm = example3(built, Some(3_822_145));
        assert_eq!(storm.transitions_text(), "4,706,646 (paper's form: 3,822,145, Storm-built)");
        assert!(storm.has_paper_size(&RQ1[3]));
        assert_eq!(example3(built, None).transitions_text(), "4,706,646 (paper's form: 3,822,145, formula)");
        assert_eq!(
            same_way_notes(&storm, &RQ1[3])[0].text(),
            "**M4's transitions.** Storm builds 1,825,976 states for the product of the Example 3 plan at maximum bounds, the paper's, and 4,706,646 transitions where the paper prints 3,822,145: our model gives a stopped agent a self-loop command, so each of the 884,501 product states where one agent has stopped and the other has not has one transition more. Written without that command (`Stopped::Deadlock`: only the 400 states where both have stopped are deadlocks, which Storm closes with a self-loop), Storm builds 3,822,145 transitions, the paper's. P and E are the same in both forms (tests/checking/storm.rs builds both)."
        );
        assert_eq!(
            Note::NoAgentsSize { model: "M3", paper: (398, 553) }.text(),
            "**M3's size.** No single agent's plan has the paper's 398 states and 553 transitions."
        );
    }

    fn ours(model: &'static str, planner: &[f64], per_agent: Runs, full_mdp: FullMdp) -> OurMethodRow {
        OurMethodRow {
            model,
            engine: Engine::Cpsat,
            travel: 4.0,
            agents: vec!["worker1".into()],
            planner_seconds: planner.to_vec(),
            per_agent_states: 14,
            per_agent_transitions: 17,
            monolithic_states: 14,
            per_agent,
            native: runs(&[0.00009, 0.00009], &[], &[], &[]),
            exact_seconds: 0.00002,
            exact_points: 1,
            exact_vectors: 1,
            full_mdp,
        }
    }

    #[test]
    fn our_method_prints_as_before() {
        let m1 = ours(
            "M1",
            &[0.40],
            runs(&[0.022, 0.026], &[1.0, 1.0], &[1.0, 1.0], &[1.0, 1.0]),
            solved(2_506, 9_207, &[0.37], 3),
        );
        let m4 = OurMethodRow {
            travel: 8.0,
            agents: vec!["worker1".into(), "r1".into()],
            per_agent_states: 3_123,
            per_agent_transitions: 4_388,
            monolithic_states: 1_825_976,
            native: runs(&[0.00032], &[], &[], &[]),
            exact_seconds: 0.00104,
            exact_points: 98,
            exact_vectors: 1_291_875,
            ..ours("M4", &[0.01], runs(&[2.5, 2.7], &[40.0, 40.0], &[29.0, 30.0], &[24.0, 27.0]), too_large())
        };
        assert_eq!(
            our_method_table([&m1, &m4]).render(),
            "| model | plan | planner s | DTMC per agent states / transitions | monolithic states | NSGA-II Storm per agent s | \\|PS\\| | front points | NSGA-II native s (mean) | exact front s | \\|PF\\| exact (vectors) | our full MDP |\n\
             |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n\
             | M1 | cpsat (travel 4, worker1) | 0.40 (n = 1) | 14 / 17 | 14 | 0.024 (0.003) | 1.00 (0.00) | 1.00 (0.00) | 0.00009 | 0.00002 | 1 (1) | 2,506 states, 0.37 (n = 1) s |\n\
             | M4 | cpsat (travel 8, worker1, r1) | 0.01 (n = 1) | 3,123 / 4,388 | 1,825,976 | 2.600 (0.141) | 29.50 (0.71) | 25.50 (2.12) | 0.00032 | 0.00104 | 98 (1291875) | too large |\n"
        );
        // Slower on M1, faster on M2, the full MDP unsolved on M4: each part of the paragraph.
        let m2 = ours("M2", &[0.01], runs(&[0.2, 0.2], &[9.0, 9.0], &[], &[]), solved(660, 2_521, &[0.5], 3));
        assert_eq!(
            hybrid_paragraph(&[&m1, &m2, &m4], 100_000),
            "**Hybrid against our baseline.** On M1 (0.424 s against 0.370 s for 2,506 states) our hybrid pipeline (planner solve plus NSGA-II with Storm per agent, means) is slower than our full-MDP baseline: our encoding keeps these MDPs small, and Storm's multi-objective engine solves each in one call, while the hybrid pays a planner solve and 17 Storm checks a run on average (each distinct per-agent query once: the evaluator keeps answers). It is faster on M2 (0.210 s against 0.500 s). The hybrid wins where the full MDP cannot be solved: M4 (beyond 100,000 states).\n\n"
        );
        assert_eq!(hybrid_paragraph(&[&m2], 100_000), "");
    }

    #[test]
    fn single_agent_plans_and_fronts_print_as_before() {
        let single = [
            SingleAgentRow {
                model: "M1",
                agent: "worker1".into(),
                chain: Some(Chain { travel: 4.0, states: 14, transitions: 17 }),
            },
            SingleAgentRow { model: "M1", agent: "r1".into(), chain: None },
        ];
        assert_eq!(
            single_agent_table(&single).render(),
            "| model | agent | travel | states | transitions |\n\
             |---|---|---:|---:|---:|\n\
             | M1 | worker1 | 4 | 14 | 17 |\n\
             | M1 | r1 | cannot do every task alone | - | - |\n"
        );
        let fronts = [
            FrontsRow::Compared {
                model: "M1",
                vertices: 3,
                hv_baseline: 0.063433294,
                hv_exact: 0.020299,
                hv_ga: 0.020299,
                dominates_exact: true,
                dominates_ga: false,
            },
            FrontsRow::Unsolved { model: "M4", status: BaselineStatus::TooLarge },
        ];
        assert_eq!(
            fronts_table(&fronts).render(),
            "| model | baseline vertices | HV baseline | HV exact front (our plan) | HV NSGA-II (last run) | baseline weakly dominates exact | baseline weakly dominates NSGA-II |\n\
             |---|---:|---:|---:|---:|---|---|\n\
             | M1 | 3 | 0.063433294 | 0.020299000 | 0.020299000 | true | false |\n\
             | M4 | too large | - | - | - | - | - |\n"
        );
        assert!((fronts[0].hv_ratio().unwrap() - 0.020299 / 0.063433294).abs() < 1e-12);
        assert_eq!((fronts[1].hv_ratio(), fronts[1].dominated()), (None, None));
    }
}
