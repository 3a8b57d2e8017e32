//! A hostile world, through the binary: links planted in run folders, inputs beside outputs, `--force`
//! above the home folder, files orchestrate did not write, closed pipes, lines that are not UTF-8 or
//! never end, a second session on one folder, flags past what the tool can honour, dead runs' partial
//! folders, tampered records. Each case asserts what is kept, the exit code and the message's place.

use crate::common::*;
use orchestrate::error::exit;
use std::io::Write;
use std::path::{Path, PathBuf};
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
    let mut first = live_session(&run, &["--planner", "enhsp"]);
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
    let mut child = live(&run, &[]);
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
    assert!(err.contains("; the other 2 were applied"), "{err}");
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

/// `run` on m1 with its first agent's id replaced by `id` (a spec in `dir`), its output.
fn run_m1_with_agent_id(dir: &Path, id: &str) -> std::process::Output {
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(spec("m1")).unwrap()).unwrap();
    v["agents"][0]["id"] = id.into();
    let path = dir.join("agent-id.json");
    std::fs::write(&path, v.to_string()).unwrap();
    bin().args(["run", "--spec", path.to_str().unwrap(), "--out", dir.join("o").to_str().unwrap()]).output().unwrap()
}

#[test]
fn an_id_of_megabytes_and_rust_type_names_never_reach_the_user() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_m1_with_agent_id(dir.path(), &"r".repeat(2000));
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

/// The binary run by bash under `limit` (a `ulimit` command) with `args`, its output.
fn limited(limit: &str, args: &str) -> std::process::Output {
    let line = format!("{limit}; exec '{}' {args}", env!("CARGO_BIN_EXE_orchestrate"));
    Command::new("bash").args(["-c", &line]).output().unwrap()
}

#[test]
fn too_few_open_files_is_said_before_any_work_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = limited("ulimit -n 8", &format!("run --spec '{}' --out '{}'", spec("m1").display(), out.display()));
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).starts_with("error: ulimit -n: 8 open files are allowed"), "{}", stderr(&o));
    assert!(!out.exists());
}

/// Under `ulimit -v` the Python worker cannot map its libraries, or OpenBLAS its threads (then it ends
/// by SIGINT): the limit is named, not setup.sh.
#[test]
fn an_address_space_limit_is_named_not_blamed_on_the_environment() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (limit, planner) in [(400_000, "enhsp-opt"), (200_000, "cpsat")] {
        let args = format!(
            "run --spec '{}' --out '{}' --planner {planner} --checker native",
            spec("m1").display(),
            out.display()
        );
        let o = limited(&format!("ulimit -v {limit}"), &args);
        assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
        let says = format!("error: ulimit -v: the address-space limit of {limit} KiB is too small for ");
        assert!(stderr(&o).contains(&says), "{}", stderr(&o));
        assert!(!stderr(&o).contains("setup.sh") && !stderr(&o).contains("not ready"), "{}", stderr(&o));
    }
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

// Round 4: one rule for every file target, one strict reader for every record, one lock against every
// writer of a run folder, whole logs for every reader, bounded limits' exits and the umask's modes.

/// `export` on `run` with `args`, its output.
fn export(run: &Path, args: &[&str]) -> std::process::Output {
    bin().args(["export", "--run", run.to_str().unwrap()]).args(args).output().unwrap()
}

