//! The job store: SQLite (WAL), one row per job id with its spec hash, state and result.
//!
//! One thread owns the connection. Operations queue up and are applied in batches, one
//! transaction per batch, so that thousands of small jobs a second cost a few commits, not
//! thousands. A reply is sent only after its batch committed: whatever a client was told
//! survives a kill -9 of the server (WAL with synchronous=NORMAL loses nothing when the
//! process dies; only an operating-system crash can cost the last commits, see docs/service.md;
//! `store_synchronous = "full"` adds an fsync per commit and survives power loss too).
//!
//! Checkpoints (copying the WAL back into the database, with an fsync) run on a thread of their
//! own with a second connection, so that they never stall the commits replies wait for.
use std::collections::HashSet;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::sync::{mpsc, Arc};
use std::thread;

use rusqlite::{params, Connection, OptionalExtension};
use tokio::sync::oneshot;

use crate::bus::{Reply, State};
use crate::job::JobId;

/// A rowid table: rows are appended in arrival order, and the random 16-byte job ids live only
/// in the primary key's small index. (Stores before this were `WITHOUT ROWID`, keyed by the id
/// itself: every job's row went to a random leaf page, and a row with its result (≈ 2 KB) was
/// more than such a leaf keeps locally (≈ 1 KB), so each job also took an overflow page — 4.7
/// KB of file and ≈ 3 random pages written per job; `migrate` converts them.) The index holds
/// only the open jobs recovery reads; finished rows leave it.
const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS jobs (
  job_id        BLOB NOT NULL PRIMARY KEY,
  spec_hash     TEXT NOT NULL,
  client_id     TEXT NOT NULL,
  kind          TEXT NOT NULL,
  state         TEXT NOT NULL,
  job_json      TEXT NOT NULL,
  deadline_s    REAL NOT NULL,
  submitted_at  REAL NOT NULL,
  finished_at   REAL,
  error_code    TEXT,
  error_message TEXT,
  error_path    TEXT,
  result_json   TEXT,
  wall_time_s   REAL
);
CREATE INDEX IF NOT EXISTS jobs_open ON jobs(submitted_at) WHERE state IN ('queued', 'running');
";

const COLUMNS: &str = "job_id, spec_hash, client_id, kind, state, job_json, deadline_s, submitted_at, finished_at, \
                       error_code, error_message, error_path, result_json, wall_time_s";

/// Converts a store of an earlier server (`jobs` WITHOUT ROWID, index `jobs_by_state`) to the
/// current schema in one transaction, rows in submission order; returns the rows moved (None:
/// nothing to do). Servers before this one open the converted store too: same table, columns
/// and key.
fn migrate(conn: &Connection) -> rusqlite::Result<Option<usize>> {
    let sql: Option<String> =
        conn.query_row("SELECT sql FROM sqlite_master WHERE type = 'table' AND name = 'jobs'", [], |r| r.get(0)).optional()?;
    let tx = conn.unchecked_transaction()?;
    tx.execute_batch("DROP INDEX IF EXISTS jobs_by_state;")?;
    let mut moved = None;
    if sql.is_some_and(|s| s.to_ascii_uppercase().contains("WITHOUT ROWID")) {
        tx.execute_batch("ALTER TABLE jobs RENAME TO jobs_without_rowid;")?;
        tx.execute_batch(SCHEMA)?;
        moved = Some(tx.execute(&format!("INSERT INTO jobs ({COLUMNS}) SELECT {COLUMNS} FROM jobs_without_rowid ORDER BY submitted_at"), [])?);
        tx.execute_batch("DROP TABLE jobs_without_rowid;")?;
    }
    tx.execute_batch(SCHEMA)?;
    tx.commit()?;
    Ok(moved)
}

/// Most operations a batch applies in one transaction.
const MAX_BATCH: usize = 512;

/// Which finished jobs the store keeps (`store_retention_jobs`, `store_retention_s`): a finished
/// job is deleted once more than `jobs` jobs were admitted after it, or once it finished more
/// than `seconds` ago; 0 turns a limit off (both 0: every job is kept). Open (queued or running)
/// jobs are never deleted. A deleted job's id is new again: resubmitted, it runs again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StoreRetention {
    pub jobs: u64,
    pub seconds: f64,
}

impl StoreRetention {
    pub const KEEP_ALL: StoreRetention = StoreRetention { jobs: 0, seconds: 0.0 };
    fn active(&self) -> bool {
        self.jobs > 0 || self.seconds > 0.0
    }
}

/// Shortest time between two prunes; a prune looks at most this many of the oldest rows plus
/// twice the admissions since the last one (so it keeps up with any admission rate while one
/// prune stays a short transaction: the writer thread runs it between two batches).
const PRUNE_INTERVAL: std::time::Duration = std::time::Duration::from_millis(20);
const PRUNE_MIN_SCAN: i64 = 64;
const PRUNE_MAX_SCAN: i64 = 4_096;

/// One prune: among the `scan` oldest rows (rowid order = admission order), deletes the
/// finished ones that `retention` no longer keeps at time `now_s`. Returns the rows deleted.
fn prune(conn: &Connection, retention: StoreRetention, now_s: f64, scan: i64) -> rusqlite::Result<usize> {
    if !retention.active() {
        return Ok(0);
    }
    // Two queries: SQLite answers a lone MIN or MAX of the rowid from the b-tree's ends, both in
    // one query by a scan.
    let end = |sql: &str| conn.prepare_cached(sql)?.query_row([], |r| r.get::<_, i64>(0));
    let oldest = end("SELECT COALESCE(MIN(rowid), 0) FROM jobs")?;
    let newest = end("SELECT COALESCE(MAX(rowid), 0) FROM jobs")?;
    // rowid <= keep_below: more than `jobs` rows were appended after it (-1: no count limit).
    let keep_below = if retention.jobs > 0 { newest - retention.jobs as i64 } else { -1 };
    let finished_before = if retention.seconds > 0.0 { now_s - retention.seconds } else { f64::NEG_INFINITY };
    if retention.seconds <= 0.0 && keep_below < oldest {
        return Ok(0); // the count limit is not reached yet: no transaction at all
    }
    let tx = rusqlite::Transaction::new_unchecked(conn, rusqlite::TransactionBehavior::Immediate)?;
    let n = tx
        .prepare_cached(
            "DELETE FROM jobs WHERE rowid IN (SELECT rowid FROM (SELECT rowid, state, finished_at FROM jobs ORDER BY rowid LIMIT ?1) \
             WHERE state NOT IN ('queued', 'running') AND (rowid <= ?2 OR finished_at < ?3))",
        )?
        .execute(params![scan, keep_below, finished_before])?;
    tx.commit()?;
    Ok(n)
}

