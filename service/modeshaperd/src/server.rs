//! The design server: admission, the worker pool, cancellation, time limits, recovery after a
//! restart and graceful shutdown, wired to the bus and the job store.
//!
//! A request flows: bus listener -> `admit` (cheap checks, then the store decides new /
//! resubmitted / conflicting) -> queue -> a worker on a blocking thread runs the engine ->
//! the reply is committed to the store, then published.
use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering::Relaxed, Ordering::SeqCst};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use modeshaper_engine::CancelToken;
use tokio::sync::{mpsc, Semaphore};

use crate::bus::{Bus, Inbound, Reply, Request, SampleIdentity, ServerInfo, State};
use crate::config::Config;
use crate::job::{self, JobId};
use crate::metrics::Metrics;
use crate::store::{Admission, NewJob, Recovery, Store, StoredJob};

/// Why a job's cancel token was raised.
const STOP_NONE: u8 = 0;
const STOP_CLIENT: u8 = 1;
const STOP_TIMEOUT: u8 = 2;
const STOP_SHUTDOWN: u8 = 3;

/// A job admitted and not yet answered.
struct Active {
    spec_hash: String,
    client_id: String,
    state: State,
    cancel: Arc<CancelToken>,
    stop: Arc<AtomicU8>,
    identity: SampleIdentity,
    arrived: Instant,
}

struct Queued {
    id: JobId,
    job_json: String,
    deadline_s: f64,
}

pub struct Shared {
    pub cfg: Config,
    bus: Bus,
    store: Store,
    pub metrics: Metrics,
    kinds: HashSet<String>,
    kinds_csv: String,
    active: Mutex<HashMap<JobId, Active>>,
    queue: mpsc::UnboundedSender<Queued>,
    accepting: AtomicBool,
    info_dirty: AtomicBool,
}

fn engine_kinds() -> Vec<String> {
    let parsed: serde_json::Value = serde_json::from_str(&modeshaper_engine::job_kinds()).unwrap_or_default();
    parsed
        .as_array()
        .map(|a| a.iter().filter_map(|k| k.get("name").and_then(|n| n.as_str()).map(String::from)).collect())
        .unwrap_or_default()
}

impl Shared {
    pub fn healthy(&self) -> bool {
        self.accepting.load(Relaxed)
    }

    pub fn health_json(&self) -> String {
        serde_json::json!({
            "server_id": self.cfg.server_id,
            "status": if self.healthy() { "serving" } else { "draining" },
            "version": env!("CARGO_PKG_VERSION"),
            "engine_version": modeshaper_engine::version(),
            "kinds": self.kinds_csv,
            "workers": self.cfg.workers,
            "queue_capacity": self.cfg.queue_capacity,
            "queued": self.metrics.queued.load(Relaxed),
            "running": self.metrics.running.load(Relaxed),
            "completed": self.metrics.completed(),
        })
        .to_string()
            + "\n"
    }

    pub fn metrics_text(&self) -> String {
        self.metrics.render(self.cfg.queue_capacity, self.cfg.workers)
    }

    fn publish_info(&self) {
        self.bus.publish_info(&ServerInfo {
            version: env!("CARGO_PKG_VERSION"),
            engine_version: modeshaper_engine::version(),
            kinds: &self.kinds_csv,
            workers: self.cfg.workers,
            queue_capacity: self.cfg.queue_capacity,
            queued: self.metrics.queued.load(Relaxed) as u32,
            running: self.metrics.running.load(Relaxed) as u32,
            completed: self.metrics.completed(),
            max_request_bytes: self.cfg.max_request_bytes,
        });
    }

    fn reject(&self, req: &Request, reply: Reply) {
        tracing::debug!(job = %req.job_id, client = %req.client_id, code = %reply.error_code, path = %reply.error_path, "rejected");
        self.metrics.rejected(&reply.error_code);
        self.bus.publish_status(&req.job_id, &req.client_id, State::Rejected, 0.0, "", &reply.error_message);
        self.bus.publish_result(&req.job_id, &req.client_id, &reply, false, req.identity);
    }

    fn conflict(&self, req: &Request) {
        self.reject(
            req,
            Reply::rejected(
                "conflict",
                "/job_id",
                format!("job_id = {}: already used for a different job (resubmit the same job, or choose a new id)", req.job_id),
            ),
        );
    }

    /// The stored answer to a resubmitted job, without recomputing.
    fn answer_from_store(&self, req: &Request, job: &StoredJob) {
        let Some(reply) = &job.reply else { return };
        self.metrics.store_hits.fetch_add(1, Relaxed);
        tracing::debug!(job = %req.job_id, "answered from the job store");
        self.bus.publish_status(&req.job_id, &req.client_id, reply.state, 1.0, "", &reply.error_message);
        self.bus.publish_result(&req.job_id, &req.client_id, reply, true, req.identity);
    }

