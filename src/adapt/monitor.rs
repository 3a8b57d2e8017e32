//! The session `orchestrate adapt` runs around Algorithm 1: events in (a file, or JSON lines as they
//! arrive), decisions out, adaptation.json saved after every decision, and the session's exit status.
//!
//! Exit status: a refused event is the user's input error (2). The file mode stops at it (the events
//! after it were written for the state it would have made); the live mode reports it on stderr and
//! reads on, then ends with 2. A stage failure behind a decision (its `error`) stops neither mode; the
//! session then ends with the first failure's own code (4 timeout, 6 planner or checker, ...). A
//! refused event takes precedence over a failure. "no plan" with a `reason` is an answer: status 0.

use super::{AdaptConfig, Adaptation, AdaptationLog, Event};
use crate::error::{Error, Result};
use crate::session::Session;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

pub struct Monitor {
    adaptation: Adaptation,
    /// One session a run folder at a time.
    _lock: Option<crate::output::FolderLock>,
    /// adaptation.json, grown a decision at a time.
    file: crate::record::LogFile,
    /// The first stage failure behind a decision.
    failure: Option<Error>,
}

impl Monitor {
    /// A session on a run folder (see [`Monitor::new`]).
    pub fn open(run_dir: &Path, config: AdaptConfig) -> Result<Monitor> {
        crate::output::check_ours(run_dir, "adapt writes adaptation.json")?;
        let lock = crate::output::FolderLock::take(run_dir, ".orchestrate-adapt.lock", "another adapt session")?;
        let mut monitor = Monitor::new(Adaptation::open(run_dir, config)?, run_dir.join("adaptation.json"))?;
        monitor._lock = Some(lock);
        Ok(monitor)
    }

    /// A session that saves its log to `path`, starting with an empty log there: a kill before the
    /// first decision must not leave an earlier session's log looking like this one's.
    pub fn new(adaptation: Adaptation, path: PathBuf) -> Result<Monitor> {
        let file = adaptation.log().create_file(&path)?;
        Ok(Monitor { adaptation, _lock: None, file, failure: None })
    }

    pub fn log(&self) -> &AdaptationLog {
        self.adaptation.log()
    }

    /// File mode: the change sets in order; the first refused one ends the session with its error.
    pub fn replay(&mut self, sets: Vec<Result<Vec<Event>>>, session: &mut Session) -> Result<()> {
        for set in sets {
            let (_, failure) = self.adaptation.apply_set(&set?, session)?;
            self.save_decision(failure)?;
        }
        self.failure.take().map_or(Ok(()), Err)
    }

    /// Live mode: one event per line of `input`, each decision written to `output` as a JSON line once
    /// it is saved; a refused line is reported on `errors`, changes nothing, and the loop reads on.
    pub fn follow(
        &mut self,
        mut input: impl BufRead,
        mut output: impl Write,
        mut errors: impl Write,
        session: &mut Session,
    ) -> Result<()> {
        // Events come when they come: the planner worker loads while the first ones are awaited, so
        // that an A3 costs its solve.
        if let Some(engine) = self.adaptation.replan_engine() {
            session.start_planner(engine)?;
        }
        let (mut refused, mut first_refused) = (0, None);
        let mut first = true;
        while let Some(line) = next_line(&mut input, MAX_LINE)? {
            let line = match line {
                Ok(text) if first => text.strip_prefix('\u{feff}').map(str::to_string).unwrap_or(text),
                Ok(text) => text,
                Err(why) => {
                    let e = Error::invalid(format!("events[{}]", self.adaptation.received), why);
                    self.adaptation.received += 1;
                    let _ = writeln!(errors, "error: {e}");
                    refused += 1;
                    first_refused.get_or_insert(e);
                    continue;
                }
            };
            first = false;
            match self.adaptation.apply_line(&line, session) {
                Ok(None) => {}
                Ok(Some((decision, failure))) => {
                    // Saved before it is printed: whoever has read a decision finds it in the file.
                    self.save_decision(failure)?;
                    let text = serde_json::to_string(&decision)?;
                    writeln!(output, "{text}").and_then(|_| output.flush()).map_err(|e| Error::io("stdout", e))?;
                }
                Err(e) => {
                    // A closed stderr loses the message, not the session.
                    let _ = writeln!(errors, "error: {e}");
                    refused += 1;
                    first_refused.get_or_insert(e);
                }
            }
        }
        if let Some(first) = first_refused {
            let received = self.adaptation.received;
            return Err(Error::setting(
                crate::error::Setting::Events,
                Some("-"),
                format!("{refused} of {received} events refused (first: {first}); the others were applied"),
            ));
        }
        self.failure.take().map_or(Ok(()), Err)
    }

    /// Saves the log with its new decision, remembering the first failure for the exit status.
    fn save_decision(&mut self, failure: Option<Error>) -> Result<()> {
        if self.failure.is_none() {
            self.failure = failure;
        }
        self.file.append(self.adaptation.log())
    }
}

/// The longest line the live mode reads: an event set of this size is already far past any mission.
pub const MAX_LINE: usize = 1 << 20;

/// The next line of `input` without its end, None at the end of the stream; a line that is longer than
/// `limit` bytes (skipped to its end) or not UTF-8 is the reason it is refused.
fn next_line(input: &mut impl BufRead, limit: usize) -> Result<Option<std::result::Result<String, String>>> {
    let mut bytes = Vec::new();
    let read = std::io::Read::take(&mut *input, limit as u64 + 1)
        .read_until(b'\n', &mut bytes)
        .map_err(|e| Error::io("stdin", e))?;
    if read == 0 {
        return Ok(None);
    }
    if bytes.last() != Some(&b'\n') && bytes.len() > limit {
        // Skip the rest of the line, a bounded piece at a time.
        let mut rest = Vec::new();
        loop {
            rest.clear();
            let n = std::io::Read::take(&mut *input, 1 << 16)
                .read_until(b'\n', &mut rest)
                .map_err(|e| Error::io("stdin", e))?;
            if n == 0 || rest.last() == Some(&b'\n') {
                break;
            }
        }
        return Ok(Some(Err(format!("the line is longer than {limit} bytes"))));
    }
    while matches!(bytes.last(), Some(b'\n' | b'\r')) {
        bytes.pop();
    }
    Ok(Some(String::from_utf8(bytes).map_err(|e| {
        format!(
            "the line is not UTF-8 text (byte 0x{:02X} at offset {})",
            e.as_bytes()[e.utf8_error().valid_up_to()],
            e.utf8_error().valid_up_to()
        )
    })))
}
