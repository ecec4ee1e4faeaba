//! Bounded bus retention of finished jobs, by writer generations.
//!
//! Every finished job's status and result are keyed TRANSIENT_LOCAL instances (KEEP_LAST 1),
//! and a Fast DDS writer gives an instance entry back only when the instance is unregistered
//! (and every reader has acknowledged that) or when the writer is deleted; the state profiles
//! allow 200 000 instances, so a server that never gives them back stops publishing new jobs
//! after 200 000 of them. Unregistering each job costs Fast DDS 2.9.1 two more samples per job,
//! a linear search of the writer history per acknowledged unregister, GAPs for the holes the
//! removed samples leave, and now and then an instance it loses track of while its sample
//! stays in the history for good (docs/benchmarks.md, "service": about a quarter of the CPU per
//! job, and the long-run slow phase). So the server unregisters nothing: answers go to the
//! current *generation* of status and result writers (server_bus.h); after `max_jobs` answers
//! (or once its first answer is `max_age` old) the generation is retired and the next one,
//! created in advance, takes over; a retired generation is deleted, with all its instances,
//! once `max_jobs` answers have been noted after its retirement (the newest `max_jobs` answers
//! all live in newer generations) or its last answer is `max_age` old — and never sooner than
//! `hold` after its last answer, so that readers have acknowledged what it holds.
//!
//! The bus therefore keeps at least the newest `max_jobs` answers (up to about twice that).
//! Older jobs are answered from the job store when resubmitted (and noted again, on the current
//! generation). The caller notes an answer before writing it; a rotation between the note and
//! the write only moves the write to the newer generation.
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// Shortest time between a generation's last answer and its deletion (answers are
/// acknowledged within ~15 ms on loopback: heartbeat 10 ms plus the reader's response delay).
pub const HOLD: Duration = Duration::from_secs(1);

#[derive(Clone, Copy, Debug, PartialEq)]
struct Generation {
    number: u64,
    answers: u64,
    first: Option<Instant>,
    last: Option<Instant>,
    /// Answers noted on newer generations since this one was retired.
    answers_after: u64,
}

impl Generation {
    fn new(number: u64) -> Generation {
        Generation { number, answers: 0, first: None, last: None, answers_after: 0 }
    }
}

/// What the caller should do with the writers now (`Retention::due`).
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Due {
    /// Retire the current generation and start the next.
    pub rotate: bool,
    /// Delete the retired generations numbered up to this one.
    pub delete_up_to: Option<u64>,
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
        }
    }

    /// A job's final answer is about to be (re)published on the current generation.
    pub fn note(&mut self, now: Instant) {
        let g = &mut self.current;
        g.answers += 1;
        g.first.get_or_insert(now);
        g.last = Some(now);
        for r in &mut self.retired {
            r.answers_after += 1;
        }
    }

    /// Answers held on the bus (current and retired generations).
    pub fn len(&self) -> u64 {
        self.current.answers + self.retired.iter().map(|g| g.answers).sum::<u64>()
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

    /// Whether the current generation is full or too old, and which retired ones may go.
    pub fn due(&self, now: Instant) -> Due {
        let c = &self.current;
        let rotate = c.answers >= self.max_jobs || c.first.is_some_and(|t| now.saturating_duration_since(t) >= self.max_age);
        let mut delete_up_to = None;
        for g in &self.retired {
            let since_last = g.last.map_or(Duration::MAX, |t| now.saturating_duration_since(t));
            if since_last < self.hold || (g.answers_after < self.max_jobs && since_last < self.max_age) {
                break; // and so are the newer ones
            }
            delete_up_to = Some(g.number);
        }
        Due { rotate, delete_up_to }
    }

    /// The writers rotated: `retired` (the former current generation's number) is retired and
    /// `next` takes the answers from now on.
    pub fn rotated(&mut self, retired: u64, next: u64) {
        let mut old = std::mem::replace(&mut self.current, Generation::new(next));
        old.number = retired;
        self.retired.push_back(old);
    }

    /// The retired generations numbered up to `number` were deleted.
    pub fn deleted(&mut self, number: u64) {
        while self.retired.front().is_some_and(|g| g.number <= number) {
            let g = self.retired.pop_front().unwrap();
            self.deleted_answers += g.answers;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(t0: Instant, n: u64) -> Instant {
        t0 + Duration::from_millis(n)
    }

    #[test]
    fn a_full_generation_rotates_and_goes_once_the_window_and_the_hold_have_passed() {
        let t0 = Instant::now();
        let mut r = Retention::new(3, Duration::from_secs(3600), Duration::from_secs(1));
        for n in 0..2 {
            r.note(ms(t0, n));
        }
        assert_eq!(r.due(ms(t0, 10)), Due::default(), "2 of 3 answers");
        r.note(ms(t0, 2));
        assert_eq!(r.due(ms(t0, 10)), Due { rotate: true, delete_up_to: None });
        r.rotated(0, 1);
        assert_eq!((r.len(), r.retired_generations(), r.current_generation()), (3, 1, 1));
        r.note(ms(t0, 20));
        r.note(ms(t0, 21));
        assert_eq!(r.due(ms(t0, 5000)).delete_up_to, None, "only 2 answers after its retirement");
        r.note(ms(t0, 22));
        assert_eq!(r.due(ms(t0, 500)), Due { rotate: true, delete_up_to: None }, "held 1 s after its last answer");
        assert_eq!(r.due(ms(t0, 1002)), Due { rotate: true, delete_up_to: Some(0) });
        r.deleted(0);
        assert_eq!((r.len(), r.deleted_answers(), r.retired_generations()), (3, 3, 0));
    }

    #[test]
    fn the_age_limit_rotates_a_quiet_generation_and_deletes_an_old_one() {
        let t0 = Instant::now();
        let mut r = Retention::new(1000, Duration::from_secs(10), Duration::from_secs(1));
        r.note(t0);
        assert!(!r.due(t0 + Duration::from_secs(9)).rotate);
        assert!(r.due(t0 + Duration::from_secs(10)).rotate);
        r.rotated(0, 1);
        assert_eq!(r.due(t0 + Duration::from_secs(11)), Due { rotate: false, delete_up_to: Some(0) });
        // An empty generation never rotates on age, and an empty retired one goes at once.
        let mut e = Retention::new(1000, Duration::from_secs(10), Duration::from_secs(1));
        assert!(!e.due(t0 + Duration::from_secs(100)).rotate);
        e.rotated(4, 5);
        assert_eq!(e.due(t0).delete_up_to, Some(4));
    }

    #[test]
    fn generations_go_oldest_first_and_a_newer_one_waits_for_its_own_window() {
        let t0 = Instant::now();
        let mut r = Retention::new(2, Duration::from_secs(3600), Duration::from_secs(1));
        for (generation, at) in [(0u64, 0u64), (1, 10), (2, 20)] {
            r.note(ms(t0, at));
            r.note(ms(t0, at + 1));
            r.rotated(generation, generation + 1);
        }
        // Generation 0 has 4 answers after it, 1 has 2, 2 has none.
        assert_eq!(r.due(ms(t0, 2000)).delete_up_to, Some(1));
        r.deleted(1);
        assert_eq!((r.len(), r.deleted_answers(), r.retired_generations()), (2, 4, 1));
        assert_eq!(r.due(ms(t0, 2000)).delete_up_to, None);
    }
}
