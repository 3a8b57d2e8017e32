//! The machine's monotonic clock, the one the core is given outside tests.

use orchestrate_core::clock::{Clock, SharedClock};
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy)]
pub struct Monotonic(Instant);

impl Clock for Monotonic {
    fn now(&self) -> Duration {
        self.0.elapsed()
    }
}

/// A monotonic clock from now, shared.
pub fn monotonic() -> SharedClock {
    std::sync::Arc::new(Monotonic(Instant::now()))
}
