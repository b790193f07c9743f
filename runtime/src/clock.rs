//! Clocks: where a process reads "now".
//!
//! Time is a [`Duration`] since the clock's origin, so the same code runs on
//! the wall clock of the rig and on the virtual clock of the deterministic
//! scheduler. Nanoseconds as `u64` cover 584 years, far past any run.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// A source of the current time, as a duration since the clock's origin.
pub trait Clock: Send + Sync + 'static {
    fn now(&self) -> Duration;
}

/// The monotonic system clock (`Instant`), counted from its creation.
#[derive(Clone, Copy, Debug)]
pub struct SystemClock {
    origin: Instant,
}

impl SystemClock {
    pub fn new() -> Self {
        SystemClock {
            origin: Instant::now(),
        }
    }

    /// The `Instant` that `t` on this clock stands for (for blocking waits).
    pub fn instant_at(&self, t: Duration) -> Instant {
        self.origin + t
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for SystemClock {
    fn now(&self) -> Duration {
        self.origin.elapsed()
    }
}

/// A clock that moves only when told to. Clones share the same time.
#[derive(Clone, Debug, Default)]
pub struct VirtualClock {
    nanos: Arc<AtomicU64>,
}

impl VirtualClock {
    /// A virtual clock at zero.
    pub fn new() -> Self {
        Self::default()
    }

    /// Move to `t`. Time never goes back: an earlier `t` is ignored and
    /// `false` returned.
    pub fn set(&self, t: Duration) -> bool {
        let target = to_nanos(t);
        let previous = self.nanos.fetch_max(target, Ordering::SeqCst);
        previous <= target
    }

    /// Move forward by `d`.
    pub fn advance(&self, d: Duration) {
        self.nanos.fetch_add(to_nanos(d), Ordering::SeqCst);
    }
}

impl Clock for VirtualClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.nanos.load(Ordering::SeqCst))
    }
}

/// Nanoseconds of `d`, saturating at `u64::MAX`.
pub fn to_nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn virtual_clock_moves_only_forward() {
        let clock = VirtualClock::new();
        let other = clock.clone();
        assert_eq!(clock.now(), Duration::ZERO);
        clock.advance(Duration::from_millis(5));
        assert_eq!(other.now(), Duration::from_millis(5));
        assert!(!clock.set(Duration::from_millis(1)));
        assert_eq!(clock.now(), Duration::from_millis(5));
        assert!(clock.set(Duration::from_secs(2)));
        assert_eq!(other.now(), Duration::from_secs(2));
    }

    #[test]
    fn system_clock_is_monotonic() {
        let clock = SystemClock::new();
        let a = clock.now();
        let b = clock.now();
        assert!(b >= a);
        assert!(clock.instant_at(b) >= clock.instant_at(a));
    }
}
