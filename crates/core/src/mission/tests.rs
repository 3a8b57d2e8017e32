use super::*;
use serde_json::{Value, json};

/// A small valid spec: three locations in a row, one worker and one robot at l1.
fn base() -> Value {
    json!({
        "_comment": "Locations",
        "locations": [{"id": "l1"}, {"id": " l2 ", "coordinates": {"x": 1, "y": 2}}, {"id": "l3"}],
        "paths": [
            {"start_location": "l1", "end_location": "l2", "distance": 1},
            {"start_location": "l2", "end_location": "l3", "distance": 2.5}
        ],
        "tasks": [
            {"id": "t1", "duration": 1, "instances": [{"id": "t1l2", "location": "l2"}]},
            {"id": "t2", "instances": [{"id": "t2l3", "location": " l3"}]}
        ],
        "agents": [
            {"id": "w1", "type": "worker", "initial_location": " l1 ",
             "tasks": [{"type": "t1", "probability_of_success": 1.0, "cost": 3, "number_of_retries": 5}]},
            {"id": "r1", "type": "robot", "initial_location": "l1",
             "tasks": [{"type": "t2", "probability_of_success": 0.97, "cost": 1, "number_of_retries": 10}]}
        ],
        "constraints": {"mission_probability_of_success": 0.95, "min_assignment_probability": 0.5}
    })
}

fn parse(v: &Value) -> Result<Mission> {
    Mission::parse("test", &v.to_string())
}

/// The error's text, asserting it is an input error (exit code 2).
fn error(v: &Value) -> String {
    let e = parse(v).expect_err("spec must be rejected");
    assert_eq!(e.exit_code(), 2, "{e}");
    e.to_string()
}

#[test]
fn accepts_the_published_quirks() {
    // Repeated "_comment" keys, padded ids, informative-only fields.
    let text = base().to_string().replacen("{", "{\"_comment\": \"a\", \"_comment\": \"b\",", 1);
    let m = Mission::parse("test", &text).unwrap();
    assert_eq!(m.locations, vec!["l1", "l2", "l3"]);
    assert_eq!(m.agents[0].location, "l1");
    assert_eq!(m.tasks[1].location, "l3");
    assert_eq!(m.agents[1].capabilities[0].max_attempts, 10);
    assert_eq!(m.distance("l3", "l2"), Some(2.5));
    assert_eq!(m.requirements.mission_probability_of_success, 0.95);
}

#[test]
fn malformed_json_names_line_and_column() {
    let e = Mission::parse("test", "{\n  \"locations\": [,\n]}").unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().starts_with("line 2 column 17: malformed JSON"), "{e}");
}

#[test]
fn wrong_type_names_the_path() {
    let mut v = base();
    v["agents"][1]["tasks"][0]["cost"] = json!("cheap");
    assert!(error(&v).starts_with("agents[1].tasks[0].cost: invalid type: string \"cheap\""), "{}", error(&v));
    let mut v = base();
    v["agents"][0]["tasks"][0]["number_of_retries"] = json!(-1);
    assert!(error(&v).starts_with("agents[0].tasks[0].number_of_retries: -1 is not a whole number"), "{}", error(&v));
    let mut v = base();
    v.as_object_mut().unwrap().remove("constraints");
    assert!(error(&v).contains("missing field `constraints`"), "{}", error(&v));
}

#[test]
fn duplicate_ids() {
    let mut v = base();
    v["locations"][2]["id"] = json!("l1");
    assert_eq!(error(&v), "locations[2].id: duplicate id \"l1\" (first at locations[0].id)");
    let mut v = base();
    v["agents"][1]["id"] = json!(" w1");
    assert_eq!(error(&v), "agents[1].id: duplicate id \"w1\" (first at agents[0].id)");
    let mut v = base();
    v["tasks"][1]["instances"][0]["id"] = json!("t1l2");
    assert_eq!(error(&v), "tasks[1].instances[0].id: duplicate id \"t1l2\" (first at tasks[0].instances[0].id)");
    let mut v = base();
    v["tasks"][1]["id"] = json!("t1");
    assert_eq!(error(&v), "tasks[1].id: duplicate id \"t1\" (first at tasks[0].id)");
}

