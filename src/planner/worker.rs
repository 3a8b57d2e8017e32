//! The long-lived planner worker (scripts/plan.py): unified-planning is imported once, so a solve
//! costs the engine's run, not a Python start (A3's latency). One worker per PlannerWorker, started on the
//! first solve; a time-out or a worker that died ends its whole process tree (ENHSP's JVM, SymK's
//! search), and the next solve starts a fresh one.

use super::routing::RoutingProblem;
use super::{Answer, Engine, Routed, Solution, Solver, parse_reply};
use crate::error::{Error, Result};
use crate::pddl::Pddl;
use crate::python::{self, Driver};
use crate::spec::Mission;
use std::process::Stdio;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt, BufReader, Lines};
use tokio::process::{Child, ChildStdin, ChildStdout};

/// How long loading an engine's packages (unified-planning and its engine, or OR-Tools) may take.
const WARM_UP: Duration = Duration::from_secs(60);

/// The last bytes of the worker's stderr kept for an error message.
const STDERR_TAIL: usize = 8192;

/// A solve request (scripts/plan.py); the reply is the module's `Reply`.
#[derive(Debug, Clone, Copy, serde::Serialize)]
struct Request<'a> {
    id: u64,
    engine: Engine,
    /// The seconds the engine may take; it stops itself then, and the worker lives on.
    timeout: f64,
    #[serde(flatten)]
    problem: Problem<'a>,
}

#[derive(Debug, Clone, Copy, serde::Serialize)]
#[serde(untagged)]
enum Problem<'a> {
    Pddl {
        domain: &'a str,
        problem: &'a str,
    },
    Routing {
        routing: &'a super::routing::Request,
    },
    /// Load the engine's packages now.
    Warm {
        warm: bool,
    },
}

/// How long past its own time limit an engine may take to answer before the worker is killed: its
/// search stops at the limit, then it writes its plan and exits (a JVM's exit, SymK's plan file).
fn grace(timeout: Duration) -> Duration {
    Duration::from_secs(3).max(timeout / 10)
}

struct Worker {
    child: Child,
    /// Ends the worker's process tree when the worker goes.
    _tree: crate::process::Tree,
    stdin: ChildStdin,
    stdout: Lines<BufReader<ChildStdout>>,
    stderr: Arc<Mutex<String>>,
    next_id: u64,
}

/// Solves planning problems in one worker process, kept between solves. A clone starts its own.
#[derive(Default)]
pub struct PlannerWorker {
    worker: Option<Worker>,
    /// Where a long solve says that it goes on.
    progress: crate::progress::Progress,
    /// The engines' logs since the last `take_log`.
    log: String,
}

impl Clone for PlannerWorker {
    fn clone(&self) -> PlannerWorker {
        PlannerWorker::default()
    }
}

impl std::fmt::Debug for PlannerWorker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlannerWorker").field("worker", &self.worker.as_ref().map(|w| w.child.id())).finish()
    }
}

impl PlannerWorker {
    pub fn new() -> PlannerWorker {
        PlannerWorker::default()
    }

    /// The worker whose long solves report to `progress`.
    pub fn with_progress(progress: crate::progress::Progress) -> PlannerWorker {
        PlannerWorker { progress, ..PlannerWorker::default() }
    }

    /// Starts the worker now and loads `engine`'s packages (unified-planning, or OR-Tools), so that the
    /// first solve pays neither (an adaptation session's first A3).
    pub fn start(&mut self, engine: Engine) -> Result<()> {
        let line = self.exchange(engine, Problem::Warm { warm: true }, WARM_UP)?;
        let (answer, log) = parse_reply(&line, engine, WARM_UP, |reply| match reply {
            super::Reply::Ready => Ok(Answer { found: (), proven_optimal: false, seconds: 0.0, peak_rss_kb: 0 }),
            _ => Err(Error::Planner(format!("{engine} answered a warm-up with a solve"))),
        });
        // As after a solve: a worker that erred is not kept.
        self.answered(engine, log, &answer);
        answer.map(|_| ())
    }

    /// The runtime of every exchange and the worker, started on first use.
    fn started(&mut self) -> Result<(&'static tokio::runtime::Runtime, &mut Worker)> {
        let runtime = crate::process::runtime()?;
        if self.worker.is_none() {
            // Inside the runtime: the worker's stderr is drained by a task on it.
            self.worker = Some(runtime.block_on(async { Worker::start() })?);
        }
        Ok((runtime, self.worker.as_mut().expect("started above")))
    }

    /// One PDDL solve (the `Solver` seam, without importing it).
    pub fn solve(&mut self, pddl: &Pddl, engine: Engine, timeout: Duration) -> Result<Solution> {
        self.solve_pddl(pddl, engine, timeout)
    }

    /// One exchange: the request with the time left, the reply line within it and a grace; a reply
    /// lost or late ends the worker (and whatever the engine left running with its tree).
    fn exchange(&mut self, engine: Engine, problem: Problem<'_>, timeout: Duration) -> Result<String> {
        let request = Request { id: 0, engine, timeout: timeout.as_secs_f64(), problem };
        let progress = self.progress.clone();
        let what = format!("the planner {engine}");
        let line = self.started().and_then(|(runtime, worker)| {
            runtime.block_on(async {
                let answer = crate::process::with_heartbeat(worker.exchange(request), &progress, &what);
                match tokio::time::timeout(timeout + grace(timeout), answer).await {
                    Ok(answer) => answer,
                    Err(_) => Err(Error::Timeout { what: what.clone(), seconds: timeout.as_secs_f64() }),
                }
            })
        });
        if line.is_err() {
            self.worker = None;
        }
        line
    }

