//! report.html from a hand-made output folder: the page's text, then the page as headless chromium
//! loads it, and proof that loading it makes no network request. Without chromium the browser test
//! fails, unless ORCHESTRATE_SKIP_BROWSER=1 lets it skip (saying so).

use orchestrate::assert_near;
use orchestrate::checker::{CheckerKind, Composition};
use orchestrate::plan::{Action, Plan, Step};
use orchestrate::record::{ParetoReport, ReportedSolution};
use orchestrate::report::html::write_report;
use orchestrate::search::SearchKind;
use regex::Regex;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SPEC: &str = "vine<yard> & co";

fn solution(p: f64, cost: f64, p_succ: f64, [t1, t3, t2, t4]: [u32; 4]) -> ReportedSolution {
    let mut max_attempts = BTreeMap::new();
    max_attempts.insert("w1".to_string(), BTreeMap::from([("t1".to_string(), t1), ("t3".to_string(), t3)]));
    max_attempts.insert("r1".to_string(), BTreeMap::from([("t2".to_string(), t2), ("t4".to_string(), t4)]));
    ReportedSolution {
        probability_of_success: p,
        expected_cost: cost,
        feasible: p >= p_succ,
        merged: None,
        makespan: None,
        max_attempts,
    }
}

fn plan() -> Plan {
    let mv = |agent: &str, from: &str, to: &str| (agent.to_string(), Step::Move { from: from.into(), to: to.into() });
    let task =
        |agent: &str, task: &str, at: &str| (agent.to_string(), Step::Do { task: task.into(), location: at.into() });
    let steps = [
        mv("w1", "l1", "l2"),
        task("w1", "t1", "l2"),
        mv("r1", "l0", "l1"),
        task("r1", "t2", "l1"),
        task("w1", "t3", "l2"),
        mv("w1", "l2", "l3"),
        mv("r1", "l1", "l2"),
        task("r1", "t4", "l2"),
    ];
    let actions = steps.into_iter().enumerate().map(|(index, (agent, step))| Action { index, agent, step }).collect();
    Plan { planner: "hand".into(), actions }
}

/// An output folder as a run leaves it: four solutions (one infeasible), the second deployed with two
/// retries allowed (t1 and t3), and an adaptation log.
fn output_folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let p_succ = 0.9;
    let report = ParetoReport {
        schema_version: Default::default(),
        spec: SPEC.into(),
        mission_probability_of_success: p_succ,
        checker: CheckerKind::Native,
        composition: Composition::PerAgent,
        search: SearchKind::Exact,
        deployed: Some(1),
        solutions: vec![
            solution(0.80, 10.0, p_succ, [1, 1, 1, 1]),
            solution(0.92, 12.0, p_succ, [2, 2, 1, 1]),
            solution(0.96, 14.5, p_succ, [2, 2, 2, 2]),
            solution(0.99, 19.0, p_succ, [3, 3, 3, 3]),
        ],
    };
    let run = json!({
        "schema_version": orchestrate::record::SCHEMA_VERSION,
        "mission": "hand",
        "config": {"synthesized_from": "hand", "checker": "native", "composition": "per-agent", "search": "exact",
                   "population": 30, "evaluations": 150, "preference": "cost"},
        "seed": 7,
        "versions": {"orchestrate": "0.1.0", "planner": "hand"},
        "stages": {
            "S0": {"seconds": 0.0012}, "S1": {"seconds": 0.004}, "S2": {"seconds": 1.25}, "S3": {"seconds": 0.02},
            "S4": {"seconds": 3.5, "evaluations": 4321, "cache_hits": 17, "checks": 40, "states": 96, "transitions": 180}
        },
        "quality": {"hypervolume": 0.8125, "exact_front": "computed: 4 points in 0.001 s"}
    });
    let adaptation = json!({"schema_version": orchestrate::record::SCHEMA_VERSION, "decisions": [{
        "time": 3, "changes": [{"change": "agent_probability", "agent": "r1", "task": "t2", "value": 0.8}],
        "decision": "A2", "stages": ["S3", "S4"],
        "probability_of_success": 0.93, "expected_cost": 13.25, "latency_ms": 41.5,
        "deployed": {"plan": "plan.json", "max_attempts": {"r1": {"t2": 3}}}
    }]});
    let write = |name: &str, value: &Value| {
        std::fs::write(dir.path().join(name), serde_json::to_string_pretty(value).unwrap()).unwrap()
    };
    write("pareto.json", &serde_json::to_value(&report).unwrap());
    write("plan.json", &serde_json::to_value(plan()).unwrap());
    write("run.json", &run);
    // The mission the plan replays against (the report refuses a plan that does not).
    let capability =
        |kind: &str| json!([{"type": kind, "probability_of_success": 0.9, "cost": 1, "number_of_retries": 3}]);
    let spec = json!({
        "locations": [{"id": "l0"}, {"id": "l1"}, {"id": "l2"}, {"id": "l3"}],
        "paths": [{"start_location": "l0", "end_location": "l1", "distance": 1},
                  {"start_location": "l1", "end_location": "l2", "distance": 1},
                  {"start_location": "l2", "end_location": "l3", "distance": 1}],
        "tasks": [{"id": "a", "instances": [{"id": "t1", "location": "l2"}, {"id": "t3", "location": "l2"}]},
                  {"id": "b", "instances": [{"id": "t2", "location": "l1"}, {"id": "t4", "location": "l2"}]}],
        "agents": [{"id": "w1", "type": "human", "initial_location": "l1", "tasks": capability("a")},
                   {"id": "r1", "type": "robot", "initial_location": "l0", "tasks": capability("b")}],
        "constraints": {"mission_probability_of_success": 0.9, "min_assignment_probability": 0.5}
    });
    write("spec.json", &spec);
    write("adaptation.json", &adaptation);
    dir
}

