//! S2 with the real engines: the planner portfolio against each other (`engines`), fleets whose
//! agents start apart (`fleet`), planning that knows p_succ (`psucc`), the cost objective
//! (`objective`), the makespan (`makespan`) and locations that hold more than one agent (`capacity`).

#[path = "../common/mod.rs"]
mod common;

mod capacity;
mod engines;
mod fleet;
mod makespan;
mod objective;
mod psucc;
