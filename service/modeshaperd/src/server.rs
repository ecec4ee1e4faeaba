//! The design server: admission, the worker pool, cancellation, time limits, recovery after a
//! restart and graceful shutdown, wired to the bus and the job store.
//!
//! A request flows: `admit` on the bus's listener thread (cheap checks; a job with room goes
//! on the work queue at once) -> the store thread decides new / resubmitted / conflicting in a
//! group commit, in parallel -> one of `workers` engine threads runs the job -> the reply is
//! committed to the store (group commit again), then published: by the store thread itself
//! when the commit holds this reply alone and the publisher is idle, else by the publisher.
//!
//! Statuses: a job's queued / running state is published by the status ticker once the job
//! is `status_delay` old, so a job that ends sooner costs one result and one final status
//! sample, not four. The ticker also enforces the per-job time limits.
use std::collections::{HashMap, HashSet, VecDeque};
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering::Relaxed, Ordering::SeqCst};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use modeshaper_engine::CancelToken;

use crate::bus::{Bus, Inbound, Reply, Request, SampleIdentity, ServerInfo, State};
use crate::config::Config;
use crate::job::{self, JobId};
use crate::metrics::Metrics;
use crate::retention::{self, Retention};
use crate::store::{Admission, NewJob, Recovery, Store, StoreRetention, StoredJob};

/// Why a job's cancel token was raised.
const STOP_NONE: u8 = 0;
const STOP_CLIENT: u8 = 1;
const STOP_TIMEOUT: u8 = 2;
const STOP_SHUTDOWN: u8 = 3;
/// The store refused the admission (the id was taken): the job that started meanwhile is
/// dropped without an answer of its own; the store's answer goes out instead.
const STOP_REFUSED: u8 = 4;

/// A job admitted and not yet answered.
struct Active {
    spec_hash: String,
    client_id: String,
    state: State,
    cancel: Arc<CancelToken>,
    stop: Arc<AtomicU8>,
    identity: SampleIdentity,
    arrived: Instant,
    /// When a worker took it, and its time limit, seconds.
    started: Option<Instant>,
    limit_s: f64,
    /// The state last published as a status (`State as u8`, 0 = none yet).
    announced: Arc<AtomicU8>,
}

impl Active {
    fn new(spec_hash: String, client_id: String, identity: SampleIdentity) -> Active {
        Active {
            spec_hash,
            client_id,
            state: State::Queued,
            cancel: Arc::new(CancelToken::new()),
            stop: Arc::new(AtomicU8::new(STOP_NONE)),
            identity,
            arrived: Instant::now(),
            started: None,
            limit_s: f64::INFINITY,
            announced: Arc::new(AtomicU8::new(0)),
        }
    }
}

/// A reply committed to the store, waiting for the publisher thread.
struct Committed {
    id: JobId,
    client_id: String,
    reply: Reply,
    identity: SampleIdentity,
    arrived: Instant,
    /// Publish a final status too (a status was published before, or every state is).
    final_status: bool,
}

/// Committed replies: one publisher thread drains them (all that are there per wake-up), so
/// that engine threads never wait for commits and a group commit costs one wake-up. A commit
/// that holds a single reply, with the publisher idle, is published by the store thread
/// itself (`finish`): that saves a small job one thread hand-off.
#[derive(Default)]
struct PublishQueue {
    replies: Mutex<VecDeque<Committed>>,
    ready: Condvar,
    /// The publisher thread holds a batch.
    busy: AtomicBool,
}

/// Hands the bus's requests and cancels to the server. Until the server is ready (`open`) they
/// wait here in order; after `close` (shutdown) they are dropped, as a stopped server's are.
#[derive(Default)]
struct Inlet {
    handler: std::sync::OnceLock<Box<dyn Fn(Inbound) + Send + Sync>>,
    early: Mutex<Vec<Inbound>>,
    closed: AtomicBool,
}

