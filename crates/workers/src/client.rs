//! The one client of the Python drivers that serve JSON lines (scripts/plan.py, scripts/storm_worker.py):
//! each request is a JSON object to which the client adds a fresh `id`, each reply one line that
//! must echo it. A reply waits for the request's time and a grace; the worker's stderr is drained all
//! along (a full pipe would stop it) and its tail kept for the error of a worker that died.

use crate::process::Tree;
use crate::python::{self, Driver};
use orchestrate_core::error::{Error, Result};
use serde_json::{Value, json};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::io::{AsyncBufReadExt, AsyncReadExt, AsyncWriteExt, BufReader, Lines};
use tokio::process::{Child, ChildStdin, ChildStdout};

/// The last bytes of a worker's stderr kept for an error message.
const STDERR_TAIL: usize = 8192;

/// How long a request may take: its own `time`, then a `grace` for the worker to answer past it (an
/// engine stops at its limit, then writes its plan and exits); `what` names it in a time-out.
#[derive(Debug, Clone)]
pub struct Wait<'a> {
    pub time: Duration,
    pub grace: Duration,
    pub what: &'a str,
}

/// A driver started as a JSON-lines worker, in a process tree of its own (dropping the client ends
/// the tree).
pub struct Client {
    driver: Driver,
    child: Child,
    _tree: Tree,
    stdin: ChildStdin,
    stdout: Lines<BufReader<ChildStdout>>,
    stderr: Arc<Mutex<String>>,
    next_id: u64,
}

impl Client {
    /// Starts `driver` under the project's interpreter; `setup` adds what one worker needs beyond
    /// that (the Storm worker's death signal and memory limit). Called inside the runtime: the stderr
    /// drain is a task on it.
    pub fn start(driver: Driver, setup: impl FnOnce(&mut tokio::process::Command)) -> Result<Client> {
        let interpreter = python::interpreter();
        let script = python::driver(driver)?;
        let tree = Tree::new();
        let mut command = tree.command(&interpreter);
        command.arg(&script).stdin(std::process::Stdio::piped()).stdout(std::process::Stdio::piped());
        command.stderr(std::process::Stdio::piped());
        setup(&mut command);
        let mut child = command.spawn().map_err(|e| match e.kind() {
            // No such interpreter, or not one that may run: the environment's fault.
            std::io::ErrorKind::NotFound | std::io::ErrorKind::PermissionDenied => {
                python::missing(format!("cannot start {}: {e}", interpreter.display()))
            }
            // Out of processes, descriptors or memory: this machine's limits, named as they are, and
            // blamed on the tool whose worker it is.
            _ => driver.error(format!("cannot start the worker {}: {e}", interpreter.display())),
        })?;
        let stdin = child.stdin.take().expect("piped stdin");
        let stdout = BufReader::new(child.stdout.take().expect("piped stdout")).lines();
        let stderr = Arc::new(Mutex::new(String::new()));
        let mut pipe = child.stderr.take().expect("piped stderr");
        let tail = stderr.clone();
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
        Ok(Client { driver, child, _tree: tree, stdin, stdout, stderr, next_id: 0 })
    }

    /// The worker's process id, while it runs.
    pub fn id(&self) -> Option<u32> {
        self.child.id()
    }

    /// Sends `request` (a JSON object) with a fresh id and returns the reply that echoes it, within
    /// the wait. A worker that exits, answers what is not JSON or answers another request is an error
    /// of its tool; a reply past the wait is a time-out. Either way the caller should not reuse it.
    pub async fn call(&mut self, request: &impl serde::Serialize, wait: Wait<'_>) -> Result<Value> {
        self.next_id += 1;
        let id = self.next_id;
        let mut request = serde_json::to_value(request)?;
        let Some(fields) = request.as_object_mut() else {
            return Err(Error::Internal(format!("a worker request must be an object, not {request}")));
        };
        fields.insert("id".into(), json!(id));
        let line = format!("{request}\n");
        let exchange = async {
            let sent = async {
                self.stdin.write_all(line.as_bytes()).await?;
                self.stdin.flush().await
            };
            if sent.await.is_err() {
                return Err(self.died().await);
            }
            match self.stdout.next_line().await {
                Ok(Some(reply)) => Ok(reply),
                Ok(None) | Err(_) => Err(self.died().await),
            }
        };
        let reply = match tokio::time::timeout(wait.time + wait.grace, exchange).await {
            Ok(reply) => reply?,
            Err(_) => return Err(Error::Timeout { what: wait.what.to_string(), seconds: wait.time.as_secs_f64() }),
        };
        let reply: Value = serde_json::from_str(reply.trim())
            .map_err(|e| self.driver.error(format!("unreadable worker reply ({e}): {}", reply.trim())))?;
        if reply["id"] != json!(id) {
            return Err(self.driver.error(format!("the worker answered request {} for {id}", reply["id"])));
        }
        Ok(reply)
    }

    /// The error for a worker that exited without its reply, with what it said last.
    async fn died(&mut self) -> Error {
        let status = match tokio::time::timeout(Duration::from_secs(2), self.child.wait()).await {
            Ok(Ok(status)) => status,
            _ => return self.driver.error("the worker stopped answering".into()),
        };
        // Let the stderr drain catch up with what the worker said last.
        tokio::time::sleep(Duration::from_millis(50)).await;
        let stderr = self.stderr.lock().unwrap_or_else(|e| e.into_inner()).clone();
        python::failed(self.driver, &python::interpreter(), status, &stderr)
    }

    /// Ends the worker now (its tree goes when the client is dropped).
    pub async fn kill(&mut self) {
        let _ = self.child.kill().await;
    }
}
