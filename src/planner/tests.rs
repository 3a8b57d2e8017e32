use super::*;
use crate::spec::Mission;

/// The symbols of the vineyard mission, whose ids are all symbols already.
fn vineyard() -> Symbols {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/vineyard.json");
    Symbols::new(&Mission::load(&path).unwrap())
}

#[test]
fn parses_a_solved_answer_into_plan_order() {
    let out = r#"{"status": "solved", "engine": "enhsp-opt", "actions": [
        {"name": "move_from_shared", "parameters": ["worker2", "l1", "l4"]},
        {"name": "do_task", "parameters": ["worker2", "t1l4", "l4"]},
        {"name": "move", "parameters": ["worker2", "l4", "l7"]}]}"#;
    let plan = parse_answer(out, "enhsp-opt", &vineyard()).unwrap();
    assert_eq!(plan.planner, "enhsp-opt");
    assert_eq!(plan.actions.len(), 3);
    assert_eq!(plan.actions[0].step, Step::Move { from: "l1".into(), to: "l4".into() });
    assert_eq!(plan.actions[1].step, Step::Do { task: "t1l4".into(), location: "l4".into() });
    assert_eq!(plan.actions[2].index, 2);
}

#[test]
fn each_failure_has_its_exit_code() {
    let code = |out: &str| parse_answer(out, "enhsp", &vineyard()).unwrap_err().exit_code();
    assert_eq!(code(r#"{"status": "unsolvable", "reason": "UNSOLVABLE_PROVEN"}"#), 3);
    assert_eq!(code(r#"{"status": "missing_dependency", "reason": "No module named up_enhsp"}"#), 2);
    assert_eq!(code(r#"{"status": "error", "reason": "parse error"}"#), 6);
    assert_eq!(code("not json"), 6);
    assert_eq!(code(r#"{"status": "solved", "actions": [{"name": "fly", "parameters": ["a"]}]}"#), 6);
    // A name the problem never declared.
    assert_eq!(code(r#"{"status": "solved", "actions": [{"name": "move", "parameters": ["r9", "l1", "l2"]}]}"#), 6);
}

#[test]
fn unknown_engines_are_refused_before_running() {
    let pddl = Pddl { domain: String::new(), problem: String::new(), symbols: Symbols::default() };
    let e = solve(&pddl, std::path::Path::new("/nonexistent"), "fast-downward", Duration::from_secs(1)).unwrap_err();
    assert_eq!(e.to_string(), "--planner: unknown engine \"fast-downward\" (known: enhsp-opt, enhsp)");
}

#[test]
fn symbols_map_back_to_the_ids_of_the_spec() {
    let text = std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/m2.json")).unwrap();
    let renamed = text.replace("\"worker1\"", "\"Worker 1\"").replace("\"l3\"", "\"module\"");
    let mission = Mission::parse("m2", &renamed).unwrap();
    let symbols = Symbols::new(&mission);
    let (w, l) = (symbols.agent("Worker 1"), symbols.location("module"));
    assert_eq!((w, l), ("worker1", "module2"));
    // ENHSP prints names in upper case at times.
    let out = format!(
        r#"{{"status": "solved", "actions": [{{"name": "MOVE", "parameters": ["{}", "l2", "{}"]}}]}}"#,
        w.to_uppercase(),
        l
    );
    let plan = parse_answer(&out, "enhsp", &symbols).unwrap();
    assert_eq!(plan.actions[0].agent, "Worker 1");
    assert_eq!(plan.actions[0].step, Step::Move { from: "l2".into(), to: "module".into() });
}