impl Inlet {
    fn deliver(&self, event: Inbound) {
        if self.closed.load(SeqCst) {
            return;
        }
        if let Some(h) = self.handler.get() {
            return h(event);
        }
        let mut early = self.early.lock().unwrap();
        match self.handler.get() {
            Some(h) => {
                drop(early);
                h(event)
            }
            None => early.push(event),
        }
    }

    /// Handles what waited, then everything as it comes; the handler is installed only once
    /// nothing waits any more, so that the order of arrival is kept.
    fn open(&self, handler: Box<dyn Fn(Inbound) + Send + Sync>) {
        loop {
            let mut early = self.early.lock().unwrap();
            if early.is_empty() {
                let _ = self.handler.set(handler);
                return;
            }
            let waiting = std::mem::take(&mut *early);
            drop(early);
            for event in waiting {
                handler(event);
            }
        }
    }

    fn close(&self) {
        self.closed.store(true, SeqCst);
    }
}

/// Admitted jobs waiting for an engine thread.
#[derive(Default)]
struct WorkQueue {
    jobs: Mutex<VecDeque<Queued>>,
    ready: Condvar,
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
    work: WorkQueue,
    publish: PublishQueue,
    rt: tokio::runtime::Handle,
    accepting: AtomicBool,
    info_dirty: AtomicBool,
    /// The bus retention's writer generations; held while the writers rotate (see `retention`).
    retention: Mutex<Retention>,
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

    /// Called before a job's final status and result are written: the answer counts towards
    /// the current writer generation (bus retention, see `retention`).
    fn retain(&self, id: &JobId) {
        let mut r = self.retention.lock().unwrap();
        r.note(*id, Instant::now());
        self.metrics.bus_retained.store(r.len(), Relaxed);
    }

    /// Moves the bus retention on (see `retention`): starts the next writer generation when the
    /// current one is full or old, unregisters jobs of the oldest retired generation once the
    /// window has passed it, and deletes it `HOLD` after the last. Old jobs are released at
    /// twice the pace new answers arrive (`Retention::release_pace`),
    /// so that clients get the unregisters spread out like the answers (a burst of 20 000
    /// unregister samples stalled a client). The unregisters run outside the lock.
    fn retention_tick(&self) {
        let now = Instant::now();
        let (release, delete) = {
            let mut r = self.retention.lock().unwrap();
            if r.rotate_due(now) {
                let retired = r.current_generation();
                match self.bus.rotate_state_writers() {
                    Some(next) => {
                        r.rotated(retired, next);
                        self.metrics.bus_rotations.fetch_add(1, Relaxed);
                        tracing::debug!(retired, next, "new generation of status and result writers");
                    }
                    None => tracing::error!("cannot create the next status and result writers; the current ones stay"),
                }
            }
            let pace = r.release_pace();
            (r.release_batch(now, pace), r.delete_due(now))
        };
        if let Some((generation, jobs)) = release {
            for id in &jobs {
                if self.bus.release_job(generation, id) < 0 {
                    break; // stopped
                }
            }
        }
        let mut r = self.retention.lock().unwrap();
        if let Some(generation) = delete {
            let started = Instant::now();
            let deleted = self.bus.retire_state_writers(generation);
            if deleted >= 0 {
                r.deleted(generation);
            }
            tracing::debug!(generation, deleted, ms = started.elapsed().as_secs_f64() * 1e3, "retired status and result writers deleted");
        }
        self.metrics.bus_retained.store(r.len(), Relaxed);
        self.metrics.bus_released.store(r.deleted_answers(), Relaxed);
        self.metrics.bus_retired_generations.store(r.retired_generations() as u64, Relaxed);
    }

    /// Runs `f` on the runtime. The listener threads that run `admit` and `cancel` must not
    /// publish or touch the bus retention themselves (see `bus::Sink`).
    fn later(self: &Arc<Self>, f: impl FnOnce(&Shared) + Send + 'static) {
        let s = self.clone();
        self.rt.spawn(async move { f(&s) });
    }

