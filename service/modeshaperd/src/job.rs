//! What a job is to the server: its id, the checks a request passes before admission, and the
//! hash that tells a resubmission from a conflicting reuse of an id.
use std::collections::HashSet;
use std::fmt;

use std::borrow::Cow;

use serde::de::{Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::bus::{Reply, Request};

#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JobId(pub [u8; 16]);

impl fmt::Display for JobId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for b in self.0 {
            write!(f, "{b:02x}")?;
        }
        Ok(())
    }
}

impl fmt::Debug for JobId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

/// A request that passed admission's checks.
pub struct Checked {
    pub job_json: String,
    pub kind: String,
    pub spec_hash: String,
}

/// Feeds serialised bytes straight into the hasher (no intermediate String).
struct HashWriter(Sha256);

impl std::io::Write for HashWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.update(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// SHA-256 of the job's canonical text (keys sorted, no whitespace): kind, spec and options
/// all decide the result, so all of them are part of the identity of the job.
///
/// The canonical text is what `job.to_string()` gives (serde_json's map is ordered by key, and
/// `Display` is the compact serialiser), streamed into the hasher by the same serialiser
/// instead of being built first: the bytes hashed, and so the stored hashes, are unchanged
/// (test `streamed_hash_equals_the_hash_of_the_canonical_string`).
pub fn spec_hash(job: &Value) -> String {
    let mut w = HashWriter(Sha256::new());
    // Writing into the hasher cannot fail, and a Value always serialises.
    serde_json::to_writer(&mut w, job).expect("a JSON value serialises");
    let digest = w.0.finalize();
    const HEX: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(71);
    s.push_str("sha256:");
    for b in digest {
        s.push(HEX[(b >> 4) as usize] as char);
        s.push(HEX[(b & 15) as usize] as char);
    }
    s
}

/// The cheap checks admission runs on every request, in the order a client would fix them.
/// Field paths name the request (`/job_json`, `/deadline_s`, `/target`) or point into the job.
pub fn check(req: &Request, server_id: &str, max_bytes: usize, kinds: &HashSet<String>) -> Result<Checked, Reply> {
    if req.target != server_id {
        return Err(Reply::rejected("unknown_target", "/target", format!("target = '{}': this is server '{server_id}'", req.target)));
    }
    if req.job_json.len() > max_bytes {
        return Err(Reply::rejected(
            "too_large",
            "/job_json",
            format!("job_json has {} bytes: must be <= {max_bytes}", req.job_json.len()),
        ));
    }
    if !req.deadline_s.is_finite() || req.deadline_s < 0.0 {
        return Err(Reply::rejected("invalid_spec", "/deadline_s", format!("deadline_s = {}: must be >= 0 (0 = server limit)", req.deadline_s)));
    }
    let text = std::str::from_utf8(&req.job_json)
        .map_err(|e| Reply::rejected("invalid_json", "/job_json", format!("job_json is not UTF-8: {e}")))?;
    let job: Value = serde_json::from_str(text)
        .map_err(|e| Reply::rejected("invalid_json", "/job_json", format!("job_json is not valid JSON: {e}")))?;
    let Some(obj) = job.as_object() else {
        return Err(Reply::rejected("invalid_spec", "", "the job must be a JSON object {\"kind\", \"spec\", \"options\"}".into()));
    };
    let kind = match obj.get("kind") {
        Some(Value::String(k)) => k.clone(),
        Some(_) => return Err(Reply::rejected("invalid_spec", "/kind", "kind: must be a string".into())),
        None => return Err(Reply::rejected("invalid_spec", "/kind", "kind: required".into())),
    };
    if !kinds.contains(&kind) {
        let mut known: Vec<&str> = kinds.iter().map(String::as_str).collect();
        known.sort_unstable();
        return Err(Reply::rejected("unknown_kind", "/kind", format!("kind = '{kind}': this server runs {}", known.join(", "))));
    }
    if !req.kind.is_empty() && req.kind != kind {
        return Err(Reply::rejected("invalid_spec", "/kind", format!("kind = '{kind}' but the request says '{}'", req.kind)));
    }
    Ok(Checked { spec_hash: spec_hash(&job), job_json: text.to_string(), kind })
}

/// A JSON value read as a string if it is one, skipped (None) if it is anything else.
struct LenientStr<'a>(Option<Cow<'a, str>>);

