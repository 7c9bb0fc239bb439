//! The bending rate for the fall rule (SAF-3), measured on arrival times that a radio link
//! bends.
//!
//! The IMUs report over Bluetooth, and the controller knows when a sample *arrived*, not when
//! it was *taken*. A sample never arrives before it is taken; call what it arrives beyond the
//! link's usual latency its *lateness* (never negative). Measured between an older sample `a`
//! and the newest `c`, the rate is `Δθ / (Δtaken + late_c − late_a)`: overstated exactly when
//! `a` was later than `c`, and never when `a` was on time. So the rate is taken between the
//! newest bar sample and several older ones (kept in a ring of [`RING`] samples), and the one
//! nearest zero is reported: it is overstated only if every one of those older samples was
//! later than the newest.
//!
//! Which older samples: on a steady link, those that arrived between one and two windows ago
//! (`[safety] fall_rate_window_s`, by default [`RATE_WINDOW_S`]): one late sample among them
//! (the link's jitter) is outvoted by an on-time one. After a *silence* longer than [`GAP_S`] on
//! either IMU (a link gap: the samples made in it are held and delivered late, oldest first, as
//! the loop takes one per step; a silent base pairs a stale chair with a fresh bar) the link is
//! *suspect* for twice the silence (the held samples drain), and every sample back to the
//! start of the silence is a candidate, at most `2 · imu_timeout_s` + a window old. Silences
//! that overlap reach back to the earliest still in force, and each expires on its own, so a
//! link that keeps stalling keeps a reach of a few silences, not a growing one. A silence
//! longer than `imu_timeout_s` is a stale input (SAF-4) and stops the device anyway.
//!
//! What it cannot do (arrival times alone cannot tell a late sample from a fast bend): a link
//! that falls behind by single missed steps (each silence 20 ms, below [`GAP_S`]) and then
//! catches up reads `(3 + L) / 3` times the true rate for a lag of `L` steps (an independent
//! review: 105 °/s read as 210 °/s after a 30 ms lag, 125 °/s after 20 ms); so does a backlog
//! still late when its suspicion ends (twice the silence), or a base sample paired late while
//! the chair pitches. The IMUs' own sample counters would end this (not used yet: the LPMS
//! counter's units are unconfirmed on the real sensor). The ring holds [`RING`] samples: at
//! 100 Hz 1.28 s; a faster IMU or a longer `imu_timeout_s` caps the reach at what it holds.
//!
//! What it costs: a rate measured over a longer span is the mean over that span, and a fall's
//! rate grows, so the rule fires later: on a steady link within two windows of a rate step
//! (instead of one; a 400 °/s fall from rest is caught 20 ms after its onset); while the link
//! is suspect, within the candidate span (the reach of the silences in force; the fall is then
//! caught at about `fall_rate_deg_s × span`: a 400 °/s fall 110 ms after its onset, at 44°, on
//! a link that keeps stalling). The fall angle (SAF-3's other half) is judged on every sample
//! regardless.

/// The default of `[safety] fall_rate_window_s`: the bending rate (SAF-3) is measured over at
/// least this much arrival time (s), two bar samples at 100 Hz.
pub const RATE_WINDOW_S: f64 = 0.02;

/// A silence longer than this (s) between two samples of one IMU is a link gap: between two and
/// three sample periods at 100 Hz (a 100 Hz stream taken by a 100 Hz loop leaves 20 ms now and
/// then; a gap counted where there was none only widens the candidates).
pub const GAP_S: f64 = 0.025;

/// Bar samples kept (at 100 Hz, 1.28 s; the candidates' reach is at most what they cover).
pub const RING: usize = 128;

/// Times closer than this (s) are equal: the controller's clock adds up steps in floating point.
const TOLERANCE_S: f64 = 1e-6;

/// The bending rate between bar samples, lateness-aware (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BendRate {
    /// Bar samples: the bend (rad) and when it arrived (s); `ring[head]` the newest.
    ring: [(f64, f64); RING],
    len: usize,
    head: usize,
    window: f64,
    max_span: f64,
    /// The silences the link is suspect for: `(began, until)` (s), each for twice its own
    /// length from its end; unused slots are `(∞, −∞)`.
    suspect: [(f64, f64); SILENCES],
    rate: f64,
}

