//! Storm through stormpy: long-lived worker subprocesses speaking JSON lines (scripts/storm_worker.py).
//!
//! Each worker parses a program once ("load") and then only defines the bound constants, builds and
//! checks ("check"). Queries are spread over the workers and run concurrently on the one runtime
//! (`process::runtime`). A failed or timed-out check is retried once on a fresh worker; a second
//! failure is an error, never a value. A refusal for good (a bad request, a model too large, a missing
//! package) and a check cut short by a signal are not retried.

use crate::client::{Client, Wait};
use crate::python::{self, Driver};
use orchestrate_core::checker::{Checker, Measure, Query, Scope, native};
use orchestrate_core::error::{Error, Result, Setting};
use orchestrate_core::model::prism::{Dialect, STORM_PROPERTIES, Stopped, render_with};
use orchestrate_core::model::{AgentModel, Gene, RetryModel};
use orchestrate_core::progress::Progress;
use serde_json::{Value, json};
use std::collections::{HashMap, HashSet};
use std::time::Duration;

/// A request to the worker (scripts/storm_worker.py), by its "op"; the client adds its id.
#[derive(Debug, serde::Serialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Request<'a> {
    Version,
    /// Parse a program once, with the properties every check of it computes.
    Load {
        key: &'a str,
        program: &'a str,
        properties: &'a [&'a str],
    },
    /// Define the program's undefined constants, build and check.
    Check {
        key: &'a str,
        constants: &'a serde_json::Map<String, Value>,
    },
    /// The full MDP's Pareto curve (the baseline), up to `max_states`.
    Pareto {
        program: &'a str,
        property: &'a str,
        max_states: u64,
        precision: f64,
    },
}

/// A check's reply: the properties' values in order, and the model's size.
#[derive(Debug, serde::Deserialize)]
struct Checked {
    values: Vec<Option<f64>>,
    #[serde(default)]
    states: u64,
    #[serde(default)]
    transitions: u64,
}

#[derive(Debug, serde::Deserialize)]
struct Versions {
    stormpy: String,
    storm: String,
}

/// Why the worker refused a request (its reply's "kind", scripts/storm_worker.py).
#[derive(Debug, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
enum Refusal {
    TooLarge,
    MissingDependency,
    BadRequest,
    Error,
}

struct Worker {
    client: Client,
    /// Program keys already loaded in this worker.
    loaded: HashSet<String>,
}

impl Worker {
    /// A worker whose address space is at most `memory` bytes if given (a memory budget: Storm's
    /// allocation then fails inside the worker instead of the machine running out).
    fn start(memory: Option<u64>) -> Result<Worker> {
        let client = Client::start(Driver::StormWorker, |command| {
            // SAFETY: prctl and setrlimit are async-signal-safe. A worker busy inside Storm reads no
            // EOF on its stdin, so the kernel ends it when the thread that started it (and so
            // orchestrate) goes.
            unsafe {
                command.pre_exec(move || {
                    libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                    if let Some(bytes) = memory {
                        let limit = libc::rlimit { rlim_cur: bytes, rlim_max: bytes };
                        if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
                            return Err(std::io::Error::last_os_error());
                        }
                    }
                    Ok(())
                });
            }
        })?;
        Ok(Worker { client, loaded: HashSet::new() })
    }

    /// Sends one request and waits for its answer, which must say it is ok.
    async fn call(&mut self, request: &Request<'_>, timeout: Duration) -> Result<Value> {
        let wait = Wait { time: timeout, grace: Duration::ZERO, what: "a Storm check" };
        let answer = self.client.call(request, wait).await?;
        if answer["ok"] != json!(true) {
            let message = answer["error"].as_str().unwrap_or("unknown error").to_string();
            return Err(match serde_json::from_value(answer["kind"].clone()).unwrap_or(Refusal::Error) {
                Refusal::MissingDependency => python::missing(message),
                Refusal::TooLarge => Error::TooLarge(message),
                Refusal::BadRequest => Error::CheckerRefused(message),
                Refusal::Error => {
                    crate::process::address_space_limited("Storm", &message).unwrap_or(Error::Checker(message))
                }
            });
        }
        Ok(answer)
    }

    async fn ensure_loaded(&mut self, key: &str, program: &str, timeout: Duration) -> Result<()> {
        if self.loaded.contains(key) {
            return Ok(());
        }
        self.call(&Request::Load { key, program, properties: &STORM_PROPERTIES }, timeout).await?;
        self.loaded.insert(key.to_string());
        Ok(())
    }

    async fn check(&mut self, job: &Job, timeout: Duration) -> Result<Measure> {
        self.ensure_loaded(&job.key, &job.program, timeout).await?;
        let answer = self.call(&Request::Check { key: &job.key, constants: &job.constants }, timeout).await?;
        let checked: Checked =
            serde_json::from_value(answer.clone()).map_err(|e| Error::Checker(format!("reply {answer}: {e}")))?;
        let value = |i: usize| {
            checked.values.get(i).copied().flatten().ok_or_else(|| Error::Checker(format!("no value {i} in {answer}")))
        };
        let measure = Measure {
            probability: value(0)?,
            expected_cost: value(1)?,
            states: checked.states,
            transitions: checked.transitions,
        };
        if !(0.0..=1.0 + 1e-12).contains(&measure.probability) || !measure.expected_cost.is_finite() {
            return Err(Error::Checker(format!("implausible result {answer}")));
        }
        Ok(measure)
    }
}