/// A job as the store keeps it.
#[derive(Clone, Debug)]
pub struct StoredJob {
    pub job_id: JobId,
    pub spec_hash: String,
    pub client_id: String,
    pub kind: String,
    pub state: State,
    pub job_json: String,
    pub deadline_s: f64,
    pub reply: Option<Reply>,
}

pub struct NewJob {
    pub job_id: JobId,
    pub spec_hash: String,
    pub client_id: String,
    pub kind: String,
    pub job_json: String,
    pub deadline_s: f64,
}

pub enum Admission {
    /// A new row, state queued.
    Inserted,
    /// Nothing was written: the id was free but `insert` was false (the queue was full).
    NotInserted,
    /// The id is taken; the caller compares hashes.
    Existing(StoredJob),
}

/// What a restarted server picks up.
pub struct Recovery {
    /// Queued or running when the last server stopped, oldest first: run them again.
    pub unfinished: Vec<StoredJob>,
    /// The most recent finished jobs: publish their results again.
    pub finished: Vec<StoredJob>,
}

/// Called on the store thread once the admission's transaction committed (or failed).
pub type AdmitDone = Box<dyn FnOnce(Result<Admission, String>) + Send>;
/// Called on the store thread once the reply's transaction committed: Ok(true) recorded,
/// Ok(false) not an open job (nothing written).
pub type FinishDone = Box<dyn FnOnce(Result<bool, String>) + Send>;

thread_local! {
    /// Set on the store thread while it runs the answers of a transaction that recorded
    /// exactly one reply (`lone_reply`).
    static LONE_REPLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// True inside a `FinishDone` whose transaction recorded no other reply: the store has nothing
/// else of that commit to hand on, so a caller may do a short follow-up (one publish) itself
/// instead of waking another thread for it.
pub fn lone_reply() -> bool {
    LONE_REPLY.with(|c| c.get())
}

enum Op {
    Admit { job: NewJob, insert: bool, done: AdmitDone },
    Barrier { done: oneshot::Sender<()> },
    SetState { id: JobId, state: State },
    Finish { id: JobId, reply: Reply, done: FinishDone },
    Get { id: JobId, done: oneshot::Sender<Result<Option<StoredJob>, String>> },
}

#[derive(Clone)]
pub struct Store {
    ops: mpsc::Sender<Op>,
}

fn now() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0)
}

fn row_to_job(row: &rusqlite::Row) -> rusqlite::Result<StoredJob> {
    let id: Vec<u8> = row.get(0)?;
    let mut job_id = [0u8; 16];
    if id.len() == 16 {
        job_id.copy_from_slice(&id);
    }
    let state_name: String = row.get(4)?;
    let state = State::from_name(&state_name).unwrap_or(State::Queued);
    let reply = if state.is_final() {
        Some(Reply {
            state,
            error_code: row.get::<_, Option<String>>(8)?.unwrap_or_default(),
            error_message: row.get::<_, Option<String>>(9)?.unwrap_or_default(),
            error_path: row.get::<_, Option<String>>(10)?.unwrap_or_default(),
            result_json: row.get::<_, Option<String>>(11)?.unwrap_or_default(),
            wall_time_s: row.get::<_, Option<f64>>(12)?.unwrap_or(0.0),
        })
    } else {
        None
    };
    Ok(StoredJob {
        job_id: JobId(job_id),
        spec_hash: row.get(1)?,
        client_id: row.get(2)?,
        kind: row.get(3)?,
        state,
        job_json: row.get(5)?,
        deadline_s: row.get(6)?,
        reply,
    })
}

const SELECT: &str = "SELECT job_id, spec_hash, client_id, kind, state, job_json, deadline_s, submitted_at, \
                      error_code, error_message, error_path, result_json, wall_time_s FROM jobs";

fn get(conn: &Connection, id: &JobId) -> rusqlite::Result<Option<StoredJob>> {
    conn.prepare_cached(&format!("{SELECT} WHERE job_id = ?1"))?.query_row(params![&id.0[..]], row_to_job).optional()
}

fn apply(conn: &Connection, op: &Op) -> rusqlite::Result<()> {
    match op {
        Op::Admit { .. } | Op::Get { .. } | Op::Barrier { .. } => Ok(()), // answered in answer(), inside the same transaction
        Op::SetState { id, state } => {
            conn.prepare_cached("UPDATE jobs SET state = ?2 WHERE job_id = ?1 AND state IN ('queued', 'running')")?
                .execute(params![&id.0[..], state.name()])?;
            Ok(())
        }
        Op::Finish { .. } => Ok(()), // record() below, if the job is open
    }
}

fn record(conn: &Connection, id: &JobId, reply: &Reply) -> rusqlite::Result<()> {
    conn.prepare_cached(
        "UPDATE jobs SET state = ?2, finished_at = ?3, error_code = ?4, error_message = ?5, error_path = ?6, \
         result_json = ?7, wall_time_s = ?8 WHERE job_id = ?1",
    )?
    .execute(params![
        &id.0[..],
        reply.state.name(),
        now(),
        reply.error_code,
        reply.error_message,
        reply.error_path,
        reply.result_json,
        reply.wall_time_s
    ])?;
    Ok(())
}

fn admit(conn: &Connection, job: &NewJob, insert: bool) -> rusqlite::Result<Admission> {
    if let Some(existing) = get(conn, &job.job_id)? {
        return Ok(Admission::Existing(existing));
    }
    if !insert {
        return Ok(Admission::NotInserted);
    }
    conn.prepare_cached(
        "INSERT INTO jobs (job_id, spec_hash, client_id, kind, state, job_json, deadline_s, submitted_at) \
         VALUES (?1, ?2, ?3, ?4, 'queued', ?5, ?6, ?7)",
    )?
    .execute(params![&job.job_id.0[..], job.spec_hash, job.client_id, job.kind, job.job_json, job.deadline_s, now()])?;
    Ok(Admission::Inserted)
}

/// The next operation; an empty channel is checked again for `spin` before the thread sleeps
/// (`spin::spin_for`), then waited for, at most `wake` when given (Timeout). Disconnected once
/// every sender is gone.
fn next_op(ops: &mpsc::Receiver<Op>, spin: std::time::Duration, wake: Option<std::time::Duration>) -> Result<Op, mpsc::RecvTimeoutError> {
    if let Some(op) = crate::spin::spin_for(spin, || ops.try_recv().ok()) {
        return Ok(op);
    }
    match wake {
        Some(d) => ops.recv_timeout(d),
        None => ops.recv().map_err(|_| mpsc::RecvTimeoutError::Disconnected),
    }
}