#[test]
fn export_writes_only_a_new_file_its_own_or_with_force_and_never_a_device_fifo_socket_or_input() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let path = |name: &str| dir.path().join(name);
    let c = |p: &Path| std::ffi::CString::new(p.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo and mknod on paths of our own temporary folder.
    assert_eq!(unsafe { libc::mkfifo(c(&path("fifo")).as_ptr(), 0o600) }, 0);
    let device = unsafe { libc::mknod(c(&path("null")).as_ptr(), libc::S_IFCHR | 0o600, libc::makedev(1, 3)) } == 0;
    let _socket = std::os::unix::net::UnixListener::bind(path("socket")).unwrap();
    std::fs::write(path("notes.txt"), "mine").unwrap();
    std::fs::hard_link(run.join("plan.json"), path("plan-link.json")).unwrap();
    std::fs::create_dir(path("folder")).unwrap();
    let pareto = std::fs::read(run.join("pareto.json")).unwrap();
    let refused: [(PathBuf, bool, &str); 7] = [
        (path("fifo"), true, "is a FIFO, not a file"),
        (path("null"), true, "is a device, not a file"),
        (path("socket"), true, "is a socket, not a file"),
        (path("folder"), true, "is a folder, not a file"),
        (run.join("pareto.json"), true, "which this command reads"),
        (path("plan-link.json"), true, "which this command reads"),
        (path("notes.txt"), false, "holds a file that orchestrate export did not write"),
    ];
    for (target, force, says) in refused.iter().filter(|(t, _, _)| device || !t.ends_with("null")) {
        let mut args = vec!["--out", target.to_str().unwrap()];
        if *force {
            args.push("--force");
        }
        let o = export(&run, &args);
        assert_eq!(o.status.code(), Some(exit::INVALID), "{target:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(&format!("error: {}: ", target.display())), "{}", stderr(&o));
        assert!(stderr(&o).contains(says), "{}", stderr(&o));
    }
    assert!(std::fs::symlink_metadata(path("fifo")).unwrap().file_type().is_fifo());
    assert!(!device || std::fs::symlink_metadata(path("null")).unwrap().file_type().is_char_device());
    assert!(std::fs::symlink_metadata(path("socket")).unwrap().file_type().is_socket());
    assert_eq!(std::fs::read(run.join("pareto.json")).unwrap(), pareto);
    assert_eq!(std::fs::read_to_string(path("notes.txt")).unwrap(), "mine");
    // A new path, then its own tree again; a user's file only with --force.
    let tree = path("tree.xml");
    for _ in 0..2 {
        assert!(export(&run, &["--out", tree.to_str().unwrap()]).status.success());
    }
    let o = export(&run, &["--out", path("notes.txt").to_str().unwrap(), "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(path("notes.txt")).unwrap().contains("<root BTCPP_format=\"4\""));
    // A FIFO at the run folder's own name is refused too; the other outputs of the folder likewise.
    std::fs::remove_file(run.join("report.html")).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c(&run.join("report.html")).as_ptr(), 0o600) }, 0);
    let o = bin().args(["report", run.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains("report.html: is a FIFO, not a file"), "{}", stderr(&o));
}

/// A live `adapt` session on `run` (with `extra` flags), its three streams piped.
fn live(run: &Path, extra: &[&str]) -> std::process::Child {
    let mut command = bin();
    command.args(["adapt", "--run", run.to_str().unwrap(), "--events", "-"]).args(extra);
    command.stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
}

/// [`live`], once it has taken its lock.
fn live_session(run: &Path, extra: &[&str]) -> std::process::Child {
    let child = live(run, extra);
    let lock = run.join(".orchestrate-adapt.lock/pid");
    let start = std::time::Instant::now();
    while !lock.exists() && start.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(lock.exists(), "the session took its lock");
    child
}

#[test]
fn no_writer_replaces_a_run_folder_that_a_live_adapt_session_holds() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let mut session = live_session(&run, &[]);
    let log = std::fs::read(run.join("adaptation.json")).unwrap();
    let m1 = spec("m1");
    let spec = run.join("spec.json");
    let inside = run.join("a3-t1");
    let writers: [Vec<&str>; 3] = [
        vec!["run", "--spec", m1.to_str().unwrap(), "--out", run.to_str().unwrap(), "--force"],
        vec!["synthesize", "--run", run.to_str().unwrap(), "--out", inside.to_str().unwrap(), "--checker", "native"],
        vec!["baseline", "--spec", spec.to_str().unwrap(), "--out", inside.to_str().unwrap()],
    ];
    for args in &writers {
        let o = bin().args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(exit::INVALID), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("an adapt session (process {}) is using", session.id())),
            "{args:?}: {}",
            stderr(&o)
        );
    }
    assert_eq!(std::fs::read(run.join("adaptation.json")).unwrap(), log, "the session's log is kept");
    drop(session.stdin.take());
    assert!(session.wait().unwrap().success());
    let o = bin().args(&writers[0]).output().unwrap();
    assert!(o.status.success(), "once the session has ended: {}", stderr(&o));
}

