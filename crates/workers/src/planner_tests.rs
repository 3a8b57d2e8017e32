//! The planner worker's replies, parsed without a worker.

use super::*;

/// The symbols of the vineyard mission, whose ids are all symbols already.
fn vineyard() -> Symbols {
    Symbols::new(&orchestrate_core::testing::spec("vineyard"))
}

fn parse(line: &str, engine: Engine, symbols: &Symbols) -> Result<Answer<Plan>> {
    let reply = serde_json::from_str(line).unwrap();
    parse_reply(reply, engine, Duration::from_secs(7), |reply| reply.into_plan(engine, symbols)).0
}

#[test]
fn parses_a_solved_reply_into_plan_order() {
    let out = r#"{"kind": "solved", "id": 1, "planner_status": "SOLVED_OPTIMALLY", "seconds": 0.5, "actions": [
        {"name": "move_from_shared", "parameters": ["worker2", "l1", "l4"]},
        {"name": "do_task", "parameters": ["worker2", "t1l4", "l4"]},
        {"name": "do_risky_task", "parameters": ["worker2", "t3l4", "l4", "risk_0", "risk_3"]},
        {"name": "move", "parameters": ["worker2", "l4", "l7"]}]}"#;
    let answer = parse(out, Engine::SymkOpt, &vineyard()).unwrap();
    let plan = answer.found;
    assert_eq!((plan.planner.as_str(), answer.proven_optimal, answer.seconds), ("symk-opt", true, 0.5));
    assert_eq!(plan.actions.len(), 4);
    assert_eq!(plan.actions[0].step, Step::Move { from: "l1".into(), to: "l4".into() });
    assert_eq!(plan.actions[1].step, Step::Do { task: "t1l4".into(), location: "l4".into() });
    assert_eq!(plan.actions[2].step, Step::Do { task: "t3l4".into(), location: "l4".into() });
    assert_eq!(plan.actions[3].index, 3);
    // A satisficing engine proves nothing, whatever it says.
    let satisficing = out.replace("SOLVED_OPTIMALLY", "SOLVED_SATISFICING");
    assert!(!parse(&satisficing, Engine::SymkOpt, &vineyard()).unwrap().proven_optimal);
    assert!(!parse(out, Engine::Enhsp, &vineyard()).unwrap().proven_optimal);
}

#[test]
fn each_kind_of_reply_has_its_exit_code() {
    let code = |out: &str| parse(out, Engine::Enhsp, &vineyard()).err().unwrap().exit_code();
    assert_eq!(code(r#"{"kind": "unsolvable", "reason": "UNSOLVABLE_PROVEN"}"#), 3);
    assert_eq!(code(r#"{"kind": "missing_dependency", "reason": "No module named up_enhsp"}"#), 2);
    assert_eq!(code(r#"{"kind": "timeout", "reason": "TIMEOUT"}"#), 4);
    assert_eq!(code(r#"{"kind": "memout", "reason": "MEMOUT"}"#), 6);
    assert_eq!(code(r#"{"kind": "error", "reason": "parse error"}"#), 6);
    assert_eq!(code(r#"{"kind": "applause"}"#), 6);
    let solved = |actions: &str| {
        format!(r#"{{"kind": "solved", "planner_status": "SOLVED_SATISFICING", "seconds": 1, "actions": {actions}}}"#)
    };
    assert_eq!(code(&solved(r#"[{"name": "fly", "parameters": ["a"]}]"#)), 6);
    // A name the problem never declared.
    assert_eq!(code(&solved(r#"[{"name": "move", "parameters": ["r9", "l1", "l2"]}]"#)), 6);
}

#[test]
fn symbols_map_back_to_the_ids_of_the_spec() {
    let text = orchestrate_core::testing::read("specs/m2.json");
    let renamed = text.replace("\"worker1\"", "\"Worker 1\"").replace("\"l3\"", "\"module\"");
    let mission = Mission::parse("m2", &renamed).unwrap();
    let symbols = Symbols::new(&mission);
    let (w, l) = (symbols.agent("Worker 1"), symbols.location("module"));
    assert_eq!((w, l), ("worker1", "module2"));
    // ENHSP prints names in upper case at times.
    let out = format!(
        r#"{{"kind": "solved", "planner_status": "SOLVED_SATISFICING", "seconds": 1, "actions": [{{"name": "MOVE", "parameters": ["{}", "l2", "{}"]}}]}}"#,
        w.to_uppercase(),
        l
    );
    let plan = parse(&out, Engine::Enhsp, &symbols).unwrap().found;
    assert_eq!(plan.actions[0].agent, "Worker 1");
    assert_eq!(plan.actions[0].step, Step::Move { from: "l2".into(), to: "module".into() });
}
