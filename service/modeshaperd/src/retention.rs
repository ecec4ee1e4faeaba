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
//! *generation* of status and result writers (server_bus.h); after `generation_jobs` answers
//! (or once its first answer is `max_age` old) the generation is retired and the next one,
//! created in advance, takes over. A retired generation goes once `max_jobs` answers have been
//! noted after its retirement (the newest `max_jobs` answers all live in newer generations) or
//! its last answer is `max_age` old, and never sooner than `hold` after its last answer
//! (readers have acknowledged what it holds): its jobs' instances are unregistered, oldest
//! first, in batches, and `hold` later the writers are deleted. Without the unregisters the
//! clients' readers kept the instances of deleted writers: a client at its instance limit
//! spent 75 % of its CPU in `DataReaderHistory::find_key`'s linear search for one to recycle,
//! on every new job.
//!
//! A generation holds fewer answers than the window (`generation_jobs`, see
//! `generation_size`): each acknowledged unregister still costs Fast DDS a linear search of
//! the retired writer's history, past every kept sample not released yet, so releasing a
//! generation of G answers costs O(G²). With the window as one generation (10 000 answers)
//! that was ≈ 12 % of the server's CPU per job at full load (docs/benchmarks.md, "service").
//!
//! The bus therefore keeps at least the newest `max_jobs` answers (up to `max_jobs` plus one
//! generation, and those being released). Older jobs are answered from the job store when
//! resubmitted (and noted again, on the current generation). The caller notes an answer
//! before writing it; a rotation between the note and the write only moves the write to the
//! newer generation.
use std::collections::VecDeque;
use std::time::{Duration, Instant};

use crate::job::JobId;

/// Shortest time between a generation's last answer and its deletion (answers are
/// acknowledged within ~15 ms on loopback: heartbeat 10 ms plus the reader's response delay).
pub const HOLD: Duration = Duration::from_secs(1);

/// Answers per generation for a window of `max_jobs`: at most `GENERATION_JOBS`, unless that
/// would keep more than `MAX_RETIRED` retired generations (writer pairs every client matches)
/// alive at once.
pub fn generation_size(max_jobs: usize) -> usize {
    let max_jobs = max_jobs.max(1);
    GENERATION_JOBS.max(max_jobs.div_ceil(MAX_RETIRED)).min(max_jobs)
}

/// Jobs of a retired generation unregistered per retention tick at least and at most (see
/// `Retention::release_pace`).
pub const RELEASE_MIN: usize = 4;
pub const RELEASE_BATCH: usize = 256;

