use super::*;

pub(crate) fn vineyard() -> Mission {
    crate::testing::spec("vineyard")
}

pub(crate) use crate::testing::example3;

#[test]
fn example3_replays() {
    let plan = example3();
    assert_eq!(plan.actions.len(), 18);
    plan.replay(&vineyard()).unwrap();
    assert_eq!(plan.agents(), vec!["worker2", "r1"]);
    assert_eq!(plan.sequence("r1").len(), 6);
}

#[test]
fn plan_json_round_trips_in_the_documented_shape() {
    let plan = example3();
    let json = serde_json::to_value(&plan).unwrap();
    assert_eq!(
        json["actions"][0],
        serde_json::json!({"index": 0, "agent": "worker2", "kind": "move", "from": "l1", "to": "l4"})
    );
    assert_eq!(
        json["actions"][1],
        serde_json::json!({"index": 1, "agent": "worker2", "kind": "do", "task": "t1l4", "location": "l4"})
    );
    let back: Plan = serde_json::from_value(json).unwrap();
    assert_eq!(back, plan);
    assert!(plan.to_text().starts_with("SequentialPlan:\n    move(worker2, l1, l4)\n    do_task(worker2, t1l4, l4)\n"));
}

fn broken(edit: impl FnOnce(&mut Plan)) -> String {
    let mut plan = example3();
    edit(&mut plan);
    plan.replay(&vineyard()).unwrap_err().to_string()
}

#[test]
fn replay_rejects_each_broken_constraint() {
    // C1: no path.
    let e = broken(|p| p.actions[0].step = Step::Move { from: "l1".into(), to: "l5".into() });
    assert_eq!(e, "plan.actions[0]: no path from l1 to l5");
    // C2: not where the move starts.
    let e = broken(|p| p.actions[3].step = Step::Move { from: "l5".into(), to: "l7".into() });
    assert_eq!(e, "plan.actions[3]: worker2 is at l4, not l5");
    // C3: r1 moves onto l4 while worker2 is there.
    let mut plan = example3();
    let r1_first = plan.actions.remove(6);
    plan.actions.insert(1, r1_first);
    for (i, a) in plan.actions.iter_mut().enumerate() {
        a.index = i;
    }
    assert_eq!(plan.replay(&vineyard()).unwrap_err().to_string(), "plan.actions[1]: l4 is occupied");
    // C4: a robot cannot harvest.
    let e = broken(|p| p.actions[8].step = Step::Do { task: "t1l4".into(), location: "l5".into() });
    assert!(e.starts_with("plan.actions[8]: t1l4 is at l4"), "{e}");
    // C5: a task left undone, and a task done twice.
    let e = broken(|p| {
        p.actions.pop();
    });
    assert_eq!(e, "plan: task t1l6a is never done (C5)");
    let e = broken(|p| p.actions[17].step = Step::Do { task: "t1l6b".into(), location: "l6".into() });
    assert_eq!(e, "plan.actions[17]: t1l6b is done twice");
}

#[test]
fn gamma_is_enforced_on_replay() {
    let mut m = vineyard();
    m.requirements.min_assignment_probability = 0.995;
    let e = example3().replay(&m).unwrap_err().to_string();
    assert_eq!(e, "plan.actions[2]: worker2 may not be allocated t3l4 (C4)");
}
