//! Bounded bus retention of finished jobs, by writer generations.
//!
//! Every finished job's status and result are keyed TRANSIENT_LOCAL instances (KEEP_LAST 1),
//! and a Fast DDS writer gives an instance entry back only when the instance is unregistered
//! (and every reader has acknowledged that) or when the writer is deleted; the state profiles
//! allow 200 000 instances, so a server that never gives them back stops publishing new jobs
//! after 200 000 of them. Unregistering each job while the writer keeps taking new answers
//! costs Fast DDS 2.9.1 a linear search of the writer history per acknowledged unregister, GAPs
//! for the holes it leaves among the kept samples, and now and then an instance it loses track
//! of while its sample stays in the history for good (docs/benchmarks.md, "service": about a
//! quarter of the CPU per job, and the long-run slow phase). So answers go to the current
//! *generation* of status and result writers (server_bus.h); after `max_jobs` answers (or once
//! its first answer is `max_age` old) the generation is retired and the next one, created in
//! advance, takes over. A retired generation goes once `max_jobs` answers have been noted after
//! its retirement (the newest `max_jobs` answers all live in newer generations) or its last
//! answer is `max_age` old, and never sooner than `hold` after its last answer (readers have
//! acknowledged what it holds): its jobs' instances are unregistered, oldest first, in batches
//! — cheap on a writer that takes no new samples, where each kept sample and each acknowledged
//! unregister is the oldest change — and `hold` later the writers are deleted. Without the
//! unregisters the clients' readers kept the instances of deleted writers: a client at its
//! instance limit spent 75 % of its CPU in `DataReaderHistory::find_key`'s linear search for
//! one to recycle, on every new job.
//!
//! The bus therefore keeps at least the newest `max_jobs` answers (up to about twice that).
//! Older jobs are answered from the job store when resubmitted (and noted again, on the current
//! generation). The caller notes an answer before writing it; a rotation between the note and
//! the write only moves the write to the newer generation.
use std::collections::VecDeque;
use std::time::{Duration, Instant};

use crate::job::JobId;

/// Shortest time between a generation's last answer and its deletion (answers are
/// acknowledged within ~15 ms on loopback: heartbeat 10 ms plus the reader's response delay).
pub const HOLD: Duration = Duration::from_secs(1);

#[derive(Clone, Debug, PartialEq)]
struct Generation {
    number: u64,
    first: Option<Instant>,
    last: Option<Instant>,
    /// `Retention::noted` when it was retired (answers noted after it: the difference).
    retired_at_noted: u64,
    /// The jobs answered on it (its answers), in answer order, and how many have been released.
    jobs: Vec<JobId>,
    released: usize,
    /// When the last of its jobs was released.
    released_at: Option<Instant>,
}

impl Generation {
    fn new(number: u64) -> Generation {
        Generation { number, first: None, last: None, retired_at_noted: 0, jobs: Vec::new(), released: 0, released_at: None }
    }
}

pub struct Retention {
    max_jobs: u64,
    max_age: Duration,
    hold: Duration,
    current: Generation,
    /// Retired generations, oldest first.
    retired: VecDeque<Generation>,
    /// Answers in generations deleted so far.
    deleted_answers: u64,
    /// Answers noted so far, and their number at the last `take_noted`.
    noted: u64,
    taken: u64,
}

impl Retention {
    pub fn new(max_jobs: usize, max_age: Duration, hold: Duration) -> Retention {
        Retention {
            max_jobs: max_jobs.max(1) as u64,
            max_age,
            hold,
            current: Generation::new(0),
            retired: VecDeque::new(),
            deleted_answers: 0,
            noted: 0,
            taken: 0,
        }
    }

    /// A job's final answer is about to be (re)published on the current generation.
    pub fn note(&mut self, id: JobId, now: Instant) {
        let g = &mut self.current;
        g.jobs.push(id);
        g.first.get_or_insert(now);
        g.last = Some(now);
        self.noted += 1;
    }

    /// Answers noted since the previous call (the caller releases old jobs at that pace, so
    /// that the unregisters never arrive at clients in bursts).
    pub fn take_noted(&mut self) -> u64 {
        let n = self.noted - self.taken;
        self.taken = self.noted;
        n
    }

    /// Answers held on the bus (current and retired generations).
    pub fn len(&self) -> u64 {
        (self.current.jobs.len() + self.retired.iter().map(|g| g.jobs.len()).sum::<usize>()) as u64
    }

    /// Answers whose generation has been deleted.
    pub fn deleted_answers(&self) -> u64 {
        self.deleted_answers
    }

    /// Retired generations not deleted yet.
    pub fn retired_generations(&self) -> usize {
        self.retired.len()
    }

    /// The number of the generation answers go to now.
    pub fn current_generation(&self) -> u64 {
        self.current.number
    }

    /// Whether the current generation is full, or its first answer too old: start the next.
    pub fn rotate_due(&self, now: Instant) -> bool {
        let c = &self.current;
        c.jobs.len() as u64 >= self.max_jobs || c.first.is_some_and(|t| now.saturating_duration_since(t) >= self.max_age)
    }

    /// The next jobs (at most `limit`) to unregister from the oldest retired generation, once
    /// the window, the age limit and the hold let it go: (generation, jobs). None while it may
    /// not, or once all its jobs are released.
    pub fn release_batch(&mut self, now: Instant, limit: usize) -> Option<(u64, Vec<JobId>)> {
        let (max_jobs, max_age, hold, noted) = (self.max_jobs, self.max_age, self.hold, self.noted);
        let g = self.retired.front_mut()?;
        if g.released_at.is_some() {
            return None;
        }
        let since_last = g.last.map_or(Duration::MAX, |t| now.saturating_duration_since(t));
        if since_last < hold || (noted - g.retired_at_noted < max_jobs && since_last < max_age) {
            return None;
        }
        let end = (g.released + limit).min(g.jobs.len());
        let batch = g.jobs[g.released..end].to_vec();
        g.released = end;
        if end == g.jobs.len() {
            g.released_at = Some(now);
        }
        (!batch.is_empty()).then_some((g.number, batch))
    }

