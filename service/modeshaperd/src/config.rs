//! Configuration in two stages: `Raw` is what the flags, the environment and the file said
//! (parsed, nothing else); `Config::resolve` checks every field and builds the typed form.
//! Precedence: flag > environment (MODESHAPERD_*) > file > built-in default.
use std::net::SocketAddr;
use std::path::PathBuf;

use clap::Parser;
use serde::Deserialize;

#[derive(Parser, Debug, Default)]
#[command(name = "modeshaperd", version, about = "modeshaper design server: engine jobs over DDS")]
pub struct Flags {
    /// TOML configuration file
    #[arg(long, env = "MODESHAPERD_CONFIG")]
    pub config: Option<PathBuf>,
    /// check the configuration (file, environment and flags) and exit: prints the resolved
    /// configuration and exits 0, or the first bad field and exits 2; starts nothing
    #[arg(long)]
    pub check_config: bool,
    /// server id that requests name as their target ([A-Za-z0-9._-], 1-64 chars)
    #[arg(long, env = "MODESHAPERD_SERVER_ID")]
    pub server_id: Option<String>,
    /// DDS domain id (default: $MODESHAPER_DDS_DOMAIN, else 0)
    #[arg(long, env = "MODESHAPERD_DOMAIN")]
    pub domain: Option<i32>,
    /// Fast DDS XML profiles file (default: $MODESHAPER_DDS_PROFILES, else the embedded profiles)
    #[arg(long, env = "MODESHAPERD_DDS_PROFILES")]
    pub dds_profiles: Option<PathBuf>,
    /// SQLite job store
    #[arg(long, env = "MODESHAPERD_STORE")]
    pub store: Option<PathBuf>,
    /// engine worker threads
    #[arg(long, env = "MODESHAPERD_WORKERS")]
    pub workers: Option<u32>,
    /// jobs that may wait for a worker before new ones are answered BUSY
    #[arg(long, env = "MODESHAPERD_QUEUE_CAPACITY")]
    pub queue_capacity: Option<u32>,
    /// largest accepted job_json, bytes
    #[arg(long, env = "MODESHAPERD_MAX_REQUEST_BYTES")]
    pub max_request_bytes: Option<u64>,
    /// longest a job may run, seconds (a request's deadline_s may only shorten it)
    #[arg(long, env = "MODESHAPERD_MAX_JOB_SECONDS")]
    pub max_job_seconds: Option<f64>,
    /// most progress updates per second and job
    #[arg(long, env = "MODESHAPERD_PROGRESS_HZ")]
    pub progress_hz: Option<f64>,
    /// health and metrics endpoint, a loopback address:port, or "off"
    #[arg(long, env = "MODESHAPERD_HTTP")]
    pub http: Option<String>,
    /// log format: text or json
    #[arg(long, env = "MODESHAPERD_LOG_FORMAT")]
    pub log_format: Option<String>,
    /// log filter (tracing EnvFilter syntax), e.g. info or modeshaperd=debug
    #[arg(long, env = "MODESHAPERD_LOG")]
    pub log: Option<String>,
    /// seconds a SIGTERM waits for running jobs before cancelling them (they re-run on restart)
    #[arg(long, env = "MODESHAPERD_SHUTDOWN_GRACE")]
    pub shutdown_grace_s: Option<f64>,
    /// finished results published again after a restart (most recent first)
    #[arg(long, env = "MODESHAPERD_REPUBLISH_LIMIT")]
    pub republish_limit: Option<u64>,
    /// job store durability: "normal" (survives a kill -9 of the server; an OS crash or power
    /// loss may cost the last commits) or "full" (an fsync per commit: survives power loss)
    #[arg(long, env = "MODESHAPERD_STORE_SYNCHRONOUS")]
    pub store_synchronous: Option<String>,
    /// a job's queued / running status is published only once it is this old, milliseconds;
    /// a job that ends sooner publishes no status, only its result (0: publish every state)
    #[arg(long, env = "MODESHAPERD_STATUS_DELAY_MS")]
    pub status_delay_ms: Option<f64>,
    /// how long the engine, store and publisher threads keep checking an empty queue before
    /// they sleep, microseconds: less latency per job at a little CPU (0: sleep at once)
    #[arg(long, env = "MODESHAPERD_IDLE_SPIN_US")]
    pub idle_spin_us: Option<u64>,
    /// finished jobs kept on the bus at least (in writer generations of 2 000, or an eighth of
    /// a larger window; late joiners read them from there, older ones are answered from the
    /// store on resubmission)
    #[arg(long, env = "MODESHAPERD_BUS_RETENTION_JOBS")]
    pub bus_retention_jobs: Option<u64>,
    /// longest a finished job stays on the bus, seconds (the count may release it sooner)
    #[arg(long, env = "MODESHAPERD_BUS_RETENTION_S")]
    pub bus_retention_s: Option<f64>,
    /// finished jobs the job store keeps: one is deleted once more than this many jobs were
    /// admitted after it (0: no count limit); a deleted job's id runs again when resubmitted
    #[arg(long, env = "MODESHAPERD_STORE_RETENTION_JOBS")]
    pub store_retention_jobs: Option<u64>,
    /// longest the job store keeps a finished job, seconds (0: no age limit)
    #[arg(long, env = "MODESHAPERD_STORE_RETENTION_S")]
    pub store_retention_s: Option<f64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct File {
    pub server_id: Option<String>,
    pub domain: Option<i32>,
    pub dds_profiles: Option<PathBuf>,
    pub store: Option<PathBuf>,
    pub workers: Option<u32>,
    pub queue_capacity: Option<u32>,
    pub max_request_bytes: Option<u64>,
    pub max_job_seconds: Option<f64>,
    pub progress_hz: Option<f64>,
    pub http: Option<String>,
    pub log_format: Option<String>,
    pub log: Option<String>,
    pub shutdown_grace_s: Option<f64>,
    pub republish_limit: Option<u64>,
    pub store_synchronous: Option<String>,
    pub status_delay_ms: Option<f64>,
    pub idle_spin_us: Option<u64>,
    pub bus_retention_jobs: Option<u64>,
    pub bus_retention_s: Option<f64>,
    pub store_retention_jobs: Option<u64>,
    pub store_retention_s: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogFormat {
    Text,
    Json,
}

#[derive(Clone, Debug)]
pub struct Config {
    pub server_id: String,
    pub domain: i32,
    pub dds_profiles: Option<PathBuf>,
    pub store: PathBuf,
    pub workers: u32,
    pub queue_capacity: u32,
    pub max_request_bytes: u64,
    pub max_job_seconds: f64,
    pub progress_hz: f64,
    pub http: Option<SocketAddr>,
    pub log_format: LogFormat,
    pub log: String,
    pub shutdown_grace_s: f64,
    pub republish_limit: u64,
    /// SQLite `synchronous` of the job store: false = NORMAL, true = FULL.
    pub store_full_sync: bool,
    pub status_delay_s: f64,
    pub idle_spin: std::time::Duration,
    pub bus_retention_jobs: u64,
    pub bus_retention_s: f64,
    /// Which finished jobs the store keeps (0 = no limit): `store::StoreRetention`.
    pub store_retention_jobs: u64,
    pub store_retention_s: f64,
}

pub const DEFAULT_QUEUE_CAPACITY: u32 = 4096;
pub const DEFAULT_MAX_REQUEST_BYTES: u64 = 4 << 20;
pub const DEFAULT_MAX_JOB_SECONDS: f64 = 3600.0;
pub const DEFAULT_PROGRESS_HZ: f64 = 4.0;
/// docs/benchmarks.md, service: p50 527-551 -> 424-519 us at no throughput cost; 100 us cost
/// throughput CPU (+20-30 % per job on 2 cores).
pub const DEFAULT_IDLE_SPIN_US: u64 = 30;
pub const DEFAULT_HTTP: &str = "127.0.0.1:9464";
pub const DEFAULT_SHUTDOWN_GRACE_S: f64 = 10.0;
pub const DEFAULT_REPUBLISH_LIMIT: u64 = 10_000;
pub const DEFAULT_STATUS_DELAY_MS: f64 = 5.0;
/// The bus retention window in answers (the bus keeps at least this many, in generations of
/// `retention::generation_size`; `retention`). A generation stays well below the state
/// profiles' max_instances (200 000 per writer) minus the jobs in flight.
pub const DEFAULT_BUS_RETENTION_JOBS: u64 = 10_000;
pub const MAX_BUS_RETENTION_JOBS: u64 = 150_000;
pub const DEFAULT_BUS_RETENTION_S: f64 = 3600.0;
/// ≈ 10 GB of store at ≈ 2 KB per small job (docs/service.md, Store); months of design jobs,
/// about 17 minutes at the 5 000 small jobs/s the server sustains.
pub const DEFAULT_STORE_RETENTION_JOBS: u64 = 5_000_000;
/// The store's retention must be at least this many times the bus retention (see `resolve`).
pub const STORE_OVER_BUS: u64 = 4;

fn default_server_id() -> String {
    let host = std::fs::read_to_string("/etc/hostname").unwrap_or_default();
    let host: String = host.trim().chars().filter(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == '.').collect();
    if host.is_empty() {
        "modeshaperd".into()
    } else {
        format!("modeshaperd-{host}").chars().take(64).collect()
    }
}

/// `field = value: rule`, as every configuration error reads.
fn bad(field: &str, value: impl std::fmt::Display, rule: &str) -> String {
    format!("{field} = {value}: {rule}")
}

impl Config {
    pub fn load(flags: Flags) -> Result<Config, String> {
        let file = match &flags.config {
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(|e| format!("config {}: {e}", path.display()))?;
                toml::from_str::<File>(&text).map_err(|e| format!("config {}: {e}", path.display()))?
            }
            None => File::default(),
        };
        Config::resolve(flags, file)
    }

    pub fn resolve(f: Flags, file: File) -> Result<Config, String> {
        let server_id = f.server_id.or(file.server_id).unwrap_or_else(default_server_id);
        let id_ok = !server_id.is_empty()
            && server_id.len() <= 64
            && server_id.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
        if !id_ok {
            return Err(bad("server_id", &server_id, "1-64 characters of [A-Za-z0-9._-]"));
        }
        let domain = f.domain.or(file.domain).unwrap_or(-1);
        if domain > 232 {
            return Err(bad("domain", domain, "must be in 0..=232"));
        }
        let workers = f
            .workers
            .or(file.workers)
            .unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get() as u32).unwrap_or(1));
        if workers == 0 || workers > 1024 {
            return Err(bad("workers", workers, "must be in 1..=1024"));
        }
        let queue_capacity = f.queue_capacity.or(file.queue_capacity).unwrap_or(DEFAULT_QUEUE_CAPACITY);
        if queue_capacity == 0 {
            return Err(bad("queue_capacity", queue_capacity, "must be >= 1"));
        }
        let max_request_bytes = f.max_request_bytes.or(file.max_request_bytes).unwrap_or(DEFAULT_MAX_REQUEST_BYTES);
        if !(1024..=(256 << 20)).contains(&max_request_bytes) {
            return Err(bad("max_request_bytes", max_request_bytes, "must be in 1024..=268435456"));
        }
        let max_job_seconds = f.max_job_seconds.or(file.max_job_seconds).unwrap_or(DEFAULT_MAX_JOB_SECONDS);
        if !(max_job_seconds > 0.0 && max_job_seconds.is_finite()) {
            return Err(bad("max_job_seconds", max_job_seconds, "must be > 0"));
        }
        let progress_hz = f.progress_hz.or(file.progress_hz).unwrap_or(DEFAULT_PROGRESS_HZ);
        if !(progress_hz > 0.0 && progress_hz <= 100.0) {
            return Err(bad("progress_hz", progress_hz, "must be in (0, 100]"));
        }
        let http_text = f.http.or(file.http).unwrap_or_else(|| DEFAULT_HTTP.into());
        let http = if http_text == "off" {
            None
        } else {
            let addr: SocketAddr = http_text.parse().map_err(|_| bad("http", &http_text, "must be address:port or 'off'"))?;
            if !addr.ip().is_loopback() {
                return Err(bad("http", &http_text, "must be a loopback address (the endpoint has no authentication)"));
            }
            Some(addr)
        };
        let log_format = match f.log_format.or(file.log_format).as_deref().unwrap_or("text") {
            "text" => LogFormat::Text,
            "json" => LogFormat::Json,
            other => return Err(bad("log_format", other, "must be 'text' or 'json'")),
        };
        let shutdown_grace_s = f.shutdown_grace_s.or(file.shutdown_grace_s).unwrap_or(DEFAULT_SHUTDOWN_GRACE_S);
        if !(shutdown_grace_s >= 0.0 && shutdown_grace_s.is_finite()) {
            return Err(bad("shutdown_grace_s", shutdown_grace_s, "must be >= 0"));
        }
        let store_full_sync = match f.store_synchronous.or(file.store_synchronous).as_deref().unwrap_or("normal") {
            "normal" => false,
            "full" => true,
            other => return Err(bad("store_synchronous", other, "must be 'normal' or 'full'")),
        };
        let status_delay_ms = f.status_delay_ms.or(file.status_delay_ms).unwrap_or(DEFAULT_STATUS_DELAY_MS);
        if !(0.0..=60_000.0).contains(&status_delay_ms) {
            return Err(bad("status_delay_ms", status_delay_ms, "must be in 0..=60000"));
        }
        let idle_spin_us = f.idle_spin_us.or(file.idle_spin_us).unwrap_or(DEFAULT_IDLE_SPIN_US);
        if idle_spin_us > 1000 {
            return Err(bad("idle_spin_us", idle_spin_us, "must be in 0..=1000"));
        }
        let bus_retention_jobs = f.bus_retention_jobs.or(file.bus_retention_jobs).unwrap_or(DEFAULT_BUS_RETENTION_JOBS);
        if !(1..=MAX_BUS_RETENTION_JOBS).contains(&bus_retention_jobs) {
            return Err(bad(
                "bus_retention_jobs",
                bus_retention_jobs,
                "must be in 1..=150000 (below the state profiles' 200000 instances, minus jobs in flight)",
            ));
        }
        let bus_retention_s = f.bus_retention_s.or(file.bus_retention_s).unwrap_or(DEFAULT_BUS_RETENTION_S);
        if !(bus_retention_s >= 1.0 && bus_retention_s.is_finite()) {
            return Err(bad("bus_retention_s", bus_retention_s, "must be >= 1"));
        }
        let republish_limit = f.republish_limit.or(file.republish_limit).unwrap_or(DEFAULT_REPUBLISH_LIMIT);
        // The store must keep every job the bus may still hold, and what a restart republishes:
        // a job gone from the store but still on the bus would run again when resubmitted while
        // a reader could still take its earlier answer. The bus keeps an answer until
        // bus_retention_jobs answers came after its generation (up to about 3 x that many after
        // it, docs/service.md), or 2 x bus_retention_s; the store counts admissions (those
        // answers plus the jobs in flight), hence the margins.
        let store_retention_jobs = f.store_retention_jobs.or(file.store_retention_jobs).unwrap_or(DEFAULT_STORE_RETENTION_JOBS);
        let at_least = (STORE_OVER_BUS * bus_retention_jobs).max(republish_limit);
        if store_retention_jobs != 0 && store_retention_jobs < at_least {
            return Err(bad(
                "store_retention_jobs",
                store_retention_jobs,
                &format!("must be 0 (no count limit) or at least 4 x bus_retention_jobs and republish_limit ({at_least})"),
            ));
        }
        let store_retention_s = f.store_retention_s.or(file.store_retention_s).unwrap_or(0.0);
        let at_least_s = STORE_OVER_BUS as f64 * bus_retention_s;
        if !(store_retention_s == 0.0 || (store_retention_s >= at_least_s && store_retention_s.is_finite())) {
            return Err(bad(
                "store_retention_s",
                store_retention_s,
                &format!("must be 0 (no age limit) or at least 4 x bus_retention_s ({at_least_s})"),
            ));
        }
        Ok(Config {
            server_id,
            domain,
            dds_profiles: f.dds_profiles.or(file.dds_profiles),
            store: f.store.or(file.store).unwrap_or_else(|| PathBuf::from("modeshaperd.db")),
            workers,
            queue_capacity,
            max_request_bytes,
            max_job_seconds,
            progress_hz,
            http,
            log_format,
            log: f.log.or(file.log).unwrap_or_else(|| "info".into()),
            shutdown_grace_s,
            republish_limit,
            store_full_sync,
            status_delay_s: status_delay_ms / 1e3,
            idle_spin: std::time::Duration::from_micros(idle_spin_us),
            bus_retention_jobs,
            bus_retention_s,
            store_retention_jobs,
            store_retention_s,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_win_over_the_file_and_the_file_over_defaults() {
        let file: File = toml::from_str("server_id = \"from-file\"\nworkers = 3\nqueue_capacity = 7").unwrap();
        let flags = Flags { workers: Some(5), ..Flags::default() };
        let c = Config::resolve(flags, file).unwrap();
        assert_eq!((c.server_id.as_str(), c.workers, c.queue_capacity), ("from-file", 5, 7));
        assert_eq!(c.http, Some(DEFAULT_HTTP.parse().unwrap()));
    }

    #[test]
    fn each_bad_field_is_named() {
        let cases: Vec<(Flags, &str)> = vec![
            (Flags { server_id: Some("a b".into()), ..Flags::default() }, "server_id = a b"),
            (Flags { workers: Some(0), ..Flags::default() }, "workers = 0"),
            (Flags { queue_capacity: Some(0), ..Flags::default() }, "queue_capacity = 0"),
            (Flags { max_request_bytes: Some(10), ..Flags::default() }, "max_request_bytes = 10"),
            (Flags { max_job_seconds: Some(-1.0), ..Flags::default() }, "max_job_seconds = -1"),
            (Flags { progress_hz: Some(0.0), ..Flags::default() }, "progress_hz = 0"),
            (Flags { http: Some("0.0.0.0:80".into()), ..Flags::default() }, "must be a loopback"),
            (Flags { http: Some("nowhere".into()), ..Flags::default() }, "http = nowhere"),
            (Flags { log_format: Some("xml".into()), ..Flags::default() }, "log_format = xml"),
            (Flags { domain: Some(900), ..Flags::default() }, "domain = 900"),
            (Flags { store_synchronous: Some("off".into()), ..Flags::default() }, "store_synchronous = off"),
            (Flags { status_delay_ms: Some(-1.0), ..Flags::default() }, "status_delay_ms = -1"),
            (Flags { idle_spin_us: Some(5000), ..Flags::default() }, "idle_spin_us = 5000"),
            (Flags { bus_retention_jobs: Some(0), ..Flags::default() }, "bus_retention_jobs = 0"),
            (Flags { bus_retention_jobs: Some(200_000), ..Flags::default() }, "bus_retention_jobs = 200000"),
            (Flags { bus_retention_s: Some(0.5), ..Flags::default() }, "bus_retention_s = 0.5"),
            (Flags { store_retention_jobs: Some(39_999), ..Flags::default() }, "store_retention_jobs = 39999"),
            (
                Flags { store_retention_jobs: Some(40_000), republish_limit: Some(50_000), ..Flags::default() },
                "store_retention_jobs = 40000",
            ),
            (Flags { store_retention_s: Some(14_000.0), ..Flags::default() }, "store_retention_s = 14000"),
            (Flags { store_retention_s: Some(-1.0), ..Flags::default() }, "store_retention_s = -1"),
            (Flags { store_retention_s: Some(f64::INFINITY), ..Flags::default() }, "store_retention_s = inf"),
        ];
        for (flags, want) in cases {
            let err = Config::resolve(flags, File::default()).unwrap_err();
            assert!(err.contains(want), "{err} should contain {want}");
        }
    }

    #[test]
    fn store_retention_defaults_and_off() {
        let c = Config::resolve(Flags::default(), File::default()).unwrap();
        assert_eq!((c.store_retention_jobs, c.store_retention_s), (DEFAULT_STORE_RETENTION_JOBS, 0.0));
        let file: File = toml::from_str("store_retention_jobs = 0\nstore_retention_s = 86400").unwrap();
        let c = Config::resolve(Flags::default(), file).unwrap();
        assert_eq!((c.store_retention_jobs, c.store_retention_s), (0, 86400.0));
        // 4 x bus_retention_jobs (10 000) and republish_limit (10 000): the least allowed.
        let c = Config::resolve(Flags { store_retention_jobs: Some(40_000), ..Flags::default() }, File::default()).unwrap();
        assert_eq!(c.store_retention_jobs, 40_000);
        let small = Flags { bus_retention_jobs: Some(5), republish_limit: Some(5), store_retention_jobs: Some(20), ..Flags::default() };
        assert_eq!(Config::resolve(small, File::default()).unwrap().store_retention_jobs, 20);
        let c = Config::resolve(Flags { store_retention_s: Some(14_400.0), ..Flags::default() }, File::default()).unwrap();
        assert_eq!(c.store_retention_s, 14_400.0); // 4 x bus_retention_s (3600)
    }

    #[test]
    fn unknown_file_keys_are_rejected() {
        assert!(toml::from_str::<File>("wrokers = 3").unwrap_err().to_string().contains("wrokers"));
    }
}