    fn enqueue(&self, id: JobId, active: Active, job_json: String, deadline_s: f64) {
        let busy_workers = self.metrics.running.load(Relaxed) >= self.cfg.workers as u64;
        let client_id = active.client_id.clone();
        self.active.lock().unwrap().insert(id, active);
        self.metrics.queued.fetch_add(1, SeqCst);
        // Only a job that must wait hears "queued": a free worker answers with "running" at once.
        if busy_workers {
            self.bus.publish_status(&id, &client_id, State::Queued, 0.0, "queued", "");
        }
        self.info_dirty.store(true, Relaxed);
        let _ = self.queue.send(Queued { id, job_json, deadline_s });
    }
}

/// Cheap checks and the in-memory view first; the store settles new versus resubmitted.
fn admit(shared: &Arc<Shared>, req: Request) {
    shared.metrics.received.fetch_add(1, Relaxed);
    if !shared.accepting.load(Relaxed) {
        shared.reject(&req, Reply::rejected("busy", "", "the server is shutting down; retry on another server".into()));
        return;
    }
    let checked = match job::check(&req, &shared.cfg.server_id, shared.cfg.max_request_bytes as usize, &shared.kinds) {
        Ok(c) => c,
        Err(reply) => return shared.reject(&req, reply),
    };
    {
        let active = shared.active.lock().unwrap();
        if let Some(a) = active.get(&req.job_id) {
            let (same, state, client) = (a.spec_hash == checked.spec_hash, a.state, a.client_id.clone());
            drop(active);
            if same {
                shared.bus.publish_status(&req.job_id, &client, state, 0.0, state.name(), "");
            } else {
                shared.conflict(&req);
            }
            return;
        }
    }
    let room = shared.metrics.queued.load(SeqCst) < shared.cfg.queue_capacity as u64;
    let shared = shared.clone();
    tokio::spawn(async move {
        let new_job = NewJob {
            job_id: req.job_id,
            spec_hash: checked.spec_hash.clone(),
            client_id: req.client_id.clone(),
            kind: checked.kind,
            job_json: checked.job_json.clone(),
            deadline_s: req.deadline_s,
        };
        match shared.store.admit(new_job, room).await {
            Ok(Admission::Inserted) => {
                let active = Active {
                    spec_hash: checked.spec_hash,
                    client_id: req.client_id.clone(),
                    state: State::Queued,
                    cancel: Arc::new(CancelToken::new()),
                    stop: Arc::new(AtomicU8::new(STOP_NONE)),
                    identity: req.identity,
                    arrived: Instant::now(),
                };
                shared.enqueue(req.job_id, active, checked.job_json, req.deadline_s);
            }
            Ok(Admission::NotInserted) => shared.reject(
                &req,
                Reply::rejected("busy", "", format!("the queue is full ({} jobs); retry later or on another server", shared.cfg.queue_capacity)),
            ),
            Ok(Admission::Existing(job)) if job.spec_hash != checked.spec_hash => shared.conflict(&req),
            Ok(Admission::Existing(job)) if job.state.is_final() => shared.answer_from_store(&req, &job),
            Ok(Admission::Existing(job)) => {
                shared.bus.publish_status(&req.job_id, &req.client_id, job.state, 0.0, job.state.name(), "");
            }
            Err(e) => {
                tracing::error!(job = %req.job_id, error = %e, "job store");
                shared.reject(&req, Reply::rejected("internal", "", format!("job store: {e}")));
            }
        }
    });
}

fn cancel(shared: &Arc<Shared>, id: JobId, client_id: &str) {
    let mut active = shared.active.lock().unwrap();
    let Some(a) = active.get_mut(&id) else {
        tracing::debug!(job = %id, client = %client_id, "cancel of a job that is not active");
        return;
    };
    tracing::info!(job = %id, client = %client_id, state = a.state.name(), "cancel");
    let _ = a.stop.compare_exchange(STOP_NONE, STOP_CLIENT, SeqCst, SeqCst);
    a.cancel.cancel();
    if a.state == State::Queued {
        // Answer now; the worker that dequeues it later finds it gone and skips it.
        let a = active.remove(&id).unwrap();
        drop(active);
        shared.metrics.queued.fetch_sub(1, SeqCst);
        let reply = Reply {
            state: State::Cancelled,
            error_code: "cancelled".into(),
            error_message: "cancelled before it started".into(),
            error_path: String::new(),
            result_json: String::new(),
            wall_time_s: a.arrived.elapsed().as_secs_f64(),
        };
        let shared = shared.clone();
        tokio::task::spawn_blocking(move || finish(&shared, id, &a.client_id, reply, a.identity, a.arrived));
    }
}

