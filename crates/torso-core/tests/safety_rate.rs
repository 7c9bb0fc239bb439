//! SAF-3's bending rate on a link that delivers late: patterns from an independent review of
//! the first fix (helper-16), each a false fall before `torso_core::rate` took the rate from
//! the older sample that reads it nearest zero, and how soon a real fall is still caught.
//! Every step is 10 ms; the bar sample delivered at step `k` is the one taken at step
//! `bar(k)` (None: no bar sample this step), the base IMU reports when `base(k)`.

mod common;

use common::*;
use torso_core::supervisor::{Rule, State};

/// The first e-stop: (step, rule, rate read °/s), and the largest |rate| read (°/s).
struct Run {
    estop: Option<(usize, Option<Rule>, f64)>,
    max_rate: f64,
}

fn run(
    n: usize,
    theta: &dyn Fn(usize) -> f64,
    bar: &dyn Fn(usize) -> Option<usize>,
    base: &dyn Fn(usize) -> bool,
) -> Run {
    let mut rig = Rig::calibrated();
    rig.arm();
    let mut r = Run {
        estop: None,
        max_rate: 0.0,
    };
    let mut last_theta = 0.0;
    for k in 1..=n {
        let b = bar(k);
        if let Some(j) = b {
            last_theta = theta(j);
        }
        let mut f = Frame::new(last_theta, FORWARD);
        f.jump = true;
        f.bar = b.is_some();
        f.base = base(k);
        let o = rig.step(&f);
        let rate = o.theta_rate.to_degrees();
        r.max_rate = r.max_rate.max(rate.abs());
        if o.state == State::Estop {
            r.estop = Some((k, o.rule, rate));
            break;
        }
    }
    r
}

/// 120 °/s (well below the 200 °/s fall rate), a triangle 0° → 35° → -15° → 0°.
fn tri120(j: usize) -> f64 {
    tri(j, 120.0)
}

/// `rate` °/s, a triangle 0° → 35° → -15° → 0°.
fn tri(j: usize, rate: f64) -> f64 {
    let p = (j as f64 * rate * 0.01) % 100.0;
    if p <= 35.0 {
        p
    } else if p <= 85.0 {
        70.0 - p
    } else {
        p - 100.0
    }
}

fn always(_: usize) -> bool {
    true
}

// ---- 1. false trips -------------------------------------------------------------------

#[test]
fn saf_3_a_30_ms_silence_then_a_20_ms_late_sample_is_not_a_fall() {
    // Two bar samples missing (silence 30 ms: not > GAP_S), the third step delivers the
    // sample taken 20 ms earlier, on time again from then on.
    for start in 20..24 {
        let bar = |k: usize| match k {
            k if k == start || k == start + 1 => None,
            k if k == start + 2 => Some(start),
            _ => Some(k),
        };
        // 125 °/s: read as 208 °/s (over the rig's effective 30 ms window; 250 °/s over an
        // exact 20 ms one). At 120 °/s it reads 200.0000000002 °/s and trips as well.
        let r = run(start + 10, &|j| tri(j, 125.0), &bar, &always);
        assert!(
            r.estop.is_none(),
            "gap at {start}: false SAF-3 {:?}, max rate {:.0} °/s",
            r.estop,
            r.max_rate
        );
    }
}

#[test]
fn saf_3_a_backlog_draining_slower_than_its_gap_is_not_a_fall() {
    // 40 ms of silence, then the link resumes at its nominal rate with the 4 held samples
    // queued (each 40 ms late) for 60 ms, then flushes: the hold (50 ms) ends on a late sample.
    let bar = |k: usize| match k {
        11..=14 => None,
        15..=20 => Some(k - 4),
        _ => Some(k),
    };
    let r = run(30, &tri120, &bar, &always);
    assert!(
        r.estop.is_none(),
        "false SAF-3 {:?}, max rate {:.0} °/s",
        r.estop,
        r.max_rate
    );
}

#[test]
fn saf_3_a_link_that_keeps_stalling_is_not_a_fall() {
    // Every 90 ms: 40 ms silent, the oldest held sample, then 40 ms on time (the pattern the
    // fix's own test ride_through_a_gap uses, repeated). The third gap ends after the 2x
    // imu_timeout cap: its late sample becomes the anchor.
    let bar = |k: usize| {
        let p = k % 9;
        match p {
            2..=5 => None,
            6 => Some(k - 4),
            _ => Some(k),
        }
    };
    let r = run(400, &tri120, &bar, &always);
    assert!(
        r.estop.is_none(),
        "false SAF-3 {:?}, max rate {:.0} °/s",
        r.estop,
        r.max_rate
    );
}