/// One check to run: which program, and the constants that instantiate it.
struct Job {
    key: String,
    program: std::sync::Arc<String>,
    constants: serde_json::Map<String, Value>,
}

pub struct StormChecker {
    workers: Vec<Option<Worker>>,
    timeout: Duration,
    /// Rendered programs by scope, with the part of the model they were rendered from.
    programs: HashMap<Scope, Program>,
    /// How the programs write a stopped agent.
    stopped: Stopped,
    /// Where a retry is reported.
    progress: Progress,
}

impl StormChecker {
    /// A checker with `workers` worker processes (started lazily) and a timeout per check.
    pub fn new(workers: usize, timeout: Duration) -> Result<StormChecker> {
        Ok(StormChecker {
            workers: (0..workers.max(1)).map(|_| None).collect(),
            timeout,
            programs: HashMap::new(),
            stopped: Stopped::SelfLoop,
            progress: Progress::default(),
        })
    }

    /// The checker that reports its retries to `progress`.
    pub fn with_progress(mut self, progress: Progress) -> StormChecker {
        self.progress = progress;
        self
    }

    /// The checker for programs whose stopped agents are written as `stopped` (the same values; the
    /// transitions of a product differ, see [`Stopped`]).
    pub fn with_stopped(mut self, stopped: Stopped) -> StormChecker {
        self.stopped = stopped;
        self.programs.clear();
        self
    }

    fn job(&mut self, model: &RetryModel, query: &Query) -> Result<Job> {
        let agents = query.scope.agents(model);
        refuse_too_large(model, query)?;
        let genes: Vec<usize> = agents.iter().flat_map(|&i| model.agents[i].genes.clone()).collect();
        // Render once per scope and model: comparing the scope's part of the model (by reference, on
        // this hot path) is far cheaper than rendering it, and a changed model (adaptation) gets a new
        // program and key.
        let same = |p: &Program| {
            p.part.agents.iter().eq(agents.iter().map(|&i| &model.agents[i]))
                && p.part.genes.iter().eq(genes.iter().map(|&g| &model.genes[g]))
        };
        let (key, text) = match self.programs.get(&query.scope).filter(|p| same(p)) {
            Some(p) => (p.key.clone(), p.text.clone()),
            None => {
                let text = std::sync::Arc::new(render_with(model, &agents, Dialect::Prism, None, self.stopped)?);
                let key = format!("{:?}-{:016x}", query.scope, fingerprint(&text));
                let part = ModelPart {
                    agents: agents.iter().map(|&i| model.agents[i].clone()).collect(),
                    genes: genes.iter().map(|&g| model.genes[g].clone()).collect(),
                };
                self.programs.insert(query.scope, Program { part, key: key.clone(), text: text.clone() });
                (key, text)
            }
        };
        let constants = genes.iter().zip(&query.attempts).map(|(&g, &n)| (model.gene_name(g), json!(n))).collect();
        Ok(Job { key, program: text, constants })
    }
}

/// The agents and genes a program was rendered from.
struct ModelPart {
    agents: Vec<AgentModel>,
    genes: Vec<Gene>,
}

struct Program {
    part: ModelPart,
    key: String,
    text: std::sync::Arc<String>,
}

fn fingerprint(text: &str) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    text.hash(&mut h);
    h.finish()
}

/// Storm workers by default: one per core, at most four (more only wait for the search).
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get().min(4))
}

/// The most states a model sent to Storm may have: its explicit build holds every state and
/// transition in memory (a failed-attempts counter per task makes an agent's chain grow with the
/// product of its bounds).
pub const MAX_STATES: u64 = 10_000_000;

