//! A hostile world, through the binary: links planted in run folders, inputs beside outputs, `--force`
//! above the home folder, files orchestrate did not write, closed pipes, lines that are not UTF-8 or
//! never end, a second session on one folder, flags past what the tool can honour, dead runs' partial
//! folders, tampered records. Each case asserts what is kept, the exit code and the message's place.

use crate::common::*;
use orchestrate::error::exit;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

#[test]
fn files_written_into_a_run_folder_replace_planted_links_and_never_write_through_them() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let victim = dir.path().join("victim.txt");
    std::fs::write(&victim, "mine").unwrap();
    let plant = |name: &str| {
        std::fs::remove_file(run.join(name)).ok();
        std::os::unix::fs::symlink(&victim, run.join(name)).unwrap();
    };
    plant("report.html");
    plant("pareto.svg");
    let o = bin().args(["report", run.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    plant("adaptation.json");
    plant("behaviortree.xml");
    let events = root().join("specs/vineyard-rq2-events.json");
    let o =
        bin().args(["adapt", "--run", run.to_str().unwrap(), "--events", events.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let o = bin().args(["export", "--run", run.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine");
    for name in ["report.html", "pareto.svg", "adaptation.json", "behaviortree.xml"] {
        let meta = std::fs::symlink_metadata(run.join(name)).unwrap();
        assert!(meta.file_type().is_file(), "{name} is a file of its own");
    }
    let left = names(&run);
    assert!(
        !left.iter().any(|n| n.contains("partial") || (n.starts_with(".orchestrate-") && n != ".orchestrate-output")),
        "{left:?}"
    );
}

#[test]
fn a_folder_that_holds_an_input_or_sits_above_home_is_never_replaced() {
    let dir = tempfile::tempdir().unwrap();
    // baseline --force on the folder of its own spec.
    let p = dir.path().join("p");
    std::fs::create_dir_all(p.join("s")).unwrap();
    std::fs::copy(spec("m1"), p.join("s/m1.json")).unwrap();
    let o = bin()
        .args(["baseline", "--spec", p.join("s/m1.json").to_str().unwrap(), "--out", p.to_str().unwrap(), "--force"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("{}: holds {}", p.display(), p.join("s/m1.json").display())),
        "{}",
        stderr(&o)
    );
    assert!(p.join("s/m1.json").exists());
    // --force on the folder above HOME.
    let home = dir.path().join("users/me");
    std::fs::create_dir_all(&home).unwrap();
    let above = dir.path().join("users");
    for target in [&above, &home] {
        let o = bin()
            .env("HOME", &home)
            .args(["run", "--spec", spec("m1").to_str().unwrap(), "--out", target.to_str().unwrap(), "--force"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
        assert!(stderr(&o).contains("is the home folder or one above it"), "{}", stderr(&o));
    }
    assert!(home.exists());
}

#[test]
fn generate_replaces_only_a_spec_it_wrote_and_never_writes_through_a_link() {
    let dir = tempfile::tempdir().unwrap();
    let mine = dir.path().join("mine.json");
    std::fs::write(&mine, "my notes").unwrap();
    let victim = dir.path().join("victim.txt");
    std::fs::write(&victim, "mine").unwrap();
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    let generate = |out: &Path, extra: &[&str]| {
        bin()
            .args(["generate", "--tasks", "3", "--agents", "2", "--out", out.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap()
    };
    for target in [&mine, &link] {
        let o = generate(target, &[]);
        assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("{}: holds a file that orchestrate generate did not write", target.display()))
        );
    }
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), "my notes");
    // Its own spec is replaced; --force replaces the link itself, not its target.
    let ours = dir.path().join("g.json");
    assert!(generate(&ours, &[]).status.success());
    assert!(generate(&ours, &["--seed", "2"]).status.success());
    assert!(generate(&link, &["--force"]).status.success());
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine");
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_file());
    assert_eq!(names(dir.path()), ["g.json", "link.json", "mine.json", "victim.txt"]);
}

#[test]
fn adapt_writes_only_into_orchestrates_folders_and_one_session_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    // A folder that orchestrate did not write: the user's adaptation.json stays.
    let theirs = dir.path().join("theirs");
    let run = native_vineyard_run(dir.path());
    std::fs::create_dir(&theirs).unwrap();
    for f in ["spec.json", "plan.json", "pareto.json"] {
        std::fs::copy(run.join(f), theirs.join(f)).unwrap();
    }
    std::fs::write(theirs.join("adaptation.json"), "my log").unwrap();
    let events = root().join("specs/vineyard-rq2-events.json");
    let o = bin()
        .args(["adapt", "--run", theirs.to_str().unwrap(), "--events", events.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("{}: is not an output folder of orchestrate", theirs.display())));
    assert_eq!(std::fs::read_to_string(theirs.join("adaptation.json")).unwrap(), "my log");
    // A live session holds the folder; a second one is refused, naming the first.
    let mut first = bin()
        .args(["adapt", "--run", run.to_str().unwrap(), "--events", "-", "--planner", "enhsp"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lock = run.join(".orchestrate-adapt.lock/pid");
    let start = std::time::Instant::now();
    while !lock.exists() && start.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let o =
        bin().args(["adapt", "--run", run.to_str().unwrap(), "--events", events.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("another adapt session (process {}) is using it", first.id())),
        "{}",
        stderr(&o)
    );
    drop(first.stdin.take());
    assert!(first.wait().unwrap().success());
    assert!(!run.join(".orchestrate-adapt.lock").exists());
    let o =
        bin().args(["adapt", "--run", run.to_str().unwrap(), "--events", events.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn the_live_mode_reports_lines_that_are_not_utf8_or_too_long_and_reads_on() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let mut child = bin()
        .args(["adapt", "--run", run.to_str().unwrap(), "--events", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(b"\xEF\xBB\xBF{\"time\": 1, \"change\": \"mission_probability\", \"value\": 0.9}\n").unwrap();
    stdin.write_all(b"{\"time\": 2, \"change\": \"mission_\xFFprobability\"}\n").unwrap();
    stdin.write_all(&vec![b' '; 2 << 20]).unwrap();
    stdin.write_all(b"\n{\"time\": 3, \"change\": \"mission_probability\", \"value\": 0.8}\n").unwrap();
    drop(stdin);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    let decisions = String::from_utf8_lossy(&o.stdout).lines().count();
    assert_eq!(decisions, 2, "the lines before and after the bad ones are answered");
    let err = stderr(&o);
    assert!(err.contains("error: events[1]: the line is not UTF-8 text (byte 0xFF at offset 31)"), "{err}");
    assert!(err.contains("error: events[2]: the line is longer than 1048576 bytes"), "{err}");
    assert!(err.contains("--events -: 2 of 4 events refused"), "{err}");
}

#[test]
fn closed_or_full_outputs_end_quietly_or_with_a_message() {
    // A reader that stops early: generate's output is cut, orchestrate ends quietly with 0.
    let o = Command::new("bash")
        .args([
            "-c",
            &format!(
                "'{}' generate --tasks 3000 --agents 5 | head -c 10 > /dev/null; echo ${{PIPESTATUS[0]}}",
                env!("CARGO_BIN_EXE_orchestrate")
            ),
        ])
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "0", "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    // A full stdout is an I/O error naming stdout (exit 1); a full stderr loses only the messages.
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let o = bin().args(["generate", "--tasks", "3", "--agents", "2"]).stdout(full).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INTERNAL));
    assert!(stderr(&o).starts_with("error: stdout: No space left on device"), "{}", stderr(&o));
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let o = bin().args(["run", "--spec", "/nonexistent.json"]).stderr(full).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID));
}

#[test]
fn flags_past_what_the_tool_can_honour_are_refused_by_the_parser() {
    let dir = tempfile::tempdir().unwrap();
    let m1 = spec("m1");
    let cases: [(&[&str], &str); 5] = [
        (
            &["run", "--spec", m1.to_str().unwrap(), "--population", "100000"],
            "--population <POPULATION>': 100000 is not in [1, 10000]",
        ),
        (&["generate", "--tasks", "3", "--agents", "2", "--grid", "1000x1000"], "more than 100000 locations"),
        (
            &["baseline", "--spec", m1.to_str().unwrap(), "--max-states", "4294967295"],
            "--max-states <MAX_STATES>': 4294967295 is not in 1..=10000000",
        ),
        (&["simulate", "--run", "x", "--runs", "1"], "--runs <RUNS>': 1 is not in [2, 1000000000]"),
        (
            &["generate", "--tasks", "3", "--agents", "2", "--grid", "0x3"],
            "needs at least one task, one agent and two locations",
        ),
    ];
    for (args, says) in cases {
        let o = bin().current_dir(dir.path()).args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(exit::INVALID), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
    assert!(names(dir.path()).is_empty(), "nothing written");
}

#[test]
fn inputs_that_would_block_or_mislead_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    // A FIFO with no writer as the spec: refused at once.
    let fifo = dir.path().join("spec.fifo");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo on a path of our own temporary folder.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let o = bin()
        .args(["run", "--spec", fifo.to_str().unwrap(), "--out", dir.path().join("o").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("{}: is not a regular file", fifo.display())), "{}", stderr(&o));
    // A dangling link as --out: refused before S0, nothing beside it.
    let link = dir.path().join("out-link");
    std::os::unix::fs::symlink(dir.path().join("nowhere"), &link).unwrap();
    let o =
        bin().args(["run", "--spec", spec("m1").to_str().unwrap(), "--out", link.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("{}: is a symbolic link", link.display())), "{}", stderr(&o));
    // An --out below a file.
    std::fs::write(dir.path().join("file"), "").unwrap();
    let below = dir.path().join("file/out");
    let o =
        bin().args(["run", "--spec", spec("m1").to_str().unwrap(), "--out", below.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains("is a file, not a folder"), "{}", stderr(&o));
    assert_eq!(names(dir.path()), ["file", "out-link", "spec.fifo"]);
    // An empty events file.
    let run = native_vineyard_run(dir.path());
    let empty = dir.path().join("none.json");
    std::fs::write(&empty, "\n").unwrap();
    let o =
        bin().args(["adapt", "--run", run.to_str().unwrap(), "--events", empty.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("{}: holds no events", empty.display())), "{}", stderr(&o));
    assert!(!run.join("adaptation.json").exists());
}

#[test]
fn a_dead_runs_partial_folder_is_removed_by_the_next_run_beside_it() {
    let dir = tempfile::tempdir().unwrap();
    // Left by a run killed outright: its writer's pid names no process (pid_max is at most 2^22).
    let stale = dir.path().join(".run.partial-dead");
    std::fs::create_dir(&stale).unwrap();
    std::fs::write(stale.join(".orchestrate-writer"), "99999999").unwrap();
    let someone = dir.path().join(".run.partial-notes");
    std::fs::create_dir(&someone).unwrap();
    let out = native_vineyard_run(dir.path());
    assert!(!stale.exists(), "the dead run's folder is gone");
    assert!(someone.exists(), "a folder without a writer is not orchestrate's to remove");
    assert!(!out.join(".orchestrate-writer").exists());
}

#[test]
fn tampered_records_are_refused_naming_the_place() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let text = std::fs::read_to_string(run.join("pareto.json")).unwrap();
    let tampered = dir.path().join("tampered.json");
    let cases: [(&str, serde_json::Value, String); 3] = [
        (
            "/solutions/0/probability_of_success",
            serde_json::json!(7.0),
            format!("{}: solutions[0].probability_of_success: 7 is not in [0, 1]", tampered.display()),
        ),
        (
            "/solutions/0/probability_of_success",
            serde_json::json!(0.1),
            "solutions[0].feasible: true contradicts P = 0.1".into(),
        ),
        (
            "/schema_version",
            serde_json::json!(99),
            "schema_version 99: this orchestrate reads records of schema_version 1".into(),
        ),
    ];
    for (pointer, value, says) in cases {
        let mut report: serde_json::Value = serde_json::from_str(&text).unwrap();
        *report.pointer_mut(pointer).unwrap() = value;
        std::fs::write(&tampered, serde_json::to_string(&report).unwrap()).unwrap();
        let o = bin()
            .args(["compare", tampered.to_str().unwrap(), run.join("pareto.json").to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
        assert!(stderr(&o).contains(&says), "{pointer}: {}", stderr(&o));
    }
    // An empty ORCHESTRATE_PYTHON is no interpreter: the project's .venv runs the planner.
    let o = bin()
        .env("ORCHESTRATE_PYTHON", "")
        .args([
            "run",
            "--spec",
            spec("m1").to_str().unwrap(),
            "--out",
            dir.path().join("m1").to_str().unwrap(),
            "--checker",
            "native",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
#[ignore = "heavy: waits out an 11 s planner timeout"]
fn a_long_solve_says_on_stderr_that_it_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let large = dir.path().join("g20.json");
    let o =
        bin().args(["generate", "--tasks", "20", "--agents", "4", "--out", large.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("out");
    let o = bin()
        .args(["run", "--spec", large.to_str().unwrap(), "--out", out.to_str().unwrap(), "--planner", "enhsp-opt"])
        .args(["--planner-timeout", "11"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(exit::TIMEOUT), "{}", stderr(&o));
    assert!(stderr(&o).contains("  ... the planner enhsp-opt still running (10 s)\n"), "{}", stderr(&o));
    // The folder keeps the spec (and what the engines said), never a plan.
    assert!(out.join("spec.json").exists() && !out.join("plan.json").exists());
}

#[test]
fn an_id_of_megabytes_and_rust_type_names_never_reach_the_user() {
    let dir = tempfile::tempdir().unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(spec("m1")).unwrap()).unwrap();
    v["agents"][0]["id"] = serde_json::json!("r".repeat(2000));
    let long = dir.path().join("long.json");
    std::fs::write(&long, v.to_string()).unwrap();
    let o = bin()
        .args(["run", "--spec", long.to_str().unwrap(), "--out", dir.path().join("o").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains("agents[0].id: the id is 2000 bytes long, more than 1024"), "{}", stderr(&o));
    let run = native_vineyard_run(dir.path());
    let events = dir.path().join("events.json");
    std::fs::write(&events, r#"[{"time": "soon", "change": "mission_probability", "value": 0.9}]"#).unwrap();
    let o =
        bin().args(["adapt", "--run", run.to_str().unwrap(), "--events", events.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains("events[0].time: invalid type: string \"soon\", expected a number"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("u32"), "{}", stderr(&o));
}

#[test]
fn too_few_open_files_is_said_before_any_work_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let command = format!(
        "ulimit -n 8; exec '{}' run --spec '{}' --out '{}'",
        env!("CARGO_BIN_EXE_orchestrate"),
        spec("m1").display(),
        out.display()
    );
    let o = Command::new("bash").args(["-c", &command]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).starts_with("error: ulimit -n: 8 open files are allowed"), "{}", stderr(&o));
    assert!(!out.exists());
}

/// Under `ulimit -v` the Python worker cannot map its libraries: the limit is named, not setup.sh.
#[test]
fn an_address_space_limit_is_named_not_blamed_on_the_environment() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let command = format!(
        "ulimit -v 400000; exec '{}' run --spec '{}' --out '{}' --planner enhsp-opt --checker native",
        env!("CARGO_BIN_EXE_orchestrate"),
        spec("m1").display(),
        out.display()
    );
    let o = Command::new("bash").args(["-c", &command]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("error: ulimit -v: the address-space limit of 400000 KiB is too small for "),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("setup.sh") && !stderr(&o).contains("not ready"), "{}", stderr(&o));
}

#[test]
fn a_results_folder_below_a_file_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("afile");
    std::fs::write(&file, "mine").unwrap();
    let out = file.join("results");
    let o = bin().args(["reproduce", "--quick", "--out", out.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert!(
        stderr(&o).contains(&format!("cannot be made: {} is a file, not a folder", file.display())),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
}

/// A long mission's records, taken to extremes the reader still accepts (one task allowed and
/// taking 500,000 attempts of 6 units, so a makespan past 3,000,000): `report` draws within fixed
/// bounds, in little memory, and the page says what it left out.
#[test]
fn report_of_a_huge_schedule_stays_small_and_says_what_it_left_out() {
    const ATTEMPTS: u32 = 500_000;
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let plan: orchestrate::plan::Plan = orchestrate::files::read_json(&run.join("plan.json")).unwrap();
    let (i, agent, task) = (plan.actions.iter().enumerate())
        .find_map(|(i, a)| match &a.step {
            orchestrate::plan::Step::Do { task, .. } => Some((i, a.agent.clone(), task.clone())),
            orchestrate::plan::Step::Move { .. } => None,
        })
        .unwrap();
    // The spec lets the plan's first task take that many attempts, each 6 units long...
    let mut spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("spec.json")).unwrap()).unwrap();
    let of_task = |t: &serde_json::Value| t["instances"].as_array().unwrap().iter().any(|x| x["id"] == *task);
    let kind = spec["tasks"].as_array().unwrap().iter().find(|t| of_task(t)).unwrap()["id"].clone();
    let agents = spec["agents"].as_array_mut().unwrap();
    let capabilities = agents.iter_mut().find(|a| a["id"] == *agent).unwrap()["tasks"].as_array_mut().unwrap();
    let capability = capabilities.iter_mut().find(|c| c["type"] == kind).unwrap();
    capability["number_of_retries"] = serde_json::json!(ATTEMPTS);
    capability["duration"] = serde_json::json!(6);
    std::fs::write(run.join("spec.json"), spec.to_string()).unwrap();
    // ...and schedule.json says it took them all, at the times the plan's schedule gives.
    let mission = orchestrate::files::read_mission(&run.join("spec.json")).unwrap();
    let mut attempts = vec![1; plan.actions.len()];
    attempts[i] = ATTEMPTS;
    let schedule = orchestrate::plan::schedule::Schedule::new(&mission, &plan, &attempts);
    assert!(schedule.makespan >= 3e6, "{}", schedule.makespan);
    std::fs::write(run.join("schedule.json"), serde_json::to_string(&schedule).unwrap()).unwrap();

    let command = format!("ulimit -v 2000000; exec '{}' report '{}'", env!("CARGO_BIN_EXE_orchestrate"), run.display());
    let o = Command::new("bash").args(["-c", &command]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(run.join("report.html")).unwrap();
    assert!(html.len() < 2 << 20, "report.html is {} bytes, over 2 MiB", html.len());
    let left_out =
        regex::Regex::new(&format!(r"{agent} {task} \(action {i}\): attempts \d+–{ATTEMPTS} of this action not drawn"))
            .unwrap();
    assert!(left_out.is_match(&html), "the page does not say which attempts it left out");
    // The time axis has a round step: some twenty ticks, not one per unit.
    let ticks = html.matches("class=\"tick\"").count();
    assert!((2..=21).contains(&ticks), "{ticks} ticks on the time axis");
}
