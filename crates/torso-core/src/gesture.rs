//! Button gestures that start calibrations (SPEC §2).
//!
//! A *long press* is held for at least 0.5 s; a *double press* is two presses each shorter than
//! 0.5 s, the second beginning within 0.5 s after the first ended. A single short press does
//! nothing. Gestures are recognised at the release of the (last) press.
//!
//! When drive profiles are configured, a third gesture selects the next one: a *hold*, a press
//! kept down for the configured hold time (at least 1.5 s, 3 s by default). It is recognised
//! while the button is still down, the moment the hold time is reached, and its release then
//! does nothing; a press released between 0.5 s and the hold time is still a long press. So a
//! hold can never end as a calibration gesture, and neither calibration gesture can become a
//! hold. Without drive profiles there is no hold: any press of 0.5 s or more is a long press,
//! as in the paper.

/// How long a press must be held to be a long press, and the most a double-press gap may be (s).
pub const GESTURE_TIME_S: f64 = 0.5;

/// A recognised gesture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gesture {
    /// A press held for at least 0.5 s: neutral calibration.
    Long,
    /// Two short presses: direction calibration.
    Double,
    /// A press held for the drive-profile hold time (recognised while held): next profile.
    Hold,
}

/// Recognises gestures from the button level over time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GestureDetector {
    pressed_since: Option<f64>,
    second_press: bool,
    last_short_release: Option<f64>,
    hold_s: Option<f64>,
    held_out: bool,
}

impl GestureDetector {
    /// A detector with the button released, recognising long and double presses.
    pub fn new() -> Self {
        Self::default()
    }

    /// A detector that also recognises a [`Gesture::Hold`] of `hold_s` seconds (which must be
    /// well above [`GESTURE_TIME_S`]; the configuration checks it).
    pub fn with_hold(hold_s: f64) -> Self {
        GestureDetector {
            hold_s: Some(hold_s),
            ..Self::default()
        }
    }

    /// Feeds the button level at time `now` (monotonic seconds); returns a gesture at the
    /// release that completes one.
    pub fn update(&mut self, pressed: bool, now: f64) -> Option<Gesture> {
        match (self.pressed_since, pressed) {
            (Some(since), true) => {
                let due = self.hold_s.is_some_and(|h| now - since >= h);
                if due && !self.held_out {
                    self.held_out = true;
                    self.last_short_release = None;
                    return Some(Gesture::Hold);
                }
                None
            }
            (Some(_), false) if self.held_out => {
                // The release of a hold: nothing more.
                self.pressed_since = None;
                self.held_out = false;
                self.last_short_release = None;
                None
            }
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
            (None, false) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds (time, level) pairs and collects gestures with their times.
    fn run(events: &[(f64, bool)]) -> heapless::Vec<(f64, Gesture), 8> {
        run_with(GestureDetector::new(), events)
    }

    fn run_with(
        mut d: GestureDetector,
        events: &[(f64, bool)],
    ) -> heapless::Vec<(f64, Gesture), 8> {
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

    /// The button level every 10 ms for a sequence of presses `(start, length)`, then 2 s
    /// released; the gestures recognised, with their times.
    fn presses(d: GestureDetector, list: &[(f64, f64)]) -> heapless::Vec<(f64, Gesture), 8> {
        let mut d = d;
        let mut out = heapless::Vec::new();
        let end = list.iter().map(|p| p.0 + p.1).fold(0.0, f64::max) + 2.0;
        let mut k = 0u32;
        loop {
            let t = f64::from(k) * 0.01;
            if t > end {
                break;
            }
            let level = list.iter().any(|&(a, l)| t >= a - 1e-9 && t < a + l - 1e-9);
            if let Some(g) = d.update(level, t) {
                out.push((t, g)).unwrap();
            }
            k += 1;
        }
        out
    }

    #[test]
    fn without_drive_profiles_a_very_long_press_is_a_long_press() {
        let g = presses(GestureDetector::new(), &[(1.0, 4.0)]);
        assert_eq!(g.len(), 1);
        assert_eq!(g[0].1, Gesture::Long);
        assert!((g[0].0 - 5.0).abs() < 1e-9);
    }

    #[test]
    fn a_hold_is_recognised_while_held_and_its_release_does_nothing() {
        let g = presses(GestureDetector::with_hold(3.0), &[(1.0, 4.5)]);
        assert_eq!(g.len(), 1, "{g:?}");
        assert_eq!(g[0].1, Gesture::Hold);
        assert!((g[0].0 - 4.0).abs() < 1e-9, "{g:?}");
        // Released just before the hold time: a long press, at the release.
        let g = presses(GestureDetector::with_hold(3.0), &[(1.0, 2.9)]);
        assert_eq!(g.len(), 1);
        assert_eq!(g[0].1, Gesture::Long);
        assert!((g[0].0 - 3.9).abs() < 1e-9);
    }

    /// The three gestures as presses starting at `t`, and how long they take.
    fn gesture_at(g: Gesture, t: f64) -> (heapless::Vec<(f64, f64), 2>, f64) {
        let mut v = heapless::Vec::new();
        match g {
            Gesture::Long => v.push((t, 0.8)).unwrap(),
            Gesture::Double => {
                v.push((t, 0.15)).unwrap();
                v.push((t + 0.35, 0.15)).unwrap();
            }
            Gesture::Hold => v.push((t, 3.4)).unwrap(),
        }
        (v, 3.5)
    }

    #[test]
    fn the_hold_is_told_apart_from_the_calibration_gestures_in_every_order() {
        let all = [Gesture::Long, Gesture::Double, Gesture::Hold];
        // Every ordered pair and triple (with repeats), separated by a pause of `gap` — from
        // well apart down to a press starting 0.3 s after the previous gesture ended.
        for gap in [2.0, 0.6, 0.3] {
            for a in all {
                for b in all {
                    for c in [
                        None,
                        Some(Gesture::Long),
                        Some(Gesture::Double),
                        Some(Gesture::Hold),
                    ] {
                        let seq: heapless::Vec<Gesture, 3> =
                            [Some(a), Some(b), c].into_iter().flatten().collect();
                        let mut list: heapless::Vec<(f64, f64), 8> = heapless::Vec::new();
                        let mut t = 1.0;
                        for &g in &seq {
                            let (p, _) = gesture_at(g, t);
                            let end = p.iter().map(|x| x.0 + x.1).fold(0.0, f64::max);
                            for x in p {
                                list.push(x).unwrap();
                            }
                            t = end + gap;
                        }
                        let got = presses(GestureDetector::with_hold(3.0), &list);
                        let kinds: heapless::Vec<Gesture, 8> = got.iter().map(|x| x.1).collect();
                        assert_eq!(kinds.as_slice(), seq.as_slice(), "gap {gap}: {list:?}");
                    }
                }
            }
        }
    }
}
