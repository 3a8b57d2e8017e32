//! Time as a port: the core bounds and measures its work by a [`Clock`] it is given and reads none
//! itself, so that its results depend on its inputs alone (a test gives it a clock that stands still;
//! the application, the machine's monotonic one).

use std::sync::Arc;
use std::time::Duration;

pub trait Clock: Send + Sync + std::fmt::Debug {
    /// The time since some fixed moment of this clock.
    fn now(&self) -> Duration;
}

/// A clock shared by the work it times.
pub type SharedClock = Arc<dyn Clock>;

/// A clock that never moves: no deadline passes, every duration is 0.
#[derive(Debug, Clone, Copy, Default)]
pub struct Still;

impl Clock for Still {
    fn now(&self) -> Duration {
        Duration::ZERO
    }
}

/// The clock that stands still, shared.
pub fn still() -> SharedClock {
    Arc::new(Still)
}

/// A moment of a clock, and the time since.
#[derive(Debug, Clone)]
pub struct Timer {
    clock: SharedClock,
    start: Duration,
}

impl Timer {
    pub fn start(clock: &SharedClock) -> Timer {
        Timer { clock: clock.clone(), start: clock.now() }
    }

    pub fn elapsed(&self) -> Duration {
        self.clock.now().saturating_sub(self.start)
    }

    pub fn seconds(&self) -> f64 {
        self.elapsed().as_secs_f64()
    }
}

/// The moment by which some work stops.
#[derive(Debug, Clone)]
pub struct Deadline {
    clock: SharedClock,
    at: Duration,
}

impl Deadline {
    /// `time` from now.
    pub fn after(clock: &SharedClock, time: Duration) -> Deadline {
        Deadline { clock: clock.clone(), at: clock.now().saturating_add(time) }
    }

    pub fn left(&self) -> Duration {
        self.at.saturating_sub(self.clock.now())
    }

    pub fn passed(&self) -> bool {
        self.left().is_zero()
    }

    /// The earlier of this deadline and `time` from now.
    pub fn within(&self, time: Duration) -> Deadline {
        Deadline { clock: self.clock.clone(), at: self.at.min(self.clock.now().saturating_add(time)) }
    }

    pub fn clock(&self) -> &SharedClock {
        &self.clock
    }
}
