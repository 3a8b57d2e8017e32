//! Trust on a user's own missions, through the real binary with the real ENHSP and Storm: orchestrate
//! never deletes what it did not write, leaves no process or temporary file behind (timeout, SIGINT,
//! SIGTERM, SIGKILL), takes any id and any number a spec can hold, and refuses bad input with exit 2.

use crate::common::*;
use orchestrate::error::exit;
use serde_json::{Value, json};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// m2 with an edit, written as `dir/name`.
fn spec_file(dir: &Path, name: &str, edit: impl FnOnce(&mut Value)) -> PathBuf {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(spec("m2")).unwrap()).unwrap();
    edit(&mut v);
    let path = dir.join(name);
    std::fs::write(&path, v.to_string()).unwrap();
    path
}

fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// `run --spec IN` or `synthesize --run IN` with the native checker into `out`, which must succeed.
fn native(command: &str, input: &Path, out: &Path) {
    let flag = if command == "run" { "--spec" } else { "--run" };
    let args = [command, flag, input.to_str().unwrap(), "--out", out.to_str().unwrap(), "--checker", "native"];
    let o = bin().args(args).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{args:?}: {}", stderr(&o));
}

// --- 1. data loss -----------------------------------------------------------------------------------

#[test]
fn a_folder_orchestrate_did_not_write_is_refused_before_planning() {
    let dir = tempfile::tempdir().unwrap();
    let mine = dir.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("thesis.tex"), "years of work").unwrap();
    let o =
        bin().args(["run", "--spec", spec("m2").to_str().unwrap(), "--out", mine.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds files that orchestrate did not write"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("[S2]"), "refused before the planner ran: {}", stderr(&o));
    assert_eq!(std::fs::read_to_string(mine.join("thesis.tex")).unwrap(), "years of work");

    // A file as --out, and the working folder (even with --force), are refused the same way.
    let file = dir.path().join("notes.txt");
    std::fs::write(&file, "keep").unwrap();
    let o =
        bin().args(["run", "--spec", spec("m2").to_str().unwrap(), "--out", file.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID));
    assert!(stderr(&o).contains("is a file, not a folder"), "{}", stderr(&o));
    for out in [".", "..", "/"] {
        let o = bin()
            .current_dir(&mine)
            .args(["run", "--spec", spec("m2").to_str().unwrap(), "--out", out, "--force"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(exit::INVALID), "--out {out}: {}", stderr(&o));
        assert!(stderr(&o).contains("must be a folder of its own"), "{}", stderr(&o));
    }
    assert_eq!(files(&mine), ["thesis.tex"]);
    assert_eq!(files(dir.path()), ["mine", "notes.txt"], "no temporary folder left");
}

#[test]
fn a_spec_whose_name_is_dots_writes_to_its_own_folder() {
    // The stem of "...json" is "..": out/.. is the working folder, which must survive.
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_file(dir.path(), "...json", |_| {});
    std::fs::write(dir.path().join("data.csv"), "1,2").unwrap();
    let o = bin()
        .current_dir(dir.path())
        .args(["run", "--spec", spec.to_str().unwrap(), "--checker", "native"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    assert_eq!(files(dir.path()), ["...json", "data.csv", "out"]);
    assert_eq!(files(&dir.path().join("out")), ["mission"]);
    let run: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("out/mission/run.json")).unwrap()).unwrap();
    assert_eq!(run["mission"], "..", "the mission keeps its name; only the folder is made safe");
}

#[test]
fn synthesize_never_replaces_the_run_it_reads_and_force_replaces_only_other_folders() {
    let dir = tempfile::tempdir().unwrap();
    let run_dir = dir.path().join("run");
    native("run", &spec("m2"), &run_dir);
    std::fs::write(run_dir.join("adaptation.json"), "{\"decisions\": []}\n").unwrap();
    for force in [false, true] {
        let mut args = vec!["synthesize", "--run", run_dir.to_str().unwrap(), "--out", run_dir.to_str().unwrap()];
        if force {
            args.push("--force");
        }
        let o = bin().args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
        assert!(stderr(&o).contains("which this run reads"), "{}", stderr(&o));
        assert!(run_dir.join("adaptation.json").exists());
    }
    // A second run into its own folder replaces it; --force replaces a user's folder on request.
    let o = bin()
        .args(["synthesize", "--run", run_dir.to_str().unwrap(), "--out", dir.path().join("again").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    let theirs = dir.path().join("theirs");
    std::fs::create_dir(&theirs).unwrap();
    std::fs::write(theirs.join("x"), "").unwrap();
    let args = ["synthesize", "--run", run_dir.to_str().unwrap(), "--out", theirs.to_str().unwrap(), "--force"];
    let o = bin().args(args).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    assert!(!theirs.join("x").exists() && theirs.join("pareto.json").exists());
}

// --- 2. processes and leftovers --------------------------------------------------------------------

/// The pids of live processes whose environment holds `ORCHESTRATE_TEST_MARK=mark` (orchestrate's
/// descendants inherit it, wherever they were re-parented), with their command names.
fn marked(mark: &str) -> Vec<(u32, String)> {
    let needle = format!("ORCHESTRATE_TEST_MARK={mark}\0").into_bytes();
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(pid) = entry.file_name().to_str().and_then(|n| n.parse::<u32>().ok()) else { continue };
        let Ok(environ) = std::fs::read(entry.path().join("environ")) else { continue };
        let stat = std::fs::read_to_string(entry.path().join("stat")).unwrap_or_default();
        let zombie = stat.rsplit_once(')').is_some_and(|(_, rest)| rest.trim_start().starts_with('Z'));
        if !zombie && environ.windows(needle.len()).any(|w| w == needle.as_slice()) {
            let comm = std::fs::read_to_string(entry.path().join("comm")).unwrap_or_default();
            out.push((pid, comm.trim().to_string()));
        }
    }
    out
}

/// Waits until `done` holds, for at most `limit`.
fn wait_for(limit: Duration, mut done: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        if done() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    done()
}

/// A run of `spec_path` marked for `marked`, with a private TMPDIR, its output in `dir/out`.
fn marked_run(dir: &Path, spec_path: &Path, mark: &str, extra: &[&str]) -> Command {
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let mut c = bin();
    c.args(["run", "--spec", spec_path.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()])
        .args(extra)
        .env("ORCHESTRATE_TEST_MARK", mark)
        .env("TMPDIR", &tmp)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// Nothing of the run is left: no process, no temporary file, no half-written folder.
fn assert_nothing_left(dir: &Path, mark: &str, files_too: bool) {
    assert!(wait_for(Duration::from_secs(10), || marked(mark).is_empty()), "still alive: {:?}", marked(mark));
    if files_too {
        assert_eq!(files(&dir.join("tmp")), Vec::<String>::new(), "temporary files left");
        assert_eq!(files(dir), ["tmp"], "an output folder was left");
    }
}

/// A generated mission that keeps SymK's search busy for seconds, written into `dir`.
fn large_mission(dir: &Path) -> PathBuf {
    let large = dir.join("g20x4.json");
    let o =
        bin().args(["generate", "--tasks", "20", "--agents", "4", "--out", large.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    large
}

#[test]
#[ignore = "heavy: waits out two 3 s planner timeouts, ENHSP and SymK (~9 s)"]
fn a_planner_timeout_ends_the_engine_and_leaves_only_the_spec_and_the_engines_log() {
    let scratch = tempfile::tempdir().unwrap();
    for (engine, spec_path) in [("enhsp-opt", spec("vineyard")), ("symk-opt", large_mission(scratch.path()))] {
        let dir = tempfile::tempdir().unwrap();
        let mark = format!("timeout-{engine}-{}", std::process::id());
        let o = marked_run(dir.path(), &spec_path, &mark, &["--planner", engine, "--planner-timeout", "3"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(exit::TIMEOUT), "{engine}: {}", stderr(&o));
        assert!(stderr(&o).contains(&format!("the planner {engine} timed out after 3 s")), "{}", stderr(&o));
        assert_nothing_left(dir.path(), &mark, false);
        assert_eq!(files(&dir.path().join("tmp")), Vec::<String>::new(), "temporary files left");
        // The folder keeps the spec and what the engines said, no partial folder beside it.
        assert_eq!(files(dir.path()), ["out", "tmp"]);
        let kept: Vec<String> = files(&dir.path().join("out")).into_iter().filter(|f| !f.starts_with('.')).collect();
        assert!(
            kept.iter().all(|f| f == "spec.json" || f == "planner.log") && kept.contains(&"spec.json".into()),
            "{kept:?}"
        );
    }
}

#[test]
#[ignore = "heavy: six runs of ENHSP and SymK, each stopped by a signal once planning (~9 s)"]
fn a_signal_during_planning_ends_every_process() {
    // ENHSP's JVM runs in a session of its own; SymK's search is a grandchild of the worker (a 20-task
    // mission keeps it busy for seconds).
    let scratch = tempfile::tempdir().unwrap();
    let large = large_mission(scratch.path());
    for (engine, process, spec_path) in [("enhsp-opt", "java", spec("vineyard")), ("symk-opt", "downward", large)] {
        for (signal, code) in [libc::SIGTERM, libc::SIGINT, libc::SIGKILL].map(|s| (s, exit::SIGNALLED + s)) {
            let dir = tempfile::tempdir().unwrap();
            let mark = format!("signal-{engine}-{signal}-{}", std::process::id());
            let mut child = marked_run(dir.path(), &spec_path, &mark, &["--planner", engine]).spawn().unwrap();
            let started = wait_for(Duration::from_secs(60), || marked(&mark).iter().any(|(_, c)| c == process));
            assert!(started, "{engine}'s {process} never started: {:?}", marked(&mark));
            // SAFETY: a signal to our own child.
            unsafe {
                libc::kill(child.id() as libc::pid_t, signal);
            }
            let status = child.wait().unwrap();
            use std::os::unix::process::ExitStatusExt;
            let got = status.code().or(status.signal().map(|s| exit::SIGNALLED + s));
            assert_eq!(got, Some(code), "{engine}, signal {signal}");
            // SIGKILL gives orchestrate no chance to tidy its files; its processes must end all the same.
            assert_nothing_left(dir.path(), &mark, signal != libc::SIGKILL);
        }
    }
}

#[test]
fn a_signal_during_an_a3_replan_ends_every_process() {
    // On the paper's Example 3 plan, worker2 below a new gamma of 0.9 for t3l9 forces a re-plan (A3).
    let dir = tempfile::tempdir().unwrap();
    let input = run_folder(dir.path(), "vineyard", &example3());
    let run_dir = dir.path().join("run");
    native("synthesize", &input, &run_dir);
    let mark = format!("a3-{}", std::process::id());
    let mut child = bin()
        .args(["adapt", "--run", run_dir.to_str().unwrap(), "--events", "-", "--planner", "enhsp-opt"])
        .env("ORCHESTRATE_TEST_MARK", &mark)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    // worker2's t3l9 falls below the new gamma: only a new allocation (A3) can meet it.
    writeln!(
        stdin,
        r#"{{"time": 1, "change": "agent_probability", "agent": "worker2", "task": "t3l9", "value": 0.89}}"#
    )
    .unwrap();
    writeln!(stdin, r#"{{"time": 2, "change": "assignment_threshold", "value": 0.9}}"#).unwrap();
    let java = wait_for(Duration::from_secs(60), || marked(&mark).iter().any(|(_, c)| c == "java"));
    assert!(java, "A3 never started ENHSP: {:?}", marked(&mark));
    // SAFETY: a signal to our own child.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
    }
    assert_eq!(child.wait().unwrap().code(), Some(exit::SIGNALLED + libc::SIGTERM));
    drop(stdin);
    assert_nothing_left(dir.path(), &mark, false);
}

// --- 3. names ----------------------------------------------------------------------------------------

/// m2 with ids no model language takes as they are: upper case, keywords of PRISM and PDDL, spaces,
/// non-ASCII letters, an agent and a location of one name, and ids that would collide once rendered.
fn awkward_ids(v: &mut Value) {
    let text = v.to_string();
    let renames = [
        ("\"worker1\"", "\"Worker-1\""),
        ("\"r1\"", "\"module\""),
        ("\"l1\"", "\"init\""),
        ("\"l2\"", "\"Feld Ä.2\""),
        ("\"l3\"", "\"module \\\" x\""),
        ("\"l4\"", "\"move\""),
        ("\"l5\"", "\"location\""),
        ("\"l6\"", "\"worker1\""),
        ("\"t3l3\"", "\"T3-L3\""),
        ("\"t3l6\"", "\"t3_l3\""),
    ];
    let mut text = text;
    for (from, to) in renames {
        text = text.replace(from, to);
    }
    *v = serde_json::from_str(&text).unwrap();
}

#[test]
fn any_ids_plan_verify_and_come_back_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_file(dir.path(), "Ä mission.json", awkward_ids);
    let mission = orchestrate::files::read_mission(&spec).unwrap();
    let evolve = regex::Regex::new(r"evolve int (\w+) \[1\.\.\d+\];").unwrap();
    for checker in ["storm", "native"] {
        let out = dir.path().join(checker);
        let o = bin()
            .args(["run", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--checker", checker])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(exit::SUCCESS), "{checker}: {}", stderr(&o));
        assert_close(&closed_form_of(&out, &mission));
        let plan = std::fs::read_to_string(out.join("plan.json")).unwrap();
        assert!(plan.contains("\"Worker-1\"") || plan.contains("\"module\""), "{plan}");
        let pareto: Value = serde_json::from_str(&std::fs::read_to_string(out.join("pareto.json")).unwrap()).unwrap();
        let agents: Vec<&String> = pareto["solutions"][0]["max_attempts"].as_object().unwrap().keys().collect();
        assert!(agents.iter().all(|a| ["Worker-1", "module"].contains(&a.as_str())), "{agents:?}");
        // model.pm is valid PRISM once its `evolve` bounds are fixed: Storm parses it.
        let model = std::fs::read_to_string(out.join("model.pm")).unwrap();
        assert!(model.contains("\"Worker-1\""), "the header maps the symbols back:\n{model}");
        let fixed = evolve.replace_all(&model, "const int $1 = 1;");
        std::fs::write(dir.path().join("fixed.pm"), fixed.as_ref()).unwrap();
        let parse = Command::new(python())
            .args(["-c", "import stormpy, sys; stormpy.parse_prism_program(sys.argv[1])"])
            .arg(dir.path().join("fixed.pm"))
            .output()
            .unwrap();
        assert!(parse.status.success(), "Storm rejects model.pm: {}", stderr(&parse));
        assert!(out.join("Ä mission_NSGAII_Front").exists(), "{:?}", files(&out));
    }
}

#[test]
fn a_mission_name_from_run_json_cannot_write_outside_out() {
    let dir = tempfile::tempdir().unwrap();
    let planned = dir.path().join("planned");
    native("run", &spec("m2"), &planned);
    let input = run_folder(
        dir.path(),
        "m2",
        &orchestrate::files::read_json::<orchestrate::plan::Plan>(&planned.join("plan.json")).unwrap(),
    );
    std::fs::write(
        input.join("run.json"),
        json!({"mission": "../../x\nnewline", "versions": {"orchestrate": "0"}}).to_string(),
    )
    .unwrap();
    let out = dir.path().join("deep/out");
    native("synthesize", &input, &out);
    assert!(out.join("_.._x_newline_NSGAII_Front").exists(), "{:?}", files(&out));
    assert!(!dir.path().join("x").exists() && !dir.path().join("deep/x").exists());
    let model = std::fs::read_to_string(out.join("model.pm")).unwrap();
    assert!(model.starts_with("// Retry model of the plan for mission \"../../x\\nnewline\", rendered"), "{model}");
}

// --- 4. numbers ---------------------------------------------------------------------------------------

#[test]
#[ignore = "heavy: ten runs at the number limits (~4 s)"]
fn tiny_and_huge_numbers_reach_every_tool_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_file(dir.path(), "tiny.json", |v| {
        v["paths"][0]["distance"] = json!(5e-05);
        v["paths"][1]["distance"] = json!(123456789.125);
        // A task type t4 at l4 that the worker does surely and the robot almost never: an unused
        // capability, far below gamma, whose PSuccess the problem still states.
        v["tasks"].as_array_mut().unwrap().push(json!({"id": "t4", "instances": [{"id": "t4l4", "location": "l4"}]}));
        v["agents"][0]["tasks"].as_array_mut().unwrap().push(json!(
            {"type": "t4", "probability_of_success": 1, "cost": 2.5e-06, "number_of_retries": 3}));
        v["agents"][1]["tasks"].as_array_mut().unwrap().push(json!(
            {"type": "t4", "probability_of_success": 9e-05, "cost": 1e-07, "number_of_retries": 2}));
    });
    let mission = orchestrate::files::read_mission(&spec).unwrap();
    // cpsat (auto) rounds the distances at its resolution, and says so in run.json.
    let out = dir.path().join("out");
    let o = bin().args(["run", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    assert_close(&closed_form_of(&out, &mission));
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let s2 = &run["stages"]["S2"]["planner"];
    assert_eq!((s2["engine"].as_str(), s2["scaling"]["exact"].as_bool()), (Some("cpsat"), Some(false)), "{s2}");
    assert!(s2["tolerance"].as_f64().unwrap() > 0.0, "{s2}");
    // ENHSP reads them exactly, written without exponents.
    let out = dir.path().join("enhsp");
    let args = ["run", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap(), "--planner", "enhsp-opt"];
    let o = bin().args(args).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    assert_close(&closed_form_of(&out, &mission));
    let problem = std::fs::read_to_string(out.join("problem.pddl")).unwrap();
    assert!(problem.contains(" 0.00005)") && problem.contains(" 0.00009)"), "{problem}");
    assert!(!regex::Regex::new(r"\de-?\d").unwrap().is_match(&problem), "no exponent form:\n{problem}");
}

#[test]
fn numbers_no_tool_can_take_are_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    // worker1's t3, which m2's tasks use (its t1 has no instance, so any cost there is harmless).
    let huge = spec_file(dir.path(), "huge.json", |v| v["agents"][0]["tasks"][1]["cost"] = json!(1e308));
    let two_paths = spec_file(dir.path(), "two.json", |v| {
        let mut p = v["paths"][0].clone();
        p["distance"] = json!(7);
        v["paths"].as_array_mut().unwrap().push(p);
    });
    let m2 = spec("m2");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["run", "--spec", huge.to_str().unwrap()], "agents[0].tasks[1].cost: 1000000000"),
        (vec!["run", "--spec", two_paths.to_str().unwrap()], "a second path between"),
        (vec!["run", "--spec", m2.to_str().unwrap(), "--planner-timeout", "nan"], "--planner-timeout"),
        (vec!["run", "--spec", m2.to_str().unwrap(), "--planner-timeout", "inf"], "--planner-timeout"),
        (vec!["run", "--spec", m2.to_str().unwrap(), "--planner-timeout", "1e30"], "--planner-timeout"),
        (vec!["run", "--spec", m2.to_str().unwrap(), "--planner-timeout=-1"], "--planner-timeout"),
        (vec!["run", "--spec", m2.to_str().unwrap(), "--checker-timeout", "nan"], "--checker-timeout"),
        (vec!["run", "--spec", m2.to_str().unwrap(), "--population", "0"], "--population"),
        (vec!["baseline", "--spec", m2.to_str().unwrap(), "--timeout", "inf"], "--timeout"),
    ];
    for (args, says) in cases {
        let o = bin().current_dir(dir.path()).args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(exit::INVALID), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("[S2]"), "refused before planning: {}", stderr(&o));
    }
    assert!(!dir.path().join("out").exists());
}

// --- 8. smaller ---------------------------------------------------------------------------------------

#[test]
fn files_that_are_not_utf8_json_specs_are_input_errors() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(spec("m2")).unwrap().replace("0.95", "1.3");
    let utf16: Vec<u8> = [0xFF, 0xFE].into_iter().chain(text.encode_utf16().flat_map(u16::to_le_bytes)).collect();
    std::fs::write(dir.path().join("utf16.json"), utf16).unwrap();
    std::fs::write(dir.path().join("latin1.json"), b"{\"locations\": [{\"id\": \"Gr\xfcn\"}]}").unwrap();
    std::fs::write(dir.path().join("bom.json"), format!("\u{feff}{text}")).unwrap();
    std::fs::write(dir.path().join("array.json"), "[[], [], [], [], {}]").unwrap();
    std::fs::write(dir.path().join("escape.json"), text.replace("\"l1\"", "\"l1\\u001b[31m\"")).unwrap();
    let path = |n: &str| dir.path().join(n).display().to_string();
    let cases = [
        (path("utf16.json"), "is UTF-16 text; save it as UTF-8"),
        (path("latin1.json"), "is not UTF-8 text: byte 0xFC at line 1"),
        (path("bom.json"), "constraints.mission_probability_of_success: 1.3 is not in (0, 1]"),
        (path("array.json"), "spec: expected an object, found an array"),
        (dir.path().display().to_string(), "is a folder, not a file"),
        ("/dev/zero".to_string(), "is not a regular file"),
        (path("escape.json"), "\\u{1b}[31m"),
    ];
    for (spec, says) in cases {
        let o = bin().current_dir(dir.path()).args(["run", "--spec", &spec]).output().unwrap();
        assert_eq!(o.status.code(), Some(exit::INVALID), "{spec}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{spec}: {}", stderr(&o));
        assert!(!stderr(&o).contains('\u{1b}'), "a control character echoed raw");
    }
}

#[test]
fn an_interpreter_that_is_not_python_is_an_environment_error() {
    let dir = tempfile::tempdir().unwrap();
    let o = bin()
        .args(["run", "--spec", spec("m2").to_str().unwrap(), "--out", dir.path().join("o").to_str().unwrap()])
        .env("ORCHESTRATE_PYTHON", "/bin/false")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(exit::INVALID), "{}", stderr(&o));
    assert!(stderr(&o).contains("/bin/false exited (exit status: 1) without an answer"), "{}", stderr(&o));
    assert!(stderr(&o).contains("fix: bash scripts/setup.sh"), "{}", stderr(&o));
}

#[test]
fn a_baseline_with_a_billion_retries_is_too_large_before_it_is_rendered() {
    let dir = tempfile::tempdir().unwrap();
    let spec =
        spec_file(dir.path(), "huge.json", |v| v["agents"][1]["tasks"][1]["number_of_retries"] = json!(1_000_000_000));
    let out = dir.path().join("b");
    let o =
        bin().args(["baseline", "--spec", spec.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(exit::SUCCESS), "{}", stderr(&o));
    let result: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("pareto-baseline.json")).unwrap()).unwrap();
    assert_eq!(result["status"], "too large");
    assert!(!out.join("mdp.pm").exists(), "a billion commands are not written out");
}