/// Refuses, before Storm builds it, a model larger than [`MAX_STATES`], from its analytic size.
fn refuse_too_large(model: &RetryModel, query: &Query) -> Result<()> {
    let (states, _) = native::query_size(model, query);
    if states <= MAX_STATES as u128 {
        return Ok(());
    }
    let what = match query.scope {
        Scope::Agent(i) => format!("agent {}'s chain", model.agents[i].agent),
        Scope::Mission => "the mission's product".to_string(),
    };
    let states = if states >= u64::MAX as u128 { format!("at least {}", u64::MAX) } else { states.to_string() };
    Err(Error::setting(
        Setting::Checker,
        Some("storm"),
        format!(
            "{what} has {states} states at bounds {:?}, above the limit of {MAX_STATES} states Storm is asked to \
             build (or give smaller number_of_retries)",
            query.attempts
        ),
    )
    .instead("native (closed form)"))
}

/// Runs one worker's share of jobs; on a failure, restarts the worker and retries that job once.
async fn run_share(
    slot: &mut Option<Worker>,
    jobs: Vec<(usize, Job)>,
    timeout: Duration,
    progress: &Progress,
) -> Result<Vec<(usize, Measure)>> {
    let mut out = Vec::with_capacity(jobs.len());
    for (i, job) in jobs {
        let mut tries = 0;
        loop {
            if slot.is_none() {
                *slot = Some(Worker::start(None)?);
            }
            let worker = slot.as_mut().expect("worker started");
            match worker.check(&job, timeout).await {
                Ok(m) => {
                    out.push((i, m));
                    break;
                }
                Err(e @ (Error::Environment { .. } | Error::TooLarge(_) | Error::CheckerRefused(_))) => return Err(e),
                Err(e) => {
                    // A fresh worker for the retry; the old one's tree ends off the runtime's threads.
                    if let Some(old) = slot.take() {
                        crate::process::drop_blocking(old).await;
                    }
                    tries += 1;
                    if tries > 1 || crate::process::stopping() {
                        return Err(e);
                    }
                    progress.warn(format!("Storm check failed ({e}); retrying on a fresh worker"));
                }
            }
        }
    }
    Ok(out)
}

impl Checker for StormChecker {
    fn name(&self) -> &'static str {
        "storm"
    }

    fn check(&mut self, model: &RetryModel, queries: &[Query]) -> Result<Vec<Measure>> {
        let n = self.workers.len();
        let mut shares: Vec<Vec<(usize, Job)>> = (0..n).map(|_| Vec::new()).collect();
        for (i, q) in queries.iter().enumerate() {
            let job = self.job(model, q)?;
            shares[i % n].push((i, job));
        }
        let (timeout, progress) = (self.timeout, &self.progress);
        let workers = &mut self.workers;
        let results = crate::process::runtime()?.block_on(async {
            let tasks = workers.iter_mut().zip(shares).map(|(slot, jobs)| run_share(slot, jobs, timeout, progress));
            futures::future::join_all(tasks).await
        });
        let mut measures = vec![None; queries.len()];
        for share in results {
            for (i, m) in share? {
                measures[i] = Some(m);
            }
        }
        Ok(measures.into_iter().map(|m| m.expect("every query answered")).collect())
    }

    fn versions(&mut self) -> Result<std::collections::BTreeMap<String, String>> {
        let timeout = self.timeout;
        let slot = &mut self.workers[0];
        crate::process::runtime()?.block_on(async {
            if slot.is_none() {
                *slot = Some(Worker::start(None)?);
            }
            let answer = slot.as_mut().expect("worker started").call(&Request::Version, timeout).await?;
            let v: Versions =
                serde_json::from_value(answer.clone()).map_err(|e| Error::Checker(format!("reply {answer}: {e}")))?;
            Ok([("stormpy".to_string(), v.stormpy), ("storm".to_string(), v.storm)].into())
        })
    }
}

/// Starts a fresh worker, sends it one request and returns the answer, then kills the worker: for
/// one-off jobs (the full-MDP baseline) whose timeout, worker start included, must stop Storm itself,
/// within `memory` bytes of address space if given.
pub fn call_once(request: &Request<'_>, timeout: Duration, memory: Option<u64>, progress: &Progress) -> Result<Value> {
    python::block_on(async {
        let mut worker = Worker::start(memory)?;
        let answer = crate::process::with_heartbeat(worker.call(request, timeout), progress, "Storm").await;
        worker.client.kill().await;
        crate::process::drop_blocking(worker).await;
        answer
    })
}