#[test]
fn unknown_locations() {
    let mut v = base();
    v["paths"][1]["end_location"] = json!("l9");
    assert_eq!(error(&v), "paths[1].end_location: unknown location \"l9\"");
    let mut v = base();
    v["tasks"][0]["instances"][0]["location"] = json!("nowhere");
    assert_eq!(error(&v), "tasks[0].instances[0].location: unknown location \"nowhere\"");
    let mut v = base();
    v["agents"][1]["initial_location"] = json!("l7");
    assert_eq!(error(&v), "agents[1].initial_location: unknown location \"l7\"");
}

#[test]
fn probability_out_of_range() {
    let mut v = base();
    v["agents"][1]["tasks"][0]["probability_of_success"] = json!(1.3);
    assert_eq!(error(&v), "agents[1].tasks[0].probability_of_success: 1.3 is not in [0, 1]");
    v["agents"][1]["tasks"][0]["probability_of_success"] = json!(-0.1);
    assert_eq!(error(&v), "agents[1].tasks[0].probability_of_success: -0.1 is not in [0, 1]");
}

#[test]
fn negative_cost_or_distance() {
    let mut v = base();
    v["agents"][0]["tasks"][0]["cost"] = json!(-3);
    assert_eq!(error(&v), "agents[0].tasks[0].cost: -3 is negative or not finite");
    let mut v = base();
    v["paths"][0]["distance"] = json!(-1);
    assert_eq!(error(&v), "paths[0].distance: -1 is negative or not finite");
    let mut v = base();
    v["agents"][0]["max_work"] = json!(-0.5);
    assert_eq!(error(&v), "agents[0].max_work: -0.5 is negative or not finite");
    let mut v = base();
    v["agents"][0]["speed"] = json!(0);
    assert_eq!(error(&v), "agents[0].speed: 0 is not a positive number");
    let mut v = base();
    v["locations"][1]["capacity"] = json!(0);
    assert_eq!(
        error(&v),
        "locations[1].capacity: 0: a location must hold at least one agent (omit it for the paper's one)"
    );
    let mut v = base();
    v["locations"][1]["capacity"] = json!(1.5);
    assert_eq!(
        error(&v),
        "locations[1].capacity: invalid type: floating point `1.5`, expected a whole number from 0 to 4294967295"
    );
    let mut v = base();
    v["agents"][0]["tasks"][0]["duration"] = json!(-2);
    assert_eq!(error(&v), "agents[0].tasks[0].duration: -2 is negative or not finite");
    let mut v = base();
    v["tasks"][0]["duration"] = json!(-1.5);
    assert_eq!(error(&v), "tasks[0].duration: -1.5 is negative or not finite");
    let mut v = base();
    v["objective"] = json!("speed");
    assert!(
        error(&v).contains("unknown variant `speed`, expected one of `travel`, `cost`, `makespan`"),
        "{}",
        error(&v)
    );
}

#[test]
fn attempts_must_be_at_least_one() {
    let mut v = base();
    v["agents"][0]["tasks"][0]["number_of_retries"] = json!(0);
    assert_eq!(error(&v), "agents[0].tasks[0].number_of_retries: 0 is less than 1 (it bounds the attempts)");
}

#[test]
fn requirements_out_of_range() {
    for (key, value) in [
        ("mission_probability_of_success", 0.0),
        ("mission_probability_of_success", 1.5),
        ("min_assignment_probability", 0.0),
    ] {
        let mut v = base();
        v["constraints"][key] = json!(value);
        assert_eq!(error(&v), format!("constraints.{key}: {value} is not in (0, 1]"));
    }
    let mut v = base();
    v["constraints"]["mission_probability_of_success"] = json!(1.0);
    assert!(parse(&v).is_ok(), "1 is allowed");
}

#[test]
fn agent_task_type_must_exist() {
    let mut v = base();
    v["agents"][0]["tasks"][0]["type"] = json!("t9");
    assert_eq!(error(&v), "agents[0].tasks[0].type: \"t9\" names no task type");
}

#[test]
fn every_task_needs_an_agent_above_gamma() {
    let mut v = base();
    v["constraints"]["min_assignment_probability"] = json!(0.98);
    assert_eq!(
        error(&v),
        "tasks[1].instances[0]: no agent can do \"t2l3\" (type \"t2\") with probability_of_success >= 0.98"
    );
}

#[test]
fn task_location_must_be_reachable() {
    let mut v = base();
    v["paths"].as_array_mut().unwrap().remove(1);
    assert_eq!(
        error(&v),
        "tasks[1].instances[0].location: \"l3\" is unreachable from every agent able to do \"t2l3\" (\"r1\")"
    );
}