impl<'de> Deserialize<'de> for LenientStr<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = LenientStr<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("any JSON value")
            }
            fn visit_borrowed_str<E>(self, v: &'de str) -> Result<Self::Value, E> {
                Ok(LenientStr(Some(Cow::Borrowed(v))))
            }
            fn visit_str<E>(self, v: &str) -> Result<Self::Value, E> {
                Ok(LenientStr(Some(Cow::Owned(v.to_string()))))
            }
            fn visit_string<E>(self, v: String) -> Result<Self::Value, E> {
                Ok(LenientStr(Some(Cow::Owned(v))))
            }
            fn visit_bool<E>(self, _: bool) -> Result<Self::Value, E> {
                Ok(LenientStr(None))
            }
            fn visit_i64<E>(self, _: i64) -> Result<Self::Value, E> {
                Ok(LenientStr(None))
            }
            fn visit_u64<E>(self, _: u64) -> Result<Self::Value, E> {
                Ok(LenientStr(None))
            }
            fn visit_f64<E>(self, _: f64) -> Result<Self::Value, E> {
                Ok(LenientStr(None))
            }
            fn visit_unit<E>(self) -> Result<Self::Value, E> {
                Ok(LenientStr(None))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
                while a.next_element::<IgnoredAny>()?.is_some() {}
                Ok(LenientStr(None))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
                while a.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(LenientStr(None))
            }
        }
        d.deserialize_any(V)
    }
}

/// The engine's `error` object: its string fields `code`, `message`, `path`; anything else
/// (other fields, a value that is not an object) is skipped, as `Value::get` would miss it.
#[derive(Default)]
struct EngineError<'a> {
    code: Option<Cow<'a, str>>,
    message: Option<Cow<'a, str>>,
    path: Option<Cow<'a, str>>,
}

impl<'de> Deserialize<'de> for EngineError<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = EngineError<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("any JSON value")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
                let mut e = EngineError::default();
                while let Some(key) = a.next_key::<Cow<'de, str>>()? {
                    // A repeated key: the last one counts, as in serde_json's Value.
                    match key.as_ref() {
                        "code" => e.code = a.next_value::<LenientStr>()?.0,
                        "message" => e.message = a.next_value::<LenientStr>()?.0,
                        "path" => e.path = a.next_value::<LenientStr>()?.0,
                        _ => {
                            a.next_value::<IgnoredAny>()?;
                        }
                    }
                }
                Ok(e)
            }
            fn visit_borrowed_str<E>(self, _: &'de str) -> Result<Self::Value, E> {
                Ok(EngineError::default())
            }
            fn visit_str<E>(self, _: &str) -> Result<Self::Value, E> {
                Ok(EngineError::default())
            }
            fn visit_bool<E>(self, _: bool) -> Result<Self::Value, E> {
                Ok(EngineError::default())
            }
            fn visit_i64<E>(self, _: i64) -> Result<Self::Value, E> {
                Ok(EngineError::default())
            }
            fn visit_u64<E>(self, _: u64) -> Result<Self::Value, E> {
                Ok(EngineError::default())
            }
            fn visit_f64<E>(self, _: f64) -> Result<Self::Value, E> {
                Ok(EngineError::default())
            }
            fn visit_unit<E>(self) -> Result<Self::Value, E> {
                Ok(EngineError::default())
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
                while a.next_element::<IgnoredAny>()?.is_some() {}
                Ok(EngineError::default())
            }
        }
        d.deserialize_any(V)
    }
}

/// The two members of a result document the server looks at; the rest (the result itself) is
/// skipped without being built. Only an object has them: anything else fails to deserialise,
/// which `reply_from_engine` treats like text that is not JSON.
#[derive(Default)]
struct EngineHead<'a> {
    status: Option<Cow<'a, str>>,
    error: Option<EngineError<'a>>,
}

impl<'de> Deserialize<'de> for EngineHead<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = EngineHead<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
                let mut h = EngineHead::default();
                while let Some(key) = a.next_key::<Cow<'de, str>>()? {
                    match key.as_ref() {
                        "status" => h.status = a.next_value::<LenientStr>()?.0,
                        "error" => h.error = Some(a.next_value()?),
                        _ => {
                            a.next_value::<IgnoredAny>()?;
                        }
                    }
                }
                Ok(h)
            }
        }
        d.deserialize_any(V)
    }
}

