//! cpsat's procedure: the routing relaxation (routing.rs), its routes realised under occupancy
//! (realise/), and the proof past the relaxation.
//!
//! Every plan's routes (each agent's task locations, in the order it first does a task at each) are a
//! solution of the relaxation that travels no more than the plan, and the plan realises them. So
//! once every routing of the relaxation travelling less than W units has been tried, every plan
//! travels at least the least of W and of what each routing tried can be realised at (its exhaustive
//! search's least; without one, its own travel). The [`Ledger`] keeps both. A relaxation solved with
//! the routings tried forbidden raises W to its proven bound, or to infinity when it has no solution;
//! every such answer, and every realisation, is in run.json's record.
//!
//! The relaxation's objective counts, beside the routes' travel, the step-asides occupancy forces on
//! every plan of them (routing.py), so a routing's objective bounds its realisations from below too.
//! Routes are asked for in the order most likely to realise the relaxed optimum: the relaxation's own,
//! in psucc mode those of the conservative budget, then each next best routing, while that can still
//! raise the bound (or, with an anytime budget, improve the plan).

use super::{Candidate, Constraint, Problem, Procedure, RealisationRecord, replayed};
use crate::error::{Error, Result};
use crate::mission::graph::Graph;
use crate::mission::{Mission, Objective, psucc};
use crate::pddl::classical::Rounding;
use crate::plan::Plan;
use crate::plan::schedule::Schedule;
use crate::planner::realise::{Blocked, Limits, realise};
use crate::planner::routing::{Routes, RoutingProblem};
use crate::planner::{Engine, PlannerMode};
use crate::stages::Stage;
use std::time::Duration;

/// Routings one planning tries at most; with an anytime budget, more.
const ROUTINGS: usize = 32;
const ANYTIME_ROUTINGS: usize = 1024;

/// Agents with a route above which a realisation that the prioritised execution finished is not
/// searched exhaustively (its states grow as locations to the power of the agents): such missions get
/// their gap, not a proof beyond the relaxation.
const SEARCH_AGENTS: usize = 6;

/// The longest one exhaustive search may take.
const SEARCH_TIME: Duration = Duration::from_secs(20);

/// CP-SAT's deterministic seconds one solve may take without an anytime budget (on the 2-core host of
/// the fleet table of docs/benchmarks.md, up to three seconds each on the largest missions: 8 of them left 500 tasks
/// x 50 agents without a solution, where 20 gave routes that the local search took to 457, 3.6% above
/// the bound).
const ROUTING_WORK: f64 = 20.0;

/// The same for the model in time (the makespan's, a deadline's), which starts from the draft's routing and seldom proves its
/// optimum: past a few seconds CP-SAT improves it little (30 x 6 4x4 and 40 x 8 6x6 apart, 40 x 8 3x3:
/// the same plans with 5 as with 20; 50 x 10 5x5: 30 against 28, in 13 s against 35).
const MAKESPAN_WORK: f64 = 5.0;

/// How many deadlines the makespan objective tries its cost routings under, and the deterministic
/// seconds each solve gets.
const SQUEEZES: usize = 2;
const SQUEEZE_WORK: f64 = 2.0;

/// The enumeration for the proof stops after this long without an anytime budget: past it a proof is
/// out of reach and the plan's gap is stated instead.
const PROOF_TIME: Duration = Duration::from_secs(5);

/// The longest the local search of draft.rs may take on one routing.
const DRAFT_TIME: Duration = Duration::from_secs(2);

/// The most tasks of a mission on which cpsat asks symk-opt where its own proof or plan is missing:
/// past it SymK's search does not finish in minutes (docs/benchmarks.md, Planners).
const SYMK_FALLBACK_TASKS: usize = 12;

