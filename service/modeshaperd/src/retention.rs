//! Bounded bus retention of finished jobs.
//!
//! Every finished job's status and result are keyed TRANSIENT_LOCAL instances (KEEP_LAST 1),
//! and a Fast DDS writer gives an instance entry back only when the instance is unregistered
//! (and every reader has acknowledged that); the state profiles allow 200 000 instances, so a
//! server that never unregisters stops publishing new jobs after 200 000 of them. The
//! retention window keeps the last `max_jobs` finished jobs (and none older than `max_age`)
//! registered; older ones are unregistered and answered from the job store when resubmitted.
//!
//! The caller notes a job *before* writing its final status and result, and releases jobs
//! while holding the same lock: a write that races a release therefore either comes after the
//! unregister (and registers the instance again, noted anew) or is seen by the release as a
//! newer generation (and the job is kept). A job is never released sooner than `hold` after
//! its last answer was written: the unregister replaces the kept sample in the writer
//! (KEEP_LAST 1), so an answer not yet acknowledged by a reader would be lost to it.
//!
//! The window also decides when a retired generation of state writers (server_bus.h,
//! msb_server_rotate_state_writers) may be deleted: once no job noted before its retirement is
//! retained, every answer it held has left the window.
use std::collections::{HashMap, VecDeque};
use std::time::{Duration, Instant};

use crate::job::JobId;

/// Shortest time between a job's last answer and its unregister (answers are acknowledged
/// within ~15 ms on loopback: heartbeat 10 ms plus the reader's response delay).
pub const HOLD: Duration = Duration::from_secs(1);

pub struct Retention {
    max_jobs: usize,
    max_age: Duration,
    hold: Duration,
    /// (job, generation, when noted), oldest first; entries of superseded generations are
    /// skipped when they reach the front.
    order: VecDeque<(JobId, u64, Instant)>,
    /// The latest generation of every retained job.
    latest: HashMap<JobId, u64>,
    generation: u64,
    /// Answers noted since the current writer generation started.
    noted_in_generation: u64,
    /// Retired writer generations and when they were retired, oldest first.
    retired: VecDeque<(u64, Instant)>,
}

impl Retention {
    pub fn new(max_jobs: usize, max_age: Duration, hold: Duration) -> Retention {
        Retention {
            max_jobs,
            max_age,
            hold,
            order: VecDeque::new(),
            latest: HashMap::new(),
            generation: 0,
            noted_in_generation: 0,
            retired: VecDeque::new(),
        }
    }

    /// The job's final answer is about to be (re)published.
    pub fn note(&mut self, id: JobId, now: Instant) {
        self.generation += 1;
        self.latest.insert(id, self.generation);
        self.order.push_back((id, self.generation, now));
        self.noted_in_generation += 1;
    }

    /// Answers noted since the last `rotated` (or the start).
    pub fn noted_in_generation(&self) -> u64 {
        self.noted_in_generation
    }

    /// The state writers of `retired_generation` were replaced by new ones at `now`.
    pub fn rotated(&mut self, retired_generation: u64, now: Instant) {
        self.retired.push_back((retired_generation, now));
        self.noted_in_generation = 0;
    }

    /// Retired writer generations waiting for their jobs to leave the window.
    pub fn retired_generations(&self) -> usize {
        self.retired.len()
    }

    /// The newest retired writer generation that holds no retained answer any more (no job
    /// noted before its retirement is still in the window), with the older ones: delete the
    /// generations up to it. None while each still holds one.
    pub fn retirable(&mut self) -> Option<u64> {
        while let Some(&(id, generation, _)) = self.order.front() {
            if self.latest.get(&id) == Some(&generation) {
                break;
            }
            self.order.pop_front(); // superseded: a newer entry follows
        }
        let oldest = self.order.front().map(|&(_, _, at)| at);
        let mut out = None;
        while let Some(&(generation, at)) = self.retired.front() {
            if oldest.is_some_and(|noted| noted < at) {
                break;
            }
            self.retired.pop_front();
            out = Some(generation);
        }
        out
    }

    /// Jobs currently retained on the bus.
    pub fn len(&self) -> usize {
        self.latest.len()
    }

    pub fn is_empty(&self) -> bool {
        self.latest.is_empty()
    }