#[test]
fn saf_3_jitter_of_10_to_20_ms_is_not_a_fall() {
    // One sample 15 ms late is not expressible on a 10 ms step: the loop takes the sample
    // taken 10 ms / 20 ms earlier at alternate steps (jitter 10–20 ms, no silence > 30 ms).
    let bar = |k: usize| match k % 7 {
        3 => Some(k - 1),
        _ => Some(k),
    };
    let r = run(300, &tri120, &bar, &always);
    assert!(
        r.estop.is_none(),
        "false SAF-3 {:?}, max rate {:.0} °/s",
        r.estop,
        r.max_rate
    );
}

// ---- 2. delayed detection ---------------------------------------------------------------

/// Falls at `rate` °/s from 0° starting at each step `s` in `40..80`: the worst delay (ms) to
/// the e-stop, the θ reached then, and the rule.
fn worst_delay(
    rate: f64,
    bar: &dyn Fn(usize) -> Option<usize>,
    base: &dyn Fn(usize) -> bool,
) -> (usize, f64, usize, bool) {
    let mut worst = (0, 0.0, 0, false);
    for s in 40..80 {
        let theta = |j: usize| {
            if j <= s {
                0.0
            } else {
                rate * 0.01 * (j - s) as f64
            }
        };
        let r = run(s + 60, &theta, bar, base);
        let (k, _, read) = r.estop.expect("caught");
        let delay = (k - s) * 10;
        // Caught by the rate, or only by the fall angle (60°)?
        let by_angle = read.abs() <= 200.0;
        if delay > worst.0 {
            worst = (delay, rate * 0.01 * (k - s) as f64, s, by_angle);
        }
    }
    worst
}

#[test]
fn saf_3_a_fall_is_caught_within_two_windows_on_a_steady_link_and_the_span_after_a_gap() {
    let on_time = |k: usize| Some(k);
    let base_every_90ms = |k: usize| k.is_multiple_of(9);
    let bar_every_40ms = |k: usize| k.is_multiple_of(4).then_some(k);
    for rate in [250.0, 400.0, 1000.0] {
        // Steady: within two windows (40 ms) and a step or two of the rate's crossing.
        let (ms, deg, start, _) = worst_delay(rate, &on_time, &always);
        eprintln!("{rate} °/s steady: {ms} ms ({deg:.1}°, start {start})");
        assert!(ms <= 60, "{rate} °/s steady: {ms} ms");
        // A link that stays suspect: within the candidate span (2 · 0.1 s + 20 ms) and before
        // the fall angle.
        for (what, bar, base) in [
            (
                "base every 90 ms",
                &on_time as &dyn Fn(usize) -> Option<usize>,
                &base_every_90ms as &dyn Fn(usize) -> bool,
            ),
            ("bar every 40 ms", &bar_every_40ms, &always),
        ] {
            let (ms, deg, start, by_angle) = worst_delay(rate, bar, base);
            eprintln!("{rate} °/s {what}: {ms} ms ({deg:.1}°, start {start}, angle {by_angle})");
            assert!(ms <= 240, "{rate} °/s {what}: {ms} ms");
        }
    }
}

#[test]
fn saf_3_the_configured_window_is_the_one_used() {
    // At rest, then a 3° step: the rate is read from the candidates one to two windows old
    // (at rest), the one nearest zero the oldest: 3° over two windows.
    for window in [0.02, 0.05] {
        let mut cfg = torso_core::config::DeviceConfig::default();
        cfg.safety.fall_rate_window_s = window;
        let profile = torso_core::profile::ProfileFile::neutral(5);
        let mut rig = Rig::with_device(cfg.validate().unwrap(), Some(&profile));
        rig.arm();
        let mut f = Frame::new(3.0, FORWARD);
        f.jump = true;
        let read = rig.step(&f).theta_rate.to_degrees();
        let expected = 3.0 / (2.0 * window);
        assert!(
            (read - expected).abs() < 1e-3 * expected,
            "window {window}: {read} °/s"
        );
    }
}

#[test]
fn saf_3_a_base_gap_makes_late_bar_samples_suspect() {
    // The bar link falls behind by single missed steps (no silence beyond GAP_S: the rate has
    // no reason to doubt it) and catches up; read from its late samples alone, 105 °/s reads
    // as 210 °/s. The base IMU was silent for 70 ms over the same stretch: a link gap, so the
    // candidates reach back to before it and the catch-up is read for what it is.
    let bar = |k: usize| match k {
        30 | 32 | 34 => None,
        31 => Some(30),
        33 => Some(31),
        35 => Some(32),
        36 => Some(33),
        37 => Some(35),
        _ => Some(k),
    };
    let base = |k: usize| !(30..=35).contains(&k);
    let ramp = |j: usize| 1.05 * j.saturating_sub(20) as f64;
    // Without the base's silence it trips (the rate cannot tell; see the README).
    assert!(run(60, &ramp, &bar, &always).estop.is_some());
    let r = run(60, &ramp, &bar, &base);
    assert!(
        r.estop.is_none(),
        "false SAF-3 {:?}, max rate {:.0} °/s",
        r.estop,
        r.max_rate
    );
}