    /// The oldest retired generation, once its jobs were released `hold` ago: delete it.
    pub fn delete_due(&self, now: Instant) -> Option<u64> {
        let g = self.retired.front()?;
        g.released_at.filter(|t| now.saturating_duration_since(*t) >= self.hold).map(|_| g.number)
    }

    /// The writers rotated: `retired` (the former current generation's number) is retired and
    /// `next` takes the answers from now on.
    pub fn rotated(&mut self, retired: u64, next: u64) {
        let mut old = std::mem::replace(&mut self.current, Generation::new(next));
        old.number = retired;
        old.retired_at_noted = self.noted;
        self.retired.push_back(old);
    }

    /// The retired generation `number` (and any older) was deleted.
    pub fn deleted(&mut self, number: u64) {
        while self.retired.front().is_some_and(|g| g.number <= number) {
            let g = self.retired.pop_front().unwrap();
            self.deleted_answers += g.jobs.len() as u64;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(t0: Instant, n: u64) -> Instant {
        t0 + Duration::from_millis(n)
    }

    fn id(n: u8) -> JobId {
        JobId([n; 16])
    }

    #[test]
    fn a_full_generation_rotates_is_released_in_batches_and_deleted_after_the_hold() {
        let t0 = Instant::now();
        let mut r = Retention::new(3, Duration::from_secs(3600), Duration::from_secs(1));
        r.note(id(0), ms(t0, 0));
        r.note(id(1), ms(t0, 1));
        assert!(!r.rotate_due(ms(t0, 10)), "2 of 3 answers");
        r.note(id(2), ms(t0, 2));
        assert!(r.rotate_due(ms(t0, 10)));
        r.rotated(0, 1);
        assert_eq!((r.len(), r.retired_generations(), r.current_generation()), (3, 1, 1));
        r.note(id(3), ms(t0, 20));
        r.note(id(4), ms(t0, 21));
        assert_eq!(r.release_batch(ms(t0, 5000), 2), None, "only 2 answers after its retirement");
        r.note(id(5), ms(t0, 22));
        assert_eq!(r.release_batch(ms(t0, 500), 2), None, "held 1 s after its last answer");
        assert_eq!(r.release_batch(ms(t0, 1002), 2), Some((0, vec![id(0), id(1)])));
        assert_eq!(r.delete_due(ms(t0, 5000)), None, "one job not released yet");
        assert_eq!(r.release_batch(ms(t0, 1003), 2), Some((0, vec![id(2)])));
        assert_eq!(r.release_batch(ms(t0, 1004), 2), None, "all released");
        assert_eq!(r.delete_due(ms(t0, 1500)), None, "the unregisters are held 1 s too");
        assert_eq!(r.delete_due(ms(t0, 2003)), Some(0));
        r.deleted(0);
        assert_eq!((r.len(), r.deleted_answers(), r.retired_generations()), (3, 3, 0));
    }

    #[test]
    fn the_age_limit_rotates_a_quiet_generation_and_releases_an_old_one() {
        let t0 = Instant::now();
        let mut r = Retention::new(1000, Duration::from_secs(10), Duration::from_secs(1));
        r.note(id(1), t0);
        assert!(!r.rotate_due(t0 + Duration::from_secs(9)));
        assert!(r.rotate_due(t0 + Duration::from_secs(10)));
        r.rotated(0, 1);
        assert_eq!(r.release_batch(t0 + Duration::from_secs(11), 100), Some((0, vec![id(1)])));
        // An empty generation never rotates on age, and an empty retired one goes after the hold.
        let mut e = Retention::new(1000, Duration::from_secs(10), Duration::from_secs(1));
        assert!(!e.rotate_due(t0 + Duration::from_secs(100)));
        e.rotated(4, 5);
        assert_eq!(e.release_batch(t0, 100), None);
        assert_eq!(e.delete_due(t0 + Duration::from_secs(1)), Some(4));
    }

    #[test]
    fn generations_go_oldest_first_and_a_newer_one_waits_for_its_own_window() {
        let t0 = Instant::now();
        let mut r = Retention::new(2, Duration::from_secs(3600), Duration::from_secs(1));
        for (generation, at) in [(0u64, 0u64), (1, 10), (2, 20)] {
            r.note(id(2 * generation as u8), ms(t0, at));
            r.note(id(2 * generation as u8 + 1), ms(t0, at + 1));
            r.rotated(generation, generation + 1);
        }
        // Generation 0 has 4 answers after it, 1 has 2, 2 has none.
        assert_eq!(r.release_batch(ms(t0, 2000), 10), Some((0, vec![id(0), id(1)])));
        assert_eq!(r.release_batch(ms(t0, 2000), 10), None, "the oldest generation first");
        assert_eq!(r.delete_due(ms(t0, 3000)), Some(0));
        r.deleted(0);
        assert_eq!(r.release_batch(ms(t0, 3000), 10), Some((1, vec![id(2), id(3)])));
        r.deleted(1);
        assert_eq!(r.release_batch(ms(t0, 4000), 10), None, "generation 2 has no answers after it");
        assert_eq!((r.len(), r.deleted_answers(), r.retired_generations()), (2, 4, 1));
    }
}