    /// Removes and returns (at most `limit`) jobs to unregister now: the oldest while more
    /// than `max_jobs` are retained or the oldest is older than `max_age`, never one noted
    /// less than `hold` ago.
    pub fn expired(&mut self, now: Instant, limit: usize) -> Vec<JobId> {
        let mut out = Vec::new();
        while out.len() < limit {
            let Some(&(id, generation, at)) = self.order.front() else { break };
            if self.latest.get(&id) != Some(&generation) {
                self.order.pop_front(); // republished since: a newer entry follows
                continue;
            }
            let age = now.saturating_duration_since(at);
            if age < self.hold || (self.latest.len() <= self.max_jobs && age < self.max_age) {
                break;
            }
            self.order.pop_front();
            self.latest.remove(&id);
            out.push(id);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(n: u8) -> JobId {
        JobId([n; 16])
    }

    #[test]
    fn keeps_the_newest_jobs_and_releases_the_oldest_once_held() {
        let t0 = Instant::now();
        let mut r = Retention::new(3, Duration::from_secs(3600), Duration::from_secs(1));
        for n in 0..5 {
            r.note(id(n), t0);
        }
        assert!(r.expired(t0 + Duration::from_millis(500), 100).is_empty(), "not held long enough");
        assert_eq!(r.expired(t0 + Duration::from_secs(1), 100), vec![id(0), id(1)]);
        assert_eq!(r.len(), 3);
        assert!(r.expired(t0 + Duration::from_secs(100), 100).is_empty());
    }

    #[test]
    fn a_republished_job_moves_to_the_back_of_the_window() {
        let t0 = Instant::now();
        let mut r = Retention::new(2, Duration::from_secs(3600), Duration::from_secs(1));
        r.note(id(1), t0);
        r.note(id(2), t0);
        r.note(id(1), t0 + Duration::from_secs(5)); // resubmitted, answered again
        r.note(id(3), t0 + Duration::from_secs(5));
        assert_eq!(r.expired(t0 + Duration::from_secs(6), 100), vec![id(2)]);
        assert_eq!(r.len(), 2);
        // the republished answer is held again from its own write
        r.note(id(4), t0 + Duration::from_secs(6));
        assert!(r.expired(t0 + Duration::from_millis(5500), 100).is_empty());
        assert_eq!(r.expired(t0 + Duration::from_secs(7), 100), vec![id(1)]);
    }

    #[test]
    fn releases_jobs_older_than_the_age_limit_and_respects_the_batch_limit() {
        let t0 = Instant::now();
        let mut r = Retention::new(100, Duration::from_secs(10), Duration::from_secs(1));
        for n in 0..4 {
            r.note(id(n), t0 + Duration::from_secs(n as u64));
        }
        assert!(r.expired(t0 + Duration::from_secs(9), 100).is_empty());
        assert_eq!(r.expired(t0 + Duration::from_secs(12), 1), vec![id(0)]);
        assert_eq!(r.expired(t0 + Duration::from_secs(12), 100), vec![id(1), id(2)]);
        assert_eq!(r.len(), 1);
    }

    #[test]
    fn a_retired_generation_is_deleted_once_its_jobs_have_left_the_window() {
        let t0 = Instant::now();
        let ms = |n: u64| t0 + Duration::from_millis(n);
        let mut r = Retention::new(2, Duration::from_secs(3600), Duration::from_secs(1));
        r.note(id(1), ms(0));
        r.note(id(2), ms(1));
        assert_eq!(r.noted_in_generation(), 2);
        r.rotated(0, ms(2));
        assert_eq!(r.noted_in_generation(), 0);
        assert_eq!(r.retirable(), None, "jobs 1 and 2 were answered on generation 0");
        r.note(id(3), ms(3));
        r.note(id(4), ms(4));
        assert_eq!(r.expired(ms(1500), 100), vec![id(1), id(2)]);
        assert_eq!(r.retirable(), Some(0));
        assert_eq!(r.retired_generations(), 0);
        assert_eq!(r.retirable(), None, "retired once");
    }

    #[test]
    fn a_job_answered_again_after_a_rotation_does_not_hold_the_old_generation() {
        let t0 = Instant::now();
        let ms = |n: u64| t0 + Duration::from_millis(n);
        let mut r = Retention::new(10, Duration::from_secs(3600), Duration::from_secs(1));
        r.note(id(1), ms(0));
        r.rotated(0, ms(1));
        r.rotated(1, ms(2));
        assert_eq!(r.retirable(), None);
        r.note(id(1), ms(3)); // resubmitted: answered on the current generation
        assert_eq!(r.retirable(), Some(1), "both retired generations are free, the newest is named");
        // An empty window frees every retired generation too.
        let mut e = Retention::new(10, Duration::from_secs(3600), Duration::from_secs(1));
        e.rotated(4, ms(0));
        assert_eq!(e.retirable(), Some(4));
    }
}
