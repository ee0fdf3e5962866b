//! `docs/summary.schema.json`: every summary the tests write is validated against it, and the
//! schema rejects what it must.

use serde_json::{json, Value};

fn validator() -> jsonschema::Validator {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/summary.schema.json");
    let schema: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    jsonschema::validator_for(&schema).expect("the schema is a valid JSON Schema")
}

/// Panics with every violation when `summary` does not follow the schema (the tests that write
/// summaries run the video pipeline).
#[cfg_attr(not(feature = "video"), allow(dead_code))]
pub fn assert_valid_summary(summary: &Value) {
    let v = validator();
    let errors: Vec<String> = v
        .iter_errors(summary)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect();
    assert!(
        errors.is_empty(),
        "summary.json breaks its schema:\n{}",
        errors.join("\n")
    );
}

#[test]
fn the_schema_rejects_a_summary_without_its_verdict_or_with_a_bad_status() {
    let v = validator();
    assert!(!v.is_valid(&json!({})));
    assert!(!v.is_valid(&json!({"verdict": {"status": "great", "reasons": [], "notes": []}})));
}
