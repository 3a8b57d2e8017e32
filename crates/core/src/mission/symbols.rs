//! The names a mission's ids take inside the rendered PDDL and PRISM models.
//!
//! A user may name things anything a JSON string holds (`Robot-1`, `Feld Ä`, `module`); PDDL folds
//! case and PRISM has keywords, so the models use their own symbols, mapped back to the user's ids on
//! the way out (the plan, pareto.json, reports). A symbol is `[a-z][a-z0-9]*`: lower case for PDDL, no
//! underscore so that the composite PRISM names (`<agent>_x_<task>`, `<agent>_<i>_move_<from>_<to>`,
//! ...) split back into their parts and never collide, and no keyword of either language. An id that is
//! already such a symbol keeps its name, so the paper's missions render exactly as before; the others
//! get the nearest free symbol, listed in the models' headers. All ids share one namespace, since
//! PDDL's objects (locations, tasks, agents) do.

use super::Mission;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// Words a symbol may not be: the keywords and built-in names of PRISM (and Storm's and EvoChecker's
/// dialects), of PDDL, and the names of our own domain and models.
#[rustfmt::skip]
const RESERVED: &[&str] = &[
    // PRISM, Storm, EvoChecker
    "bool", "ceil", "clock", "coalition", "const", "ctmc", "ctmdp", "double", "dtmc", "endcoalition", "endinit",
    "endinvariant", "endmodule", "endobservables", "endplayer", "endrewards", "endsystem", "evolve", "false", "floor",
    "formula", "filter", "func", "global", "init", "invariant", "int", "label", "log", "lts", "ma", "max", "mdp",
    "min", "mod", "module", "nondeterministic", "observable", "observables", "of", "player", "pomdp", "popta", "pow",
    "prob", "probabilistic", "pta", "rate", "rewards", "round", "smg", "stochastic", "system", "true",
    // PDDL
    "action", "all", "always", "and", "assign", "at", "constants", "decrease", "define", "domain", "durative",
    "effect", "either", "end", "exists", "forall", "functions", "goal", "imply", "increase", "metric", "maximize",
    "minimize", "not", "number", "object", "objects", "or", "over", "parameters", "precondition", "predicates",
    "preference", "problem", "requirements", "start", "time", "total", "types", "when", "within",
    // our domain (templates/domain.pddl.j2; unified-planning gives all its names one namespace) and models
    "agent", "location", "task", "path", "empty", "distance", "move", "complete", "success", "done",
];

/// Which kind of thing an id names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    Location,
    Task,
    Agent,
}

impl Kind {
    /// The first letter of a symbol made for an id with no usable letters of its own.
    fn prefix(self) -> char {
        match self {
            Kind::Location => 'l',
            Kind::Task => 't',
            Kind::Agent => 'a',
        }
    }
}

/// The symbol of every location, task instance and agent of a mission.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Symbols {
    symbols: BTreeMap<Kind, BTreeMap<String, String>>,
    /// symbol -> (kind, id)
    ids: BTreeMap<String, (Kind, String)>,
}

/// Whether an id can stand in the models as it is.
pub fn is_symbol(id: &str) -> bool {
    let mut chars = id.chars();
    chars.next().is_some_and(|c| c.is_ascii_lowercase())
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit())
        && !RESERVED.contains(&id)
        && !id.contains(STORM_CUTS_AT)
}

/// Storm 2.0's PRISM parser ends a module at the first "endmodule" it meets, even inside a name.
const STORM_CUTS_AT: &str = "endmodule";

impl Symbols {
    pub fn new(mission: &Mission) -> Symbols {
        let ids: Vec<(Kind, &str)> = mission
            .locations
            .iter()
            .map(|l| (Kind::Location, l.as_str()))
            .chain(mission.tasks.iter().map(|t| (Kind::Task, t.id.as_str())))
            .chain(mission.agents.iter().map(|a| (Kind::Agent, a.id.as_str())))
            .collect();
        Symbols::of(&ids)
    }

    /// Ids that are symbols already claim themselves first (the first of two equal ones of different
    /// kinds wins), so a renamed id can never take the name another id has as written.
    fn of(ids: &[(Kind, &str)]) -> Symbols {
        let mut out = Symbols::default();
        let mut taken: BTreeSet<String> = BTreeSet::new();
        let mut rest = Vec::new();
        for &(kind, id) in ids {
            if is_symbol(id) && taken.insert(id.to_string()) {
                out.insert(kind, id, id.to_string());
            } else {
                rest.push((kind, id));
            }
        }
        for (kind, id) in rest {
            let mut base: String =
                id.chars().filter(char::is_ascii_alphanumeric).map(|c| c.to_ascii_lowercase()).collect();
            base = base.replace(STORM_CUTS_AT, "endmod");
            if !base.starts_with(|c: char| c.is_ascii_lowercase()) {
                base.insert(0, kind.prefix());
            }
            let symbol = std::iter::once(base.clone())
                .chain((2..).map(|n| format!("{base}{n}")))
                .find(|s| is_symbol(s) && !taken.contains(s))
                .expect("an unbounded supply of names");
            taken.insert(symbol.clone());
            out.insert(kind, id, symbol);
        }
        out
    }

