//! S2 with the real engines: the planner portfolio against each other (`engines`), fleets whose
//! agents start apart (`fleet`), planning that knows p_succ (`psucc`), and the cost objective (`objective`).

#[path = "../common/mod.rs"]
mod common;

mod engines;
mod fleet;
mod makespan;
mod objective;
mod psucc;
