//! The fleet decentralised adaptation is measured on, shared by its test and its benchmark: 30 tasks
//! and 6 agents apart on a 6x6 grid, every task one that a few attempts make likely (PSuccess 0.86 to
//! 0.94, 4 attempts), p_succ 0.9, run as a user runs it (the default planner, the native checker).

use std::path::{Path, PathBuf};

pub fn likely_fleet_run(dir: &Path) -> PathBuf {
    let g = orchestrate::generate::Generation {
        tasks: 30,
        agents: 6,
        seed: 3,
        width: 6,
        height: 6,
        apart: true,
        ..Default::default()
    };
    let mut spec = orchestrate::generate::generate(&g).unwrap();
    for (i, agent) in spec.agents.iter_mut().enumerate() {
        for (k, c) in agent.tasks.iter_mut().enumerate() {
            c.probability_of_success = 0.86 + 0.02 * ((i + k) % 5) as f64;
            c.number_of_retries = 4;
        }
    }
    spec.constraints.mission_probability_of_success = 0.9;
    let file = dir.join("fleet.json");
    std::fs::write(&file, serde_json::to_string(&spec).unwrap()).unwrap();
    let out = dir.join("run");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_orchestrate"))
        .args(["run", "--spec", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--checker", "native"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}
