//! Rendering of the retry model in the PRISM language, from templates/model.pm.j2.
//!
//! One template serves every use: the EvoChecker file (`evolve int` bounds), the Storm program with the
//! bounds as undefined constants (defined per evaluation by the worker), a fully instantiated program,
//! and any subset of agents (per-agent composition checks one module alone).

use super::{AgentModel, RetryModel, StepKind};
use crate::error::Result;
use crate::mission::symbols::quoted;
use crate::template::number;
use serde::Serialize;

const MODEL_TEMPLATE: &str = include_str!("../../../../templates/model.pm.j2");
const PROPS_TEMPLATE: &str = include_str!("../../../../templates/model.props.j2");

/// The properties Storm checks, in the order of the values it returns: P[F success], R{cost}[F done].
pub const STORM_PROPERTIES: [&str; 2] = ["P=? [ F \"success\" ]", "R{\"cost\"}=? [ F \"done\" ]"];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialect {
    /// `evolve int` bounds, for EvoChecker.
    EvoChecker,
    /// `const int` bounds: undefined when no values are given, defined otherwise.
    Prism,
}

/// How a stopped agent (at Final or Fail) is written; P and E are the same either way.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum Stopped {
    /// A self-loop command at Final and Fail in every module (ours): in a product of several agents,
    /// every state where some agent has stopped has one (merged) self-loop.
    #[default]
    SelfLoop,
    /// No command for a stopped agent: only a state where every agent has stopped is a deadlock, which
    /// PRISM and Storm close with a self-loop. The transitions the paper reports (3,822,145 for the
    /// Example 3 product, its Table RQ1 row M4) are those of this form.
    Deadlock,
}

#[derive(Serialize)]
struct GeneView {
    name: String,
    max: u32,
    value: Option<u32>,
}

#[derive(Serialize)]
struct StepView {
    action: String,
    label: String,
    kind: &'static str,
    index: usize,
    next: usize,
    cost: String,
    task: String,
    p_name: String,
    probability: String,
    certain: bool,
    x: String,
    bound: String,
}

#[derive(Serialize)]
struct AgentView {
    id: String,
    c: String,
    r#final: usize,
    fail: usize,
    steps: Vec<StepView>,
}

fn agent_view(model: &RetryModel, a: &AgentModel) -> AgentView {
    let symbols = &model.symbols;
    let agent = symbols.agent(&a.agent);
    let c = format!("{agent}_c");
    let steps = a
        .steps
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mut view = StepView {
                action: String::new(),
                label: s.label.clone(),
                kind: "move",
                index: i,
                next: i + 1,
                cost: String::new(),
                task: String::new(),
                p_name: String::new(),
                probability: String::new(),
                certain: false,
                x: String::new(),
                bound: String::new(),
            };
            match &s.kind {
                StepKind::Move { from, to, distance } => {
                    view.action = format!("move({agent}, {}, {})", symbols.location(from), symbols.location(to));
                    view.cost = number(*distance);
                }
                StepKind::Task { task, probability, cost, gene } => {
                    let task = symbols.task(task);
                    view.bound = model.gene_name(*gene);
                    view.action = format!("do_task({agent}, {task}), at most {} attempts", view.bound);
                    view.kind = "task";
                    view.cost = number(*cost);
                    view.task = task.to_string();
                    view.p_name = format!("{agent}_p_{task}");
                    view.probability = number(*probability);
                    view.certain = *probability >= 1.0;
                    view.x = format!("{agent}_x_{task}");
                }
            }
            view
        })
        .collect();
    AgentView { id: agent.to_string(), c, r#final: a.final_state(), fail: a.final_state() + 1, steps }
}

/// Renders the model for the given agents (indices into `model.agents`). `values`, when given, holds
/// one bound per gene of the model and makes the bounds defined constants.
pub fn render(model: &RetryModel, agents: &[usize], dialect: Dialect, values: Option<&[u32]>) -> Result<String> {
    render_with(model, agents, dialect, values, Stopped::SelfLoop)
}

/// [`render`] with stopped agents written as `stopped` says.
pub fn render_with(
    model: &RetryModel,
    agents: &[usize],
    dialect: Dialect,
    values: Option<&[u32]>,
    stopped: Stopped,
) -> Result<String> {
    let views: Vec<AgentView> = agents.iter().map(|&i| agent_view(model, &model.agents[i])).collect();
    let genes: Vec<GeneView> = agents
        .iter()
        .flat_map(|&i| model.agents[i].genes.clone())
        .map(|g| GeneView { name: model.gene_name(g), max: model.genes[g].max_attempts, value: values.map(|v| v[g]) })
        .collect();
    let success: Vec<String> = views.iter().map(|a| format!("{}={}_Final", a.c, a.id)).collect();
    let done: Vec<String> = views.iter().map(|a| format!("{}>={}_Final", a.c, a.id)).collect();
    let bound_note = match dialect {
        Dialect::EvoChecker => {
            "EvoChecker dialect: each `evolve int` bounds the attempts of one task (1..number_of_retries)."
        }
        Dialect::Prism => {
            "PRISM/Storm instantiation: each `const int` bounds the attempts of one task (1..number_of_retries)."
        }
    };
    let renamed: Vec<String> = model.symbols.renamed().iter().map(|(s, id)| format!("{s} = {}", quoted(id))).collect();
    let context = minijinja::context! {
        mission => quoted(&model.mission),
        renamed => renamed,
        bound_note => bound_note,
        dialect => match dialect { Dialect::EvoChecker => "evochecker", Dialect::Prism => "prism" },
        genes => crate::template::value(&genes),
        agents => crate::template::value(&views),
        stopped_loops => stopped == Stopped::SelfLoop,
        success => if success.is_empty() { "true".to_string() } else { success.join(" & ") },
        done => if done.is_empty() { "true".to_string() } else { done.join(" & ") },
    };
    crate::template::render("model.pm.j2", MODEL_TEMPLATE, context)
}

/// The whole model in the EvoChecker dialect (model.pm).
pub fn evochecker_model(model: &RetryModel) -> Result<String> {
    render(model, &all_agents(model), Dialect::EvoChecker, None)
}

/// The EvoChecker properties file (model.props).
pub fn evochecker_properties(mission_probability_of_success: f64) -> Result<String> {
    crate::template::render(
        "model.props.j2",
        PROPS_TEMPLATE,
        minijinja::context! { mission_probability_of_success => number(mission_probability_of_success) },
    )
}

pub fn all_agents(model: &RetryModel) -> Vec<usize> {
    (0..model.agents.len()).collect()
}