/// Silences remembered at once (the oldest-ending is replaced when all are in use).
const SILENCES: usize = 8;

impl BendRate {
    /// A meter measuring over at least `window` s, whose link gaps last at most
    /// `imu_timeout_s` (longer ones are stale inputs).
    pub fn new(window: f64, imu_timeout_s: f64) -> Self {
        BendRate {
            ring: [(0.0, 0.0); RING],
            len: 0,
            head: 0,
            window,
            max_span: 2.0 * imu_timeout_s + window,
            suspect: [(f64::INFINITY, f64::NEG_INFINITY); SILENCES],
            rate: 0.0,
        }
    }

    /// A sample of one IMU arrived at `now`, `silence` seconds after that IMU's previous one.
    /// A silence longer than [`GAP_S`] makes the link suspect for twice as long, with the
    /// bar samples from before it as candidates. Each silence expires on its own: silences that
    /// overlap reach back to the earliest still in force, and no further.
    pub fn arrived(&mut self, silence: f64, now: f64) {
        if !(silence > GAP_S) {
            return;
        }
        let entry = (now - silence, now + (2.0 * silence).min(self.max_span));
        // The slot that ends first (an expired or unused one among them).
        let mut slot = 0;
        for (i, e) in self.suspect.iter().enumerate() {
            if e.1 < self.suspect[slot].1 {
                slot = i;
            }
        }
        self.suspect[slot] = entry;
    }

    /// Where the candidates reach back to at `now`: the start of the earliest silence still in
    /// force (`None`: the link is not suspect).
    fn reach(&self, now: f64) -> Option<f64> {
        self.suspect
            .iter()
            .filter(|e| now < e.1)
            .map(|e| e.0)
            .fold(None, |m: Option<f64>, b| Some(m.map_or(b, |m| m.min(b))))
    }

    /// A fresh bar sample: the bend `theta` (rad) at `now`. Returns the rate (rad/s), which is
    /// also kept for the steps without a bar sample (and while no older sample is a window
    /// old).
    pub fn sample(&mut self, theta: f64, now: f64) -> f64 {
        // The oldest candidate's age: two windows, or back to before the silence.
        let span = match self.reach(now) {
            Some(from) => (now - from).clamp(2.0 * self.window, self.max_span),
            None => 2.0 * self.window,
        };
        let mut best: Option<f64> = None;
        for k in 0..self.len {
            let (th, at) = self.ring[(self.head + RING - k) % RING];
            let age = now - at;
            if age > span + TOLERANCE_S {
                break;
            }
            if age + TOLERANCE_S >= self.window {
                let r = (theta - th) / age;
                // NaN (a non-finite bend) wins: it must not be outvoted.
                best = match best {
                    Some(b) if b.is_nan() => Some(b),
                    Some(b) if !r.is_nan() && libm::fabs(r) >= libm::fabs(b) => Some(b),
                    _ => Some(r),
                };
            }
        }
        if let Some(r) = best {
            self.rate = r;
        }
        self.head = (self.head + 1) % RING;
        self.ring[self.head] = (theta, now);
        self.len = (self.len + 1).min(RING);
        self.rate
    }