    fn reject(&self, req: &Request, reply: Reply) {
        tracing::debug!(job = %req.job_id, client = %req.client_id, code = %reply.error_code, path = %reply.error_path, "rejected");
        self.metrics.rejected(&reply.error_code);
        self.retain(&req.job_id);
        if self.every_status() {
            self.bus.publish_status(&req.job_id, &req.client_id, State::Rejected, 0.0, "", &reply.error_message);
        }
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
        self.retain(&req.job_id);
        if self.every_status() {
            self.bus.publish_status(&req.job_id, &req.client_id, reply.state, 1.0, "", &reply.error_message);
        }
        self.bus.publish_result(&req.job_id, &req.client_id, reply, true, req.identity);
    }

    /// Without a status delay every state is a status (queued, running, the final one). With
    /// one, a status is published only for a job that reached the delay (the ticker announces
    /// it): a job answered sooner has its result alone, which holds its final state.
    fn every_status(&self) -> bool {
        self.cfg.status_delay_s == 0.0
    }

    /// Whether a finished job's answer carries a final status: when every state is one, or
    /// when a status of it was published (`announced`, read once nothing can announce it any more).
    fn final_status(&self, announced: &AtomicU8) -> bool {
        self.every_status() || announced.load(SeqCst) != 0
    }

    /// `active` is already in the active map (and counted as queued).
    fn enqueue(&self, id: JobId, client_id: &str, announced: &AtomicU8, job_json: String, deadline_s: f64) {
        let busy_workers = self.metrics.running.load(Relaxed) >= self.cfg.workers as u64;
        // Without a status delay, only a job that must wait hears "queued": a free worker
        // answers with "running" at once.
        if self.cfg.status_delay_s == 0.0 && busy_workers {
            announced.store(State::Queued as u8, SeqCst);
            self.bus.publish_status(&id, client_id, State::Queued, 0.0, "queued", "");
        }
        self.info_dirty.store(true, Relaxed);
        self.work.jobs.lock().unwrap().push_back(Queued { id, job_json, deadline_s });
        self.work.ready.notify_one();
    }

    /// Drops a job queued before the store refused its admission (if it is still this one).
    fn withdraw(&self, id: &JobId, token: &Arc<CancelToken>) {
        let mut active = self.active.lock().unwrap();
        let ours = active.get(id).is_some_and(|a| Arc::ptr_eq(&a.cancel, token));
        if !ours {
            return;
        }
        let a = active.remove(id).unwrap();
        a.stop.store(STOP_REFUSED, SeqCst);
        a.cancel.cancel();
        if a.state == State::Queued {
            // The worker that dequeues it finds it gone and skips it (as for a cancel).
            self.metrics.queued.fetch_sub(1, SeqCst);
        }
    }

    /// Answers a request the store did not take as a new job (runs on the runtime).
    fn answer_admission(&self, req: &Request, spec_hash: &str, outcome: Result<Admission, String>) {
        match outcome {
            Ok(Admission::Inserted) => {}
            Ok(Admission::NotInserted) => self.reject(
                req,
                Reply::rejected("busy", "", format!("the queue is full ({} jobs); retry later or on another server", self.cfg.queue_capacity)),
            ),
            Ok(Admission::Existing(job)) if job.spec_hash != spec_hash => self.conflict(req),
            Ok(Admission::Existing(job)) if job.state.is_final() => self.answer_from_store(req, &job),
            Ok(Admission::Existing(job)) => {
                // In the store, not active: its answer is being committed and follows.
                if self.every_status() {
                    self.bus.publish_status(&req.job_id, &req.client_id, job.state, 0.0, job.state.name(), "");
                }
            }
            Err(e) => {
                tracing::error!(job = %req.job_id, error = %e, "job store");
                self.reject(req, Reply::rejected("internal", "", format!("job store: {e}")));
            }
        }
    }
}