#[test]
fn every_record_is_read_as_strictly_as_a_spec_by_every_command_that_reads_it() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let events = root().join("specs/vineyard-rq2-events.json");
    let o =
        bin().args(["adapt", "--run", run.to_str().unwrap(), "--events", events.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let json = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(run.join(name)).unwrap()).unwrap()
    };
    let (pareto, log, schedule) = (json("pareto.json"), json("adaptation.json"), json("schedule.json"));
    let a3 = log["decisions"].as_array().unwrap().iter().rposition(|d| d["decision"] == "A3").unwrap();
    let first_bound = |v: &serde_json::Value| {
        let (agent, tasks) = v.as_object().unwrap().iter().find(|(_, t)| !t.as_object().unwrap().is_empty()).unwrap();
        format!("{agent}/{}", tasks.as_object().unwrap().keys().next().unwrap())
    };
    let bound = first_bound(&pareto["solutions"][0]["max_attempts"]);
    let deployed_bound = first_bound(&log["decisions"][a3]["deployed"]["max_attempts"]);
    let cases: Vec<(&str, String, serde_json::Value, String)> = vec![
        (
            "pareto.json",
            format!("/solutions/0/max_attempts/{bound}"),
            99.into(),
            format!(
                "solutions[0].max_attempts.{}: 99 is not a number of attempts the spec allows",
                bound.replace('/', ".")
            ),
        ),
        (
            "adaptation.json",
            format!("/decisions/{a3}/deployed/max_attempts/{deployed_bound}"),
            0.into(),
            format!("decisions[{a3}].deployed.max_attempts.{}: 0 is not a number", deployed_bound.replace('/', ".")),
        ),
        (
            "adaptation.json",
            format!("/decisions/{a3}/deployed/plan"),
            "/etc/plan.json".into(),
            format!("decisions[{a3}].deployed.plan: \"/etc/plan.json\" is not a plan of the run folder"),
        ),
        (
            "adaptation.json",
            format!("/decisions/{a3}/deployed/plan"),
            "../run/plan.json".into(),
            format!("decisions[{a3}].deployed.plan: \"../run/plan.json\" is not a plan of the run folder"),
        ),
        (
            "schedule.json",
            "/actions/1/attempts/0".into(),
            7.5.into(),
            "actions[1].attempts[0]: 7.5 is not the time the plan's schedule gives".into(),
        ),
        (
            "schedule.json",
            "/actions/1/attempts".into(),
            serde_json::json!([]),
            "actions[1].attempts: 0 attempts".into(),
        ),
        (
            "pareto.json",
            "/schema_version".into(),
            "1".into(),
            "pareto.json: schema_version: schema_version \"1\": this orchestrate reads".into(),
        ),
        (
            "adaptation.json",
            "/schema_version".into(),
            serde_json::Value::Null,
            "adaptation.json: schema_version: schema_version null".into(),
        ),
        (
            "schedule.json",
            "/schema_version".into(),
            1.0.into(),
            "schedule.json: schema_version: schema_version 1.0".into(),
        ),
        ("pareto.json", "/schema_version".into(), 99_999_999_999u64.into(), "schema_version 99999999999".into()),
    ];
    let originals = [("pareto.json", &pareto), ("adaptation.json", &log), ("schedule.json", &schedule)];
    for (file, pointer, value, says) in cases {
        let original = originals.iter().find(|(f, _)| *f == file).unwrap().1;
        let mut tampered = original.clone();
        *tampered.pointer_mut(&pointer).unwrap_or_else(|| panic!("{pointer}")) = value;
        std::fs::write(run.join(file), serde_json::to_string_pretty(&tampered).unwrap()).unwrap();
        for command in
            [vec!["export", "--run", run.to_str().unwrap(), "--out", "-"], vec!["report", run.to_str().unwrap()]]
        {
            let o = bin().args(&command).output().unwrap();
            assert_eq!(o.status.code(), Some(exit::INVALID), "{file} {pointer} {command:?}: {}", stderr(&o));
            assert!(stderr(&o).contains(&says), "{file} {pointer}: {}", stderr(&o));
            assert!(stderr(&o).contains(file) && !stderr(&o).contains("u32"), "{}", stderr(&o));
        }
        std::fs::write(run.join(file), serde_json::to_string_pretty(original).unwrap()).unwrap();
    }
    // Malformed JSON names its file, an A3's spec, a run folder's and a user's spec alike.
    let a3_spec = run.join(log["decisions"][a3]["deployed"]["plan"].as_str().unwrap()).with_file_name("spec.json");
    let a3_text = std::fs::read_to_string(&a3_spec).unwrap();
    std::fs::write(&a3_spec, &a3_text[..a3_text.len() / 2]).unwrap();
    let o = bin().args(["report", run.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("error: {}: line ", a3_spec.display())), "{}", stderr(&o));
    std::fs::write(&a3_spec, a3_text).unwrap();
    let spec = run.join("spec.json");
    let text = std::fs::read_to_string(&spec).unwrap();
    std::fs::write(&spec, &text[..text.len() / 2]).unwrap();
    let o = bin().args(["report", run.to_str().unwrap()]).output().unwrap();
    assert!(stderr(&o).contains(&format!("error: {}: line ", spec.display())), "{}", stderr(&o));
    let o = bin()
        .args(["run", "--spec", spec.to_str().unwrap(), "--out", dir.path().join("o").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert!(
        stderr(&o).contains(&format!("error: {}: line ", spec.display())) && stderr(&o).contains("malformed JSON"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn adapt_checks_every_record_before_its_first_write() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let record = std::fs::read_to_string(run.join("run.json")).unwrap();
    std::fs::write(run.join("run.json"), &record[..record.len() / 2]).unwrap();
    let before = names(&run);
    let events = root().join("specs/vineyard-rq2-events.json");
    let o =
        bin().args(["adapt", "--run", run.to_str().unwrap(), "--events", events.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("{}: line ", run.join("run.json").display())), "{}", stderr(&o));
    assert_eq!(names(&run), before, "no adaptation.json, no A3 folder, no report written");
    assert!(o.stdout.is_empty(), "no decision made");
}

#[test]
fn export_after_a_session_that_deployed_another_solution_exports_that_one() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let pareto: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("pareto.json")).unwrap()).unwrap();
    let other = (0..pareto["solutions"].as_array().unwrap().len())
        .find(|&i| Some(i as u64) != pareto["deployed"].as_u64())
        .unwrap();
    let o = bin()
        .args(["adapt", "--run", run.to_str().unwrap(), "--events", "-", "--deploy", &other.to_string()])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let o = export(&run, &["--out", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let tree = String::from_utf8_lossy(&o.stdout);
    assert!(tree.contains(&format!("solution {other} of pareto.json, deployed when adaptation started")), "{tree}");
    let direct = export(&run, &["--out", "-", "--solution", &other.to_string()]);
    let body = |t: &str| t.split_once("<root").unwrap().1.to_string();
    assert_eq!(body(&tree), body(&String::from_utf8_lossy(&direct.stdout)), "the same bounds as solution {other}");
}

#[test]
fn a_reader_never_sees_a_torn_adaptation_log_during_a_long_live_session() {
    use std::io::Read;
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let mut session = live_session(&run, &[]);
    let mut stdin = session.stdin.take().unwrap();
    let path = run.join("adaptation.json");
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let reader = {
        let (path, done) = (path.clone(), done.clone());
        std::thread::spawn(move || {
            let mut reads = 0;
            while !done.load(std::sync::atomic::Ordering::SeqCst) {
                // To the end, then once more, under a shared lock as documented: never torn.
                let Ok(mut file) = std::fs::File::open(&path) else { continue };
                use std::os::fd::AsRawFd;
                // SAFETY: flock on a file this thread holds open.
                assert_eq!(unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_SH) }, 0);
                let mut text = String::new();
                file.read_to_string(&mut text).unwrap();
                std::thread::sleep(std::time::Duration::from_micros(200));
                file.read_to_string(&mut text).unwrap();
                drop(file);
                let parsed: Result<serde_json::Value, _> = serde_json::from_str(&text);
                assert!(parsed.is_ok(), "read {reads}: a torn log: {parsed:?}");
                reads += 1;
            }
            reads
        })
    };
    for time in 0..200 {
        let p = if time % 2 == 0 { 0.8 } else { 0.85 };
        writeln!(stdin, r#"{{"time": {time}, "change": "mission_probability", "value": {p}}}"#).unwrap();
        // orchestrate's own readers, meanwhile.
        if time % 20 == 0 {
            let o = export(&run, &["--out", "-"]);
            assert!(o.status.success(), "export during the session: {}", stderr(&o));
        }
    }
    drop(stdin);
    let o = session.wait_with_output().unwrap();
    done.store(true, std::sync::atomic::Ordering::SeqCst);
    let reads = reader.join().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 200);
    assert!(reads > 20, "{reads} reads");
}