/// Commits the reply, then publishes it: what a client hears is always in the store.
fn finish(shared: &Shared, id: JobId, client_id: &str, reply: Reply, identity: SampleIdentity, arrived: Instant) {
    if let Err(e) = shared.store.finish_blocking(id, reply.clone()) {
        tracing::error!(job = %id, error = %e, "job store: result not recorded");
    }
    shared.bus.publish_result(&id, client_id, &reply, false, identity);
    shared.bus.publish_status(&id, client_id, reply.state, 1.0, "", &reply.error_message);
    shared.metrics.finished(reply.state);
    shared.metrics.observe_latency(arrived.elapsed().as_secs_f64());
    shared.info_dirty.store(true, Relaxed);
}

/// Runs one job on the calling (blocking) thread.
fn work(shared: &Arc<Shared>, rt: &tokio::runtime::Handle, q: Queued) {
    let (cancel, stop, client_id, identity, arrived) = {
        let mut active = shared.active.lock().unwrap();
        let Some(a) = active.get_mut(&q.id) else { return }; // cancelled while queued
        a.state = State::Running;
        (a.cancel.clone(), a.stop.clone(), a.client_id.clone(), a.identity, a.arrived)
    };
    shared.metrics.queued.fetch_sub(1, SeqCst);
    shared.metrics.running.fetch_add(1, SeqCst);
    shared.store.set_state(q.id, State::Running);
    shared.bus.publish_status(&q.id, &client_id, State::Running, 0.0, "started", "");
    shared.info_dirty.store(true, Relaxed);

    let limit = if q.deadline_s > 0.0 { q.deadline_s.min(shared.cfg.max_job_seconds) } else { shared.cfg.max_job_seconds };
    let timer = {
        let (cancel, stop) = (cancel.clone(), stop.clone());
        rt.spawn(async move {
            tokio::time::sleep(Duration::from_secs_f64(limit)).await;
            if stop.compare_exchange(STOP_NONE, STOP_TIMEOUT, SeqCst, SeqCst).is_ok() {
                cancel.cancel();
            }
        })
    };
    let min_gap = Duration::from_secs_f64(1.0 / shared.cfg.progress_hz);
    let mut last = Instant::now();
    let mut progress = |fraction: f64, stage: &str| {
        if last.elapsed() >= min_gap {
            last = Instant::now();
            shared.bus.publish_status(&q.id, &client_id, State::Running, fraction.clamp(0.0, 1.0), stage, "");
        }
    };
    let result = modeshaper_engine::run_job(&q.job_json, Some(&mut progress), Some(&cancel));
    timer.abort();
    shared.metrics.running.fetch_sub(1, SeqCst);

    if stop.load(SeqCst) == STOP_SHUTDOWN {
        // Not an answer: the job stays queued in the store and runs again after the restart.
        shared.store.set_state(q.id, State::Queued);
        shared.active.lock().unwrap().remove(&q.id);
        tracing::info!(job = %q.id, "interrupted by shutdown; re-queued for the next start");
        return;
    }
    let reply = job::reply_from_engine(result, stop.load(SeqCst) == STOP_TIMEOUT, arrived.elapsed().as_secs_f64());
    shared.active.lock().unwrap().remove(&q.id);
    tracing::debug!(job = %q.id, state = reply.state.name(), seconds = reply.wall_time_s, "finished");
    finish(shared, q.id, &client_id, reply, identity, arrived);
}

async fn dispatch(shared: Arc<Shared>, mut queue: mpsc::UnboundedReceiver<Queued>) {
    let workers = Arc::new(Semaphore::new(shared.cfg.workers as usize));
    let rt = tokio::runtime::Handle::current();
    while let Some(q) = queue.recv().await {
        let permit = workers.clone().acquire_owned().await.expect("the semaphore is never closed");
        let (shared, rt) = (shared.clone(), rt.clone());
        tokio::task::spawn_blocking(move || {
            work(&shared, &rt, q);
            drop(permit);
        });
    }
}