/// Cheap checks and the in-memory view first; the store settles new versus resubmitted. Runs
/// on the bus's listener thread (`bus::Sink`): whatever it publishes goes through `later`.
fn admit(shared: &Arc<Shared>, req: Request) {
    shared.metrics.received.fetch_add(1, Relaxed);
    if !shared.accepting.load(Relaxed) {
        let reply = Reply::rejected("busy", "", "the server is shutting down; retry on another server".into());
        return shared.later(move |s| s.reject(&req, reply));
    }
    let checked = match job::check(&req, &shared.cfg.server_id, shared.cfg.max_request_bytes as usize, &shared.kinds) {
        Ok(c) => c,
        Err(reply) => return shared.later(move |s| s.reject(&req, reply)),
    };
    let room;
    let cancel_token;
    {
        let mut active = shared.active.lock().unwrap();
        if let Some(a) = active.get(&req.job_id) {
            let (same, state, client) = (a.spec_hash == checked.spec_hash, a.state, a.client_id.clone());
            drop(active);
            if same {
                // With a status delay the ticker's announcement (TRANSIENT_LOCAL) stands, or,
                // for a job younger than the delay, its result soon does.
                if shared.every_status() {
                    shared.later(move |s| {
                        s.bus.publish_status(&req.job_id, &client, state, 0.0, state.name(), "");
                    });
                }
            } else {
                shared.later(move |s| s.conflict(&req));
            }
            return;
        }
        room = shared.metrics.queued.load(SeqCst) < shared.cfg.queue_capacity as u64;
        // With room, the job is queued at once, while the store decides (in parallel) whether
        // the id is new: a reply is recorded and published only for a job the store admitted,
        // after the commit that holds both the admission and the reply (store.rs, `open`).
        let a = Active::new(checked.spec_hash.clone(), req.client_id.clone(), req.identity);
        cancel_token = a.cancel.clone();
        if room {
            active.insert(req.job_id, a);
            shared.metrics.queued.fetch_add(1, SeqCst);
        }
    }
    let new_job = NewJob {
        job_id: req.job_id,
        spec_hash: checked.spec_hash.clone(),
        client_id: req.client_id.clone(),
        kind: checked.kind,
        job_json: if room { checked.job_json.clone() } else { String::new() },
        deadline_s: req.deadline_s,
    };
    let (id, deadline_s, client_id) = (req.job_id, req.deadline_s, req.client_id.clone());
    let s = shared.clone();
    let spec_hash = checked.spec_hash;
    // Runs on the store thread after the commit: quick unless refused (then answered on the
    // runtime).
    shared.store.admit_then(
        new_job,
        room,
        Box::new(move |outcome| {
            if matches!(outcome, Ok(Admission::Inserted)) {
                return;
            }
            if room {
                s.withdraw(&id, &cancel_token);
            }
            let s2 = s.clone();
            s.rt.spawn(async move { s2.answer_admission(&req, &spec_hash, outcome) });
        }),
    );
    // Sent to the store first: its Admit precedes this job's Finish.
    if room {
        let announced = shared.active.lock().unwrap().get(&id).map(|a| a.announced.clone());
        if let Some(announced) = announced {
            shared.enqueue(id, &client_id, &announced, checked.job_json, deadline_s);
        }
    }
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
        let final_status = shared.final_status(&a.announced);
        finish(&shared, id, &a.client_id, reply, a.identity, a.arrived, final_status);
    }
}