    /// The last rate measured (rad/s).
    pub fn rate(&self) -> f64 {
        self.rate
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec::Vec;

    const W: f64 = RATE_WINDOW_S;
    const TIMEOUT: f64 = 0.1;

    /// A 100 Hz stream of a bend `theta(taken)` where `taken(k)` says which sample the step
    /// `k` delivers (`None`: none); returns the rates read.
    fn stream(
        n: usize,
        theta: impl Fn(f64) -> f64,
        taken: impl Fn(usize) -> Option<usize>,
    ) -> Vec<f64> {
        let mut r = BendRate::new(W, TIMEOUT);
        let mut last: Option<f64> = None;
        let mut out = Vec::new();
        for k in 0..n {
            let now = 1000.0 + 0.01 * k as f64;
            if let Some(j) = taken(k) {
                if let Some(at) = last {
                    r.arrived(now - at, now);
                }
                last = Some(now);
                r.sample(theta(1000.0 + 0.01 * j as f64), now);
            }
            out.push(r.rate());
        }
        out
    }

    #[test]
    fn a_steady_stream_reads_its_rate() {
        let rates = stream(20, |t| 2.0 * t, Some);
        assert!((rates[19] - 2.0).abs() < 1e-6, "{}", rates[19]);
    }

    #[test]
    fn an_old_sample_at_a_gap_s_end_is_not_a_fast_bend() {
        // 1 rad/s; silent for steps 11–15, then the sample of step 11, the newest after.
        let rates = stream(
            40,
            |t| t,
            |k| match k {
                11..=15 => None,
                16 => Some(11),
                _ => Some(k),
            },
        );
        let top = rates.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        assert!(top <= 1.0 + 1e-6, "{top}");
    }

    #[test]
    fn a_backlog_that_drains_slowly_is_not_a_fast_bend() {
        // Silent 40 ms, then delivered 40 ms late for 60 ms, then on time.
        let rates = stream(
            40,
            |t| t,
            |k| match k {
                11..=14 => None,
                15..=20 => Some(k - 4),
                _ => Some(k),
            },
        );
        let top = rates.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        assert!(top <= 1.0 + 1e-6, "{top}");
    }

    #[test]
    fn a_link_that_keeps_stalling_is_not_a_fast_bend() {
        let rates = stream(
            400,
            |t| t,
            |k| match k % 9 {
                2..=5 => None,
                6 => Some(k - 4),
                _ => Some(k),
            },
        );
        let top = rates.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        assert!(top <= 1.0 + 1e-6, "{top}");
    }

    #[test]
    fn one_late_sample_without_a_gap_is_outvoted() {
        // Every seventh step delivers the sample of the step before (10 ms late).
        let rates = stream(200, |t| t, |k| Some(if k % 7 == 3 { k - 1 } else { k }));
        let top = rates.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        assert!(top <= 1.0 + 1e-6, "{top}");
    }

    #[test]
    fn the_suspicion_ends_twice_the_silence_after_it() {
        // A 60 ms silence at a standstill, then a rate step at step 40 (1 rad/s): the gap ended
        // at step 16, the suspicion 120 ms later (step 28), so the step is read over the
        // steady link's candidates (two windows), within two windows of it.
        let bend = |t: f64| if t < 1000.395 { 0.0 } else { t - 1000.395 };
        let rates = stream(60, bend, |k| match k {
            11..=15 => None,
            _ => Some(k),
        });
        assert!(rates[43] > 0.3, "{:?}", &rates[38..46]);
        // Kept suspect for longer, the candidates would reach back before the step.
        let suspect = stream(60, bend, |k| match k {
            11..=15 | 31..=35 => None,
            _ => Some(k),
        });
        assert!(suspect[43] < rates[43], "{} {}", suspect[43], rates[43]);
    }

    #[test]
    fn overlapping_silences_reach_back_to_the_earliest_in_force_and_expire_on_their_own() {
        let mut r = BendRate::new(W, TIMEOUT);
        // 60 ms silence ending at 1.0 (in force to 1.12), 30 ms one ending at 1.05 (to 1.11).
        r.arrived(0.06, 1.0);
        r.arrived(0.03, 1.05);
        assert_eq!(r.reach(1.06), Some(1.0 - 0.06));
        // A link that keeps stalling does not keep the first reach: silences of 30 ms every
        // 40 ms reach back about three of them, never to the first.
        for k in 0..50 {
            r.arrived(0.03, 1.2 + 0.04 * k as f64);
        }
        let now = 1.2 + 0.04 * 49.0;
        let from = r.reach(now).unwrap();
        assert!(now - from < 0.1 + 1e-9, "{}", now - from);
    }

    #[test]
    fn a_base_gap_makes_the_link_suspect_too() {
        let mut r = BendRate::new(W, TIMEOUT);
        for k in 0..10 {
            let t = 0.01 * k as f64;
            r.sample(t, t);
        }
        // The base was silent for 60 ms: the bar sample at 0.10 is paired with a late base.
        r.arrived(0.06, 0.10);
        assert_eq!(r.reach(0.2), Some(0.10 - 0.06));
        assert_eq!(r.reach(0.23), None);
    }

    #[test]
    fn a_non_finite_bend_is_not_outvoted() {
        let mut r = BendRate::new(W, TIMEOUT);
        for k in 0..5 {
            r.sample(0.0, 0.01 * k as f64);
        }
        assert!(r.sample(f64::NAN, 0.05).is_nan());
    }
}
