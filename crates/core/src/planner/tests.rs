use super::*;
use crate::mission::Mission;

#[test]
fn auto_is_cpsat_for_any_distance_and_each_engine_refuses_the_numbers_it_cannot_take() {
    let text = crate::testing::read("specs/m2.json");
    let whole = Mission::parse("m2", &text).unwrap();
    assert_eq!(Engine::Auto.resolve(), Engine::Cpsat);
    assert_eq!(Engine::EnhspOpt.resolve(), Engine::EnhspOpt);
    for engine in [Engine::Cpsat, Engine::SymkOpt, Engine::EnhspOpt, Engine::Enhsp] {
        engine.admits(&whole).unwrap();
    }
    // A third: symk-opt's whole costs cannot hold it, cpsat rounds it at its resolution.
    let third = Mission::parse("m2", &text.replacen("\"distance\": 1", "\"distance\": 0.3333333333333333", 1)).unwrap();
    Engine::Cpsat.admits(&third).unwrap();
    let refused = Engine::SymkOpt.admits(&third).unwrap_err().to_string();
    assert!(refused.contains("symk-opt") && refused.ends_with("use planner cpsat"), "{refused}");
    // Past 32-bit floats: ENHSP refuses, cpsat takes it.
    let huge = Mission::parse("m2", &text.replacen("\"distance\": 1", "\"distance\": 1e200", 1)).unwrap();
    Engine::Cpsat.admits(&huge).unwrap();
    for engine in [Engine::EnhspOpt, Engine::Enhsp] {
        let refused = engine.admits(&huge).unwrap_err().to_string();
        assert!(refused.contains("32-bit floats") && refused.ends_with("use planner cpsat"), "{refused}");
    }
}