/// Commits the reply, then publishes it: what a client hears is always in the store.
/// `final_status`: publish the final status beside the result (see `Shared::every_status`).
fn finish(
    shared: &Arc<Shared>,
    id: JobId,
    client_id: &str,
    reply: Reply,
    identity: SampleIdentity,
    arrived: Instant,
    final_status: bool,
) {
    let s = shared.clone();
    let client_id = client_id.to_string();
    shared.store.finish_then(
        id,
        reply.clone(),
        Box::new(move |recorded| {
            match recorded {
                Ok(true) => {}
                Ok(false) => {
                    // Its admission was refused meanwhile (the id was taken): the store's
                    // answer went out instead.
                    tracing::debug!(job = %id, "not admitted; reply dropped");
                    return;
                }
                Err(e) => tracing::error!(job = %id, error = %e, "job store: result not recorded"),
            }
            let c = Committed { id, client_id, reply, identity, arrived, final_status };
            let mut queue = s.publish.replies.lock().unwrap();
            if crate::store::lone_reply() && queue.is_empty() && !s.publish.busy.load(SeqCst) {
                drop(queue);
                publish_committed(&s, c);
                return;
            }
            queue.push_back(c);
            drop(queue);
            s.publish.ready.notify_one();
        }),
    );
}

/// Publishes one committed reply: its result, and its final status when one is due.
fn publish_committed(shared: &Shared, c: Committed) {
    shared.retain(&c.id);
    shared.bus.publish_result(&c.id, &c.client_id, &c.reply, false, c.identity);
    if c.final_status {
        shared.bus.publish_status(&c.id, &c.client_id, c.reply.state, 1.0, "", &c.reply.error_message);
    }
    shared.metrics.finished(c.reply.state);
    shared.metrics.observe_latency(c.arrived.elapsed().as_secs_f64());
    shared.info_dirty.store(true, Relaxed);
}

fn publisher_loop(shared: Arc<Shared>) {
    loop {
        let batch: Vec<Committed> = take_spinning(&shared.publish.replies, &shared.publish.ready, shared.cfg.idle_spin, |q| {
            if q.is_empty() {
                None
            } else {
                shared.publish.busy.store(true, SeqCst);
                Some(q.drain(..).collect())
            }
        });
        for c in batch {
            publish_committed(&shared, c);
        }
        shared.publish.busy.store(false, SeqCst);
    }
}

/// Runs one job on the calling (engine worker) thread.
fn work(shared: &Arc<Shared>, q: Queued) {
    let limit = if q.deadline_s > 0.0 { q.deadline_s.min(shared.cfg.max_job_seconds) } else { shared.cfg.max_job_seconds };
    let (cancel, stop, client_id, identity, arrived, announced) = {
        let mut active = shared.active.lock().unwrap();
        let Some(a) = active.get_mut(&q.id) else { return }; // cancelled while queued
        if a.stop.load(SeqCst) == STOP_SHUTDOWN {
            return; // stays queued in the store and runs after the restart
        }
        a.state = State::Running;
        a.started = Some(Instant::now());
        a.limit_s = limit;
        (a.cancel.clone(), a.stop.clone(), a.client_id.clone(), a.identity, a.arrived, a.announced.clone())
    };
    shared.metrics.queued.fetch_sub(1, SeqCst);
    shared.metrics.running.fetch_add(1, SeqCst);
    if shared.cfg.status_delay_s == 0.0 {
        shared.store.set_state(q.id, State::Running);
        announced.store(State::Running as u8, SeqCst);
        shared.bus.publish_status(&q.id, &client_id, State::Running, 0.0, "started", "");
    }
    shared.info_dirty.store(true, Relaxed);

    let min_gap = Duration::from_secs_f64(1.0 / shared.cfg.progress_hz);
    let mut last = Instant::now();
    let mut progress = |fraction: f64, stage: &str| {
        // Progress only after "running" was announced (the ticker does that at status_delay).
        if last.elapsed() >= min_gap && announced.load(Relaxed) == State::Running as u8 {
            last = Instant::now();
            shared.bus.publish_status(&q.id, &client_id, State::Running, fraction.clamp(0.0, 1.0), stage, "");
        }
    };
    let result = modeshaper_engine::run_job(&q.job_json, Some(&mut progress), Some(&cancel));
    shared.metrics.running.fetch_sub(1, SeqCst);

    if stop.load(SeqCst) == STOP_REFUSED {
        return; // withdrawn: the store's answer was published instead
    }
    if stop.load(SeqCst) == STOP_SHUTDOWN {
        // Not an answer: the job stays queued in the store and runs again after the restart.
        shared.store.set_state(q.id, State::Queued);
        shared.active.lock().unwrap().remove(&q.id);
        tracing::info!(job = %q.id, "interrupted by shutdown; re-queued for the next start");
        return;
    }
    let reply = job::reply_from_engine(result, stop.load(SeqCst) == STOP_TIMEOUT, arrived.elapsed().as_secs_f64());
    // Removed before the final status is published: the ticker (which publishes under the
    // same lock) can no longer announce an earlier state after it.
    {
        let mut active = shared.active.lock().unwrap();
        if active.get(&q.id).is_some_and(|a| Arc::ptr_eq(&a.cancel, &cancel)) {
            active.remove(&q.id);
        }
    }
    tracing::debug!(job = %q.id, state = reply.state.name(), seconds = reply.wall_time_s, "finished");
    // Read after the removal: the ticker can no longer announce it.
    let final_status = shared.final_status(&announced);
    finish(shared, q.id, &client_id, reply, identity, arrived, final_status);
}

