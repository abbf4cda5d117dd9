//! The JSON channels of a log and their JSON Schemas. Each schema is derived from the type
//! itself (a serialized sample of it), so it names every field the messages carry and can
//! never drift from the struct:
//!
//! | topic | schema | type |
//! | --- | --- | --- |
//! | `trgail/<run>/metrics/learner` | `trgail.UpdateReport` | [`trgail_learner::UpdateReport`] |
//! | `trgail/<run>/metrics/discriminator` | `trgail.DiscMetrics` | [`trgail_proto::DiscMetrics`] |
//! | `trgail/<run>/episodes/<actor>/json` | `trgail.EpisodeSummary.json` | the recorder's mirror of an episode summary |
//!
//! Numbers may be `null` (serde_json writes NaN so, e.g. the mean D without a discriminator),
//! and so may nested objects (an update report's `ppo` on a BC round).

use serde_json::{json, Map, Value};
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// Schema name of the learner's update reports.
pub const UPDATE_REPORT: &str = "trgail.UpdateReport";
/// Schema name of the discriminator's metrics.
pub const DISC_METRICS: &str = "trgail.DiscMetrics";
/// Schema name of the recorder's episode-summary mirrors.
pub const EPISODE_MIRROR: &str = "trgail.EpisodeSummary.json";

/// The JSON Schema (draft 2020-12 subset: `type`, `properties`, `required`) of values shaped
/// like `sample`.
pub fn schema_of(title: &str, sample: &Value) -> Value {
    let mut s = schema_of_value(sample);
    if let Value::Object(o) = &mut s {
        o.insert("title".into(), json!(title));
        o.insert("$schema".into(), json!("https://json-schema.org/draft/2020-12/schema"));
    }
    s
}

fn schema_of_value(v: &Value) -> Value {
    match v {
        Value::Null => json!({}),
        Value::Bool(_) => json!({"type": "boolean"}),
        Value::Number(n) if n.is_f64() => json!({"type": ["number", "null"]}),
        Value::Number(_) => json!({"type": "integer"}),
        Value::String(_) => json!({"type": "string"}),
        Value::Array(_) => json!({"type": "array"}),
        Value::Object(o) if o.is_empty() => json!({"type": "object"}),
        Value::Object(o) => {
            let properties: Map<String, Value> = o.iter().map(|(k, v)| (k.clone(), schema_of_value(v))).collect();
            let required: Vec<&String> = o.keys().collect();
            json!({"type": ["object", "null"], "properties": properties, "required": required})
        }
    }
}

/// The schema name of the JSON channel `topic`, for the channels the project writes; `None`
/// for any other JSON.
fn schema_name_for(topic: &str) -> Option<&'static str> {
    if topic.ends_with("/metrics/learner") {
        Some(UPDATE_REPORT)
    } else if topic.ends_with(&format!("/metrics/{}", trgail_proto::DISC_METRICS_ROLE)) {
        Some(DISC_METRICS)
    } else if topic.contains("/episodes/") && topic.ends_with("/json") {
        Some(EPISODE_MIRROR)
    } else {
        None
    }
}

/// The JSON Schema named `name` (one of the three above), derived once from a sample of its
/// type.
fn schema_named(name: &str) -> Option<&'static Value> {
    static SCHEMAS: OnceLock<BTreeMap<&'static str, Value>> = OnceLock::new();
    let schemas = SCHEMAS.get_or_init(|| {
        let report = trgail_learner::UpdateReport {
            ppo: Some(Default::default()),
            bc: Some(Default::default()),
            ..Default::default()
        };
        let samples = [
            (UPDATE_REPORT, serde_json::to_value(report).expect("an update report serializes")),
            (DISC_METRICS, serde_json::to_value(trgail_proto::DiscMetrics::default()).expect("metrics serialize")),
            (EPISODE_MIRROR, episode_json(&sample_episode())),
        ];
        samples
            .into_iter()
            .map(|(name, sample)| {
                let mut schema = schema_of(name, &sample);
                // The top level is always an object.
                schema["type"] = json!("object");
                (name, schema)
            })
            .collect()
    });
    schemas.get(name)
}

/// The schema `(name, JSON Schema)` of the JSON channel `topic`, for the channels the project
/// writes; `None` for any other JSON.
pub fn json_schema_for(topic: &str) -> Option<(&'static str, &'static Value)> {
    let name = schema_name_for(topic)?;
    Some((name, schema_named(name)?))
}

