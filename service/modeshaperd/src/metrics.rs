//! Counters and the job latency histogram, rendered in the Prometheus text format.
use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::sync::{Arc, Mutex};

use crate::bus::State;

/// Upper bounds (seconds) of the latency histogram: from sub-millisecond small jobs to
/// optimisation studies of minutes.
const BUCKETS: [f64; 17] = [0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0, 300.0];

const FINAL_STATES: [State; 5] = [State::Succeeded, State::Failed, State::Cancelled, State::TimedOut, State::Rejected];

#[derive(Default)]
pub struct Metrics {
    pub queued: AtomicU64,
    pub running: AtomicU64,
    pub received: AtomicU64,
    pub store_hits: AtomicU64,
    /// Finished jobs the job store deleted under its retention (the store thread counts them).
    pub store_pruned: Arc<AtomicU64>,
    /// Answers held on the bus (current and retired writer generations).
    pub bus_retained: AtomicU64,
    /// Answers whose writer generation was deleted (the retention window moved past them).
    pub bus_released: AtomicU64,
    /// New generations of status and result writers started.
    pub bus_rotations: AtomicU64,
    /// Retired generations of state writers not deleted yet (they still hold retained jobs).
    pub bus_retired_generations: AtomicU64,
    finished: [AtomicU64; 5],
    rejected: Mutex<BTreeMap<String, u64>>,
    buckets: [AtomicU64; 17],
    latency_count: AtomicU64,
    latency_sum_us: AtomicU64,
}

impl Metrics {
    /// Metrics whose `store_pruned` is the job store's counter.
    pub fn with_store_pruned(store_pruned: Arc<AtomicU64>) -> Metrics {
        Metrics { store_pruned, ..Metrics::default() }
    }

    pub fn finished(&self, state: State) {
        if let Some(i) = FINAL_STATES.iter().position(|s| *s == state) {
            self.finished[i].fetch_add(1, Relaxed);
        }
    }

    pub fn completed(&self) -> u64 {
        self.finished.iter().map(|c| c.load(Relaxed)).sum()
    }

    pub fn rejected(&self, code: &str) {
        self.finished(State::Rejected);
        *self.rejected.lock().unwrap().entry(code.to_string()).or_default() += 1;
    }

    /// Time from the request's arrival to its reply.
    pub fn observe_latency(&self, seconds: f64) {
        for (i, bound) in BUCKETS.iter().enumerate() {
            if seconds <= *bound {
                self.buckets[i].fetch_add(1, Relaxed);
            }
        }
        self.latency_count.fetch_add(1, Relaxed);
        self.latency_sum_us.fetch_add((seconds * 1e6) as u64, Relaxed);
    }

