//! Progress of long work as events: the library sends them to a sink and never writes to stderr
//! itself; the command line renders them (a line per stage, S4's bar, warnings), and a test collects
//! them.

use std::sync::{Arc, Mutex};

/// What the library reports while it works.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A stage starts (S0-S4, by its name): what it does.
    Stage { stage: &'static str, doing: &'static str },
    /// A line within a stage: a solve of S2 or a realisation of its routes (the engine and what it is
    /// for), a choice made for the user (the checker `auto` picks).
    Detail(String),
    /// S4's search has made `done` of its `total` evaluations.
    Evaluations { done: u64, total: u64 },
    /// Something a user should know that does not stop the work (a check retried on a fresh worker).
    Warning(String),
    /// A long wait on a subprocess goes on: what runs, and for how many seconds so far.
    Working { what: String, seconds: u64 },
    /// A step of long work made of many runs (the reproduction): what it does now.
    Step(String),
}

type Sink = dyn Fn(&Event) + Send + Sync;

/// Where events go: nowhere by default. Cheap to clone; every clone sends to the same sink.
#[derive(Clone, Default)]
pub struct Progress(Option<Arc<Sink>>);

impl Progress {
    /// Events to `sink`.
    pub fn to(sink: impl Fn(&Event) + Send + Sync + 'static) -> Progress {
        Progress(Some(Arc::new(sink)))
    }

    /// Events kept in order, for a test to read.
    pub fn collected() -> (Progress, Arc<Mutex<Vec<Event>>>) {
        let events = Arc::new(Mutex::new(Vec::new()));
        let kept = events.clone();
        (Progress::to(move |e| kept.lock().unwrap_or_else(|p| p.into_inner()).push(e.clone())), events)
    }

    pub fn send(&self, event: Event) {
        if let Some(sink) = &self.0 {
            sink(&event);
        }
    }

    pub fn warn(&self, message: impl Into<String>) {
        self.send(Event::Warning(message.into()));
    }
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() { "Progress(sink)" } else { "Progress(none)" })
    }
}