/// The JSON mirror of an episode summary.
pub fn episode_json(s: &trgail_proto::EpisodeSummary) -> serde_json::Value {
    serde_json::json!({
        "score": s.score, "ret": s.ret, "task_return": s.task_return, "length": s.length,
        "success": s.success, "policy_version": s.policy_version, "env": s.env,
        "sender": s.header.sender, "seq": s.header.seq, "time_ns": s.header.time_ns,
    })
}

fn sample_episode() -> trgail_proto::EpisodeSummary {
    trgail_proto::EpisodeSummary {
        header: trgail_proto::Header::new("run", "actor-0", 0),
        policy_version: 0,
        env: 0,
        score: 0,
        ret: 0.5,
        task_return: 0.5,
        length: 0,
        success: false,
    }
}

/// Checks a JSON message of a channel with schema `schema`: valid JSON, and for the schemas
/// the project writes, every field of the type present with its type (numbers may be null).
pub fn check_json(schema: &str, data: &[u8]) -> Result<(), String> {
    let v: Value = serde_json::from_slice(data).map_err(|e| format!("invalid JSON: {e}"))?;
    let Some(s) = schema_named(schema) else { return Ok(()) };
    conforms(&v, s, "").map_err(|e| format!("not a {schema}: {e}"))
}

/// Whether `v` has the shape `schema` describes (the subset [`schema_of`] writes).
fn conforms(v: &Value, schema: &Value, path: &str) -> Result<(), String> {
    let types: Vec<&str> = match &schema["type"] {
        Value::String(t) => vec![t.as_str()],
        Value::Array(ts) => ts.iter().filter_map(Value::as_str).collect(),
        _ => return Ok(()),
    };
    let ok = types.iter().any(|t| match (*t, v) {
        ("null", Value::Null) | ("boolean", Value::Bool(_)) | ("string", Value::String(_)) => true,
        ("array", Value::Array(_)) | ("object", Value::Object(_)) => true,
        ("number", Value::Number(_)) => true,
        ("integer", Value::Number(n)) => n.is_u64() || n.is_i64(),
        _ => false,
    });
    if !ok {
        return Err(format!("{} is {v}, expected {}", if path.is_empty() { "the message" } else { path }, types.join(" or ")));
    }
    if let (Value::Object(o), Some(Value::Object(props))) = (v, schema.get("properties")) {
        for (k, s) in props {
            let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
            match o.get(k) {
                Some(x) => conforms(x, s, &p)?,
                None => return Err(format!("field {p} is missing")),
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_list_every_field_of_the_types() {
        let (name, s) = json_schema_for("trgail/r/metrics/discriminator").unwrap();
        assert_eq!(name, DISC_METRICS);
        assert_eq!(s["type"], "object");
        for field in ["version", "loss", "acc_expert", "d_agent", "steps_per_s"] {
            assert!(s["properties"].get(field).is_some(), "{field}: {s}");
        }
        assert_eq!(s["properties"]["version"]["type"], "integer");
        let (name, s) = json_schema_for("trgail/r/metrics/learner").unwrap();
        assert_eq!(name, UPDATE_REPORT);
        assert!(s["properties"]["ppo"]["properties"].get("approx_kl").is_some(), "{s}");
        assert!(s["properties"]["reward"]["properties"].get("d_mean").is_some(), "{s}");
        assert!(json_schema_for("trgail/r/episodes/a0/json").is_some());
        assert!(json_schema_for("trgail/r/something").is_none());
    }

    #[test]
    fn messages_are_checked_against_their_schema() {
        let good = serde_json::to_vec(&trgail_proto::DiscMetrics { d_agent: f64::NAN, ..Default::default() }).unwrap();
        assert_eq!(check_json(DISC_METRICS, &good), Ok(()));
        let err = check_json(DISC_METRICS, br#"{"version": 3}"#).unwrap_err();
        assert!(err.contains("is missing"), "{err}");
        let mut wrong: Value = serde_json::from_slice(&good).unwrap();
        wrong["version"] = json!("x");
        let err = check_json(DISC_METRICS, wrong.to_string().as_bytes()).unwrap_err();
        assert!(err.contains("expected integer"), "{err}");
        assert!(check_json(DISC_METRICS, b"{ nope").unwrap_err().contains("invalid JSON"));
        assert_eq!(check_json("json", br#"{"anything": 1}"#), Ok(()));
        let report = trgail_learner::UpdateReport::default();
        assert_eq!(check_json(UPDATE_REPORT, &serde_json::to_vec(&report).unwrap()), Ok(()));
    }
}
