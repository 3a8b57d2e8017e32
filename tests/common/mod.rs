//! Helpers shared by the integration tests: paths, the Python interpreter, the CLI, and an independent
//! closed form.
#![allow(dead_code)]

pub mod fleet;

use orchestrate::assert_near;
use orchestrate::mission::Mission;
use orchestrate::plan::{Plan, Step};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

pub fn spec(name: &str) -> PathBuf {
    root().join("specs").join(format!("{name}.json"))
}

pub fn mission(name: &str) -> Mission {
    orchestrate::files::read_mission(&spec(name)).unwrap()
}

/// The paper's Example 3 plan for the vineyard.
pub fn example3() -> Plan {
    orchestrate::files::read_json::<orchestrate::plan::Plan>(&root().join("tests/fixtures/example3-plan.json")).unwrap()
}

/// A file of the authors' published front (tests/fixtures/published-front, its source named there).
pub fn reference(name: &str) -> PathBuf {
    root().join("tests/fixtures/published-front").join(name)
}

/// The Python interpreter the library runs its drivers with, found as the library finds it
/// (`orchestrate::workers::python::interpreter`: `ORCHESTRATE_PYTHON` if set, else the repository's `.venv`),
/// so that a test calling Python itself (stormpy) uses the same one as the binary.
pub fn python() -> PathBuf {
    orchestrate::workers::python::interpreter()
}

/// The binary under test, as a command to add to.
pub fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_orchestrate"))
}

pub fn orchestrate(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

pub fn orchestrate_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    bin().args(args).envs(env.iter().copied()).output().unwrap()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The names in a folder, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// P[success] and E[cost] of a plan for bounds given by agent and task, computed straight from the
/// plan and the mission (not from the retry model): an agent pays for an action only if every earlier
/// task of its own succeeded; a task with n attempts succeeds w.p. 1-(1-p)^n and costs
/// c * (sum_{k<n} (1-p)^k + (1-p)^n), the last term being the give-up step.
pub fn closed_form(mission: &Mission, plan: &Plan, bounds: &BTreeMap<String, BTreeMap<String, u32>>) -> (f64, f64) {
    let mut agents: Vec<&str> = Vec::new();
    for a in &plan.actions {
        if !agents.contains(&a.agent.as_str()) {
            agents.push(&a.agent);
        }
    }
    let (mut p, mut e) = (1.0, 0.0);
    for agent in agents {
        let mut reach = 1.0;
        for a in plan.actions.iter().filter(|a| a.agent == agent) {
            match &a.step {
                Step::Move { from, to } => e += reach * mission.distance(from, to).unwrap(),
                Step::Do { task, .. } => {
                    let c = mission.capability(agent, task).unwrap();
                    let n = bounds[agent][task] as i32;
                    let f = 1.0 - c.probability_of_success;
                    let attempts: f64 = (0..n).map(|k| f.powi(k)).sum();
                    e += reach * c.cost * (attempts + f.powi(n));
                    reach *= 1.0 - f.powi(n);
                }
            }
        }
        p *= reach;
    }
    (p, e)
}

/// A folder that `synthesize` accepts as an earlier run: the named spec and a plan.
pub fn run_folder(dir: &Path, spec_name: &str, plan: &Plan) -> PathBuf {
    let text = std::fs::read_to_string(spec(spec_name)).unwrap();
    input_folder(&dir.join(format!("{spec_name}-input")), &text, &serde_json::to_string(plan).unwrap())
}

/// The folder `input` holding a spec and a plan as given, for `synthesize --run`.
pub fn input_folder(input: &Path, spec: &str, plan: &str) -> PathBuf {
    std::fs::create_dir_all(input).unwrap();
    std::fs::write(input.join("spec.json"), spec).unwrap();
    std::fs::write(input.join("plan.json"), plan).unwrap();
    input.to_path_buf()
}

/// `orchestrate synthesize --run input --out out --checker native`.
pub fn synthesize_native(input: &Path, out: &Path) -> Output {
    orchestrate(&[
        "synthesize",
        "--run",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--checker",
        "native",
    ])
}

/// (reported (P, E), closed-form (P, E)) of each solution.
pub type Checked = ((f64, f64), (f64, f64));

pub fn closed_form_of(out: &Path, mission: &orchestrate::mission::Mission) -> Vec<Checked> {
    let plan = orchestrate::files::read_json::<orchestrate::plan::Plan>(&out.join("plan.json")).unwrap();
    plan.replay(mission).unwrap();
    let pareto: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("pareto.json")).unwrap()).unwrap();
    pareto["solutions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let bounds: BTreeMap<String, BTreeMap<String, u32>> =
                serde_json::from_value(s["max_attempts"].clone()).unwrap();
            let got = (s["probability_of_success"].as_f64().unwrap(), s["expected_cost"].as_f64().unwrap());
            (got, closed_form(mission, &plan, &bounds))
        })
        .collect()
}

pub fn assert_close(pairs: &[Checked]) {
    assert!(!pairs.is_empty());
    for &((p, e), (q, f)) in pairs {
        assert_near!(p, q, 1e-9 * q.abs().max(1.0), "P {p} vs closed form {q}");
        assert_near!(e, f, 1e-9 * f.abs().max(1.0), "E {e} vs closed form {f}");
    }
}

/// A run folder of the vineyard with the paper's Example 3 plan, synthesised by the binary with the
/// native checker.
pub fn native_vineyard_run(dir: &Path) -> PathBuf {
    let input = run_folder(dir, "vineyard", &example3());
    let out = dir.join("run");
    let o = synthesize_native(&input, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// Which sample of each mission family a heavy equivalence test takes: `ORCHESTRATE_TEST_ROTATION`, or
/// the day, so that successive runs cover every member. Printed, so that a failure can be repeated.
pub fn rotation(test: &str) -> u64 {
    let r = std::env::var("ORCHESTRATE_TEST_ROTATION").ok().and_then(|v| v.parse().ok()).unwrap_or_else(|| {
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs() / 86_400
    });
    eprintln!("{test}: rotation {r} (ORCHESTRATE_TEST_ROTATION={r} repeats this sample)");
    r
}

/// `work` over `items` in two threads (each with its own planner, say), the results in no fixed order.
pub fn side_by_side<T: Sync, R: Send>(items: &[T], work: impl Fn(&[&T]) -> R + Sync) -> Vec<R> {
    let halves: [Vec<&T>; 2] = [items.iter().step_by(2).collect(), items.iter().skip(1).step_by(2).collect()];
    std::thread::scope(|scope| {
        let work = &work;
        let handles: Vec<_> = halves.iter().map(|half| scope.spawn(move || work(half))).collect();
        handles.into_iter().map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
    })
}

/// The next choice of one option per place (`sizes[t]` options at place t), as a number in mixed
/// radix; false once every choice has been given.
pub fn next_choice(choice: &mut [usize], sizes: impl Fn(usize) -> usize) -> bool {
    for (t, c) in choice.iter_mut().enumerate() {
        *c += 1;
        if *c < sizes(t) {
            return true;
        }
        *c = 0;
    }
    false
}

/// The first of these programs on PATH.
pub fn on_path(names: &[&str]) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).flat_map(|d| names.iter().map(move |n| d.join(n))).find(|p| p.is_file())
}
