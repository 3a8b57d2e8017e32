//! The long-lived planner worker (scripts/plan.py): unified-planning is imported once, so a solve
//! costs the engine's run, not a Python start (A3's latency). One worker per Planner, started on the
//! first solve; a time-out or a worker that died ends its whole process tree (ENHSP's JVM, SymK's
//! search), and the next solve starts a fresh one.

use super::{Answer, Engine, Solution, parse_reply};
use crate::error::{Error, Result};
use crate::pddl::Pddl;
use crate::python::{self, Driver};
use std::path::Path;
use std::process::Stdio;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt, BufReader, Lines};
use tokio::process::{Child, ChildStdin, ChildStdout};

/// The last bytes of the worker's stderr kept for an error message.
const STDERR_TAIL: usize = 8192;

/// A solve request (scripts/plan.py); the reply is the module's `Reply`.
#[derive(Debug, Clone, Copy, serde::Serialize)]
struct Request<'a> {
    id: u64,
    domain: &'a Path,
    problem: &'a Path,
    engine: Engine,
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
pub struct Planner {
    /// One runtime for every exchange with the worker, built on the first solve.
    runtime: Option<tokio::runtime::Runtime>,
    worker: Option<Worker>,
}

impl Clone for Planner {
    fn clone(&self) -> Planner {
        Planner::default()
    }
}

impl std::fmt::Debug for Planner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Planner").field("worker", &self.worker.as_ref().map(|w| w.child.id())).finish()
    }
}

impl Planner {
    pub fn new() -> Planner {
        Planner::default()
    }

    /// Starts the worker now, so that its Python and unified-planning are loaded before the first
    /// solve needs them (an adaptation session's first A3).
    pub fn start(&mut self) -> Result<()> {
        self.started().map(|_| ())
    }

    /// The runtime of every exchange and the worker, each started on first use.
    fn started(&mut self) -> Result<(&tokio::runtime::Runtime, &mut Worker)> {
        if self.runtime.is_none() {
            let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build().map_err(Error::Runtime)?;
            self.runtime = Some(runtime);
        }
        let runtime = self.runtime.as_ref().expect("built above");
        if self.worker.is_none() {
            // Inside the runtime: the worker's stderr is drained by a task on it.
            self.worker = Some(runtime.block_on(async { Worker::start() })?);
        }
        Ok((runtime, self.worker.as_mut().expect("started above")))
    }

    /// Writes the PDDL into `dir` (domain.pddl, problem.pddl), solves it with `engine` (resolved, not
    /// auto) within `timeout`, and maps the plan back to the mission's ids.
    pub fn solve(&mut self, pddl: &Pddl, dir: &Path, engine: Engine, timeout: Duration) -> Result<Solution> {
        if engine == Engine::Auto {
            return Err(Error::Internal("the planner was asked for \"auto\", not an engine".into()));
        }
        // Absolute: the worker runs in a folder of its own.
        let dir = std::path::absolute(dir).map_err(|e| Error::io(dir, e))?;
        let domain = dir.join("domain.pddl");
        let problem = dir.join("problem.pddl");
        crate::error::write(&domain, &pddl.domain)?;
        crate::error::write(&problem, &pddl.problem)?;
        let request = Request { id: 0, domain: &domain, problem: &problem, engine };
        let start = Instant::now();
        let line = self.started().and_then(|(runtime, worker)| {
            runtime.block_on(async {
                match tokio::time::timeout(timeout, worker.exchange(request)).await {
                    Ok(answer) => answer,
                    Err(_) => {
                        Err(Error::Timeout { what: format!("the planner {engine}"), seconds: timeout.as_secs_f64() })
                    }
                }
            })
        });
        let answer = line.and_then(|line| parse_reply(&line, engine, &pddl.symbols, timeout));
        if let Err(e) = &answer
            && !matches!(e, Error::Unsolvable { .. })
        {
            // Whatever the engine left running goes with the worker's tree.
            self.worker = None;
        }
        let Answer { plan, proven_optimal, seconds, peak_rss_kb } = answer?;
        let wall = start.elapsed().as_secs_f64();
        Ok(Solution {
            plan,
            engine,
            proven_optimal,
            solve_seconds: seconds,
            overhead_seconds: (wall - seconds).max(0.0),
            engine_peak_kb: peak_rss_kb,
        })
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
