//! Times in the records: a whole time is written as a whole number (`3`, not `3.0`), so that records
//! of missions in the paper's unit steps read as they did before durations, and readers that take
//! them as integers go on doing so.

use serde::{Deserialize, Deserializer, Serializer};

/// The largest whole number a double holds exactly.
const EXACT: f64 = 9_007_199_254_740_992.0;

pub fn whole<S: Serializer>(t: &f64, s: S) -> Result<S::Ok, S::Error> {
    if t.fract() == 0.0 && (0.0..=EXACT).contains(t) { s.serialize_u64(*t as u64) } else { s.serialize_f64(*t) }
}

pub fn whole_option<S: Serializer>(t: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match t {
        Some(t) => whole(t, s),
        None => s.serialize_none(),
    }
}

pub fn whole_list<S: Serializer>(ts: &[f64], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(ts.len()))?;
    for t in ts {
        seq.serialize_element(&Whole(*t))?;
    }
    seq.end()
}

/// A time as events give it: a number >= 0.
pub fn at_or_after_zero<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let t = f64::deserialize(d)?;
    if t >= 0.0 {
        Ok(t)
    } else {
        Err(serde::de::Error::invalid_value(serde::de::Unexpected::Float(t), &"a time (a number >= 0)"))
    }
}

struct Whole(f64);

impl serde::Serialize for Whole {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        whole(&self.0, s)
    }
}

#[cfg(test)]
mod tests {
    #[derive(serde::Serialize)]
    struct T {
        #[serde(serialize_with = "super::whole")]
        a: f64,
        #[serde(serialize_with = "super::whole_list")]
        b: Vec<f64>,
        #[serde(serialize_with = "super::whole_option")]
        c: Option<f64>,
    }

    #[test]
    fn whole_times_are_whole_numbers_and_others_decimals() {
        let t = T { a: 3.0, b: vec![0.0, 2.5, 1e300], c: Some(-1.0) };
        assert_eq!(serde_json::to_string(&t).unwrap(), r#"{"a":3,"b":[0,2.5,1e+300],"c":-1.0}"#);
    }
}