#[test]
fn ids_that_xml_or_a_blackboard_would_misread_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["r\u{FFFE}", "r\u{FFFF}", "\u{FDD0}"] {
        let o = run_m1_with_agent_id(dir.path(), bad);
        assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("agents[0].id: ") && stderr(&o).contains("holds the Unicode noncharacter U+"),
            "{}",
            stderr(&o)
        );
    }
    // An id in braces plans and verifies, but the tree would read it as a blackboard key: refused.
    let text = std::fs::read_to_string(spec("m1")).unwrap();
    let original: serde_json::Value = serde_json::from_str(&text).unwrap();
    let id = original["agents"][0]["id"].as_str().unwrap().to_string();
    let braced = text.replace(&format!("\"{id}\""), "\"{r}\"");
    assert_ne!(braced, text);
    let path = dir.path().join("braced.json");
    std::fs::write(&path, braced).unwrap();
    let out = dir.path().join("braced");
    let o = bin()
        .args(["run", "--spec", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "--checker", "native"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let o = export(&out, &[]);
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the agent id \"{r}\": BehaviorTree.CPP reads a port value in braces"),
        "{}",
        stderr(&o)
    );
    assert!(!out.join("behaviortree.xml").exists());
}

#[test]
fn a_json_lines_file_is_read_whichever_line_is_an_array() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let set = r#"[{"time": 1, "change": "mission_probability", "value": 0.8}, {"time": 1, "change": "assignment_threshold", "value": 0.5}]"#;
    let one = r#"{"time": 3, "change": "mission_probability", "value": 0.85}"#;
    let table = |lines: &str| {
        let events = dir.path().join("events.jsonl");
        std::fs::write(&events, lines).unwrap();
        let o = bin()
            .args(["adapt", "--run", run.to_str().unwrap(), "--events", events.to_str().unwrap(), "--json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{lines}: {}", stderr(&o));
        let log: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        log["decisions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| (d["time"].clone(), d["decision"].clone()))
            .collect::<Vec<_>>()
    };
    let first = table(&format!("{set}\n{one}\n"));
    assert_eq!(first.len(), 2, "{first:?}");
    let later = r#"{"time": 0, "change": "mission_probability", "value": 0.85}"#;
    assert_eq!(table(&format!("{later}\n{set}\n")).len(), 2);
}

#[test]
fn the_live_summary_counts_the_events_refused_and_applied() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    let bad_set = r#"[{"time": 2, "change": "mission_probability", "value": 0.8}, {"time": 2, "change": "mission_probability", "value": 7}, {"time": 2, "change": "assignment_threshold", "value": 0.5}]"#;
    let good = r#"{"time": 1, "change": "mission_probability", "value": 0.8}"#;
    for (input, says) in [
        (
            format!("{good}\n{bad_set}\n"),
            "3 of 4 events refused (first: events[2].value: 7 is not in (0, 1]); the other one was applied",
        ),
        (
            format!("{bad_set}\n"),
            "3 of 3 events refused (first: events[1].value: 7 is not in (0, 1]); none was applied",
        ),
    ] {
        let mut child = live(&run, &[]);
        child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
        assert!(stderr(&o).contains(says), "{}", stderr(&o));
    }
}