    pub fn render(&self, queue_capacity: u32, workers: u32) -> String {
        let mut out = String::new();
        let gauge = |out: &mut String, name: &str, help: &str, v: u64| {
            let _ = writeln!(out, "# HELP {name} {help}\n# TYPE {name} gauge\n{name} {v}");
        };
        gauge(&mut out, "modeshaperd_queue_depth", "Jobs admitted and waiting for a worker.", self.queued.load(Relaxed));
        gauge(&mut out, "modeshaperd_running_jobs", "Jobs running on a worker.", self.running.load(Relaxed));
        gauge(&mut out, "modeshaperd_queue_capacity", "Queue depth at which new jobs are answered busy.", queue_capacity as u64);
        gauge(&mut out, "modeshaperd_workers", "Engine worker threads.", workers as u64);
        let _ = writeln!(out, "# HELP modeshaperd_requests_total Job requests received.\n# TYPE modeshaperd_requests_total counter");
        let _ = writeln!(out, "modeshaperd_requests_total {}", self.received.load(Relaxed));
        let _ = writeln!(out, "# HELP modeshaperd_jobs_total Jobs by final state.\n# TYPE modeshaperd_jobs_total counter");
        for (i, s) in FINAL_STATES.iter().enumerate() {
            let _ = writeln!(out, "modeshaperd_jobs_total{{state=\"{}\"}} {}", s.name(), self.finished[i].load(Relaxed));
        }
        let _ = writeln!(out, "# HELP modeshaperd_rejected_total Requests answered with an error before running, by code.");
        let _ = writeln!(out, "# TYPE modeshaperd_rejected_total counter");
        for (code, n) in self.rejected.lock().unwrap().iter() {
            let _ = writeln!(out, "modeshaperd_rejected_total{{code=\"{code}\"}} {n}");
        }
        let _ = writeln!(out, "# HELP modeshaperd_store_hits_total Requests answered from the job store without recomputing.");
        let _ = writeln!(out, "# TYPE modeshaperd_store_hits_total counter\nmodeshaperd_store_hits_total {}", self.store_hits.load(Relaxed));
        let _ = writeln!(out, "# HELP modeshaperd_store_pruned_total Finished jobs deleted from the job store by its retention.");
        let _ = writeln!(out, "# TYPE modeshaperd_store_pruned_total counter\nmodeshaperd_store_pruned_total {}", self.store_pruned.load(Relaxed));
        gauge(
            &mut out,
            "modeshaperd_bus_retained_jobs",
            "Finished jobs whose status and result are kept on the bus (bus_retention_jobs, bus_retention_s).",
            self.bus_retained.load(Relaxed),
        );
        let _ = writeln!(out, "# HELP modeshaperd_bus_released_total Answers removed from the bus with their writer generation (answered from the store if resubmitted).");
        let _ = writeln!(out, "# TYPE modeshaperd_bus_released_total counter\nmodeshaperd_bus_released_total {}", self.bus_released.load(Relaxed));
        let _ = writeln!(out, "# HELP modeshaperd_bus_rotations_total New generations of status and result writers started.");
        let _ = writeln!(out, "# TYPE modeshaperd_bus_rotations_total counter\nmodeshaperd_bus_rotations_total {}", self.bus_rotations.load(Relaxed));
        gauge(
            &mut out,
            "modeshaperd_bus_retired_writer_generations",
            "Retired generations of status and result writers still holding retained jobs.",
            self.bus_retired_generations.load(Relaxed),
        );
        let name = "modeshaperd_job_latency_seconds";
        let _ = writeln!(out, "# HELP {name} Request arrival to reply, queueing and the job store included.\n# TYPE {name} histogram");
        for (i, bound) in BUCKETS.iter().enumerate() {
            let _ = writeln!(out, "{name}_bucket{{le=\"{bound}\"}} {}", self.buckets[i].load(Relaxed));
        }
        let count = self.latency_count.load(Relaxed);
        let _ = writeln!(out, "{name}_bucket{{le=\"+Inf\"}} {count}");
        let _ = writeln!(out, "{name}_sum {}", self.latency_sum_us.load(Relaxed) as f64 / 1e6);
        let _ = writeln!(out, "{name}_count {count}");
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_buckets_are_cumulative() {
        let m = Metrics::default();
        m.observe_latency(0.0003);
        m.observe_latency(0.002);
        m.observe_latency(1000.0);
        let text = m.render(8, 2);
        assert!(text.contains("modeshaperd_job_latency_seconds_bucket{le=\"0.0005\"} 1\n"), "{text}");
        assert!(text.contains("modeshaperd_job_latency_seconds_bucket{le=\"0.0025\"} 2\n"));
        assert!(text.contains("modeshaperd_job_latency_seconds_bucket{le=\"300\"} 2\n"));
        assert!(text.contains("modeshaperd_job_latency_seconds_bucket{le=\"+Inf\"} 3\n"));
        assert!(text.contains("modeshaperd_job_latency_seconds_count 3\n"));
    }

    #[test]
    fn rejections_count_by_code_and_as_a_final_state() {
        let m = Metrics::default();
        m.rejected("busy");
        m.rejected("busy");
        m.rejected("invalid_json");
        let text = m.render(8, 2);
        assert!(text.contains("modeshaperd_rejected_total{code=\"busy\"} 2\n"));
        assert!(text.contains("modeshaperd_jobs_total{state=\"rejected\"} 3\n"));
    }
}