    fn insert(&mut self, kind: Kind, id: &str, symbol: String) {
        self.ids.insert(symbol.clone(), (kind, id.to_string()));
        self.symbols.entry(kind).or_default().insert(id.to_string(), symbol);
    }

    /// The symbol of an id of the mission; an id outside it (a model built by hand) renders as a name
    /// no model declares, which the tools then refuse.
    pub fn of_id(&self, kind: Kind, id: &str) -> &str {
        self.symbols.get(&kind).and_then(|m| m.get(id)).map_or("undeclared", String::as_str)
    }

    pub fn location(&self, id: &str) -> &str {
        self.of_id(Kind::Location, id)
    }

    pub fn task(&self, id: &str) -> &str {
        self.of_id(Kind::Task, id)
    }

    pub fn agent(&self, id: &str) -> &str {
        self.of_id(Kind::Agent, id)
    }

    /// The id a symbol stands for, if it is one of the given kind. Symbols are matched without regard to
    /// case, as PDDL planners may print names in either.
    pub fn id(&self, kind: Kind, symbol: &str) -> Option<&str> {
        match self.ids.get(&symbol.to_ascii_lowercase()) {
            Some((k, id)) if *k == kind => Some(id),
            _ => None,
        }
    }

    /// The ids whose symbol differs from the id, as (symbol, id) in symbol order, for the models' headers.
    pub fn renamed(&self) -> Vec<(&str, &str)> {
        self.ids.iter().filter(|(s, (_, id))| s != &id).map(|(s, (_, id))| (s.as_str(), id.as_str())).collect()
    }
}

/// A user's text for a comment line of a rendered model or an error message: control characters,
/// quotes and backslashes escaped, so that it can neither end the line nor the quotes around it.
pub fn quoted(text: &str) -> String {
    format!("{text:?}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn symbols(ids: &[(Kind, &str)]) -> Vec<String> {
        let s = Symbols::of(ids);
        ids.iter().map(|&(k, id)| s.of_id(k, id).to_string()).collect()
    }

    #[test]
    fn the_papers_ids_keep_their_names() {
        let ids = [(Kind::Location, "l1"), (Kind::Task, "t1l4"), (Kind::Agent, "worker2"), (Kind::Agent, "r1")];
        assert_eq!(symbols(&ids), ["l1", "t1l4", "worker2", "r1"]);
        assert!(Symbols::of(&ids).renamed().is_empty());
    }

    #[test]
    fn other_ids_get_the_nearest_free_symbol() {
        let ids = [
            (Kind::Agent, "Robot-1"),
            (Kind::Agent, "robot1"),
            (Kind::Location, "module"),
            (Kind::Location, "7"),
            (Kind::Task, "Ä"),
            (Kind::Task, "l7"),
            (Kind::Agent, "l7"),
            (Kind::Agent, "worker_2"),
        ];
        assert_eq!(symbols(&ids), ["robot12", "robot1", "module2", "l72", "t", "l7", "l73", "worker2"]);
        let s = Symbols::of(&ids);
        assert_eq!(s.id(Kind::Agent, "ROBOT12"), Some("Robot-1"));
        assert_eq!(s.id(Kind::Location, "robot12"), None, "the symbol of another kind");
        assert_eq!(s.id(Kind::Agent, "l73"), Some("l7"));
    }

    #[test]
    fn symbols_are_distinct_identifiers_of_both_languages() {
        let ids: Vec<String> =
            ["a", "A", "a2", "a-2", "_", "", "1", "init", "INIT", "x.y", "x_y", "xy", "taskendmodule"]
                .iter()
                .map(|s| s.to_string())
                .collect();
        let typed: Vec<(Kind, &str)> = ids.iter().map(|s| (Kind::Agent, s.as_str())).collect();
        let out = symbols(&typed);
        assert_eq!(out.iter().collect::<BTreeSet<_>>().len(), out.len(), "{out:?}");
        assert!(out.iter().all(|s| is_symbol(s)), "{out:?}");
        assert_eq!(out.last().unwrap(), "taskendmod");
    }

    #[test]
    fn quoting_escapes_what_could_end_a_line_or_a_string() {
        assert_eq!(quoted("a\nb\"c\\"), r#""a\nb\"c\\""#);
        assert_eq!(quoted("Feld Ä"), "\"Feld Ä\"");
    }
}