#[test]
fn any_text_is_an_id_but_control_characters_and_empty_ones() {
    let mut v = base();
    v["agents"][0]["id"] = json!("Worker 1");
    v["agents"][1]["id"] = json!("module");
    v["locations"][2]["id"] = json!("Feld Ä.3");
    v["paths"][1]["end_location"] = json!("Feld Ä.3");
    v["tasks"][1]["instances"][0]["location"] = json!("Feld Ä.3");
    let m = parse(&v).unwrap();
    assert_eq!(m.agents[0].id, "Worker 1");
    assert_eq!(m.tasks[1].location, "Feld Ä.3");

    v["agents"][0]["id"] = json!("a\nb");
    assert_eq!(
        error(&v),
        "agents[0].id: \"a\\nb\" holds the control character '\\n', which no output could show as it is"
    );
    v["agents"][0]["id"] = json!("  ");
    assert_eq!(error(&v), "agents[0].id: the id is empty");
}

#[test]
fn a_second_path_between_two_locations_is_a_copy_or_refused() {
    let mut v = base();
    v["paths"].as_array_mut().unwrap().push(json!({"start_location": "l2", "end_location": "l1", "distance": 1}));
    assert_eq!(parse(&v).unwrap().paths.len(), 2, "an exact copy is dropped");
    v["paths"].as_array_mut().unwrap().push(json!({"start_location": "l1", "end_location": "l2", "distance": 0.5}));
    assert_eq!(
        error(&v),
        "paths[3]: a second path between \"l1\" and \"l2\" with distance 0.5 (paths[0] has distance 1); keep one"
    );
}

#[test]
fn records_given_as_arrays_are_refused() {
    assert_eq!(
        Mission::parse("test", "[[], [], [], [], {}]").unwrap_err().to_string(),
        "spec: expected an object, found an array"
    );
    let mut v = base();
    v["agents"][1]["tasks"][0] = json!(["t2", 0.97, 1, 10]);
    assert_eq!(error(&v), "agents[1].tasks[0]: expected an object, found an array");
}

#[test]
fn costs_that_could_overflow_are_refused() {
    let mut v = base();
    v["agents"][0]["tasks"][0]["cost"] = json!(1e308);
    let e = error(&v);
    assert!(e.starts_with("agents[0].tasks[0].cost: 100000000000000000000"), "{e}");
    assert!(e.contains("beyond 1e300"), "{e}");
    v["agents"][0]["tasks"][0]["cost"] = json!(1e200);
    parse(&v).unwrap();
}

#[test]
fn round_trips_through_the_spec_format() {
    let m = parse(&base()).unwrap();
    let again = Mission::from_spec("test", &m.to_spec()).unwrap();
    assert_eq!(m.agents, again.agents);
    assert_eq!(m.paths, again.paths);
    assert_eq!(m.requirements, again.requirements);
    let mut tasks = m.tasks.clone();
    let mut again_tasks = again.tasks.clone();
    tasks.sort_by(|a, b| a.id.cmp(&b.id));
    again_tasks.sort_by(|a, b| a.id.cmp(&b.id));
    assert_eq!(tasks, again_tasks);
}

#[test]
fn the_shipped_specs_are_valid() {
    for name in ["vineyard", "m1", "m2", "m3"] {
        let m = crate::testing::spec(name);
        assert_eq!(m.name, name);
        assert_eq!(m.locations.len(), if name == "m2" { 6 } else { 9 });
    }
}

#[test]
fn type_errors_name_json_types_not_rust_ones() {
    let mut v = base();
    v["agents"][1]["tasks"][0]["probability_of_success"] = json!("high");
    assert_eq!(
        error(&v),
        "agents[1].tasks[0].probability_of_success: invalid type: string \"high\", expected a number"
    );
    v = base();
    v["agents"][0]["tasks"][0]["number_of_retries"] = json!(2.5);
    assert_eq!(error(&v), "agents[0].tasks[0].number_of_retries: 2.5 is not a whole number from 0 to 4294967295");
    // JSON's 2.0 is 2.
    v["agents"][0]["tasks"][0]["number_of_retries"] = json!(2.0);
    assert!(Mission::parse("m", &v.to_string()).is_ok());
}