/// `open`: the jobs admitted (or recovered) and not answered yet; only these take a reply, so
/// a job that ran before its admission was decided (see server.rs) can never overwrite the
/// stored answer of an earlier job with the same id.
fn run(conn: Connection, ops: mpsc::Receiver<Op>, mut open: HashSet<JobId>, spin: std::time::Duration, retention: StoreRetention,
       pruned: Arc<AtomicU64>) {
    let mut last_prune = std::time::Instant::now() - PRUNE_INTERVAL;
    let mut admitted_since_prune: i64 = 0;
    loop {
        // Prune between batches, after the last batch's answers left (never in a reply's path).
        if retention.active() && last_prune.elapsed() >= PRUNE_INTERVAL {
            let scan = (PRUNE_MIN_SCAN + 2 * admitted_since_prune).min(PRUNE_MAX_SCAN);
            let started = std::time::Instant::now();
            match prune(&conn, retention, now(), scan) {
                Ok(n) => {
                    pruned.fetch_add(n as u64, Relaxed);
                    if n > 0 {
                        tracing::debug!(rows = n, scan, ms = started.elapsed().as_secs_f64() * 1e3, "job store pruned");
                    }
                }
                Err(e) => tracing::warn!(error = %e, "job store prune"),
            }
            last_prune = std::time::Instant::now();
            admitted_since_prune = 0;
        }
        // With a retention, wake for the next prune even when no operation comes.
        let first = match next_op(&ops, spin, retention.active().then_some(PRUNE_INTERVAL)) {
            Ok(op) => op,
            Err(mpsc::RecvTimeoutError::Timeout) => continue,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        };
        let mut batch = vec![first];
        while batch.len() < MAX_BATCH {
            match ops.try_recv() {
                Ok(op) => batch.push(op),
                Err(_) => break,
            }
        }
        let lone = batch.iter().filter(|op| matches!(op, Op::Finish { .. })).count() == 1;
        // Admissions are answered inside the transaction (they read what earlier operations of
        // the batch wrote), but the answers leave only after the commit.
        let mut answers: Vec<Box<dyn FnOnce(Result<(), String>)>> = Vec::new();
        let outcome = (|| -> rusqlite::Result<()> {
            // IMMEDIATE: the write lock is taken at the start, where the busy handler waits out
            // a restarting checkpoint (`checkpoint`). A deferred transaction read first and then
            // failed at once (SQLITE_BUSY, no wait) to upgrade after the WAL had been restarted.
            let tx = rusqlite::Transaction::new_unchecked(&conn, rusqlite::TransactionBehavior::Immediate)?;
            for op in batch {
                apply(&tx, &op)?;
                match op {
                    Op::Admit { job, insert, done } => {
                        let a = admit(&tx, &job, insert).map_err(|e| e.to_string());
                        if matches!(a, Ok(Admission::Inserted)) {
                            open.insert(job.job_id);
                            admitted_since_prune += 1;
                        }
                        answers.push(Box::new(move |c: Result<(), String>| done(c.and(a))));
                    }
                    Op::Barrier { done } => answers.push(Box::new(move |_| {
                        let _ = done.send(());
                    })),
                    Op::Get { id, done } => {
                        let g = get(&tx, &id).map_err(|e| e.to_string());
                        answers.push(Box::new(move |c: Result<(), String>| {
                            let _ = done.send(c.and(g));
                        }));
                    }
                    Op::Finish { id, reply, done } => {
                        let recorded = open.remove(&id);
                        if recorded {
                            record(&tx, &id, &reply)?;
                        }
                        answers.push(Box::new(move |c: Result<(), String>| done(c.map(|()| recorded))));
                    }
                    Op::SetState { .. } => {}
                }
            }
            tx.commit()
        })();
        let committed = outcome.map_err(|e| format!("job store: {e}"));
        if let Err(e) = &committed {
            tracing::error!(error = %e, "job store transaction failed");
        }
        LONE_REPLY.with(|c| c.set(lone));
        for answer in answers {
            answer(committed.clone());
        }
        LONE_REPLY.with(|c| c.set(false));
    }
}

/// WAL frames (pages) from which on a checkpoint also restarts the WAL: 32 768 frames of the
/// default 4 KiB pages, 128 MiB (the file is reused; `journal_size_limit` caps it at 256 MiB).
const WAL_RESTART_FRAMES: i64 = 32_768;

/// Copies committed WAL frames back into the database a few times a second (PASSIVE: never
/// blocks the writer), and restarts the WAL when it is long (`checkpoint`).
fn checkpoint_loop(conn: Connection) {
    loop {
        thread::sleep(std::time::Duration::from_millis(200));
        if let Err(e) = checkpoint(&conn, WAL_RESTART_FRAMES) {
            tracing::warn!(error = %e, "job store checkpoint");
        }
    }
}

/// One checkpoint; returns the WAL's frames before it. The WAL only starts again from its
/// beginning when a writer finds every frame of it copied, which a PASSIVE checkpoint never
/// achieves while the writer commits without pause: under sustained load the WAL grew without
/// bound (5.6 GB in 100 s at 4 700 jobs/s), and with it the cost of every page lookup in it
/// (the server's CPU per job rose by half within a minute). From `restart_frames` frames on, a
/// second PASSIVE checkpoint copies what was committed during the first, and a RESTART one
/// waits for the writer's transaction, copies the few frames since and restarts the WAL. It
/// holds the writer only for that: on this machine at full load, every ~2 s, 16 ms median (one
/// transaction of the writer took 35 ms, against 80 ms with TRUNCATE, whose truncation of the
/// file is slow on this discard-mounted disk). Requires the writer's IMMEDIATE transactions.
fn checkpoint(conn: &Connection, restart_frames: i64) -> rusqlite::Result<i64> {
    let frames = |mode: &str| conn.query_row(&format!("PRAGMA wal_checkpoint({mode})"), [], |row| row.get::<_, i64>(1));
    let log = frames("PASSIVE")?;
    if log >= restart_frames {
        frames("PASSIVE")?;
        let started = std::time::Instant::now();
        frames("RESTART")?;
        tracing::debug!(frames = log, ms = started.elapsed().as_secs_f64() * 1e3, "job store WAL restarted");
    }
    Ok(log)
}

