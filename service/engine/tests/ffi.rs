//! The FFI path end to end: Rust -> C ABI -> engine -> JSON back, with progress and cancel.
use modeshaper_engine::{job_kinds, run_job, validate_job, version, CancelToken};
use serde_json::Value;

fn cavity_job() -> String {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../schemas/examples/specify_cavity.json");
    std::fs::read_to_string(root).expect("example job")
}

#[test]
fn runs_the_cavity_specification_through_the_c_abi() {
    let mut stages = Vec::new();
    let mut progress = |f: f64, stage: &str| stages.push((f, stage.to_string()));
    let out: Value = serde_json::from_str(&run_job(&cavity_job(), Some(&mut progress), None)).unwrap();
    assert_eq!(out["status"], "ok", "{out}");
    assert_eq!(out["engine_version"], version());
    let result = &out["result"];
    assert_eq!(result["states"], 6);
    assert!(result["checks"]["eigenvalue_relative_error"].as_f64().unwrap() < 1e-9);
    assert!(result["checks"]["imag_residual"].as_f64().unwrap() < 1e-9);
    assert!(stages.iter().any(|(f, _)| *f == 1.0), "progress reached 100%: {stages:?}");
}

#[test]
fn a_raised_cancel_token_stops_the_job_with_a_typed_error() {
    let token = CancelToken::new();
    token.cancel();
    assert!(token.is_cancelled());
    let out: Value = serde_json::from_str(&run_job(&cavity_job(), None, Some(&token))).unwrap();
    assert_eq!(out["status"], "error");
    assert_eq!(out["error"]["code"], "cancelled");
}

#[test]
fn invalid_json_is_a_typed_error_not_a_crash() {
    let out: Value = serde_json::from_str(&run_job("{not json", None, None)).unwrap();
    assert_eq!(out["error"]["code"], "invalid_json");
    let out: Value = serde_json::from_str(&validate_job(r#"{"kind":"specify","spec":{"period":-1}}"#)).unwrap();
    assert_eq!(out["error"]["code"], "invalid_spec");
    assert_eq!(out["error"]["path"], "/spec/period");
}

#[test]
fn lists_the_job_kinds() {
    let kinds: Value = serde_json::from_str(&job_kinds()).unwrap();
    let names: Vec<&str> = kinds.as_array().unwrap().iter().map(|k| k["name"].as_str().unwrap()).collect();
    assert!(names.contains(&"specify") && names.contains(&"simulate"), "{names:?}");
}
