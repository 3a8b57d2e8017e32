//! The session `orchestrate adapt` runs around Algorithm 1: events in (a file, or JSON lines as they
//! arrive), decisions out, adaptation.json saved after every decision, and the session's exit status.
//!
//! Exit status: a refused event is the user's input error (2). The file mode stops at it (the events
//! after it were written for the state it would have made); the live mode reports it on stderr and
//! reads on, then ends with 2. A stage failure behind a decision (its `error`) stops neither mode; the
//! session then ends with the first failure's own code (4 timeout, 6 planner or checker, ...). A
//! refused event takes precedence over a failure. "no plan" with a `reason` is an answer: status 0.

use crate::adapt::{AdaptConfig, Adaptation, AdaptationLog, Applied, Event};
use crate::adaptation_log::LogFile;
use crate::engines::Engines;
use crate::error::{Error, Result};
use crate::run_folder::{Reading, RunFolder};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

pub struct Monitor {
    adaptation: Adaptation,
    /// The run folder, where A3's folders go.
    run_dir: PathBuf,
    /// One session a run folder at a time.
    _lock: Option<crate::output::FolderLock>,
    /// adaptation.json, grown a decision at a time.
    file: LogFile,
    /// The first stage failure behind a decision.
    failure: Option<Error>,
}

/// The knowledge a run folder holds (its spec, plan and front, read with the rest of its records by
/// [`RunFolder`] before anything is written), for `config`.
pub fn knowledge(run_dir: &Path, config: AdaptConfig) -> Result<Adaptation> {
    knowledge_of(RunFolder::read(run_dir, Reading::Run)?, config)
}

fn knowledge_of(folder: RunFolder, config: AdaptConfig) -> Result<Adaptation> {
    let RunFolder { dir, run, record, .. } = folder;
    let mut mission = run.mission;
    // A3 plans for what the run's S2 planned for, where `run --objective` chose other than the spec
    // (synthesize's run.json has no S2).
    let planned = record.stages.get(&crate::stages::Stage::S2).and_then(|s| s.planner.as_ref()).map(|p| p.objective);
    if config.planner.objective.is_none()
        && let Some(objective) = planned
    {
        mission.requirements.objective = objective;
    }
    Adaptation::of_run(mission, run.plan, run.report, config, &dir.display().to_string())
}

impl Monitor {
    /// A session on a run folder (see [`Monitor::new`]), which keeps each A3's files in a folder of
    /// it (`a3-t<time>`).
    pub fn open(run_dir: &Path, config: AdaptConfig) -> Result<Monitor> {
        crate::output::check_ours(run_dir, "adapt writes adaptation.json")?;
        let lock = crate::output::FolderLock::take(run_dir, crate::output::ADAPT_LOCK, "another adapt session")?;
        let config = AdaptConfig { keep_replans: true, ..config };
        let folder = RunFolder::read(run_dir, Reading::Run)?;
        // What the session writes last (the report) is checked before its first write too.
        crate::report::html::check_targets(run_dir, &folder.inputs)?;
        let mut monitor = Monitor::new(knowledge_of(folder, config)?, run_dir.join("adaptation.json"))?;
        monitor._lock = Some(lock);
        Ok(monitor)
    }

    /// A session that saves its log to `path`, starting with an empty log there: a kill before the
    /// first decision must not leave an earlier session's log looking like this one's. A3's folders,
    /// where the configuration keeps them, go beside it.
    pub fn new(adaptation: Adaptation, path: PathBuf) -> Result<Monitor> {
        let file = crate::adaptation_log::create(adaptation.log(), &path)?;
        let run_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(Monitor { adaptation, run_dir, _lock: None, file, failure: None })
    }

    pub fn log(&self) -> &AdaptationLog {
        self.adaptation.log()
    }

    /// The engine an A3 would plan with, if A3 may run: the one to load while events are awaited.
    pub fn replan_engine(&self) -> Option<crate::planner::Engine> {
        self.adaptation.replan_engine()
    }

