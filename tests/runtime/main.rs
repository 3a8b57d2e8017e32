//! After planning: adaptation with the real engines (`adapt`), Monte Carlo against the verified
//! values (`simulate`), and the exported behaviour tree executed by BehaviorTree.CPP (`behaviortree`).

#[path = "../common/mod.rs"]
mod common;

mod adapt;
mod behaviortree;
mod decentralised;
mod simulate;
