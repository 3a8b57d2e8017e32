//! A run folder read back: spec.json, plan.json, pareto.json, run.json, schedule.json and
//! adaptation.json with the A3 folders its decisions deployed. One reader for every command (report,
//! export, adapt, simulate, synthesize, the editor): each record is read once, before anything is
//! written, and checked as strictly as a spec and against the others (the plan replays against the
//! spec beside it, every bound is one that spec allows for a task of that plan, every plan a decision
//! deployed is a plan of the folder), so that no command trusts what another refuses.

use crate::error::{Error, Result};
use crate::files::{read_json, read_record, read_report};
use crate::mission::Mission;
use crate::model::RetryModel;
use crate::plan::Plan;
use crate::plan::schedule::Schedule;
use crate::record::{AdaptationLog, ParetoReport, RunRecord, check_bounds};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A plan of the folder with what it is read with: the spec beside it (the run's, or an A3's derived
/// mission) and the front its bounds came from.
pub struct Planned {
    /// Its file in the run folder: `plan.json`, or `a3-t<time>/plan.json`.
    pub file: String,
    pub mission: Mission,
    pub plan: Plan,
    pub report: ParetoReport,
    model: RetryModel,
}

/// What a command reads of a run folder (see [`RunFolder::read`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    /// The run itself: its spec, plan, front, run.json and schedule.json.
    Run,
    /// That and adaptation.json, where there is one, with the plans it deployed.
    WithAdaptation,
}

pub struct RunFolder {
    pub dir: PathBuf,
    /// The run's own plan.
    pub run: Planned,
    pub record: RunRecord,
    pub schedule: Option<Schedule>,
    /// adaptation.json, where read and present.
    pub adaptation: Option<AdaptationLog>,
    /// The A3 plans the log deployed, by file.
    pub replans: BTreeMap<String, Planned>,
    /// Every file read: a command writes over none of them.
    pub inputs: Vec<PathBuf>,
}

impl RunFolder {
    pub fn read(dir: &Path, reading: Reading) -> Result<RunFolder> {
        let mut inputs = Vec::new();
        let run = Planned::read(dir, "plan.json", &mut inputs)?;
        let record: RunRecord = read_json(&input(dir.join("run.json"), &mut inputs))?;
        let schedule_path = dir.join("schedule.json");
        let schedule = match schedule_path.exists() {
            true => {
                let schedule: Schedule = read_json(&input(schedule_path.clone(), &mut inputs))?;
                schedule.check(&run.mission, &run.plan).map_err(|e| e.in_file(&schedule_path.display().to_string()))?;
                Some(schedule)
            }
            false => None,
        };
        let log_path = dir.join("adaptation.json");
        let mut folder = RunFolder {
            dir: dir.to_path_buf(),
            run,
            record,
            schedule,
            adaptation: None,
            replans: BTreeMap::new(),
            inputs,
        };
        if reading == Reading::WithAdaptation && log_path.exists() {
            // Under a shared lock: a live session may be growing it (see `adaptation_log`).
            let text = crate::files::read_log(&input(log_path.clone(), &mut folder.inputs))?;
            let log: AdaptationLog = crate::record::parse_json(&text, &log_path.display().to_string())?;
            folder.check_log(&log)?;
            folder.adaptation = Some(log);
        }
        Ok(folder)
    }

    /// The plan of `file` as the log names it.
    pub fn planned(&self, file: &str) -> Option<&Planned> {
        if file == self.run.file { Some(&self.run) } else { self.replans.get(file) }
    }

    /// Checks every deployment of the log (its start, then each decision's) against the plan it names,
    /// reading each A3 plan once.
    fn check_log(&mut self, log: &AdaptationLog) -> Result<()> {
        let place = self.dir.join("adaptation.json").display().to_string();
        if let Some(start) = &log.start {
            let at = format!("{place}: start");
            if start.solution >= self.run.report.solutions.len() {
                let why = format!(
                    "{} is not one of the {} solutions of pareto.json",
                    start.solution,
                    self.run.report.solutions.len()
                );
                return Err(Error::invalid(format!("{at}.solution"), why));
            }
            check_bounds(&self.run.model, &start.max_attempts, &at, true)?;
        }
        for (i, decision) in log.decisions.iter().enumerate() {
            let at = format!("{place}: decisions[{i}].deployed");
            let Some(file) = decision.deployed.plan.as_deref() else { continue };
            if self.planned(file).is_none() {
                let folder = replan_folder(file).ok_or_else(|| {
                    Error::invalid(
                        format!("{at}.plan"),
                        format!("{file:?} is not a plan of the run folder (plan.json or a3-t<time>/plan.json)"),
                    )
                })?;
                let at = self.dir.join(folder);
                if std::fs::symlink_metadata(&at).is_ok_and(|m| m.file_type().is_symlink())
                    || !crate::output::is_ours(&at)
                {
                    let why =
                        "is not a folder orchestrate wrote (a link, or no marker): the log names no A3 of this run";
                    return Err(Error::invalid(at.display().to_string(), why));
                }
                let replan = Planned::read(&at, file, &mut self.inputs)?;
                self.replans.insert(file.to_string(), replan);
            }
            let planned = self.planned(file).expect("read above");
            check_bounds(&planned.model, &decision.deployed.max_attempts, &at, false)?;
        }
        Ok(())
    }
}

/// The A3 folder of a plan file a log names: `a3-t<time>/plan.json` and nothing else (no other
/// folder, no `..`, no absolute path).
fn replan_folder(file: &str) -> Option<&str> {
    let folder = file.strip_suffix("/plan.json")?;
    let plain = folder.starts_with("a3-t") && !folder.contains(['/', '\\', '\0']) && folder != "." && folder != "..";
    plain.then_some(folder)
}

/// Notes `path` as read, and gives it back.
fn input(path: PathBuf, inputs: &mut Vec<PathBuf>) -> PathBuf {
    inputs.push(path.clone());
    path
}

impl Planned {
    /// The plan.json of folder `at` with the spec and the front beside it; `file` is its name in the
    /// run folder.
    fn read(at: &Path, file: &str, inputs: &mut Vec<PathBuf>) -> Result<Planned> {
        let report = read_report(&input(at.join("pareto.json"), inputs))?;
        let spec = input(at.join("spec.json"), inputs);
        let mission =
            Mission::parse(&report.spec, &read_record(&spec)?).map_err(|e| e.in_file(&spec.display().to_string()))?;
        let plan_path = input(at.join("plan.json"), inputs);
        let plan: Plan = read_json(&plan_path)?;
        plan.replay(&mission).map_err(|e| {
            Error::invalid(plan_path.display().to_string(), format!("does not replay against {}: {e}", spec.display()))
        })?;
        let model = RetryModel::new(&mission, &plan)?;
        let pareto = at.join("pareto.json").display().to_string();
        for (i, s) in report.solutions.iter().enumerate() {
            check_bounds(&model, &s.max_attempts, &format!("{pareto}: solutions[{i}]"), true)?;
        }
        Ok(Planned { file: file.to_string(), mission, plan, report, model })
    }
}
