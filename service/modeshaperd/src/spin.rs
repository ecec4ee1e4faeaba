//! Bounded busy waits before a thread sleeps on an empty queue (`idle_spin_us`): a sleeping
//! thread is woken tens of µs later, more when its vCPU has gone idle, and a small job crosses
//! two or three hand-offs (engine, store, publisher).

use std::time::{Duration, Instant};

/// Tries `attempt` until it gives something or `spin` has passed (none when `spin` is zero).
pub fn spin_for<R>(spin: Duration, mut attempt: impl FnMut() -> Option<R>) -> Option<R> {
    if spin.is_zero() {
        return None;
    }
    let until = Instant::now() + spin;
    loop {
        if let Some(r) = attempt() {
            return Some(r);
        }
        if Instant::now() >= until {
            return None;
        }
        std::hint::spin_loop();
    }
}