/// What `take` finds in `queue`, waiting on `ready` for it; an empty queue is first checked
/// again for `spin` (`spin::spin_for`).
fn take_spinning<T, R>(queue: &Mutex<VecDeque<T>>, ready: &Condvar, spin: Duration, mut take: impl FnMut(&mut VecDeque<T>) -> Option<R>) -> R {
    if let Some(r) = crate::spin::spin_for(spin, || queue.try_lock().ok().and_then(|mut q| take(&mut q))) {
        return r;
    }
    let mut q = queue.lock().unwrap();
    loop {
        if let Some(r) = take(&mut q) {
            return r;
        }
        q = ready.wait(q).unwrap();
    }
}

fn worker_loop(shared: Arc<Shared>) {
    loop {
        let q = take_spinning(&shared.work.jobs, &shared.work.ready, shared.cfg.idle_spin, |q| q.pop_front());
        work(&shared, q);
    }
}

/// Announces the queued / running state of jobs older than status_delay (each state once) and
/// cancels jobs past their time limit. Publishes while holding the active map's lock, so that
/// nothing it says can follow a job's final status (the worker removes the job first).
async fn status_ticker(shared: Arc<Shared>) {
    let delay = shared.cfg.status_delay_s;
    let period = if delay > 0.0 { (delay / 2.0).clamp(0.001, 0.05) } else { 0.05 };
    let mut tick = tokio::time::interval(Duration::from_secs_f64(period));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let delay = Duration::from_secs_f64(delay);
    loop {
        tick.tick().await;
        shared.retention_tick();
        let active = shared.active.lock().unwrap();
        if active.is_empty() {
            continue;
        }
        let now = Instant::now();
        for (id, a) in active.iter() {
            if let Some(t0) = a.started {
                if now.duration_since(t0).as_secs_f64() >= a.limit_s
                    && a.stop.compare_exchange(STOP_NONE, STOP_TIMEOUT, SeqCst, SeqCst).is_ok()
                {
                    a.cancel.cancel();
                }
            }
            if delay.is_zero() || now.duration_since(a.arrived) < delay {
                continue;
            }
            let (want, prev) = (a.state as u8, a.announced.load(SeqCst));
            if prev != want && a.announced.compare_exchange(prev, want, SeqCst, SeqCst).is_ok() {
                let stage = if a.state == State::Running { "started" } else { "queued" };
                shared.bus.publish_status(id, &a.client_id, a.state, 0.0, stage, "");
                if a.state == State::Running {
                    shared.store.set_state(*id, State::Running);
                }
            }
        }
    }
}