impl Store {
    /// Opens (creating if needed) the store and reads what a restarted server must pick up.
    /// `full_sync`: SQLite synchronous=FULL (an fsync per commit) instead of NORMAL.
    /// `idle_spin`: how long the store thread checks an empty queue again before it sleeps.
    /// `retention`: which finished jobs are kept (`StoreRetention`); `pruned` counts the jobs
    /// deleted by it.
    pub fn open(
        path: &Path,
        republish_limit: usize,
        full_sync: bool,
        idle_spin: std::time::Duration,
        retention: StoreRetention,
        pruned: Arc<AtomicU64>,
    ) -> Result<(Store, Recovery), String> {
        let err = |e: rusqlite::Error| format!("job store {}: {e}", path.display());
        let conn = Connection::open(path).map_err(err)?;
        conn.pragma_update(None, "journal_mode", "WAL").map_err(err)?;
        conn.pragma_update(None, "synchronous", if full_sync { "FULL" } else { "NORMAL" }).map_err(err)?;
        // 8 MiB of page cache (SQLite's default is 2 MiB). Not more: while the file is under
        // 1 GiB, a B-tree balance renumbers pages through the page after the lock-byte page
        // (262 145 at 4 KiB pages), and the next commit's cache truncation then walks the whole
        // cache. At 64 MiB that walk was 6 % of the server's CPU per job (docs/benchmarks.md,
        // "The job store's page cache"); the store alone, 200 000 jobs: 92-95 µs CPU per job
        // at 64 MiB, 78 at 16, 68-69 at 8, 64 at 2. Admissions miss the cache more often in
        // a large store, but a miss is a pread from the OS cache.
        conn.pragma_update(None, "cache_size", -8192i64).map_err(err)?;
        conn.busy_timeout(std::time::Duration::from_secs(5)).map_err(err)?;
        if let Some(rows) = migrate(&conn).map_err(err)? {
            tracing::info!(rows, store = %path.display(), "job store converted to the rowid schema");
        }
        // The checkpointer's connection does the checkpoints; the writer never does.
        let checkpointer = Connection::open(path).map_err(err)?;
        checkpointer.busy_timeout(std::time::Duration::from_secs(5)).map_err(err)?;
        conn.pragma_update(None, "wal_autocheckpoint", 0).map_err(err)?;
        conn.pragma_update(None, "journal_size_limit", 256i64 << 20).map_err(err)?;
        let unfinished = conn
            .prepare(&format!("{SELECT} WHERE state IN ('queued', 'running') ORDER BY submitted_at"))
            .and_then(|mut s| s.query_map([], row_to_job)?.collect::<rusqlite::Result<Vec<_>>>())
            .map_err(err)?;
        let finished = conn
            .prepare(&format!("{SELECT} WHERE state NOT IN ('queued', 'running') ORDER BY finished_at DESC LIMIT ?1"))
            .and_then(|mut s| s.query_map([republish_limit as i64], row_to_job)?.collect::<rusqlite::Result<Vec<_>>>())
            .map_err(err)?;
        let (tx, rx) = mpsc::channel();
        let open: HashSet<JobId> = unfinished.iter().map(|j| j.job_id).collect();
        thread::Builder::new().name("job-store".into()).spawn(move || run(conn, rx, open, idle_spin, retention, pruned)).map_err(|e| e.to_string())?;
        thread::Builder::new()
            .name("job-store-ckpt".into())
            .spawn(move || checkpoint_loop(checkpointer))
            .map_err(|e| e.to_string())?;
        Ok((Store { ops: tx }, Recovery { unfinished, finished }))
    }

    /// Decides a new job; `done` runs on the store thread after the commit, so it must be quick
    /// (hand anything slow to another thread).
    pub fn admit_then(&self, job: NewJob, insert: bool, done: AdmitDone) {
        if let Err(mpsc::SendError(Op::Admit { done, .. })) = self.ops.send(Op::Admit { job, insert, done }) {
            done(Err("job store stopped".to_string()));
        }
    }

    pub async fn admit(&self, job: NewJob, insert: bool) -> Result<Admission, String> {
        let (done, rx) = oneshot::channel();
        self.admit_then(job, insert, Box::new(move |a| {
            let _ = done.send(a);
        }));
        rx.await.map_err(|_| "job store stopped".to_string())?
    }

    /// Returns once every operation sent before it is committed (or `timeout` passed).
    pub fn flush_blocking(&self, timeout: std::time::Duration) -> bool {
        let (done, mut rx) = oneshot::channel();
        if self.ops.send(Op::Barrier { done }).is_err() {
            return false;
        }
        let end = std::time::Instant::now() + timeout;
        while std::time::Instant::now() < end {
            match rx.try_recv() {
                Ok(()) => return true,
                Err(oneshot::error::TryRecvError::Closed) => return false,
                Err(oneshot::error::TryRecvError::Empty) => thread::sleep(std::time::Duration::from_millis(2)),
            }
        }
        false
    }

    /// Records a state change; ordered with every other operation, not waited for.
    pub fn set_state(&self, id: JobId, state: State) {
        let _ = self.ops.send(Op::SetState { id, state });
    }

    /// Records the final reply of an open job; returns once it is committed: Ok(true), or
    /// Ok(false) when the job was not open (its admission was refused, or it was answered).
    pub fn finish_blocking(&self, id: JobId, reply: Reply) -> Result<bool, String> {
        let (done, rx) = oneshot::channel();
        self.finish_then(id, reply, Box::new(move |r| {
            let _ = done.send(r);
        }));
        rx.blocking_recv().map_err(|_| "job store stopped".to_string())?
    }

    /// Records the final reply of an open job; `done` runs on the store thread after the
    /// commit (keep it quick).
    pub fn finish_then(&self, id: JobId, reply: Reply, done: FinishDone) {
        if let Err(mpsc::SendError(Op::Finish { done, .. })) = self.ops.send(Op::Finish { id, reply, done }) {
            done(Err("job store stopped".to_string()));
        }
    }

