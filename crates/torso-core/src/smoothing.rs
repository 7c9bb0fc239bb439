//! Command smoothing (SPEC §1 step 9, erratum E8).
//!
//! The paper's `v' = v + k_d·v̇·Δt` with `k_d = −0.9` is read as a first-order low-pass,
//! `v'_n = v'_(n−1) + a(v_n − v'_(n−1))`, `a = 1 − exp(−dt/τ)` ([`SmoothingMode::Ema`]); the
//! literal two-tap reading `v'_n = 0.1 v_n + 0.9 v_(n−1)` is [`SmoothingMode::Fir`];
//! [`SmoothingMode::None`] passes the command through. `v` and `w` are filtered alike.

/// Which smoothing filter runs on the command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum SmoothingMode {
    /// Exponential moving average with time constant `τ`, independent of the loop rate.
    #[default]
    Ema,
    /// The literal two-tap FIR `0.1·v_n + 0.9·v_(n−1)` (its result depends on the loop rate).
    Fir,
    /// No smoothing.
    None,
}

/// Below this distance (m/s or rad/s) the EMA output snaps to its input.
pub const SNAP: f64 = 1e-6;

/// Weight of the newest sample in the two-tap FIR.
pub const FIR_NEW_WEIGHT: f64 = 0.1;

/// The smoothing filter's state for `(v, w)`; starts at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smoother {
    mode: SmoothingMode,
    tau_s: f64,
    out: [f64; 2],
    prev_in: [f64; 2],
}

impl Smoother {
    /// A filter at rest (`v = w = 0`).
    pub fn new(mode: SmoothingMode, tau_s: f64) -> Self {
        Smoother {
            mode,
            tau_s,
            out: [0.0; 2],
            prev_in: [0.0; 2],
        }
    }

    /// Filters one command `(v, w)` taken `dt_s` after the previous one.
    ///
    /// A non-finite input or a non-positive or non-finite `dt` holds the previous output (the
    /// supervisor decides what happens to motion then); the state never becomes non-finite.
    pub fn step(&mut self, v: f64, w: f64, dt_s: f64) -> (f64, f64) {
        let input = [v, w];
        if !(v.is_finite() && w.is_finite() && dt_s.is_finite() && dt_s > 0.0) {
            return (self.out[0], self.out[1]);
        }
        match self.mode {
            SmoothingMode::None => self.out = input,
            SmoothingMode::Fir => {
                for k in 0..2 {
                    self.out[k] =
                        FIR_NEW_WEIGHT * input[k] + (1.0 - FIR_NEW_WEIGHT) * self.prev_in[k];
                }
            }
            SmoothingMode::Ema => {
                let a = 1.0 - libm::exp(-dt_s / self.tau_s);
                for k in 0..2 {
                    self.out[k] += a * (input[k] - self.out[k]);
                    // An EMA only approaches its input; snap the last micro-step so a stop
                    // ends at exactly zero and the device can be seen to be at rest.
                    if libm::fabs(input[k] - self.out[k]) < SNAP {
                        self.out[k] = input[k];
                    }
                }
            }
        }
        self.prev_in = input;
        (self.out[0], self.out[1])
    }

    /// Sets the filter state to `(v, w)` (e.g. to the supervisor's limited command, so the
    /// filter never holds a speed the device is not doing).
    pub fn reset_to(&mut self, v: f64, w: f64) {
        self.out = [v, w];
        self.prev_in = [v, w];
    }

    /// The last output.
    pub fn output(&self) -> (f64, f64) {
        (self.out[0], self.out[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ema_matches_the_papers_a_at_100_hz() {
        // τ = 0.0949 s at dt = 0.01 s gives a = 1 − e^(−0.01/0.0949) ≈ 0.1000.
        let mut s = Smoother::new(SmoothingMode::Ema, 0.0949);
        let (v, w) = s.step(1.0, -2.0, 0.01);
        assert!((v - 0.1).abs() < 5e-4, "{v}");
        assert!((w + 0.2).abs() < 1e-3, "{w}");
    }

    #[test]
    fn ema_is_rate_independent() {
        // One second of a unit step reaches 1 − e^(−1/τ) whatever the step size.
        let tau = 0.25;
        for (dt, n) in [(0.01, 100), (0.005, 200), (0.05, 20)] {
            let mut s = Smoother::new(SmoothingMode::Ema, tau);
            let mut v = 0.0;
            for _ in 0..n {
                v = s.step(1.0, 0.0, dt).0;
            }
            assert!(
                (v - (1.0 - (-1.0f64 / tau).exp())).abs() < 1e-9,
                "dt={dt} v={v}"
            );
        }
    }

    #[test]
    fn fir_is_the_literal_two_tap_reading() {
        let mut s = Smoother::new(SmoothingMode::Fir, 0.0949);
        assert!((s.step(1.0, 0.0, 0.01).0 - 0.1).abs() < 1e-15);
        // Second sample: 0.1·0.5 + 0.9·1.0.
        assert!((s.step(0.5, 0.0, 0.01).0 - 0.95).abs() < 1e-15);
        // Rate-dependent by construction: dt does not enter.
        assert!((s.step(0.5, 0.0, 1.0).0 - 0.5).abs() < 1e-15);
    }

    #[test]
    fn ema_reaches_zero_exactly() {
        let mut s = Smoother::new(SmoothingMode::Ema, 0.0949);
        s.reset_to(1.0, -1.0);
        let mut n = 0;
        while s.output() != (0.0, 0.0) {
            s.step(0.0, 0.0, 0.01);
            n += 1;
            assert!(n < 1000, "never reached zero: {:?}", s.output());
        }
        // ln(1e6)/ln(1/0.9) ≈ 131 steps.
        assert!((125..140).contains(&n), "{n}");
    }

    #[test]
    fn none_passes_through() {
        let mut s = Smoother::new(SmoothingMode::None, 0.0949);
        assert_eq!(s.step(0.7, -0.3, 0.01), (0.7, -0.3));
    }

    #[test]
    fn bad_input_or_dt_holds_the_output() {
        let mut s = Smoother::new(SmoothingMode::Ema, 0.1);
        let first = s.step(1.0, 1.0, 0.01);
        for (v, dt) in [(f64::NAN, 0.01), (1.0, 0.0), (1.0, -0.01), (1.0, f64::NAN)] {
            assert_eq!(s.step(v, 1.0, dt), first);
        }
    }
}