    /// File mode: the change sets in order; the first refused one ends the session with its error.
    pub fn replay(&mut self, sets: Vec<Result<Vec<Event>>>, engines: &mut dyn Engines) -> Result<()> {
        for set in sets {
            let applied = self.adaptation.apply_set(&set?, engines)?;
            self.save_decision(applied)?;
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
        engines: &mut dyn Engines,
    ) -> Result<()> {
        // Refused events, counted as the events their lines held (a line's array is one set).
        let (mut refused, mut first_refused) = (0, None);
        let mut first = true;
        while let Some(line) = next_line(&mut input, MAX_LINE)? {
            let before = self.adaptation.received();
            let line = match line {
                Ok(text) if first => text.strip_prefix('\u{feff}').map(str::to_string).unwrap_or(text),
                Ok(text) => text,
                Err(why) => {
                    let e = Error::invalid(format!("events[{}]", self.adaptation.count_unreadable()), why);
                    let _ = writeln!(errors, "error: {e}");
                    refused += 1;
                    first_refused.get_or_insert(e);
                    continue;
                }
            };
            first = false;
            match self.adaptation.apply_line(&line, engines) {
                Ok(None) => {}
                Ok(Some(applied)) => {
                    // Saved before it is printed: whoever has read a decision finds it in the file.
                    let text = serde_json::to_string(&applied.decision)?;
                    self.save_decision(applied)?;
                    writeln!(output, "{text}").and_then(|_| output.flush()).map_err(|e| Error::io("stdout", e))?;
                }
                Err(e) => {
                    // A closed stderr loses the message, not the session.
                    let _ = writeln!(errors, "error: {e}");
                    refused += (self.adaptation.received() - before).max(1);
                    first_refused.get_or_insert(e);
                }
            }
        }
        if let Some(first) = first_refused {
            let received = self.adaptation.received().max(refused);
            let applied = match received - refused {
                0 => "none was applied".to_string(),
                1 => "the other one was applied".to_string(),
                n => format!("the other {n} were applied"),
            };
            return Err(Error::setting(
                crate::error::Setting::Events,
                Some("-"),
                format!("{refused} of {received} events refused (first: {first}); {applied}"),
            ));
        }
        self.failure.take().map_or(Ok(()), Err)
    }

    /// Keeps an A3's folder, then saves the log with its new decision (which names that folder's
    /// plan), remembering the first failure for the exit status.
    /// A folder that cannot be written ends the session with its error, after the decision is saved.
    fn save_decision(&mut self, applied: Applied) -> Result<()> {
        let kept = applied.replanned.map(|replanned| {
            let dir = crate::output::OutputDir::new(&self.run_dir.join(&replanned.folder))?;
            crate::pipeline::write(dir, &replanned.artifacts)
        });
        if self.failure.is_none() {
            self.failure = applied.failure;
        }
        self.file.append(self.adaptation.log())?;
        kept.transpose().map(|_| ())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adapt::{DecisionKind, read_events};
    use crate::checker::native::NativeChecker;
    use crate::engines::Local;
    use crate::record::Decision;
    use orchestrate_core::testing::tiny::adaptation;
    use orchestrate_core::testing::{ScriptedPlanner, engines, go, work};

    fn saved(path: &Path) -> AdaptationLog {
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    #[test]
    fn the_live_session_saves_each_decision_reads_past_refused_lines_and_ends_with_2() {
        let mut session = engines(ScriptedPlanner::none());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("adaptation.json");
        std::fs::write(&path, "an earlier session's log").unwrap();
        let mut m = Monitor::new(adaptation(1, false), path.clone()).unwrap();
        assert!(saved(&path).decisions.is_empty() && saved(&path).start.is_some());
        let input = [
            r#"{"time": 1, "change": "task_failure", "agent": "a", "task": "x"}"#,
            r#"{"time": 2, "change": "mission_probability", "value": 1.7}"#,
            "",
            r#"{"time": 2, "change": "mission_probability", "value": 0.6}"#,
        ]
        .join("\n");
        let (mut output, mut errors) = (Vec::new(), Vec::new());
        let e = m.follow(input.as_bytes(), &mut output, &mut errors, &mut session).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert_eq!(
            e.to_string(),
            "events -: 1 of 3 events refused (first: events[1].value: 1.7 is not in (0, 1]); the other 2 were applied"
        );
        assert_eq!(String::from_utf8(errors).unwrap(), "error: events[1].value: 1.7 is not in (0, 1]\n");
        let printed: Vec<Decision> =
            String::from_utf8(output).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        assert_eq!(printed.iter().map(|d| d.time).collect::<Vec<_>>(), [1.0, 2.0]);
        assert_eq!((&printed, &saved(&path)), (&m.log().decisions, m.log()));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left behind");
    }

    #[test]
    fn the_file_session_stops_at_a_refused_event_and_keeps_the_decisions_before_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("adaptation.json");
        let mut m = Monitor::new(adaptation(1, false), path.clone()).unwrap();
        let events = read_events(
            r#"[{"time": 1, "change": "task_failure", "agent": "a", "task": "x"},
                {"time": 2, "change": "weather"},
                {"time": 2, "change": "mission_probability", "value": 0.6}]"#,
        )
        .unwrap();
        let e = m.replay(events, &mut engines(ScriptedPlanner::none())).unwrap_err();
        assert!(e.to_string().starts_with("events[1]: unknown variant `weather`"), "{e}");
        assert_eq!((m.log().decisions.len(), &saved(&path)), (1, m.log()));
        assert_eq!(m.log().decisions[0].decision, DecisionKind::None);
    }

    /// C3 at 0.8 takes y from c (0.7); b (0.9) may do it, so A3 asks the planner, which crashes.
    fn misallocated(time: u32) -> String {
        format!(r#"{{"time": {time}, "change": "assignment_threshold", "value": 0.8}}"#)
    }

    fn crashing(solves: usize) -> Local<ScriptedPlanner, NativeChecker> {
        engines(ScriptedPlanner::answering((0..solves).map(|_| Err(Error::Planner("the engine crashed".into())))))
    }

    #[test]
    fn a_session_goes_on_past_a_failed_stage_and_ends_with_its_code() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("adaptation.json");
        let mut m = Monitor::new(adaptation(0, true), path.clone()).unwrap();
        let events = read_events(&format!(
            "{}\n{}",
            misallocated(0),
            r#"{"time": 1, "change": "mission_probability", "value": 0.5}"#
        ))
        .unwrap();
        let e = m.replay(events, &mut crashing(2)).unwrap_err();
        assert_eq!((e.exit_code(), e.to_string()), (6, "planner: the engine crashed".to_string()));
        let log = saved(&path);
        assert_eq!(log.decisions.len(), 2);
        assert!(log.decisions.iter().all(|d| d.error.as_ref().unwrap().message == e.to_string()));
        // The live mode: the same, and a refused line takes precedence.
        let mut m = Monitor::new(adaptation(0, true), path.clone()).unwrap();
        let e = m.follow(misallocated(0).as_bytes(), Vec::new(), Vec::new(), &mut crashing(1)).unwrap_err();
        assert_eq!(e.exit_code(), 6);
        let mut m = Monitor::new(adaptation(0, true), path).unwrap();
        let input = format!("{}\n{{oops", misallocated(0));
        let e = m.follow(input.as_bytes(), Vec::new(), Vec::new(), &mut crashing(1)).unwrap_err();
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn an_a3_folder_holds_what_a_run_folder_holds_and_the_log_names_its_plan() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("adaptation.json");
        let mut a = adaptation(0, true);
        let replanned = orchestrate_core::testing::plan_of(
            "scripted",
            vec![
                ("a", work("x", "l1")),
                ("c", go("l2", "l4")),
                ("b", go("l0", "l3")),
                ("b", go("l3", "l2")),
                ("b", work("y", "l2")),
            ],
        );
        let mut session = engines(ScriptedPlanner::answering([Ok(replanned.clone())]));
        a = Adaptation::new(
            a.mission().clone(),
            a.plan().clone(),
            orchestrate_core::testing::tiny::set(),
            0,
            AdaptConfig { keep_replans: true, ..a.config().clone() },
        )
        .unwrap();
        let mut m = Monitor::new(a, path.clone()).unwrap();
        m.replay(read_events(&misallocated(0)).unwrap(), &mut session).unwrap();
        let folder = dir.path().join("a3-t0");
        let mut names: Vec<String> =
            std::fs::read_dir(&folder).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        names.sort();
        let run_folder = [
            ".orchestrate-output",
            "domain.pddl",
            "model.pm",
            "model.props",
            "pareto.json",
            "pareto.svg",
            "plan.json",
            "plan.txt",
            "problem.pddl",
            "report.html",
            "run.json",
            "schedule.json",
            "spec.json",
            "tiny_NSGAII_Front",
            "tiny_NSGAII_Set",
        ];
        assert_eq!(names, run_folder);
        let plan: crate::plan::Plan = crate::files::read_json(&folder.join("plan.json")).unwrap();
        assert_eq!(plan, replanned);
        assert_eq!(saved(&path).decisions[0].deployed.plan.as_deref(), Some("a3-t0/plan.json"));
    }
}