/// Maps the engine's result document to a reply. The engine reports every failure as
/// `{"status": "error", "error": {"code", "message", "path"}}`. Only `status` and `error` are
/// read (a borrowed, partial parse: the result members are skipped, not built as a `Value`);
/// the outcome is the same as reading them from the whole parsed document (test
/// `partial_parse_maps_like_the_whole_document`).
pub fn reply_from_engine(result_json: String, timed_out: bool, wall_time_s: f64) -> Reply {
    let head: EngineHead = serde_json::from_str(&result_json).unwrap_or_default();
    let status = head.status.as_deref().unwrap_or("error");
    if status != "error" {
        return Reply {
            state: crate::bus::State::Succeeded,
            error_code: String::new(),
            error_message: String::new(),
            error_path: String::new(),
            result_json,
            wall_time_s,
        };
    }
    let err = head.error.unwrap_or_default();
    let text = |f: Option<Cow<str>>| f.map(Cow::into_owned).unwrap_or_default();
    let mut code = text(err.code);
    if code.is_empty() {
        code = "internal".into();
    }
    let mut message = text(err.message);
    let error_path = text(err.path);
    let state = match code.as_str() {
        "cancelled" if timed_out => {
            code = "timed_out".into();
            message = "the job's time limit passed".into();
            crate::bus::State::TimedOut
        }
        "cancelled" => crate::bus::State::Cancelled,
        "timed_out" => crate::bus::State::TimedOut,
        _ => crate::bus::State::Failed,
    };
    Reply { state, error_code: code, error_message: message, error_path, result_json, wall_time_s }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::SampleIdentity;

    fn request(json: &str) -> Request {
        Request {
            job_id: JobId([7; 16]),
            client_id: "c".into(),
            target: "s1".into(),
            kind: String::new(),
            job_json: json.as_bytes().to_vec(),
            deadline_s: 0.0,
            identity: SampleIdentity::NONE,
        }
    }

    fn kinds() -> HashSet<String> {
        ["specify".to_string(), "simulate".to_string()].into_iter().collect()
    }

    fn rejected(req: &Request) -> Reply {
        match check(req, "s1", 1000, &kinds()) {
            Err(r) => r,
            Ok(_) => panic!("request was admitted"),
        }
    }

    #[test]
    fn hash_ignores_key_order_and_whitespace() {
        let a: Value = serde_json::from_str(r#"{"kind":"specify","spec":{"a":1,"b":[1,2]}}"#).unwrap();
        let b: Value = serde_json::from_str(r#"{ "spec": {"b": [1, 2], "a": 1}, "kind": "specify" }"#).unwrap();
        assert_eq!(spec_hash(&a), spec_hash(&b));
        let c: Value = serde_json::from_str(r#"{"kind":"specify","spec":{"a":2,"b":[1,2]}}"#).unwrap();
        assert_ne!(spec_hash(&a), spec_hash(&c));
    }

    /// The method the stored hashes were made with (before the streamed hash): SHA-256 of
    /// `to_string()`, formatted byte by byte.
    fn spec_hash_via_string(job: &Value) -> String {
        let digest = Sha256::digest(job.to_string().as_bytes());
        let mut s = String::from("sha256:");
        for b in digest {
            s.push_str(&format!("{b:02x}"));
        }
        s
    }

    #[test]
    fn streamed_hash_equals_the_hash_of_the_canonical_string() {
        let jobs = [
            r#"{"kind":"simulate","spec":{"system":{"a":{"rows":2,"cols":2,"data":[0.0,1.0,-1.0,-0.1]},"b":{"rows":2,"cols":1,"data":[0.0,1.0]}},"forcing":[{"omega":0.5,"amplitude":[1.0]}],"duration":1.0,"sample_rate":10.0}}"#,
            r#"{"kind":"specify","spec":{"s":"tab\t quote\" uni\u00e9 \ud83d\ude00 ctl\u0001","n":null,"t":true,"f":false,"e":[],"o":{}},"options":{"seed":18446744073709551615,"threads":-3,"x":1e-300,"y":123456789.123456789}}"#,
            r#"[1, 2.5, "x", {"z": 1, "a": [{}]}]"#,
            r#""just a string""#,
            "0",
        ];
        for text in jobs {
            let v: Value = serde_json::from_str(text).unwrap();
            assert_eq!(spec_hash(&v), spec_hash_via_string(&v), "{text}");
        }
    }

    #[test]
    fn hash_values_of_a_fixed_job_are_unchanged() {
        // Stores written by earlier servers hold these values: a resubmission must still match
        // (the value is `sha256sum` of the canonical text, computed outside this code).
        let v: Value = serde_json::from_str(r#"{"spec": {"b": [1, 2], "a": 1}, "kind": "specify"}"#).unwrap();
        assert_eq!(v.to_string(), r#"{"kind":"specify","spec":{"a":1,"b":[1,2]}}"#);
        assert_eq!(spec_hash(&v), "sha256:046862c345b8baf9a0d1f6daaadafd732a3dec9ee0058b204562875de788e58e");
    }

    #[test]
    fn each_invalid_request_gets_its_own_code_and_field() {
        let r = rejected(&request("{not json"));
        assert_eq!((r.error_code.as_str(), r.error_path.as_str()), ("invalid_json", "/job_json"));
        let r = rejected(&request(r#"{"kind":"nope","spec":{}}"#));
        assert_eq!((r.error_code.as_str(), r.error_path.as_str()), ("unknown_kind", "/kind"));
        assert!(r.error_message.contains("simulate, specify"), "{}", r.error_message);
        let r = rejected(&request(r#"[1,2]"#));
        assert_eq!(r.error_code, "invalid_spec");
        let r = rejected(&request(r#"{"spec":{}}"#));
        assert_eq!((r.error_code.as_str(), r.error_path.as_str()), ("invalid_spec", "/kind"));
        let r = rejected(&request(&format!(r#"{{"kind":"specify","pad":"{}"}}"#, "x".repeat(2000))));
        assert_eq!((r.error_code.as_str(), r.error_path.as_str()), ("too_large", "/job_json"));
        let mut q = request(r#"{"kind":"specify","spec":{}}"#);
        q.target = "other".into();
        assert_eq!(rejected(&q).error_code, "unknown_target");
        let mut q = request(r#"{"kind":"specify","spec":{}}"#);
        q.deadline_s = -1.0;
        assert_eq!(rejected(&q).error_path, "/deadline_s");
        let mut q = request(r#"{"kind":"specify","spec":{}}"#);
        q.kind = "simulate".into();
        assert_eq!(rejected(&q).error_path, "/kind");
        let mut q = request("{}");
        q.job_json = vec![0xff, 0xfe];
        assert_eq!(rejected(&q).error_code, "invalid_json");
    }

    #[test]
    fn a_well_formed_request_is_admitted_with_its_kind() {
        let c = check(&request(r#"{"kind":"simulate","spec":{}}"#), "s1", 1000, &kinds()).ok().unwrap();
        assert_eq!(c.kind, "simulate");
        assert!(c.spec_hash.starts_with("sha256:"));
    }

    /// The mapping as it was, from the whole parsed document.
    fn reply_from_whole_document(result_json: String, timed_out: bool, wall_time_s: f64) -> Reply {
        let parsed: Option<Value> = serde_json::from_str(&result_json).ok();
        let status = parsed.as_ref().and_then(|v| v.get("status")).and_then(Value::as_str).unwrap_or("error");
        if status != "error" {
            return Reply {
                state: crate::bus::State::Succeeded,
                error_code: String::new(),
                error_message: String::new(),
                error_path: String::new(),
                result_json,
                wall_time_s,
            };
        }
        let err = parsed.as_ref().and_then(|v| v.get("error"));
        let field = |k: &str| err.and_then(|e| e.get(k)).and_then(Value::as_str).unwrap_or("").to_string();
        let mut code = field("code");
        if code.is_empty() {
            code = "internal".into();
        }
        let mut message = field("message");
        let state = match code.as_str() {
            "cancelled" if timed_out => {
                code = "timed_out".into();
                message = "the job's time limit passed".into();
                crate::bus::State::TimedOut
            }
            "cancelled" => crate::bus::State::Cancelled,
            "timed_out" => crate::bus::State::TimedOut,
            _ => crate::bus::State::Failed,
        };
        Reply { state, error_code: code, error_message: message, error_path: field("path"), result_json, wall_time_s }
    }

    #[test]
    fn partial_parse_maps_like_the_whole_document() {
        let docs = [
            r#"{"result":{"t":[0,0.1],"y":{"rows":1,"cols":2,"data":[1e-3,"x"]}},"status":"ok","wall_time_s":3.5e-5}"#,
            r#"{"status":"converged","result":[{"a":[[[]]]}]}"#,
            r#"{"status":"error","error":{"code":"invalid_spec","message":"m \"q\" \u00e9","path":"/spec/x","extra":[1]}}"#,
            r#"{"error":{"path":"/p","code":"cancelled"},"status":"error"}"#,
            r#"{"status":"error","error":{"code":"timed_out","message":"late"}}"#,
            r#"{"status":"error","error":{"code":5,"message":{"no":1},"path":[1]}}"#,
            r#"{"status":"error","error":"just text"}"#,
            r#"{"status":"error","error":[1,2]}"#,
            r#"{"status":"error","error":null}"#,
            r#"{"status":"error"}"#,
            r#"{"status":7,"error":{"code":"invalid_spec","message":"m"}}"#,
            r#"{"status":null}"#,
            r#"{"status":"ok","status":"error","error":{"code":"a","code":"b"}}"#,
            r#"{"status":"error","error":{"code":"x"},"error":{"message":"second"}}"#,
            r#"{}"#,
            r#"[]"#,
            r#"["ok"]"#,
            r#""ok""#,
            "3",
            "null",
            "garbage",
            r#"{"status":"ok"} trailing"#,
            r#"{"status":"ok""#,
            "",
        ];
        for doc in docs {
            for timed_out in [false, true] {
                let a = reply_from_engine(doc.to_string(), timed_out, 0.25);
                let b = reply_from_whole_document(doc.to_string(), timed_out, 0.25);
                let key = |r: &Reply| {
                    (r.state, r.error_code.clone(), r.error_message.clone(), r.error_path.clone(), r.result_json.clone(), r.wall_time_s)
                };
                assert_eq!(key(&a), key(&b), "{doc} (timed_out {timed_out})");
            }
        }
    }

    /// Not a check (nothing timed is asserted): the per-call cost of admission's JSON work and
    /// of the reply mapping, old method beside new, on the service benchmark's small job and
    /// the engine's real result for it. `cargo test --release -p modeshaperd json_cost -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn json_cost_old_and_new() {
        let job = r#"{"kind":"simulate","spec":{"duration":1.0,"forcing":[{"amplitude":[1.0],"omega":0.5}],"sample_rate":10.0,"system":{"a":{"cols":2,"data":[0.0,1.0,-1.0,-0.1],"rows":2},"b":{"cols":1,"data":[0.0,1.0],"rows":2}}}}"#;
        let result = modeshaper_engine::run_job(job, None, None);
        let req = request(job);
        let kinds = kinds();
        let n = 20_000;
        let time = |f: &mut dyn FnMut()| {
            let t = std::time::Instant::now();
            for _ in 0..n {
                f();
            }
            t.elapsed().as_secs_f64() * 1e6 / n as f64
        };
        for round in 0..3 {
            let old_check = time(&mut || {
                let text = std::str::from_utf8(&req.job_json).unwrap();
                let v: Value = serde_json::from_str(text).unwrap();
                std::hint::black_box((spec_hash_via_string(&v), text.to_string()));
            });
            let new_check = time(&mut || {
                std::hint::black_box(check(&req, "s1", 1 << 20, &kinds).ok());
            });
            let old_reply = time(&mut || {
                std::hint::black_box(reply_from_whole_document(result.clone(), false, 0.1));
            });
            let new_reply = time(&mut || {
                std::hint::black_box(reply_from_engine(result.clone(), false, 0.1));
            });
            println!(
                "round {round}: job {} B, result {} B; admission JSON old {old_check:.2} us, new {new_check:.2} us; \
                 reply mapping old {old_reply:.2} us, new {new_reply:.2} us",
                job.len(),
                result.len()
            );
        }
    }

    #[test]
    fn engine_errors_map_to_states() {
        let r = reply_from_engine(r#"{"status":"ok","result":{}}"#.into(), false, 0.1);
        assert!(r.ok());
        let r = reply_from_engine(
            r#"{"status":"error","error":{"code":"invalid_spec","message":"m","path":"/spec/x"}}"#.into(),
            false,
            0.1,
        );
        assert_eq!((r.state, r.error_code.as_str(), r.error_path.as_str()), (crate::bus::State::Failed, "invalid_spec", "/spec/x"));
        let r = reply_from_engine(r#"{"status":"error","error":{"code":"cancelled","message":"m","path":""}}"#.into(), true, 0.1);
        assert_eq!((r.state, r.error_code.as_str()), (crate::bus::State::TimedOut, "timed_out"));
        let r = reply_from_engine(r#"{"status":"error","error":{"code":"cancelled","message":"m","path":""}}"#.into(), false, 0.1);
        assert_eq!(r.state, crate::bus::State::Cancelled);
        let r = reply_from_engine("garbage".into(), false, 0.1);
        assert_eq!((r.state, r.error_code.as_str()), (crate::bus::State::Failed, "internal"));
    }
}
