//! S2: solve the PDDL with a named unified-planning engine (ENHSP) in a Python subprocess.

use crate::error::{Error, Result};
use crate::pddl::Pddl;
use crate::plan::{Action, Plan, Step};
use crate::python::{self, Driver};
use crate::spec::symbols::{Kind, Symbols};
use serde::Deserialize;
use std::path::Path;
use std::time::Duration;

/// What S2 plans for.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PlannerMode {
    /// Least travel among the plans whose best P reaches p_succ (a risk budget in the PDDL).
    #[default]
    Psucc,
    /// The paper's cost-only domain: least travel, p_succ left to S4.
    Paper,
}

/// Engines the driver may be asked for, pinned by name (never discovered by problem kind).
pub const ENGINES: [&str; 2] = ["enhsp-opt", "enhsp"];

#[derive(Debug, Deserialize)]
struct DriverAnswer {
    status: String,
    #[serde(default)]
    engine: String,
    #[serde(default)]
    reason: String,
    #[serde(default)]
    actions: Vec<DriverAction>,
}

#[derive(Debug, Deserialize)]
struct DriverAction {
    name: String,
    parameters: Vec<String>,
}

/// Writes the PDDL into `dir`, runs the engine with a timeout and parses its plan.
pub fn solve(pddl: &Pddl, dir: &Path, engine: &str, timeout: Duration) -> Result<Plan> {
    if !ENGINES.contains(&engine) {
        return Err(Error::invalid(
            "--planner",
            format!("unknown engine \"{engine}\" (known: {})", ENGINES.join(", ")),
        ));
    }
    let domain = dir.join("domain.pddl");
    let problem = dir.join("problem.pddl");
    crate::error::write(&domain, &pddl.domain)?;
    crate::error::write(&problem, &pddl.problem)?;
    let output = run_driver(&domain, &problem, engine, timeout)?;
    parse_answer(&output, engine, &pddl.symbols)
}

fn run_driver(domain: &Path, problem: &Path, engine: &str, timeout: Duration) -> Result<String> {
    let python = python::interpreter();
    let script = python::driver(Driver::Plan)?;
    let tree = crate::process::Tree::new();
    python::block_on(async {
        let mut child = tree
            .command(&python)
            .arg(&script)
            .arg("--domain")
            .arg(domain)
            .arg("--problem")
            .arg(problem)
            .arg("--engine")
            .arg(engine)
            // The driver ends its tree (ENHSP's JVM) when this pipe closes: when orchestrate dies.
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .map_err(|e| python::missing(format!("cannot start {}: {e}", python.display())))?;
        let _alive = child.stdin.take();
        let output = tokio::time::timeout(timeout, child.wait_with_output())
            .await
            .map_err(|_| Error::Timeout { what: format!("the planner {engine}"), seconds: timeout.as_secs_f64() })?
            .map_err(|e| Error::Planner(format!("waiting for the planner: {e}")))?;
        let stdout = String::from_utf8_lossy(&output.stdout).to_string();
        if !output.status.success() && stdout.trim().is_empty() {
            let stderr = String::from_utf8_lossy(&output.stderr);
            return Err(python::failed(&python, output.status, &stderr));
        }
        Ok(stdout)
    })
    // Dropping the tree ends whatever the driver left running: ENHSP's JVM after a timeout or error.
}

/// Turns the driver's JSON into a Plan of the mission's ids (the planner speaks in `symbols`); an
/// unsolvable problem, a missing package or a driver error each become their own error.
pub fn parse_answer(stdout: &str, engine: &str, symbols: &Symbols) -> Result<Plan> {
    let answer: DriverAnswer = serde_json::from_str(stdout.trim())
        .map_err(|e| Error::Planner(format!("unreadable driver output ({e}): {}", stdout.trim())))?;
    match answer.status.as_str() {
        "solved" => {}
        "unsolvable" => return Err(Error::Unsolvable { reason: answer.reason }),
        "missing_dependency" => return Err(python::missing(answer.reason)),
        _ => return Err(Error::Planner(answer.reason)),
    }
    let actions = answer
        .actions
        .iter()
        .enumerate()
        .map(|(index, a)| parse_action(index, a, symbols))
        .collect::<Result<Vec<_>>>()?;
    let planner = if answer.engine.is_empty() { engine.to_string() } else { answer.engine };
    Ok(Plan { planner, actions })
}

fn parse_action(index: usize, a: &DriverAction, symbols: &Symbols) -> Result<Action> {
    let p = &a.parameters;
    let bad = || Error::Planner(format!("unexpected action {}({})", a.name, p.join(", ")));
    let id = |kind: Kind, i: usize| symbols.id(kind, &p[i]).map(str::to_string).ok_or_else(bad);
    let step = match (a.name.to_ascii_lowercase().as_str(), p.len()) {
        ("move" | "move_from_shared", 3) => Step::Move { from: id(Kind::Location, 1)?, to: id(Kind::Location, 2)? },
        ("do_task", 3) => Step::Do { task: id(Kind::Task, 1)?, location: id(Kind::Location, 2)? },
        _ => return Err(bad()),
    };
    Ok(Action { index, agent: id(Kind::Agent, 0)?, step })
}

#[cfg(test)]
mod tests;
