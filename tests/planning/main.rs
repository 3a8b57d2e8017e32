//! S2 with the real engines: the planner portfolio against each other (`engines`), fleets whose
//! agents start apart (`fleet`), and planning that knows p_succ (`psucc`).

#[path = "../common/mod.rs"]
mod common;

mod engines;
mod fleet;
mod psucc;
