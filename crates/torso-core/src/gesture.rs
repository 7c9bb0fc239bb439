//! Button gestures that start calibrations (SPEC §2).
//!
//! A *long press* is held for at least 0.5 s; a *double press* is two presses each shorter than
//! 0.5 s, the second beginning within 0.5 s after the first ended. A single short press does
//! nothing. Gestures are recognised at the release of the (last) press.

/// How long a press must be held to be a long press, and the most a double-press gap may be (s).
pub const GESTURE_TIME_S: f64 = 0.5;

/// A recognised gesture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gesture {
    /// A press held for at least 0.5 s: neutral calibration.
    Long,
    /// Two short presses: direction calibration.
    Double,
}

/// Recognises gestures from the button level over time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GestureDetector {
    pressed_since: Option<f64>,
    second_press: bool,
    last_short_release: Option<f64>,
}

impl GestureDetector {
    /// A detector with the button released.
    pub fn new() -> Self {
        Self::default()
    }

    /// Feeds the button level at time `now` (monotonic seconds); returns a gesture at the
    /// release that completes one.
    pub fn update(&mut self, pressed: bool, now: f64) -> Option<Gesture> {
        match (self.pressed_since, pressed) {
            (None, true) => {
                self.second_press = self
                    .last_short_release
                    .is_some_and(|r| now - r <= GESTURE_TIME_S);
                self.pressed_since = Some(now);
                None
            }
            (Some(since), false) => {
                self.pressed_since = None;
                let held = now - since;
                if held >= GESTURE_TIME_S {
                    self.last_short_release = None;
                    Some(Gesture::Long)
                } else if self.second_press {
                    self.last_short_release = None;
                    Some(Gesture::Double)
                } else {
                    self.last_short_release = Some(now);
                    None
                }
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds (time, level) pairs and collects gestures with their times.
    fn run(events: &[(f64, bool)]) -> heapless::Vec<(f64, Gesture), 8> {
        let mut d = GestureDetector::new();
        let mut out = heapless::Vec::new();
        for &(t, p) in events {
            if let Some(g) = d.update(p, t) {
                out.push((t, g)).unwrap();
            }
        }
        out
    }

    #[test]
    fn long_press_recognised_at_release() {
        let g = run(&[(0.0, false), (1.0, true), (1.3, true), (1.5, false)]);
        assert_eq!(g.as_slice(), &[(1.5, Gesture::Long)]);
    }

    #[test]
    fn press_just_short_of_half_a_second_is_not_long() {
        let g = run(&[(1.0, true), (1.49, false), (3.0, false)]);
        assert!(g.is_empty());
    }

    #[test]
    fn double_press_within_half_a_second() {
        let g = run(&[(1.0, true), (1.2, false), (1.6, true), (1.8, false)]);
        assert_eq!(g.as_slice(), &[(1.8, Gesture::Double)]);
    }

    #[test]
    fn presses_too_far_apart_are_two_singles() {
        let g = run(&[(1.0, true), (1.2, false), (1.75, true), (1.9, false)]);
        assert!(g.is_empty());
    }

    #[test]
    fn short_then_long_is_a_long_press() {
        let g = run(&[(1.0, true), (1.2, false), (1.4, true), (2.0, false)]);
        assert_eq!(g.as_slice(), &[(2.0, Gesture::Long)]);
    }

    #[test]
    fn a_third_press_starts_afresh() {
        let g = run(&[
            (1.0, true),
            (1.1, false),
            (1.2, true),
            (1.3, false),
            (1.4, true),
            (1.5, false),
        ]);
        assert_eq!(g.as_slice(), &[(1.3, Gesture::Double)]);
    }
}