    /// Keeps a reply's log for `take_log`, and ends the worker after an engine error or a memory-out
    /// (a clean process for the next solve); an answer (solved, unsolvable, timeout) keeps it.
    fn answered<T>(&mut self, engine: Engine, log: String, answer: &Result<T>) {
        if !log.is_empty() {
            self.log.push_str(&format!("== {engine}\n{}\n", log.trim_end()));
        }
        if let Err(e) = answer
            && !matches!(e, Error::Unsolvable { .. } | Error::Timeout { .. })
        {
            self.worker = None;
        }
    }
}

impl Solver for PlannerWorker {
    fn solve_pddl(&mut self, pddl: &Pddl, engine: Engine, timeout: Duration) -> Result<Solution> {
        if engine == Engine::Auto || engine == Engine::Cpsat {
            return Err(Error::Internal(format!("the PDDL planner was asked for \"{engine}\"")));
        }
        let start = Instant::now();
        let line = self.exchange(engine, Problem::Pddl { domain: &pddl.domain, problem: &pddl.problem }, timeout)?;
        let (answer, log) = parse_reply(&line, engine, timeout, |reply| reply.into_plan(engine, &pddl.symbols));
        self.answered(engine, log, &answer);
        let Answer { found: plan, proven_optimal, seconds, peak_rss_kb } = answer?;
        Ok(Solution {
            plan,
            engine,
            proven_optimal,
            solve_seconds: seconds,
            overhead_seconds: (start.elapsed().as_secs_f64() - seconds).max(0.0),
            engine_peak_kb: peak_rss_kb,
        })
    }

    fn solve_routing(&mut self, problem: &RoutingProblem, mission: &Mission, timeout: Duration) -> Result<Routed> {
        let start = Instant::now();
        let request = Problem::Routing { routing: &problem.request };
        let line = self.exchange(Engine::Cpsat, request, timeout)?;
        let (answer, log) = parse_reply(&line, Engine::Cpsat, timeout, |reply| reply.into_routes(problem, mission));
        self.answered(Engine::Cpsat, log, &answer);
        let Answer { found: routes, seconds, peak_rss_kb, .. } = answer?;
        Ok(Routed {
            routes,
            solve_seconds: seconds,
            overhead_seconds: (start.elapsed().as_secs_f64() - seconds).max(0.0),
            engine_peak_kb: peak_rss_kb,
        })
    }

    fn take_log(&mut self) -> String {
        std::mem::take(&mut self.log)
    }
}

impl Worker {
    fn start() -> Result<Worker> {
        // The worker ends its tree (ENHSP's JVM) when its stdin closes: when orchestrate dies.
        let python::Spawned { mut child, tree, stdin, stdout } = python::spawn(Driver::Plan, Stdio::piped(), |_| {})?;
        let stderr = Arc::new(Mutex::new(String::new()));
        let mut pipe = child.stderr.take().expect("piped stderr");
        let tail = stderr.clone();
        // Drained all along (a full pipe would stop the engine), keeping the tail for errors.
        tokio::spawn(async move {
            let mut buffer = [0u8; 4096];
            while let Ok(n @ 1..) = pipe.read(&mut buffer).await {
                let mut tail = tail.lock().unwrap_or_else(|e| e.into_inner());
                tail.push_str(&String::from_utf8_lossy(&buffer[..n]));
                if tail.len() > STDERR_TAIL {
                    let cut = tail.len() - STDERR_TAIL;
                    let cut = (cut..tail.len()).find(|&i| tail.is_char_boundary(i)).unwrap_or(cut);
                    tail.drain(..cut);
                }
            }
        });
        Ok(Worker { child, _tree: tree, stdin, stdout, stderr, next_id: 0 })
    }

    /// Sends one request and returns its reply line.
    async fn exchange(&mut self, request: Request<'_>) -> Result<String> {
        self.next_id += 1;
        let line = serde_json::to_string(&Request { id: self.next_id, ..request })?;
        let sent = async {
            self.stdin.write_all(format!("{line}\n").as_bytes()).await?;
            self.stdin.flush().await
        };
        match sent.await {
            Ok(()) => {}
            Err(_) => return Err(self.died().await),
        }
        match self.stdout.next_line().await {
            Ok(Some(line)) => Ok(line),
            Ok(None) | Err(_) => Err(self.died().await),
        }
    }

    /// The error for a worker that exited without its reply.
    async fn died(&mut self) -> Error {
        let status = match tokio::time::timeout(Duration::from_secs(2), self.child.wait()).await {
            Ok(Ok(status)) => status,
            _ => return Error::Planner("the planner worker stopped answering".into()),
        };
        // Let the stderr drain catch up with what the worker said last.
        tokio::time::sleep(Duration::from_millis(50)).await;
        let stderr = self.stderr.lock().unwrap_or_else(|e| e.into_inner()).clone();
        python::failed(&python::interpreter(), status, &stderr)
    }
}
