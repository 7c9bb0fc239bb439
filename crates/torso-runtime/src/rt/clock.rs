//! The loop's clock: sleeping to absolute deadlines on the monotonic clock (`next += period`,
//! never `sleep(period)`, so lateness does not accumulate), behind a trait so tests drive the
//! loop with a clock they control.

use rustix::thread::clock_nanosleep_absolute;
use rustix::time::{ClockId, Timespec, clock_gettime};

/// A clock the loop sleeps on. Times are seconds from an origin of the clock's choosing.
pub trait Ticker {
    /// Now.
    fn now(&self) -> f64;
    /// Sleeps until `deadline` (returns at once when it has passed).
    fn sleep_until(&mut self, deadline: f64);
}

/// `CLOCK_MONOTONIC`, origin at creation.
#[derive(Debug)]
pub struct Monotonic {
    origin_ns: i128,
}

fn ns(t: Timespec) -> i128 {
    t.tv_sec as i128 * 1_000_000_000 + t.tv_nsec as i128
}

impl Monotonic {
    /// Starts the clock at 0.
    pub fn start() -> Monotonic {
        Monotonic {
            origin_ns: ns(clock_gettime(ClockId::Monotonic)),
        }
    }
}

impl Ticker for Monotonic {
    fn now(&self) -> f64 {
        (ns(clock_gettime(ClockId::Monotonic)) - self.origin_ns) as f64 * 1e-9
    }

    fn sleep_until(&mut self, deadline: f64) {
        if !deadline.is_finite() {
            return;
        }
        let target = self.origin_ns + (deadline * 1e9) as i128;
        let request = Timespec {
            tv_sec: (target.div_euclid(1_000_000_000)) as _,
            tv_nsec: (target.rem_euclid(1_000_000_000)) as _,
        };
        // A signal interrupts the sleep: sleep again to the same deadline.
        while let Err(rustix::io::Errno::INTR) =
            clock_nanosleep_absolute(ClockId::Monotonic, &request)
        {}
    }
}

/// A bare absolute-deadline sleep loop with nothing else in it: the reference the runtime's
/// wake-up jitter is compared with. Returns each wake-up's lateness (s).
pub fn bare_wakeups(rate_hz: f64, n: usize) -> Vec<f64> {
    let mut clock = Monotonic::start();
    let period = 1.0 / rate_hz;
    let mut late = Vec::with_capacity(n);
    let mut deadline = clock.now() + period;
    for _ in 0..n {
        clock.sleep_until(deadline);
        late.push((clock.now() - deadline).max(0.0));
        deadline += period;
    }
    late
}