    pub async fn get(&self, id: JobId) -> Result<Option<StoredJob>, String> {
        let (done, rx) = oneshot::channel();
        self.ops.send(Op::Get { id, done }).map_err(|_| "job store stopped".to_string())?;
        rx.await.map_err(|_| "job store stopped".to_string())?
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A store that keeps every job (the retention tests pass theirs to `Store::open`).
    fn open_test(path: &Path, republish_limit: usize, full_sync: bool, idle_spin: std::time::Duration) -> Result<(Store, Recovery), String> {
        Store::open(path, republish_limit, full_sync, idle_spin, StoreRetention::KEEP_ALL, Arc::default())
    }

    fn new_job(id: u8, hash: &str) -> NewJob {
        NewJob {
            job_id: JobId([id; 16]),
            spec_hash: hash.into(),
            client_id: "c".into(),
            kind: "specify".into(),
            job_json: "{}".into(),
            deadline_s: 0.0,
        }
    }

    fn reply() -> Reply {
        Reply {
            state: State::Succeeded,
            error_code: String::new(),
            error_message: String::new(),
            error_path: String::new(),
            result_json: r#"{"status":"ok"}"#.into(),
            wall_time_s: 0.5,
        }
    }

    #[tokio::test]
    async fn admission_inserts_once_then_reports_the_existing_job() {
        let dir = tempfile::tempdir().unwrap();
        let (store, rec) = open_test(&dir.path().join("s.db"), 10, false, std::time::Duration::ZERO).unwrap();
        assert!(rec.unfinished.is_empty() && rec.finished.is_empty());
        assert!(matches!(store.admit(new_job(1, "h1"), true).await.unwrap(), Admission::Inserted));
        match store.admit(new_job(1, "h2"), true).await.unwrap() {
            Admission::Existing(j) => assert_eq!((j.spec_hash.as_str(), j.state), ("h1", State::Queued)),
            _ => panic!("expected the existing job"),
        }
        assert!(matches!(store.admit(new_job(2, "h"), false).await.unwrap(), Admission::NotInserted));
        assert!(store.get(JobId([2; 16])).await.unwrap().is_none());
    }

    /// `lone_reply` is true only inside the answer of a commit that recorded one reply: two
    /// replies that wait together (the store held up by another connection's write lock) are
    /// committed together and both see false; a reply alone sees true; outside, false.
    #[tokio::test]
    async fn lone_reply_tells_a_commit_of_one_reply_from_a_group_commit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.db");
        let (store, _) = open_test(&path, 10, false, std::time::Duration::ZERO).unwrap();
        for id in 1..=3 {
            store.admit(new_job(id, "h"), true).await.unwrap();
        }
        let (seen_tx, seen_rx) = std::sync::mpsc::channel();
        let finish = |id: u8| {
            let seen = seen_tx.clone();
            store.finish_then(JobId([id; 16]), reply(), Box::new(move |r| seen.send((id, r.unwrap(), lone_reply())).unwrap()));
        };
        let blocker = Connection::open(&path).unwrap();
        blocker.execute_batch("BEGIN IMMEDIATE").unwrap();
        store.set_state(JobId([3; 16]), State::Running); // the store thread now waits for the lock
        std::thread::sleep(std::time::Duration::from_millis(50));
        finish(1);
        finish(2);
        std::thread::sleep(std::time::Duration::from_millis(50));
        blocker.execute_batch("COMMIT").unwrap();
        let mut group: Vec<_> = (0..2).map(|_| seen_rx.recv_timeout(std::time::Duration::from_secs(10)).unwrap()).collect();
        group.sort_by_key(|s| s.0);
        assert_eq!(group, vec![(1, true, false), (2, true, false)]);
        finish(3);
        assert_eq!(seen_rx.recv_timeout(std::time::Duration::from_secs(10)).unwrap(), (3, true, true));
        assert!(!lone_reply());
    }