fn recover(shared: &Arc<Shared>, recovery: Recovery) {
    let (requeued, republished) = (recovery.unfinished.len(), recovery.finished.len());
    for job in recovery.unfinished {
        let active = Active {
            spec_hash: job.spec_hash,
            client_id: job.client_id,
            state: State::Queued,
            cancel: Arc::new(CancelToken::new()),
            stop: Arc::new(AtomicU8::new(STOP_NONE)),
            identity: SampleIdentity::NONE,
            arrived: Instant::now(),
        };
        shared.enqueue(job.job_id, active, job.job_json, job.deadline_s);
    }
    let s = shared.clone();
    tokio::task::spawn_blocking(move || {
        for job in recovery.finished.iter().rev() {
            if let Some(reply) = &job.reply {
                s.bus.publish_result(&job.job_id, &job.client_id, reply, true, SampleIdentity::NONE);
                s.bus.publish_status(&job.job_id, &job.client_id, reply.state, 1.0, "", &reply.error_message);
            }
        }
    });
    tracing::info!(requeued, republished, "recovered the job store");
}

async fn publish_info_loop(shared: Arc<Shared>) {
    let mut tick = tokio::time::interval(Duration::from_millis(250));
    let mut since = 0u32;
    loop {
        tick.tick().await;
        since += 1;
        // On change (at most 4 Hz), and every 5 s regardless.
        if shared.info_dirty.swap(false, Relaxed) || since >= 20 {
            since = 0;
            shared.publish_info();
        }
    }
}

async fn shutdown_signal() {
    use tokio::signal::unix::{signal, SignalKind};
    let mut term = signal(SignalKind::terminate()).expect("SIGTERM handler");
    let mut int = signal(SignalKind::interrupt()).expect("SIGINT handler");
    tokio::select! {
        _ = term.recv() => tracing::info!("SIGTERM: draining"),
        _ = int.recv() => tracing::info!("SIGINT: draining"),
    }
}

async fn drain(shared: &Arc<Shared>) {
    shared.accepting.store(false, Relaxed);
    shared.publish_info();
    let grace = Instant::now() + Duration::from_secs_f64(shared.cfg.shutdown_grace_s);
    while shared.metrics.running.load(SeqCst) > 0 && Instant::now() < grace {
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let still = {
        let active = shared.active.lock().unwrap();
        let mut n = 0;
        for a in active.values() {
            a.stop.store(STOP_SHUTDOWN, SeqCst);
            if a.state == State::Running {
                a.cancel.cancel();
                n += 1;
            }
        }
        n
    };
    if still > 0 {
        tracing::info!(jobs = still, "grace period over: cancelling running jobs, they re-run on restart");
    }
    let hard = Instant::now() + Duration::from_secs(10);
    while shared.metrics.running.load(SeqCst) > 0 && Instant::now() < hard {
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Runs the server until SIGTERM or SIGINT.
pub async fn run(cfg: Config) -> Result<(), String> {
    let (store, recovery) = Store::open(&cfg.store, cfg.republish_limit as usize)?;
    let (inbound_tx, mut inbound) = mpsc::unbounded_channel();
    let bus = Bus::open(cfg.domain, &cfg.server_id, cfg.dds_profiles.as_ref().and_then(|p| p.to_str()), inbound_tx)
        .map_err(|e| format!("dds: {e}"))?;
    let http = match cfg.http {
        Some(addr) => Some(crate::http::bind(addr).await?),
        None => None,
    };
    let kinds = engine_kinds();
    let (queue_tx, queue_rx) = mpsc::unbounded_channel();
    let shared = Arc::new(Shared {
        kinds_csv: kinds.join(","),
        kinds: kinds.into_iter().collect(),
        cfg,
        bus,
        store,
        metrics: Metrics::default(),
        active: Mutex::new(HashMap::new()),
        queue: queue_tx,
        accepting: AtomicBool::new(true),
        info_dirty: AtomicBool::new(true),
    });
    tracing::info!(
        server_id = %shared.cfg.server_id,
        workers = shared.cfg.workers,
        queue_capacity = shared.cfg.queue_capacity,
        store = %shared.cfg.store.display(),
        http = ?shared.cfg.http,
        kinds = %shared.kinds_csv,
        "modeshaperd serving"
    );
    recover(&shared, recovery);
    shared.publish_info();
    let tasks = vec![
        tokio::spawn(dispatch(shared.clone(), queue_rx)),
        tokio::spawn(publish_info_loop(shared.clone())),
    ];
    let http_task = http.map(|l| tokio::spawn(crate::http::serve(l, shared.clone())));
    let admission = {
        let shared = shared.clone();
        tokio::spawn(async move {
            while let Some(event) = inbound.recv().await {
                match event {
                    Inbound::Request(req) => admit(&shared, req),
                    Inbound::Cancel { job_id, client_id } => cancel(&shared, job_id, &client_id),
                }
            }
        })
    };
    shutdown_signal().await;
    drain(&shared).await;
    admission.abort();
    for t in tasks {
        t.abort();
    }
    if let Some(t) = http_task {
        t.abort();
    }
    tracing::info!(completed = shared.metrics.completed(), "modeshaperd stopped");
    Ok(())
}