/// Answers per writer generation (see the module doc: the O(G²) release).
pub const GENERATION_JOBS: usize = 2_000;
/// Retired generations serving a full window at most (beyond `GENERATION_JOBS` × this, the
/// generations grow instead).
pub const MAX_RETIRED: usize = 8;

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
    generation_jobs: u64,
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
    /// A window of `max_jobs` answers (or `max_age`), in generations of `generation_jobs`
    /// (at most `max_jobs`; `generation_size` chooses it for the server).
    pub fn new(max_jobs: usize, generation_jobs: usize, max_age: Duration, hold: Duration) -> Retention {
        Retention {
            max_jobs: max_jobs.max(1) as u64,
            generation_jobs: generation_jobs.clamp(1, max_jobs.max(1)) as u64,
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
    fn take_noted(&mut self) -> u64 {
        let n = self.noted - self.taken;
        self.taken = self.noted;
        n
    }

    /// How many jobs to release this tick: twice the answers noted since the last call,
    /// within RELEASE_MIN..=RELEASE_BATCH. Twice the answer rate: a retired generation must be
    /// gone (released, then held) before the next one is due, or they pile up.
    pub fn release_pace(&mut self) -> usize {
        (2 * self.take_noted() as usize).clamp(RELEASE_MIN, RELEASE_BATCH)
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
        c.jobs.len() as u64 >= self.generation_jobs || c.first.is_some_and(|t| now.saturating_duration_since(t) >= self.max_age)
    }

    /// The next jobs (at most `limit`) to unregister from the oldest retired generation not
    /// released yet, once the window, the age limit and the hold let it go: (generation,
    /// jobs). None while it may not, or once all retired jobs are released. A generation is
    /// released while the one before it waits out its hold before deletion: generations
    /// retire faster than one per `hold` at full load (2 000 answers at 5 000 jobs/s), and
    /// releasing one at a time, hold included, let them pile up to the readers' instance limit.
    pub fn release_batch(&mut self, now: Instant, limit: usize) -> Option<(u64, Vec<JobId>)> {
        let (max_jobs, max_age, hold, noted) = (self.max_jobs, self.max_age, self.hold, self.noted);
        let g = self.retired.iter_mut().find(|g| g.released_at.is_none())?;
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
        let mut r = Retention::new(3, 3, Duration::from_secs(3600), Duration::from_secs(1));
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
        let mut r = Retention::new(1000, 1000, Duration::from_secs(10), Duration::from_secs(1));
        r.note(id(1), t0);
        assert!(!r.rotate_due(t0 + Duration::from_secs(9)));
        assert!(r.rotate_due(t0 + Duration::from_secs(10)));
        r.rotated(0, 1);
        assert_eq!(r.release_batch(t0 + Duration::from_secs(11), 100), Some((0, vec![id(1)])));
        // An empty generation never rotates on age, and an empty retired one goes after the hold.
        let mut e = Retention::new(1000, 1000, Duration::from_secs(10), Duration::from_secs(1));
        assert!(!e.rotate_due(t0 + Duration::from_secs(100)));
        e.rotated(4, 5);
        assert_eq!(e.release_batch(t0, 100), None);
        assert_eq!(e.delete_due(t0 + Duration::from_secs(1)), Some(4));
    }

    #[test]
    fn generations_go_oldest_first_and_a_newer_one_waits_for_its_own_window() {
        let t0 = Instant::now();
        let mut r = Retention::new(2, 2, Duration::from_secs(3600), Duration::from_secs(1));
        for (generation, at) in [(0u64, 0u64), (1, 10), (2, 20)] {
            r.note(id(2 * generation as u8), ms(t0, at));
            r.note(id(2 * generation as u8 + 1), ms(t0, at + 1));
            r.rotated(generation, generation + 1);
        }
        // Generation 0 has 4 answers after it, 1 has 2, 2 has none.
        assert_eq!(r.release_batch(ms(t0, 2000), 10), Some((0, vec![id(0), id(1)])));
        // Generation 1 is released while 0 waits out its hold (not after its deletion).
        assert_eq!(r.release_batch(ms(t0, 2000), 10), Some((1, vec![id(2), id(3)])));
        assert_eq!(r.release_batch(ms(t0, 2000), 10), None, "generation 2 has no answers after it");
        assert_eq!(r.delete_due(ms(t0, 2500)), None, "held 1 s after its release");
        assert_eq!(r.delete_due(ms(t0, 3000)), Some(0));
        r.deleted(0);
        assert_eq!(r.delete_due(ms(t0, 3000)), Some(1), "released at the same time as 0");
        r.deleted(1);
        assert_eq!(r.release_batch(ms(t0, 4000), 10), None, "generation 2 has no answers after it");
        assert_eq!((r.len(), r.deleted_answers(), r.retired_generations()), (2, 4, 1));
    }

    #[test]
    fn generations_smaller_than_the_window_keep_the_window() {
        // A window of 4 answers in generations of 2: a retired generation stays until 4
        // answers came after it, so the newest 4 are always on the bus.
        let t0 = Instant::now();
        let mut r = Retention::new(4, 2, Duration::from_secs(3600), Duration::from_secs(1));
        let mut next = 0u8;
        let mut note = |r: &mut Retention, at: u64| {
            r.note(id(next), ms(t0, at));
            next += 1;
        };
        note(&mut r, 0);
        assert!(!r.rotate_due(ms(t0, 1)));
        note(&mut r, 1);
        assert!(r.rotate_due(ms(t0, 2)), "a generation is full at 2 answers, not at the window's 4");
        r.rotated(0, 1);
        note(&mut r, 10);
        note(&mut r, 11);
        r.rotated(1, 2);
        note(&mut r, 20);
        assert_eq!(r.release_batch(ms(t0, 5000), 10), None, "3 answers after generation 0");
        note(&mut r, 21);
        assert_eq!(r.release_batch(ms(t0, 5000), 10), Some((0, vec![id(0), id(1)])));
        assert_eq!(r.release_batch(ms(t0, 5000), 10), None, "generation 1 has only 2 after it");
        assert_eq!(r.len(), 6, "the 4 newest and the 2 being released");
    }

    #[test]
    fn the_generation_size_is_bounded_and_never_above_the_window() {
        assert_eq!(generation_size(10_000), 2_000);
        assert_eq!(generation_size(500), 500);
        assert_eq!(generation_size(0), 1);
        assert_eq!(generation_size(150_000), 18_750, "at most MAX_RETIRED generations per window");
        for w in [1usize, 7, 2_000, 2_001, 16_000, 16_001, 150_000] {
            let g = generation_size(w);
            assert!(g >= 1 && g <= w && w.div_ceil(g) <= MAX_RETIRED, "{w}: {g}");
        }
    }

    /// The server's loop (`Shared::retention_tick`, every 2.5 ms, `release_pace`) at a sustained 5 000 answers/s for 60 s with the default window:
    /// what is held stays bounded. Releasing one generation at a time, each waiting out its
    /// hold before the next began, let 2.5 generations/s retire against fewer than one
    /// deleted per second, up to the readers' instance limit (a benchmark stall at 284 328 jobs).
    #[test]
    fn sustained_full_load_holds_a_bounded_number_of_answers() {
        let t0 = Instant::now();
        let window = 10_000;
        let g = generation_size(window);
        let mut r = Retention::new(window, g, Duration::from_secs(3600), HOLD);
        let (mut next_id, mut next_gen) = (0u64, 1u64);
        let (mut most_held, mut most_retired) = (0u64, 0usize);
        let tick = Duration::from_micros(2_500);
        let mut now = t0;
        while now < t0 + Duration::from_secs(60) {
            for _ in 0..(5_000 * tick.as_micros() as u64 / 1_000_000) {
                let mut b = [0u8; 16];
                b[..8].copy_from_slice(&next_id.to_le_bytes());
                r.note(JobId(b), now);
                next_id += 1;
            }
            if r.rotate_due(now) {
                r.rotated(r.current_generation(), next_gen);
                next_gen += 1;
            }
            let pace = r.release_pace();
            let _ = r.release_batch(now, pace);
            if let Some(number) = r.delete_due(now) {
                r.deleted(number);
            }
            most_held = most_held.max(r.len());
            most_retired = most_retired.max(r.retired_generations());
            now += tick;
        }
        assert!(r.deleted_answers() > 250_000, "deleted {}", r.deleted_answers());
        // The window, the current generation, the one being released and those in their hold
        // (1 s at 5 000 answers/s: 5 000 answers, 3 generations).
        assert!(most_held <= (window + 5 * g) as u64, "held {most_held}");
        assert!(most_retired <= window / g + 4, "retired {most_retired}");
    }
}