#[test]
fn a_file_size_limit_ends_export_and_report_with_153_and_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let run = native_vineyard_run(dir.path());
    for _ in 0..3 {
        for command in [format!("export --run '{}'", run.display()), format!("report '{}'", run.display())] {
            let o = limited("ulimit -f 4", &command);
            assert_eq!(o.status.code(), Some(exit::SIGNALLED + libc::SIGXFSZ), "{command}: {}", stderr(&o));
            let left: Vec<String> = names(&run)
                .into_iter()
                .filter(|n| n.starts_with(".orchestrate-") && n != ".orchestrate-output")
                .collect();
            assert!(left.is_empty(), "{command}: {left:?}");
        }
    }
}

#[test]
fn files_and_folders_are_written_with_the_umasks_modes() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let spec_out = dir.path().join("g.json");
    let events = dir.path().join("events.json");
    std::fs::write(&events, r#"[{"time": 1, "change": "mission_probability", "value": 0.5}]"#).unwrap();
    let line = format!(
        "umask 022; b='{}'; $b run --spec '{}' --out '{out}' --checker native >/dev/null && $b export --run '{out}' >/dev/null \
         && $b report '{out}' >/dev/null && $b adapt --run '{out}' --events '{}' >/dev/null && $b generate --tasks 3 --agents 2 --out '{}'",
        env!("CARGO_BIN_EXE_orchestrate"),
        spec("m1").display(),
        events.display(),
        spec_out.display(),
        out = out.display(),
    );
    let o = Command::new("bash").args(["-c", &line]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&out), 0o755);
    assert_eq!(mode(&spec_out), 0o644);
    for name in ["report.html", "pareto.svg", "behaviortree.xml", "adaptation.json", "pareto.json", "plan.json"] {
        assert_eq!(mode(&out.join(name)), 0o644, "{name}");
    }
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