fn count(text: &str, needle: &str) -> usize {
    text.matches(needle).count()
}

/// (index, feasible, cx, cy) of each point of the front.
fn points(svg: &str) -> Vec<(usize, bool, f64, f64)> {
    let re =
        Regex::new(r#"<circle class="point (feasible|infeasible)" data-index="(\d+)" cx="([-\d.]+)" cy="([-\d.]+)""#)
            .unwrap();
    re.captures_iter(svg)
        .map(|c| (c[2].parse().unwrap(), &c[1] == "feasible", c[3].parse().unwrap(), c[4].parse().unwrap()))
        .collect()
}

#[test]
fn report_is_one_self_contained_page_with_both_charts() {
    let dir = output_folder();
    write_report(dir.path()).unwrap();
    let svg = std::fs::read_to_string(dir.path().join("pareto.svg")).unwrap();
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();

    assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"pareto-plot\""), "{svg}");
    for id in ["pareto-front", "psucc-line", "psucc-label", "feasible-region", "deployed", "x-label", "y-label"] {
        assert_eq!(count(&svg, &format!("id=\"{id}\"")), 1, "pareto.svg has one #{id}");
        assert_eq!(count(&html, &format!("id=\"{id}\"")), 1, "report.html has one #{id}");
    }
    assert!(html.contains("<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"timeline\""));

    // One circle per solution, coloured by feasibility, and the deployed one ringed.
    let pts = points(&svg);
    assert_eq!(pts.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>(), vec![(0, false), (1, true), (2, true), (3, true)]);
    assert_eq!(count(&svg, "class=\"point "), 4);
    assert!(svg.contains("<g id=\"deployed\" data-index=\"1\">"));

    // The p_succ line sits where the points' own scale puts P = 0.9: between the infeasible point and the
    // feasible ones, at the linear interpolation of their heights.
    let line =
        Regex::new(r#"id="psucc-line" data-p="0.9" x1="[-\d.]+" y1="([-\d.]+)" x2="[-\d.]+" y2="([-\d.]+)""#).unwrap();
    let c = line.captures(&svg).expect("psucc-line with its p");
    let (y1, y2): (f64, f64) = (c[1].parse().unwrap(), c[2].parse().unwrap());
    assert_eq!(y1, y2, "horizontal");
    let (low, high) = (pts[0].3, pts[3].3);
    let expected = low + (0.9 - 0.80) / (0.99 - 0.80) * (high - low);
    assert_near!(y1, expected, 0.05, "p_succ line at y {y1}, expected {expected}");
    assert!(
        pts.iter().all(|&(_, feasible, _, cy)| feasible == (cy < y1)),
        "feasible points above the line, others below"
    );
    // Cost grows to the right.
    assert!(pts.windows(2).all(|w| w[0].2 < w[1].2));

    // The timeline: 8 actions, one attempt each in the nominal schedule, and one retry slot each for t1
    // and t3, the deployed plan's bounds of 2.
    assert_eq!(count(&html, "<g class=\"agent-row\""), 2);
    assert_eq!(count(&html, "<g class=\"action move\""), 4);
    assert_eq!(count(&html, "<g class=\"action task\""), 4);
    assert_eq!(count(&html, "class=\"attempt "), 8);
    assert_eq!(count(&html, "class=\"slot task\""), 2);
    assert!(html.contains(">l1→l2</text>") && html.contains(">t4</text>"));

    // Tables: the deployed row highlighted, every stage timed, S4's counts, the adaptation log.
    assert_eq!(count(&html, "<tr class=\"deployed\">"), 1);
    assert_eq!(count(&html, "<tr class=\"infeasible\">"), 1);
    assert!(html.contains("<th colspan=\"2\">r1</th><th colspan=\"2\">w1</th>"));
    for stage in ["S0", "S1", "S2", "S3", "S4"] {
        assert!(html.contains(&format!("<td>{stage}</td>")), "stage {stage}");
    }
    assert!(html.contains(">4321</td>") && html.contains(">evaluations</th>"));
    assert!(html.contains("id=\"adaptation-table\"") && html.contains(">41.5</td>"));

    // Text is escaped, in the SVG and the page alike.
    assert!(svg.contains("vine&lt;yard&gt; &amp; co") && !svg.contains(SPEC));
    assert!(html.contains("vine&lt;yard&gt; &amp; co") && !html.contains(SPEC));
    assert!(html.contains("<td>agent_probability</td>"));

    // Nothing to fetch: no scripts, no links, no URLs but the SVG namespace.
    let rest = html.replace("http://www.w3.org/2000/svg", "");
    for banned in ["http://", "https://", "<script", "<link", "<img", "url(", "@import", " src=", " href="] {
        assert!(!rest.contains(banned), "report.html contains {banned}");
    }
    assert!(!svg.replace("http://www.w3.org/2000/svg", "").contains("://"));
}