/// What the routings tried so far prove.
struct Ledger {
    /// Arcs of every routing tried: a relaxation asked with these forbidden gives an untried one.
    tried: Vec<Vec<(usize, usize, usize)>>,
    /// Every routing of the relaxation that travels less than this many units has been tried.
    complete_below: u64,
    /// The admissible bound of bound.rs, in units: no plan travels less, whatever was tried.
    floor: u64,
    /// No tried routing is realised by a plan that travels less (u64::MAX: none is realised at all).
    least: u64,
    /// The plan of least travel in units that meets the mode's requirement, and its problem.
    best: Option<(Plan, u64, RoutingProblem)>,
    /// Why the first routing that could not be realised could not.
    blocked: Option<Blocked>,
    /// CP-SAT proved the relaxation's optimum: only then can it enumerate the routings past it in time.
    relaxation_solved: bool,
    /// The soonest nominal makespan of the plans realised that missed the deadline.
    late: Option<f64>,
}

impl Ledger {
    /// No plan travels fewer units.
    fn lower_bound(&self) -> u64 {
        self.complete_below.min(self.least).max(self.floor)
    }

    fn best_units(&self) -> Option<u64> {
        self.best.as_ref().map(|(_, units, _)| *units)
    }

    fn proven(&self) -> bool {
        self.best_units().is_some_and(|b| b <= self.lower_bound())
    }

    /// More routings can raise the bound to the best plan, or find a first one.
    fn worth_more(&self) -> bool {
        match self.best_units() {
            Some(best) => {
                self.relaxation_solved && self.least >= best && self.complete_below < best && self.floor < best
            }
            None => self.complete_below < u64::MAX,
        }
    }
}