fn recover(shared: &Arc<Shared>, recovery: Recovery) {
    let (requeued, republished) = (recovery.unfinished.len(), recovery.finished.len());
    for job in recovery.unfinished {
        let active = Active::new(job.spec_hash, job.client_id.clone(), SampleIdentity::NONE);
        let announced = active.announced.clone();
        shared.active.lock().unwrap().insert(job.job_id, active);
        shared.metrics.queued.fetch_add(1, SeqCst);
        shared.enqueue(job.job_id, &job.client_id, &announced, job.job_json, job.deadline_s);
    }
    let s = shared.clone();
    tokio::task::spawn_blocking(move || {
        for job in recovery.finished.iter().rev() {
            if let Some(reply) = &job.reply {
                s.retain(&job.job_id);
                s.bus.publish_result(&job.job_id, &job.client_id, reply, true, SampleIdentity::NONE);
                if s.every_status() {
                    s.bus.publish_status(&job.job_id, &job.client_id, reply.state, 1.0, "", &reply.error_message);
                }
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

/// Leaves at once, without running destructors (the store is flushed by then).
pub fn hard_exit(code: i32) -> ! {
    extern "C" {
        fn _exit(code: i32) -> !;
    }
    unsafe { _exit(code) }
}

/// Runs the server until SIGTERM or SIGINT.
pub async fn run(cfg: Config) -> Result<(), String> {
    let store_pruned = Arc::new(std::sync::atomic::AtomicU64::new(0));
    let store_retention = StoreRetention { jobs: cfg.store_retention_jobs, seconds: cfg.store_retention_s };
    let (store, recovery) =
        Store::open(&cfg.store, cfg.republish_limit as usize, cfg.store_full_sync, cfg.idle_spin, store_retention, store_pruned.clone())?;
    let inlet = Arc::new(Inlet::default());
    let sink = {
        let inlet = inlet.clone();
        Box::new(move |event| inlet.deliver(event))
    };
    let bus = Bus::open(cfg.domain, &cfg.server_id, cfg.dds_profiles.as_ref().and_then(|p| p.to_str()), sink)
        .map_err(|e| format!("dds: {e}"))?;
    let http = match cfg.http {
        Some(addr) => Some(crate::http::bind(addr).await?),
        None => None,
    };
    let kinds = engine_kinds();
    let window = cfg.bus_retention_jobs as usize;
    let retention = Retention::new(window, retention::generation_size(window), Duration::from_secs_f64(cfg.bus_retention_s), retention::HOLD);
    let shared = Arc::new(Shared {
        kinds_csv: kinds.join(","),
        kinds: kinds.into_iter().collect(),
        cfg,
        bus,
        store,
        metrics: Metrics::with_store_pruned(store_pruned),
        active: Mutex::new(HashMap::new()),
        work: WorkQueue::default(),
        publish: PublishQueue::default(),
        rt: tokio::runtime::Handle::current(),
        accepting: AtomicBool::new(true),
        info_dirty: AtomicBool::new(true),
        retention: Mutex::new(retention),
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
    for i in 0..shared.cfg.workers {
        let s = shared.clone();
        std::thread::Builder::new()
            .name(format!("engine-{i}"))
            .spawn(move || worker_loop(s))
            .map_err(|e| format!("worker thread: {e}"))?;
    }
    {
        let s = shared.clone();
        std::thread::Builder::new()
            .name("publisher".into())
            .spawn(move || publisher_loop(s))
            .map_err(|e| format!("publisher thread: {e}"))?;
    }
    recover(&shared, recovery);
    shared.publish_info();
    let tasks = vec![tokio::spawn(status_ticker(shared.clone())), tokio::spawn(publish_info_loop(shared.clone()))];
    let http_task = http.map(|l| tokio::spawn(crate::http::serve(l, shared.clone())));
    {
        // From here on requests and cancels are handled on the listener threads as they
        // arrive (those that came during the start first, in order). Weak: the bus (in
        // Shared) holds the inlet, which must not hold Shared in turn.
        let shared = Arc::downgrade(&shared);
        inlet.open(Box::new(move |event| {
            let Some(shared) = shared.upgrade() else { return };
            match event {
                Inbound::Request(req) => admit(&shared, req),
                Inbound::Cancel { job_id, client_id } => cancel(&shared, job_id, &client_id),
            }
        }));
    }
    shutdown_signal().await;
    drain(&shared).await;
    inlet.close();
    for t in tasks {
        t.abort();
    }
    if let Some(t) = http_task {
        t.abort();
    }
    // Bounded teardown: everything a client was told is committed first; then the DDS
    // entities go, and if Fast DDS does not let go within a few seconds (seen after long runs:
    // an event thread busy in the writers' histories) the process leaves anyway.
    if !shared.store.flush_blocking(Duration::from_secs(10)) {
        tracing::error!("job store did not flush within 10 s");
    }
    // Committed replies still being published (bounded).
    let publish_end = Instant::now() + Duration::from_secs(2);
    while !shared.publish.replies.lock().unwrap().is_empty() && Instant::now() < publish_end {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    {
        let shared = shared.clone();
        std::thread::spawn(move || {
            shared.bus.stop();
            let _ = done_tx.send(());
        });
    }
    let dds_closed = done_rx.recv_timeout(Duration::from_secs(5)).is_ok();
    tracing::info!(completed = shared.metrics.completed(), dds_closed, "modeshaperd stopped");
    if !dds_closed {
        tracing::warn!("DDS teardown did not finish within 5 s; exiting without it (the job store is flushed)");
        hard_exit(0);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cancel_of(n: u8) -> Inbound {
        Inbound::Cancel { job_id: JobId([n; 16]), client_id: format!("c{n}") }
    }

    fn number(event: &Inbound) -> u8 {
        match event {
            Inbound::Cancel { job_id, .. } => job_id.0[0],
            Inbound::Request(r) => r.job_id.0[0],
        }
    }

    /// Events before `open` wait and are handled first, in order, also when more arrive from
    /// another thread while they are handled; after `close` nothing is handled.
    #[test]
    fn the_inlet_keeps_the_order_of_arrival_across_open_and_drops_after_close() {
        let inlet = Arc::new(Inlet::default());
        let seen = Arc::new(Mutex::new(Vec::new()));
        for n in 0..3 {
            inlet.deliver(cancel_of(n));
        }
        let feeder = {
            let inlet = inlet.clone();
            std::thread::spawn(move || {
                for n in 3..200 {
                    inlet.deliver(cancel_of(n));
                }
            })
        };
        {
            let seen = seen.clone();
            inlet.open(Box::new(move |e| {
                std::thread::sleep(Duration::from_micros(20));
                seen.lock().unwrap().push(number(&e));
            }));
        }
        feeder.join().unwrap();
        inlet.deliver(cancel_of(200));
        inlet.close();
        inlet.deliver(cancel_of(201));
        assert_eq!(*seen.lock().unwrap(), (0..=200).collect::<Vec<u8>>());
    }

    #[test]
    fn a_spinning_take_gets_what_arrives_while_it_spins_and_after_it_sleeps() {
        let queue = Arc::new((Mutex::new(VecDeque::new()), Condvar::new()));
        for (spin_us, delay_ms) in [(0u64, 0u64), (0, 20), (50_000, 5), (50, 30)] {
            let q = queue.clone();
            let producer = std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(delay_ms));
                q.0.lock().unwrap().push_back(delay_ms);
                q.1.notify_one();
            });
            let got = take_spinning(&queue.0, &queue.1, Duration::from_micros(spin_us), |v| v.pop_front());
            assert_eq!(got, delay_ms, "spin {spin_us} us, item after {delay_ms} ms");
            producer.join().unwrap();
        }
        // A take that finds nothing takes nothing.
        queue.0.lock().unwrap().push_back(7);
        assert_eq!(take_spinning(&queue.0, &queue.1, Duration::from_micros(10), |v| v.pop_front()), 7);
        assert!(queue.0.lock().unwrap().is_empty());
    }
}