/// The solution of a front whose bounds a decision deployed.
fn solution_of(front: &Path, decision: &Value) -> Option<usize> {
    let front: Value = serde_json::from_str(&std::fs::read_to_string(front).unwrap()).unwrap();
    front["solutions"]
        .as_array()
        .unwrap()
        .iter()
        .position(|s| s["max_attempts"] == decision["deployed"]["max_attempts"])
}

fn adapted(run: &Path, events: &[Value]) -> (String, String, Vec<Value>) {
    let file = run.join("events.json");
    std::fs::write(&file, serde_json::to_string(events).unwrap()).unwrap();
    let o = crate::common::orchestrate(&["adapt", "--run", run.to_str().unwrap(), "--events", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", crate::common::stderr(&o));
    let read = |name: &str| std::fs::read_to_string(run.join(name)).unwrap();
    let log: Value = serde_json::from_str(&read("adaptation.json")).unwrap();
    (read("report.html"), read("pareto.svg"), log["decisions"].as_array().unwrap().clone())
}

#[test]
fn after_adapt_the_page_shows_the_plan_deployed_last_and_what_ran_before_it() {
    let dir = tempfile::tempdir().unwrap();
    let run = crate::common::native_vineyard_run(dir.path());
    let rq2: Vec<Value> =
        serde_json::from_str(&std::fs::read_to_string(crate::common::spec("vineyard-rq2-events")).unwrap()).unwrap();
    let plan: Plan = serde_json::from_str(&std::fs::read_to_string(run.join("plan.json")).unwrap()).unwrap();
    let first =
        serde_json::from_str::<Value>(&std::fs::read_to_string(run.join("pareto.json")).unwrap()).unwrap()["deployed"]
            .clone();

    // The first failure makes an A1: its choice is squared on the run's front, beside the first ring.
    let (html, svg, decisions) = adapted(&run, &rq2[..1]);
    assert_eq!(decisions[0]["decision"], "A1");
    let k = solution_of(&run.join("pareto.json"), &decisions[0]).expect("A1 deploys a solution of the set");
    assert_ne!(json!(k), first);
    assert!(svg.contains(&format!("<g id=\"deployed-last\" data-index=\"{k}\">")), "{svg}");
    assert!(svg.contains(&format!("<g id=\"deployed\" data-index=\"{first}\">")));
    assert!(
        html.contains(&format!(
            "Deployed last, by the decision at 1 (A1): plan.json, solution #{k} of the run&#x27;s front"
        )),
        "{html}"
    );
    // No re-plan: the run's plan, its failed attempt of t1l4 drawn beside the others' first ones.
    let tasks = plan.actions.iter().filter(|a| matches!(a.step, Step::Do { .. })).count();
    assert_eq!(count(&html, "class=\"attempt task\""), tasks + 1);
    assert_eq!(count(&html, "class=\"replan\""), 0);

    // All of RQ2: the A3 at 10 deploys its re-plan, squared on that re-plan's own front.
    let (html, svg, decisions) = adapted(&run, &rq2);
    let last = decisions.last().unwrap();
    assert_eq!((last["time"].clone(), last["decision"].clone()), (json!(10), json!("A3")));
    let j = solution_of(&run.join("a3-t10/pareto.json"), last).expect("A3 deploys a solution of its front");
    assert!(!svg.contains("deployed-last"), "the run's front holds no plan deployed last");
    assert_eq!(count(&html, &format!("<g id=\"deployed-last\" data-index=\"{j}\">")), 1);
    assert!(html.contains("id=\"replan-front\"") && html.contains("(A3): a3-t10&#x2f;plan.json"));
    // What ran until 10: each task once, done before or in the re-plan; every agent resumes where its
    // last move took it; the failed attempts of t1l4 are there.
    let executed = last["executed"].as_array().unwrap();
    let replan: Plan = serde_json::from_str(&std::fs::read_to_string(run.join("a3-t10/plan.json")).unwrap()).unwrap();
    let derived: Value = serde_json::from_str(&std::fs::read_to_string(run.join("a3-t10/spec.json")).unwrap()).unwrap();
    let done: Vec<&str> = executed
        .iter()
        .filter(|e| e["kind"] == "do" && e.get("abandoned").is_none())
        .map(|e| e["task"].as_str().unwrap())
        .collect();
    let mut every: Vec<String> =
        done.iter().map(|t| t.to_string()).chain(replan.tasks().map(|(_, t)| t.to_string())).collect();
    every.sort();
    let mut planned: Vec<String> = plan.tasks().map(|(_, t)| t.to_string()).collect();
    planned.sort();
    assert_eq!(every, planned, "each task once, before the re-plan or in it");
    for agent in derived["agents"].as_array().unwrap() {
        let id = agent["id"].as_str().unwrap();
        let moved = executed.iter().rev().find(|e| e["agent"] == id && e["kind"] == "move");
        if let Some(m) = moved {
            assert_eq!(m["to"], agent["initial_location"], "{id}");
        }
    }
    assert!(executed.iter().all(|e| e["attempts"].as_array().unwrap().iter().all(|t| t.as_f64().unwrap() <= 10.0)));
    let t1l4 = executed.iter().find(|e| e["task"] == "t1l4").unwrap();
    assert_eq!(t1l4["attempts"].as_array().unwrap().len(), 3, "two failures and the success");
    // The timeline: what ran faded, the re-plan's actions after the line at 10.
    assert_eq!(count(&html, "<g class=\"replan\" data-time=\"10\">"), 1);
    let faded = count(&html, " executed\" opacity=") + count(&html, " abandoned\" opacity=");
    assert_eq!(faded, executed.len());
    let drawn =
        count(&html, "<g class=\"action move\" data-index") + count(&html, "<g class=\"action task\" data-index");
    assert_eq!(drawn, replan.actions.len());
}

#[test]
fn schedule_json_when_present_gives_the_attempts() {
    let dir = output_folder();
    // t1 took three attempts (actions are tried 1, 3, 1, ... times).
    let mut attempts = vec![1; 8];
    attempts[1] = 3;
    let spec = std::fs::read_to_string(dir.path().join("spec.json")).unwrap();
    let mission = orchestrate::mission::Mission::parse("spec", &spec).unwrap();
    let schedule = orchestrate::plan::schedule::Schedule::new(&mission, &plan(), &attempts);
    std::fs::write(dir.path().join("schedule.json"), serde_json::to_string(&schedule).unwrap()).unwrap();
    // Without an adaptation log, which would draw what it reports instead.
    std::fs::remove_file(dir.path().join("adaptation.json")).unwrap();
    write_report(dir.path()).unwrap();
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    // Ten attempts made; t1 used beyond its bound of 2 leaves it no slot, t3 keeps one.
    assert_eq!(count(&html, "class=\"attempt "), 10);
    assert_eq!(count(&html, "class=\"slot task\""), 1);
    assert!(html.contains("the attempts of schedule.json"));
}

/// Loads `page` in headless chromium with every host name unresolvable (so nothing can leave the
/// machine) and a network log; returns the dumped DOM and the http(s) URLs requested on behalf of the
/// page. Chromium's own background requests are told apart by their network isolation key: a request
/// the page makes is keyed by the page's top-frame site, file://.
fn load_in_chromium(chromium: &Path, work: &Path, name: &str, page: &Path) -> (String, Vec<String>) {
    let netlog = work.join(format!("{name}.netlog.json"));
    let (dom, err) = (work.join(format!("{name}.dom")), work.join(format!("{name}.stderr")));
    let mut child = Command::new(chromium)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking"])
        .arg(format!("--user-data-dir={}", work.join(format!("{name}.profile")).display()))
        .arg("--host-resolver-rules=MAP * ~NOTFOUND")
        .arg(format!("--log-net-log={}", netlog.display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", page.display()))
        .stdout(Stdio::from(std::fs::File::create(&dom).unwrap()))
        .stderr(Stdio::from(std::fs::File::create(&err).unwrap()))
        .spawn()
        .expect("chromium starts");
    let deadline = Instant::now() + Duration::from_secs(90);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            child.kill().unwrap();
            panic!("chromium did not finish loading {}", page.display());
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let stderr = std::fs::read_to_string(&err).unwrap_or_default();
    assert!(status.success(), "chromium failed on {}: {stderr}", page.display());

    let log: Value = serde_json::from_str(&std::fs::read_to_string(&netlog).unwrap()).expect("a complete net log");
    let start_job = &log["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"];
    assert!(start_job.is_number(), "net log names URL_REQUEST_START_JOB");
    let urls = log["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| &e["type"] == start_job)
        .map(|e| &e["params"])
        .filter(|p| p["network_isolation_key"].as_str().is_some_and(|k| k.starts_with("file://")))
        .filter_map(|p| p["url"].as_str())
        .filter(|u| u.starts_with("http://") || u.starts_with("https://"))
        .map(str::to_string)
        .collect();
    (std::fs::read_to_string(&dom).unwrap(), urls)
}

#[test]
fn chromium_renders_the_report_without_network_requests() {
    let Some(chromium) = crate::common::on_path(&["chromium", "chromium-browser"]) else {
        // A missing browser is a failure, not a pass that checked nothing; a machine without one may say
        // so explicitly.
        if std::env::var("ORCHESTRATE_SKIP_BROWSER").is_ok_and(|v| v == "1") {
            eprintln!(
                "SKIPPED chromium_renders_the_report_without_network_requests: neither chromium nor \
                 chromium-browser is on PATH, and ORCHESTRATE_SKIP_BROWSER=1 is set: the page was not loaded"
            );
            return;
        }
        panic!(
            "neither chromium nor chromium-browser is on PATH, so the report cannot be loaded in a browser: \
             install chromium (apt-get install chromium), or set ORCHESTRATE_SKIP_BROWSER=1 to skip this test"
        );
    };
    let dir = output_folder();
    write_report(dir.path()).unwrap();
    let work = tempfile::tempdir().unwrap();

    // The check must see a request when a page makes one, or its silence on the report proves nothing.
    let control = work.path().join("control.html");
    std::fs::write(&control, "<!DOCTYPE html><p>control</p><img src=\"http://report-check.invalid/probe.png\">")
        .unwrap();
    let (_, urls) = load_in_chromium(&chromium, work.path(), "control", &control);
    assert_eq!(urls, vec!["http://report-check.invalid/probe.png".to_string()], "the net log shows the page's request");

    let (dom, urls) = load_in_chromium(&chromium, work.path(), "report", &dir.path().join("report.html"));
    assert!(urls.is_empty(), "report.html requested {urls:?}");
    for id in [
        "pareto-plot",
        "pareto-front",
        "psucc-line",
        "deployed",
        "timeline",
        "bounds-table",
        "stages-table",
        "adaptation-table",
    ] {
        assert!(dom.contains(&format!("id=\"{id}\"")), "rendered DOM has #{id}");
    }
    assert_eq!(count(&dom, "<circle class=\"point "), 4);
    assert_eq!(count(&dom, "class=\"attempt "), 8);
}