impl Procedure<'_> {
    /// The routing procedure of cpsat (see the module's comment).
    pub(super) fn routing(&mut self, mode: PlannerMode) -> Result<Candidate> {
        let mission = self.mission;
        let graph = Graph::new(mission);
        let makespan = mission.requirements.objective == Objective::Makespan;
        // No plan finishes sooner: the makespan's floor, and what a deadline is held against.
        let soonest = (makespan || mission.requirements.nominal_deadline().is_some()).then(|| least_makespan(mission));
        if let (Some(deadline), Some(soonest)) = (mission.requirements.nominal_deadline(), soonest)
            && !mission.requirements.meets_deadline(soonest)
        {
            return Err(Error::Unsolvable {
                reason: format!(
                    "no plan finishes by the deadline {}: none can before {} (each task's soonest finish by an agent \
                     that may do it, and the tasks' least durations shared out among the agents)",
                    crate::template::number(deadline),
                    crate::template::number(soonest)
                ),
            });
        }
        let down = (mode == PlannerMode::Psucc).then(|| RoutingProblem::units(Rounding::Down));
        let mut relaxation = self.stages.time(Stage::S1, || RoutingProblem::new(mission, &graph, down))?;
        // The objective's units: the graph's for travel and cost, time's for the makespan.
        let scaling = relaxation.scaling;
        self.scaling = Some(scaling);
        // A solve gets its share of work unless an anytime budget asked for all the time: the plan of
        // the routes found so far stands meanwhile.
        // A deadline puts the times in the model too.
        let timed = makespan || mission.requirements.nominal_deadline().is_some();
        let work = (!self.anytime).then_some(if timed { MAKESPAN_WORK } else { ROUTING_WORK });
        relaxation.request.work = work;
        let floor = match soonest.filter(|_| makespan) {
            Some(soonest) => scaling.cost(soonest),
            None => crate::planner::bound::lower_bound_units(mission, &graph) + relaxation.least_assigned_units(),
        };
        let mut ledger = Ledger {
            tried: Vec::new(),
            complete_below: 0,
            floor,
            least: u64::MAX,
            best: None,
            blocked: None,
            relaxation_solved: false,
            late: None,
        };
        // A plan at once from routes without a solver, which every later step can only improve on.
        let greedy = relaxation.drafted(mission, &self.deadline.within(DRAFT_TIME))?;
        let mut relaxed = greedy.travel;
        // The makespan's model is slow to find good routings of its own: it starts from the draft's.
        if makespan {
            relaxation.request.hint = Some(relaxation.hint(mission, &greedy));
        }
        self.realise_routes(&mut ledger, &graph, &relaxation, greedy, None)?;
        match self.route(&relaxation, down.map_or(Constraint::CostOnly, Constraint::RiskUnits)) {
            Ok((first, solve)) => {
                relaxed = first.travel;
                ledger.complete_below = first.bound_units;
                ledger.relaxation_solved = first.optimal;
                // The relaxation's budget is rounded down: its routes may miss p_succ, the conservative
                // budget's never do.
                let missed = mode == PlannerMode::Psucc && !self.reaches(&first);
                // Routes the solver found without proving them may be improved by local search.
                let better = match first.optimal {
                    true => None,
                    false => relaxation.improved(mission, &first, &self.deadline.within(DRAFT_TIME))?,
                };
                self.realise_routes(&mut ledger, &graph, &relaxation, first, Some(solve))?;
                if let Some(better) = better {
                    self.realise_routes(&mut ledger, &graph, &relaxation, better, None)?;
                }
                if missed && !ledger.proven() {
                    let up = RoutingProblem::units(Rounding::Up);
                    let mut conservative = RoutingProblem::new(mission, &graph, Some(up))?;
                    conservative.request.work = work;
                    match self.route(&conservative, Constraint::RiskUnits(up)) {
                        Ok((routes, solve)) => {
                            self.realise_routes(&mut ledger, &graph, &conservative, routes, Some(solve))?
                        }
                        Err(Error::Unsolvable { .. } | Error::Timeout { .. }) => {}
                        Err(e) => return Err(e),
                    }
                }
            }
            // The greedy routes are a solution of the relaxation, so it has one: only a time-out
            // leaves it without, and the greedy plan stands. With work limits the greedy routes may
            // break them, and CP-SAT proves that no allocation keeps within them.
            Err(Error::Timeout { .. }) => {}
            Err(Error::Unsolvable { .. })
                if mission.limits_work() || mission.requirements.nominal_deadline().is_some() =>
            {
                let limits: Vec<String> = mission
                    .agents
                    .iter()
                    .filter_map(|a| a.max_work.map(|w| format!("{} {}", crate::mission::symbols::quoted(&a.id), w)))
                    .collect();
                let mut binds = Vec::new();
                if !limits.is_empty() {
                    binds.push(format!("keeps every agent within its max_work ({})", limits.join(", ")));
                }
                if let Some(d) = mission.requirements.nominal_deadline() {
                    binds.push(format!(
                        "finishes by the deadline {} even without the one-agent-per-location rule",
                        crate::template::number(d)
                    ));
                }
                if mode == PlannerMode::Psucc {
                    binds.push("reaches p_succ".into());
                }
                return Err(Error::Unsolvable {
                    reason: format!("no allocation of the tasks {}", binds.join(" and ")),
                });
            }
            Err(e) => return Err(e),
        }
        if makespan {
            self.realise_others(&mut ledger, &graph, &relaxation, mode)?;
        }
        let most = if self.anytime { ANYTIME_ROUTINGS } else { ROUTINGS };
        let enumerating = crate::clock::Timer::start(self.deadline.clock());
        // For the makespan, more routings seldom raise the bound (the next one's relaxed makespan is no
        // less than the first's) but are searched for a plan that queues less, where CP-SAT solves the
        // relaxation (each solve of one it cannot takes all its work).
        while !ledger.proven()
            && (ledger.worth_more() || self.anytime || (makespan && ledger.relaxation_solved))
            && ledger.tried.len() < most
            && (self.anytime || ledger.best.is_none() || enumerating.elapsed() < PROOF_TIME)
        {
            let mut next = relaxation.clone();
            next.request.forbid = ledger.tried.clone();
            let constraint = Constraint::OtherRouting { budget: down, tried: ledger.tried.len() };
            match self.route(&next, constraint) {
                Ok((routes, solve)) => {
                    ledger.complete_below = ledger.complete_below.max(routes.bound_units);
                    self.realise_routes(&mut ledger, &graph, &relaxation, routes, Some(solve))?;
                }
                Err(Error::Unsolvable { .. }) => {
                    ledger.complete_below = u64::MAX;
                    break;
                }
                Err(Error::Timeout { .. }) => break,
                Err(e) => return Err(e),
            }
        }
        self.concluded(&ledger, scaling);
        let tasks = mission.tasks.len();
        // symk-opt closes gaps of travel only, without work limits, on missions it can search.
        let symk = tasks <= SYMK_FALLBACK_TASKS && Engine::SymkOpt.admits(mission).is_ok();
        match ledger.best {
            Some((plan, _, problem)) if ledger.proven() || !symk => Ok(self.routed(plan, problem)),
            Some((plan, units, problem)) => {
                let why = format!(
                    "to close the gap: cpsat's plan travels {}, the proven bound is {}",
                    crate::template::number(scaling.distance(units)),
                    crate::template::number(self.lower_bound)
                );
                let ours = self.routed(plan, problem);
                match self.fallback(mode, why) {
                    Ok(exact) if exact.value < ours.value => Ok(exact),
                    Ok(_) | Err(Error::Timeout { .. } | Error::Setting { .. }) => Ok(ours),
                    Err(e) => Err(e),
                }
            }
            None if ledger.lower_bound() == u64::MAX => {
                Err(Error::Unsolvable { reason: self.none_realised(&ledger, relaxed) })
            }
            None if symk => {
                let why = "no routing tried could be realised under the one-agent-per-location rule".to_string();
                match self.fallback(mode, why) {
                    Err(Error::Unsolvable { reason }) => Err(Error::Unsolvable {
                        reason: format!("{} ({reason})", self.none_realised(&ledger, relaxed)),
                    }),
                    other => other,
                }
            }
            None if ledger.late.is_some() => Err(Error::GaveUp {
                what: "the planner cpsat".into(),
                reason: format!(
                    "no plan found finishes by the deadline {}: the soonest of the {} routings realised finishes at {}, \
                     and without the one-agent-per-location rule a plan could finish by {}",
                    crate::template::number(mission.requirements.nominal_deadline().unwrap_or(f64::INFINITY)),
                    self.realisations.len(),
                    crate::template::number(ledger.late.unwrap_or(f64::INFINITY)),
                    crate::template::number(match makespan {
                        true => self.lower_bound,
                        false => soonest.unwrap_or(0.0),
                    })
                ),
            }),
            None => Err(Error::GaveUp {
                what: "the planner cpsat".into(),
                reason: format!(
                    "{}; {}",
                    self.none_realised(&ledger, relaxed),
                    if tasks > SYMK_FALLBACK_TASKS {
                        format!("the mission has more than {SYMK_FALLBACK_TASKS} tasks, past symk-opt's reach")
                    } else {
                        "symk-opt, which could search further, cannot take this mission's objective or limits"
                            .to_string()
                    }
                ),
            }),
        }
    }

    /// Whether some allocation of the tasks to the agents the routes bring to them (or that start
    /// there) reaches p_succ at its largest bounds: every plan with these moves has such an allocation.
    fn visits_reach(&self, routes: &Routes) -> bool {
        let mission = self.mission;
        let mut there: std::collections::HashMap<&str, Vec<&str>> = Default::default();
        for a in &mission.agents {
            there.entry(a.location.as_str()).or_default().push(a.id.as_str());
        }
        for r in &routes.routes {
            for (location, _) in &r.stops {
                there.entry(location.as_str()).or_default().push(r.agent.as_str());
            }
        }
        let best: f64 = mission
            .tasks
            .iter()
            .map(|t| {
                let agents = there.get(t.location.as_str()).map_or(&[][..], Vec::as_slice);
                agents
                    .iter()
                    .filter(|a| mission.can_allocate(a, &t.id))
                    .map(|a| psucc::best_factor(mission, a, &t.id))
                    .fold(0.0, f64::max)
            })
            .product();
        best >= mission.requirements.mission_probability_of_success
    }

    fn reaches(&self, routes: &Routes) -> bool {
        psucc::probability_of(self.mission, routes.tasks()) >= self.mission.requirements.mission_probability_of_success
    }

    /// Realises the routes of a solve of `problem`, and enters them into the ledger.
    fn realise_routes(
        &mut self,
        ledger: &mut Ledger,
        graph: &Graph,
        problem: &RoutingProblem,
        routes: Routes,
        solve: Option<usize>,
    ) -> Result<()> {
        // Routes whose visits no allocation reaching p_succ can serve are no plan's routes; routes whose
        // objective is no better than the plan kept cannot give a better one (the objective bounds
        // every realisation below). Both are tried, neither realised.
        if ledger.tried.contains(&routes.arcs) {
            return Ok(());
        }
        // An allocation above an agent's max_work is no plan. Local search's routes do not know the
        // limits: they are dropped. A solve's may exceed one by its rounding: tried, and bounded by the
        // solve's own bound (its moves with another allocation are never below it).
        if self.mission.over_work(routes.tasks()).is_some() {
            if solve.is_some() {
                ledger.tried.push(routes.arcs);
                ledger.least = ledger.least.min(routes.bound_units);
            }
            return Ok(());
        }
        if self.mode == PlannerMode::Psucc && !self.visits_reach(&routes) {
            ledger.tried.push(routes.arcs);
            return Ok(());
        }
        if ledger.best_units().is_some_and(|b| routes.units >= b) {
            ledger.tried.push(routes.arcs);
            ledger.least = ledger.least.min(routes.units);
            return Ok(());
        }
        let moving = routes.routes.iter().filter(|r| !r.stops.is_empty()).count();
        let mut limits = Limits::until(self.deadline.within(SEARCH_TIME));
        // Past a few agents the search cannot look at every plan: a prioritised plan stands, and only
        // where there is none is the search tried, for a plan.
        limits.improve = moving <= SEARCH_AGENTS;
        let soonest = self.mission.requirements.objective == Objective::Makespan;
        limits.soonest = soonest;
        let reaches = self.reaches(&routes);
        let line = crate::progress::Event::Detail(format!(
            "realising {} ({} {}) under the one-agent-per-location rule",
            solve.map_or("the routes of the local search".to_string(), |_| format!(
                "routing {}",
                ledger.tried.len() + 1
            )),
            self.mission.requirements.objective,
            crate::template::number(routes.travel)
        ));
        let (mission, progress) = (self.mission, self.progress.clone());
        let realised = self.stages.time(Stage::S2, || {
            progress.send(line);
            Ok(realise(mission, graph, &routes, limits))
        })?;
        ledger.tried.push(routes.arcs.clone());
        // Occupancy changes the moves, never the assignments: a realisation's objective is its travel
        // and what the routes' assignments add, or its nominal makespan.
        let assigned = problem.assigned_units(mission, &routes);
        // The routing's objective bounds its realisations below as the search's least does (a least
        // travel, which says nothing of time: waits only add to a route's time).
        ledger.least = ledger.least.min(match soonest {
            true => routes.units,
            false => realised.least.saturating_add(assigned).max(routes.units),
        });
        self.realisations.push(RealisationRecord {
            solve,
            routes_travel: graph.scaling.distance(realised.routes_travel),
            travel: realised.travel.map(|t| graph.scaling.distance(t)),
            method: realised.method,
            least: (realised.least != u64::MAX).then(|| graph.scaling.distance(realised.least)),
            settled: realised.settled,
            states: realised.states,
            seconds: realised.seconds,
            reaches_p_succ: reaches,
        });
        match (realised.plan, realised.travel) {
            (Ok(plan), Some(travel)) if reaches => {
                // The plan's nominal makespan, once: what the makespan objective and a deadline ask.
                let timed = soonest || mission.requirements.nominal_deadline().is_some();
                let makespan = timed.then(|| Schedule::nominal(mission, &plan).makespan);
                if let Some(m) = makespan.filter(|&m| !mission.requirements.meets_deadline(m)) {
                    ledger.late = Some(ledger.late.map_or(m, |l| l.min(m)));
                    return Ok(());
                }
                let units = match makespan.filter(|_| soonest) {
                    Some(m) => problem.scaling.cost(m),
                    None => travel + assigned,
                };
                if ledger.best_units().is_none_or(|b| units < b) {
                    replayed(self.mission, &plan)?;
                    ledger.best = Some((plan, units, problem.clone()));
                }
            }
            (Err(blocked), _) => {
                ledger.blocked.get_or_insert(blocked);
            }
            _ => {}
        }
        Ok(())
    }

    /// For the makespan: the routings of least travel and of least cost, realised in time, then those
    /// of least cost under deadlines between the soonest plan so far and the bound (bisected, at most
    /// [`SQUEEZES`]): where the agents queue, the makespan's own routings may finish later than these.
    /// They only add plans (their objective is not the makespan's, so they bound nothing and are not
    /// tried routings).
    fn realise_others(
        &mut self,
        ledger: &mut Ledger,
        graph: &Graph,
        relaxation: &RoutingProblem,
        mode: PlannerMode,
    ) -> Result<()> {
        for objective in [Objective::Travel, Objective::Cost] {
            self.realise_other(ledger, graph, relaxation, mode, objective, None)?;
        }
        let clock = relaxation.scaling;
        // A deadline that no realised plan met (at first the bound): the next is halfway between it
        // and the best.
        let Some(first) = ledger.best_units() else { return Ok(()) };
        let mut missed = clock.distance(ledger.lower_bound().min(first));
        let step = least_step(self.mission);
        for _ in 0..SQUEEZES {
            let Some(best) = ledger.best_units().map(|u| clock.distance(u)) else { break };
            let deadline = (best + missed) / 2.0;
            if best - deadline < step / 2.0 || self.deadline.passed() {
                break;
            }
            if !self.realise_other(ledger, graph, relaxation, mode, Objective::Cost, Some(deadline))? {
                missed = deadline;
            }
        }
        Ok(())
    }

    /// The routing of `objective` (under `deadline`), realised in time and by its least travel: whether
    /// a plan sooner than the best so far came of it.
    fn realise_other(
        &mut self,
        ledger: &mut Ledger,
        graph: &Graph,
        relaxation: &RoutingProblem,
        mode: PlannerMode,
        objective: Objective,
        deadline: Option<f64>,
    ) -> Result<bool> {
        let down = (mode == PlannerMode::Psucc).then(|| RoutingProblem::units(Rounding::Down));
        let mut sooner = false;
        {
            let mut other = self.mission.clone();
            other.requirements.objective = objective;
            if deadline.is_some() {
                other.requirements.deadline = deadline;
            }
            let mut problem = RoutingProblem::new(&other, graph, down)?;
            // A squeeze gets less work: it only looks for a sooner plan.
            problem.request.work = match deadline {
                Some(_) => relaxation.request.work.map(|w| w.min(SQUEEZE_WORK)),
                None => relaxation.request.work,
            };
            let routes = match self.route(&problem, down.map_or(Constraint::CostOnly, Constraint::RiskUnits)) {
                Ok((routes, _)) => routes,
                Err(Error::Unsolvable { .. } | Error::Timeout { .. }) => return Ok(false),
                Err(e) => return Err(e),
            };
            if self.mission.over_work(routes.tasks()).is_some() || !self.reaches(&routes) {
                return Ok(false);
            }
            // The plan that objective's run makes of them (its least travel), and the one in time.
            let moving = routes.routes.iter().filter(|r| !r.stops.is_empty()).count();
            for soonest in [false, true] {
                let mut limits = Limits::until(self.deadline.within(SEARCH_TIME));
                (limits.improve, limits.soonest) = (moving <= SEARCH_AGENTS, soonest);
                let mission = self.mission;
                let realised = self.stages.time(Stage::S2, || Ok(realise(mission, graph, &routes, limits)))?;
                if let Ok(plan) = realised.plan
                    && plan.past_deadline(mission).is_none()
                {
                    let units = relaxation.scaling.cost(Schedule::nominal(mission, &plan).makespan);
                    if ledger.best_units().is_none_or(|b| units < b) {
                        replayed(mission, &plan)?;
                        ledger.best = Some((plan, units, relaxation.clone()));
                        sooner = true;
                    }
                }
            }
        }
        Ok(sooner)
    }

    /// The ledger's bound and the enumeration's reach, into what the procedure records.
    fn concluded(&mut self, ledger: &Ledger, scaling: crate::mission::graph::Scaling) {
        let bound = ledger.lower_bound();
        if bound != u64::MAX {
            self.lower_bound = self.lower_bound.max(scaling.distance(bound));
        }
        if ledger.complete_below > 0 {
            self.enumerated_to = Some(if ledger.complete_below == u64::MAX {
                f64::INFINITY
            } else {
                scaling.distance(ledger.complete_below - 1)
            })
            .filter(|t| t.is_finite());
        }
        if let Some((plan, _, _)) = &ledger.best {
            let moves = plan.actions.iter().filter(|a| matches!(a.step, crate::plan::Step::Move { .. })).count();
            // Each assignment's cost is rounded down too; with the makespan, each action's time.
            let rounded = match self.mission.requirements.objective {
                Objective::Travel => moves,
                Objective::Cost => moves + self.mission.tasks.len(),
                Objective::Makespan => plan.actions.len(),
            };
            self.tolerance = scaling.tolerance(rounded);
        }
    }

    /// Another engine where cpsat's plan or proof is missing, with the reason on its lines.
    fn fallback(&mut self, mode: PlannerMode, why: String) -> Result<Candidate> {
        Engine::SymkOpt.admits(self.mission)?;
        self.reason = Some(why);
        let exact = self.run_engine(Engine::SymkOpt, mode);
        self.reason = None;
        exact
    }

    /// Why no routing gave a plan: proven where every routing of the relaxation was tried and none
    /// can be realised.
    fn none_realised(&self, ledger: &Ledger, relaxed: f64) -> String {
        let tried = ledger.tried.len();
        let why = ledger.blocked.as_ref().map_or_else(String::new, |b| format!(": {b}"));
        let relaxed = crate::template::number(relaxed);
        let objective = self.mission.requirements.objective;
        if ledger.lower_bound() == u64::MAX {
            let routings = if tried == 1 {
                "the relaxation's only routing".to_string()
            } else {
                format!("any of the relaxation's {tried} routings")
            };
            format!(
                "without the one-agent-per-location rule the least {objective} would be {relaxed}; with it there is no \
                 plan, as no plan does {routings}{why}"
            )
        } else {
            format!(
                "without the one-agent-per-location rule the least {objective} would be {relaxed}; none of the {tried} \
                 routings tried could be realised{why}"
            )
        }
    }

    fn routed(&self, plan: Plan, problem: RoutingProblem) -> Candidate {
        let travel = plan.travel(self.mission);
        let value = match self.mission.requirements.objective {
            Objective::Makespan => Schedule::nominal(self.mission, &plan).makespan,
            objective => objective.value(self.mission, travel, plan.tasks()),
        };
        let reaches = psucc::probability_of(self.mission, plan.tasks())
            >= self.mission.requirements.mission_probability_of_success;
        Candidate { plan, engine: Engine::Cpsat, problem: Problem::Routing(Box::new(problem)), travel, value, reaches }
    }
}

