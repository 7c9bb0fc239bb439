//! The bending rate for the fall rule (SAF-3), measured on arrival times that a radio link
//! bends.
//!
//! The IMUs report over Bluetooth, and the controller knows when a sample *arrived*, not when
//! it was *taken*. A sample never arrives before it is taken, and on a steady link every sample
//! is late by about the same latency, so a rate measured between two arrivals at least a
//! window apart (`[safety] fall_rate_window_s`, by default [`RATE_WINDOW_S`]) is the true rate
//! but for the jitter: with the link's lateness varying by `J`, by up to `1 + J / window` (1.75×
//! for the simulated link's 15 ms over 20 ms; a longer window reads less of it and judges a
//! fall's onset within two windows). A radio gap breaks that: the
//! samples the sensor made during the silence are held and then delivered together, and the
//! loop, which takes the newest sample each step, may take an old one at the gap's end and the
//! newest a step later. Measured from that old sample, a window of 20 ms of arrival time spans
//! up to the whole gap of sensor time: up to `1 + gap / window` times the true rate (6× for a
//! 100 ms gap), a false emergency stop at full deceleration with a rider aboard.
//!
//! The cure without the sensors' own clocks: a sample that arrives after a silence longer
//! than [`GAP_S`] (on either IMU) may be late, and so may every sample delivered for as long
//! again, while the held ones drain. During that *hold* the rate is measured from the last
//! sample before the gap (an on-time anchor); measured from an on-time anchor to a late
//! sample, the arrival span is at least the sensor span, so the rate can only be understated,
//! never overstated. When the hold is over, the sample then delivered becomes the anchor. A
//! hold lasts at most the input timeout (`imu_timeout_s`): a longer silence is a stale input
//! (SAF-4) and stops the device anyway.
//!
//! What it costs: for up to a gap's length after a gap, the rate is averaged over the gap and
//! the hold (the anchor is held at most twice the input timeout, then moves on the next
//! sample a window later, even on a link that keeps stalling), so a fall that begins in a gap is
//! judged on its mean rate since the gap began; the fall angle (SAF-3's other half) is judged
//! on every sample as before.

/// The default of `[safety] fall_rate_window_s`: the bending rate (SAF-3) is measured over at
/// least this much arrival time (s), two bar samples at 100 Hz.
pub const RATE_WINDOW_S: f64 = 0.02;

/// A silence longer than this (s) between two samples of one IMU is a link gap: three sample
/// periods at 100 Hz (a steady stream with the loop's phase and jitter stays below it; a hold
/// started by a slow sample only lengthens the window).
pub const GAP_S: f64 = 0.03;

/// The bending rate between bar samples, gap-aware (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BendRate {
    /// The anchor: a bend (rad) and the time it arrived (s).
    anchor: Option<(f64, f64)>,
    /// Until this time (s) samples may be late: the anchor stays.
    hold_until: f64,
    /// The last rate measured (rad/s).
    rate: f64,
}

impl Default for BendRate {
    fn default() -> Self {
        BendRate {
            anchor: None,
            hold_until: f64::NEG_INFINITY,
            rate: 0.0,
        }
    }
}

impl BendRate {
    /// A meter that has seen no sample.
    pub fn new() -> Self {
        Self::default()
    }

    /// A sample of one IMU arrived at `now`, `silence` seconds after that IMU's previous one.
    /// A silence longer than [`GAP_S`] holds the anchor for as long again (at most
    /// `max_hold_s`), from `now`; gaps in a row hold it for at most `2 · max_hold_s` from the
    /// time it arrived (a link that keeps stalling must not freeze the anchor, and the rate with
    /// it, for good).
    pub fn arrived(&mut self, silence: f64, now: f64, max_hold_s: f64) {
        if silence > GAP_S {
            let hold = if silence < max_hold_s {
                silence
            } else {
                max_hold_s
            };
            let mut until = now + hold;
            if let Some((_, at)) = self.anchor
                && until > at + 2.0 * max_hold_s
            {
                until = at + 2.0 * max_hold_s;
            }
            if until > self.hold_until {
                self.hold_until = until;
            }
        }
    }

    /// A fresh bar sample: the bend `theta` (rad) at `now`, the rate measured over at least
    /// `window` s. Returns the rate (rad/s), which is also kept for the steps without a bar
    /// sample.
    pub fn sample(&mut self, theta: f64, now: f64, window: f64) -> f64 {
        match self.anchor {
            None => self.anchor = Some((theta, now)),
            Some((prev, at)) if now - at >= window => {
                self.rate = (theta - prev) / (now - at);
                if now >= self.hold_until {
                    self.anchor = Some((theta, now));
                }
            }
            Some(_) => {}
        }
        self.rate
    }

    /// The last rate measured (rad/s).
    pub fn rate(&self) -> f64 {
        self.rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: f64 = RATE_WINDOW_S;

    #[test]
    fn a_steady_stream_reads_its_rate() {
        let mut r = BendRate::new();
        for k in 0..10 {
            let t = 0.01 * k as f64;
            r.arrived(0.01, t, 0.1);
            r.sample(2.0 * t, t, W);
        }
        assert!((r.rate() - 2.0).abs() < 1e-9, "{}", r.rate());
    }

    #[test]
    fn a_gap_keeps_the_anchor_before_it_for_as_long_again() {
        let mut r = BendRate::new();
        r.sample(0.0, 0.0, W);
        r.sample(0.02, 0.02, W);
        // 60 ms of silence, then a sample taken at 0.03 s (1 rad/s true rate).
        r.arrived(0.06, 0.08, 0.1);
        let first = r.sample(0.03, 0.08, W);
        assert!((first - 0.01 / 0.06).abs() < 1e-9, "{first}");
        // The newest one a step later: measured from 0.02, not from the late sample.
        let next = r.sample(0.09, 0.09, W);
        assert!((next - 1.0).abs() < 1e-9, "{next}");
        // After the hold (0.08 + 0.06) the anchor moves on.
        r.sample(0.14, 0.14, W);
        let after = r.sample(0.16, 0.16, W);
        assert!((after - 1.0).abs() < 1e-9, "{after}");
    }

    #[test]
    fn a_link_that_keeps_stalling_does_not_freeze_the_anchor() {
        // A sample every 40 ms (each after a "gap"), the bend at 1 rad/s, then at 4 rad/s from
        // t = 1 s: within two holds and a window of the change, the rate reads the new one.
        let mut r = BendRate::new();
        let mut theta = 0.0;
        let mut read_at_2s = 0.0;
        for k in 1..=50 {
            let t = 0.04 * k as f64;
            theta += if t <= 1.0 { 0.04 } else { 0.16 };
            r.arrived(0.04, t, 0.1);
            read_at_2s = r.sample(theta, t, W);
        }
        assert!((read_at_2s - 4.0).abs() < 1e-6, "{read_at_2s}");
    }

    #[test]
    fn a_hold_lasts_at_most_the_given_bound() {
        let mut r = BendRate::new();
        r.sample(0.0, 0.0, W);
        r.arrived(5.0, 5.0, 0.1);
        r.sample(0.0, 5.0, W);
        // The hold ends at 5.1: the sample at 5.2 becomes the anchor.
        r.sample(1.0, 5.2, W);
        let v = r.sample(1.4, 5.3, W);
        assert!((v - 4.0).abs() < 1e-6, "{v}");
    }
}