    #[tokio::test]
    async fn a_reopened_store_requeues_unfinished_and_keeps_finished_results() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.db");
        {
            let (store, _) = open_test(&path, 10, false, std::time::Duration::ZERO).unwrap();
            store.admit(new_job(1, "h1"), true).await.unwrap();
            store.admit(new_job(2, "h2"), true).await.unwrap();
            store.admit(new_job(3, "h3"), true).await.unwrap();
            store.set_state(JobId([2; 16]), State::Running);
            let s = store.clone();
            tokio::task::spawn_blocking(move || s.finish_blocking(JobId([1; 16]), reply())).await.unwrap().unwrap();
        }
        let (store, rec) = open_test(&path, 10, false, std::time::Duration::ZERO).unwrap();
        let ids: Vec<u8> = rec.unfinished.iter().map(|j| j.job_id.0[0]).collect();
        assert_eq!(ids, vec![2, 3]);
        assert_eq!(rec.finished.len(), 1);
        assert_eq!(rec.finished[0].reply.as_ref().unwrap(), &reply());
        let j = store.get(JobId([1; 16])).await.unwrap().unwrap();
        assert_eq!(j.state, State::Succeeded);
    }

    #[tokio::test]
    async fn a_reply_is_recorded_only_for_an_admitted_unanswered_job() {
        let dir = tempfile::tempdir().unwrap();
        let (store, _) = open_test(&dir.path().join("s.db"), 10, false, std::time::Duration::ZERO).unwrap();
        // Never admitted: nothing is written.
        let s = store.clone();
        let never = tokio::task::spawn_blocking(move || s.finish_blocking(JobId([9; 16]), reply())).await.unwrap();
        assert_eq!(never, Ok(false));
        assert!(store.get(JobId([9; 16])).await.unwrap().is_none());
        // Admitted: the first reply is kept, a second one (a job with the same id that ran
        // before its admission was refused) is not.
        assert!(matches!(store.admit(new_job(1, "h1"), true).await.unwrap(), Admission::Inserted));
        let s = store.clone();
        assert_eq!(tokio::task::spawn_blocking(move || s.finish_blocking(JobId([1; 16]), reply())).await.unwrap(), Ok(true));
        let mut other = reply();
        other.result_json = r#"{"status":"ok","other":true}"#.into();
        let s = store.clone();
        assert_eq!(tokio::task::spawn_blocking(move || s.finish_blocking(JobId([1; 16]), other)).await.unwrap(), Ok(false));
        assert_eq!(store.get(JobId([1; 16])).await.unwrap().unwrap().reply.unwrap(), reply());
        // A refused resubmission does not reopen the job either.
        assert!(matches!(store.admit(new_job(1, "h1"), true).await.unwrap(), Admission::Existing(_)));
        let s = store.clone();
        assert_eq!(tokio::task::spawn_blocking(move || s.finish_blocking(JobId([1; 16]), reply())).await.unwrap(), Ok(false));
    }

    #[test]
    fn an_admission_and_the_reply_sent_right_after_it_commit_in_order() {
        // The server queues a job before its admission committed; the store applies the
        // admission first (FIFO), even when both land in one group commit.
        let dir = tempfile::tempdir().unwrap();
        let (store, _) = open_test(&dir.path().join("s.db"), 10, false, std::time::Duration::from_micros(50)).unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        for i in 0..200u8 {
            let tx = tx.clone();
            store.admit_then(new_job(i, "h"), true, Box::new(move |a| {
                let _ = tx.send(matches!(a, Ok(Admission::Inserted)));
            }));
            assert_eq!(store.finish_blocking(JobId([i; 16]), reply()), Ok(true), "job {i}");
        }
        drop(tx);
        assert_eq!(rx.iter().filter(|inserted| *inserted).count(), 200);
        assert!(store.flush_blocking(std::time::Duration::from_secs(10)));
    }

    /// Job id n (little-endian in its first four bytes).
    fn numbered(n: u32) -> JobId {
        let mut id = [0u8; 16];
        id[..4].copy_from_slice(&n.to_le_bytes());
        JobId(id)
    }

    /// `new_job` under a numbered id (more than 255 jobs).
    fn numbered_job(n: u32, hash: &str) -> NewJob {
        NewJob { job_id: numbered(n), ..new_job(0, hash) }
    }

    /// The prune itself, on a connection of its own: by count (finished rows with more than
    /// `jobs` admissions after them), by age (finished_at before now - seconds), never an open
    /// row, at most the `scan` oldest rows per call.
    #[test]
    fn prune_deletes_only_finished_jobs_the_retention_no_longer_keeps() {
        let dir = tempfile::tempdir().unwrap();
        let conn = Connection::open(dir.path().join("s.db")).unwrap();
        conn.execute_batch(SCHEMA).unwrap();
        for n in 0..100u32 {
            let job = numbered_job(n, "h");
            assert!(matches!(admit(&conn, &job, true).unwrap(), Admission::Inserted));
            if n % 10 != 3 {
                record(&conn, &numbered(n), &reply()).unwrap(); // 3, 13, ..., 93 stay queued
            }
        }
        // finished_at of job n: 1000 + n (seconds).
        conn.execute("UPDATE jobs SET finished_at = 1000.0 + (rowid - 1) WHERE finished_at IS NOT NULL", []).unwrap();
        let ids = |conn: &Connection| -> Vec<u32> {
            let mut st = conn.prepare("SELECT job_id FROM jobs ORDER BY rowid").unwrap();
            st.query_map([], |r| r.get::<_, Vec<u8>>(0)).unwrap().map(|b| u32::from_le_bytes(b.unwrap()[..4].try_into().unwrap())).collect()
        };
        assert_eq!(prune(&conn, StoreRetention::KEEP_ALL, 5000.0, 1000).unwrap(), 0);
        assert_eq!(prune(&conn, StoreRetention { jobs: 100, seconds: 0.0 }, 5000.0, 1000).unwrap(), 0); // not reached
        // Keep the newest 50 admissions' worth: rows 1..=50 (jobs 0..=49) may go, but only the
        // 20 oldest rows are looked at: jobs 0..=19 less the queued 3 and 13.
        let by_count = StoreRetention { jobs: 50, seconds: 0.0 };
        assert_eq!(prune(&conn, by_count, 5000.0, 20).unwrap(), 18);
        assert_eq!(prune(&conn, by_count, 5000.0, 1000).unwrap(), 27); // 20..=49 less 23, 33, 43
        let left = ids(&conn);
        assert_eq!(left.len(), 100 - 45);
        assert!(left.iter().all(|n| *n >= 50 || n % 10 == 3), "{left:?}");
        assert_eq!(prune(&conn, by_count, 5000.0, 1000).unwrap(), 0); // nothing more to do
        // By age: finished before 1080 - 10 = 1070 (jobs 50..=69 less 53, 63).
        let by_age = StoreRetention { jobs: 0, seconds: 10.0 };
        assert_eq!(prune(&conn, by_age, 1080.0, 1000).unwrap(), 18);
        let left = ids(&conn);
        assert!(left.iter().all(|n| *n >= 70 || n % 10 == 3), "{left:?}");
        assert_eq!(left.iter().filter(|n| *n % 10 == 3).count(), 10); // every open job is still there
    }

    /// Through the store thread: with a retention of 20 jobs, 200 finished jobs leave about the
    /// newest 20 (the pruned counter says how many went), an open job stays, and a pruned id is
    /// new again (admitted and run, not answered from the store).
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_store_thread_prunes_by_its_retention() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.db");
        let pruned = Arc::new(AtomicU64::new(0));
        let retention = StoreRetention { jobs: 20, seconds: 0.0 };
        let (store, _) = Store::open(&path, 10, false, std::time::Duration::ZERO, retention, pruned.clone()).unwrap();
        let open_job = numbered_job(1_000_000, "h");
        assert!(matches!(store.admit(open_job, true).await.unwrap(), Admission::Inserted));
        for n in 0..200u32 {
            let job = numbered_job(n, "h");
            assert!(matches!(store.admit(job, true).await.unwrap(), Admission::Inserted));
            let s = store.clone();
            tokio::task::spawn_blocking(move || s.finish_blocking(numbered(n), reply())).await.unwrap().unwrap();
        }
        // A prune runs at most every PRUNE_INTERVAL, also when no operation comes.
        let end = std::time::Instant::now() + std::time::Duration::from_secs(10);
        while pruned.load(Relaxed) < 180 && std::time::Instant::now() < end {
            tokio::time::sleep(std::time::Duration::from_millis(20)).await;
        }
        assert_eq!(pruned.load(Relaxed), 181 - 1, "rows 1..=181 may go (201 rows, keep 20), less the open one");
        assert!(store.get(numbered(0)).await.unwrap().is_none());
        assert!(store.get(numbered(179)).await.unwrap().is_none());
        assert!(store.get(numbered(180)).await.unwrap().is_some());
        assert!(store.get(numbered(1_000_000)).await.unwrap().is_some(), "an open job is never pruned");
        let again = numbered_job(0, "other");
        assert!(matches!(store.admit(again, true).await.unwrap(), Admission::Inserted), "a pruned id is new again");
    }

    #[test]
    fn the_wal_restarts_while_the_writer_never_pauses() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.db");
        let (store, _) = open_test(&path, 10, false, std::time::Duration::ZERO).unwrap();
        let checkpointer = Connection::open(&path).unwrap();
        checkpointer.busy_timeout(std::time::Duration::from_secs(5)).unwrap();
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let done = std::sync::Arc::new(std::sync::atomic::AtomicU32::new(0));
        let writer = {
            let (store, stop, done) = (store.clone(), stop.clone(), done.clone());
            thread::spawn(move || {
                let mut result = reply();
                result.result_json = format!(r#"{{"status":"ok","pad":"{}"}}"#, "r".repeat(8000));
                let mut n: u32 = 0;
                while !stop.load(std::sync::atomic::Ordering::SeqCst) {
                    let mut job = new_job(0, "h");
                    job.job_id = numbered(n);
                    store.admit_then(job, true, Box::new(|_| {}));
                    assert_eq!(store.finish_blocking(numbered(n), result.clone()), Ok(true), "job {n}");
                    n += 1;
                    done.store(n, std::sync::atomic::Ordering::SeqCst);
                }
                n
            })
        };
        const RESTART: i64 = 512;
        let mut log = 0;
        for _ in 0..20_000 {
            log = checkpoint(&checkpointer, RESTART).unwrap();
            if log >= RESTART || writer.is_finished() {
                break;
            }
            thread::sleep(std::time::Duration::from_millis(1));
        }
        if writer.is_finished() {
            writer.join().unwrap();
            panic!("the writer stopped");
        }
        assert!(log >= RESTART, "the writer never filled {RESTART} WAL frames");
        // Restarted: the writer's next commits fill it again from its first frame (with PASSIVE
        // checkpoints alone the frame count only grew, and the file with it).
        let n0 = done.load(std::sync::atomic::Ordering::SeqCst);
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
        while done.load(std::sync::atomic::Ordering::SeqCst) < n0 + 3 && !writer.is_finished() && std::time::Instant::now() < deadline {
            thread::sleep(std::time::Duration::from_millis(1));
        }
        let after = checkpoint(&checkpointer, i64::MAX).unwrap();
        stop.store(true, std::sync::atomic::Ordering::SeqCst);
        let jobs = writer.join().unwrap();
        assert!(after < log / 2, "{after} WAL frames right after a restart at {log}");
        // Nothing committed was lost by it.
        let rt = tokio::runtime::Builder::new_current_thread().build().unwrap();
        for n in [0u32, jobs / 2, jobs - 1] {
            let j = rt.block_on(store.get(numbered(n))).unwrap().expect("committed job");
            assert_eq!(j.state, State::Succeeded);
        }
    }

    /// The schema and index of the stores written before the rowid table.
    const OLD_SCHEMA: &str = "