/// No plan's nominal makespan is shorter: each task needs some agent that may do it to get there and
/// do it, and the tasks' least times shared out among every agent.
/// The shortest time a move or an attempt takes (1 where nothing is shorter): closer deadlines than
/// half of it tell no plans apart.
fn least_step(mission: &Mission) -> f64 {
    let moves =
        mission.agents.iter().flat_map(|a| mission.paths.iter().map(move |p| a.speed.map_or(1.0, |s| p.distance / s)));
    let attempts = mission.agents.iter().flat_map(|a| mission.tasks.iter().map(|t| mission.attempt_time(&a.id, &t.id)));
    let least = moves.chain(attempts).filter(|&t| t > 0.0).fold(f64::INFINITY, f64::min);
    if least.is_finite() { least } else { 1.0 }
}

pub(crate) fn least_makespan(mission: &Mission) -> f64 {
    let starts: Vec<(&str, Vec<f64>)> = mission
        .agents
        .iter()
        .map(|a| {
            let start = mission.location(&a.location).expect("a mission's location");
            (a.id.as_str(), crate::mission::timing::times_from(mission, &a.id, start))
        })
        .collect();
    let (mut reach, mut work) = (0.0, 0.0);
    for t in &mission.tasks {
        let at = mission.location(&t.location).expect("a mission's location");
        let able = starts.iter().filter(|(a, _)| mission.can_allocate(a, &t.id));
        let (soonest, least) = able.fold((f64::INFINITY, f64::INFINITY), |(s, l), (a, time)| {
            let d = mission.attempt_time(a, &t.id);
            (s.min(time[at] + d), l.min(d))
        });
        if soonest.is_finite() {
            reach = f64::max(reach, soonest);
            work += least;
        }
    }
    f64::max(reach, work / mission.agents.len().max(1) as f64)
}