CREATE TABLE jobs (
  job_id        BLOB PRIMARY KEY,
  spec_hash     TEXT NOT NULL,
  client_id     TEXT NOT NULL,
  kind          TEXT NOT NULL,
  state         TEXT NOT NULL,
  job_json      TEXT NOT NULL,
  deadline_s    REAL NOT NULL,
  submitted_at  REAL NOT NULL,
  finished_at   REAL,
  error_code    TEXT,
  error_message TEXT,
  error_path    TEXT,
  result_json   TEXT,
  wall_time_s   REAL
) WITHOUT ROWID;
CREATE INDEX jobs_by_state ON jobs(state, submitted_at);
";

    #[tokio::test]
    async fn a_store_of_an_earlier_server_is_converted_and_keeps_every_job() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("old.db");
        {
            let conn = Connection::open(&path).unwrap();
            conn.pragma_update(None, "journal_mode", "WAL").unwrap();
            conn.execute_batch(OLD_SCHEMA).unwrap();
            let ins = "INSERT INTO jobs (job_id, spec_hash, client_id, kind, state, job_json, deadline_s, submitted_at, \
                       finished_at, error_code, error_message, error_path, result_json, wall_time_s) \
                       VALUES (?1, ?2, 'c', 'specify', ?3, '{}', 0.0, ?4, ?5, '', '', '', ?6, 0.5)";
            // Inserted out of submission order: the conversion orders them.
            conn.execute(ins, params![&[3u8; 16][..], "h3", "queued", 3.0, None::<f64>, None::<String>]).unwrap();
            conn.execute(ins, params![&[1u8; 16][..], "h1", "succeeded", 1.0, Some(1.5), Some(r#"{"status":"ok"}"#)]).unwrap();
            conn.execute(ins, params![&[2u8; 16][..], "h2", "running", 2.0, None::<f64>, None::<String>]).unwrap();
        }
        let (store, rec) = open_test(&path, 10, false, std::time::Duration::ZERO).unwrap();
        let unfinished: Vec<u8> = rec.unfinished.iter().map(|j| j.job_id.0[0]).collect();
        assert_eq!(unfinished, vec![2, 3]);
        assert_eq!(rec.finished.len(), 1);
        assert_eq!(rec.finished[0].reply.as_ref().unwrap(), &reply());
        // Resubmissions find the stored jobs; a new id is inserted and its reply recorded.
        match store.admit(new_job(1, "h"), true).await.unwrap() {
            Admission::Existing(j) => assert_eq!((j.spec_hash.as_str(), j.state), ("h1", State::Succeeded)),
            _ => panic!("expected the stored job"),
        }
        assert!(matches!(store.admit(new_job(4, "h4"), true).await.unwrap(), Admission::Inserted));
        let s = store.clone();
        assert_eq!(tokio::task::spawn_blocking(move || s.finish_blocking(JobId([4; 16]), reply())).await.unwrap(), Ok(true));
        assert!(store.flush_blocking(std::time::Duration::from_secs(10)));
        drop(store);
        let conn = Connection::open(&path).unwrap();
        let sql: String = conn.query_row("SELECT sql FROM sqlite_master WHERE name = 'jobs'", [], |r| r.get(0)).unwrap();
        assert!(!sql.contains("WITHOUT ROWID"), "{sql}");
        let names: Vec<String> = conn
            .prepare("SELECT name FROM sqlite_master WHERE type IN ('table', 'index') ORDER BY name")
            .unwrap()
            .query_map([], |r| r.get(0))
            .unwrap()
            .collect::<rusqlite::Result<_>>()
            .unwrap();
        assert_eq!(names, vec!["jobs", "jobs_open", "sqlite_autoindex_jobs_1"]);
        let order: Vec<u8> = conn
            .prepare("SELECT job_id FROM jobs ORDER BY rowid")
            .unwrap()
            .query_map([], |r| r.get::<_, Vec<u8>>(0))
            .unwrap()
            .map(|id| id.unwrap()[0])
            .collect();
        assert_eq!(order, vec![1, 2, 3, 4]);
        // Opening again changes nothing.
        drop(conn);
        let (_, rec) = open_test(&path, 10, false, std::time::Duration::ZERO).unwrap();
        assert_eq!((rec.unfinished.len(), rec.finished.len()), (2, 2));
    }

    #[test]
    fn the_open_jobs_index_serves_recovery() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.db");
        drop(open_test(&path, 10, false, std::time::Duration::ZERO).unwrap());
        let conn = Connection::open(&path).unwrap();
        let plan: Vec<String> = conn
            .prepare(&format!("EXPLAIN QUERY PLAN {SELECT} WHERE state IN ('queued', 'running') ORDER BY submitted_at"))
            .unwrap()
            .query_map([], |r| r.get::<_, String>(3))
            .unwrap()
            .collect::<rusqlite::Result<_>>()
            .unwrap();
        assert!(plan.iter().any(|p| p.contains("jobs_open")), "{plan:?}");
    }

    /// User + system CPU seconds of this process (all threads: the store's, the
    /// checkpointer's and the caller's).
    fn process_cpu_s() -> f64 {
        let stat = std::fs::read_to_string("/proc/self/stat").unwrap();
        let f: Vec<&str> = stat[stat.rfind(')').unwrap() + 2..].split(' ').collect();
        (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) / 100.0
    }

    /// Not a check (nothing timed is asserted): the store's CPU per job in the server's
    /// pattern — random 16-byte ids, the small job's 209-byte job and 1 435-byte result, the
    /// admissions of a group and their replies in separate commits, 8 jobs per group.
    /// `cargo test --release -p modeshaperd store_cost -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn store_cost_per_job() {
        let jobs: usize = std::env::var("STORE_COST_JOBS").ok().and_then(|v| v.parse().ok()).unwrap_or(40_000);
        let dir = tempfile::tempdir().unwrap();
        let (store, _) = open_test(&dir.path().join("s.db"), 10, false, std::time::Duration::ZERO).unwrap();
        let job_json = format!(r#"{{"kind":"simulate","spec":{{"pad":"{}"}}}}"#, "x".repeat(170));
        let mut result = reply();
        result.result_json = format!(r#"{{"status":"ok","result":{{"pad":"{}"}}}}"#, "y".repeat(1400));
        let mut x: u64 = 0x9e3779b97f4a7c15;
        let mut next_id = || {
            let mut id = [0u8; 16];
            for half in id.chunks_mut(8) {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                half.copy_from_slice(&x.to_le_bytes());
            }
            JobId(id)
        };
        let flush = || assert!(store.flush_blocking(std::time::Duration::from_secs(30)));
        for phase in 0..2 {
            let (t0, c0) = (std::time::Instant::now(), process_cpu_s());
            let n = if phase == 0 { jobs / 4 } else { jobs };
            for _ in 0..n / 8 {
                let ids: Vec<JobId> = (0..8).map(|_| next_id()).collect();
                for id in &ids {
                    let job = NewJob {
                        job_id: *id,
                        spec_hash: "sha256:0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef".into(),
                        client_id: "service-bench".into(),
                        kind: "simulate".into(),
                        job_json: job_json.clone(),
                        deadline_s: 0.0,
                    };
                    store.admit_then(job, true, Box::new(|a| assert!(matches!(a, Ok(Admission::Inserted)))));
                }
                flush();
                for id in ids {
                    store.finish_then(id, result.clone(), Box::new(|r| assert_eq!(r, Ok(true))));
                }
                flush();
            }
            let (wall, cpu) = (t0.elapsed().as_secs_f64(), process_cpu_s() - c0);
            println!(
                "{}: {n} jobs, {:.1} us CPU per job ({:.1} us wall)",
                if phase == 0 { "warm-up" } else { "measured" },
                cpu * 1e6 / n as f64,
                wall * 1e6 / n as f64
            );
        }
        let size = std::fs::metadata(dir.path().join("s.db")).unwrap().len();
        println!("database: {:.1} MB", size as f64 / 1e6);
    }

    const KILL9_CHILD: &str = "MODESHAPERD_STORE_KILL9_CHILD";

    /// Parent: runs this test binary as a child that commits replies, says so, and is then
    /// killed with SIGKILL (no destructor, no checkpoint); the reopened store has them all.
    /// Child (KILL9_CHILD = store path[,full]): commits 100 jobs and their replies, then waits.
    #[test]
    fn committed_replies_survive_a_kill_9() {
        if let Ok(arg) = std::env::var(KILL9_CHILD) {
            let (path, full) = arg.split_once(',').map_or((arg.as_str(), false), |(p, f)| (p, f == "full"));
            let rt = tokio::runtime::Builder::new_current_thread().build().unwrap();
            let (store, _) = open_test(Path::new(path), 10, full, std::time::Duration::ZERO).unwrap();
            for i in 0..100u8 {
                assert!(matches!(rt.block_on(store.admit(new_job(i, "h"), true)).unwrap(), Admission::Inserted));
                assert_eq!(store.finish_blocking(JobId([i; 16]), reply()), Ok(true));
            }
            // Two more admitted, never finished: they must come back as unfinished.
            rt.block_on(store.admit(new_job(200, "h"), true)).unwrap();
            rt.block_on(store.admit(new_job(201, "h"), true)).unwrap();
            println!("committed");
            use std::io::Write;
            std::io::stdout().flush().unwrap();
            std::thread::sleep(std::time::Duration::from_secs(600));
            return;
        }
        for mode in ["normal", "full"] {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("k.db");
            let mut child = std::process::Command::new(std::env::current_exe().unwrap())
                .args(["--exact", "store::tests::committed_replies_survive_a_kill_9", "--nocapture", "--test-threads", "1"])
                .env(KILL9_CHILD, format!("{},{mode}", path.display()))
                .stdout(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            let mut out = std::io::BufReader::new(child.stdout.take().unwrap());
            let mut line = String::new();
            loop {
                line.clear();
                use std::io::BufRead;
                assert!(out.read_line(&mut line).unwrap() > 0, "child ended before committing ({mode})");
                if line.contains("committed") {
                    break;
                }
            }
            child.kill().unwrap(); // SIGKILL
            child.wait().unwrap();
            let (_, rec) = open_test(&path, 1000, false, std::time::Duration::ZERO).unwrap();
            assert_eq!(rec.finished.len(), 100, "{mode}");
            assert!(rec.finished.iter().all(|j| j.reply.as_ref() == Some(&reply())), "{mode}");
            let unfinished: Vec<u8> = rec.unfinished.iter().map(|j| j.job_id.0[0]).collect();
            assert_eq!(unfinished, vec![200, 201], "{mode}");
        }
    }
}
