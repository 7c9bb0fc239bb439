//! The options beyond the paper, through `Controller::step`: the stop assist, the One Euro
//! filter on the inputs, drive profiles chosen by a button hold, drift-free offsets and
//! backward turning. Each is off by default; the tests turn them on one by one.

mod common;

use common::{FORWARD, Frame, LEFT_ARC, RIDER_RATE_DEG_S, Rig};
use proptest::prelude::*;
use torso_core::config::{Device, DeviceConfig, DriveProfileSection};
use torso_core::controller::{CalibrationEvent, CalibrationKind, Notice, Output};
use torso_core::profile::ProfileFile;
use torso_core::smoothing::SmoothingMode;
use torso_core::supervisor::State;

fn device_with(f: impl FnOnce(&mut DeviceConfig)) -> Device {
    let mut c = DeviceConfig::default();
    f(&mut c);
    c.validate().unwrap()
}

fn stop_assist() -> Device {
    device_with(|c| {
        c.mapping.stop_assist.enabled = true;
        c.mapping.stop_assist.fall_tau_s = 0.03;
        c.mapping.stop_assist.zero_after_s = 0.1;
    })
}

/// Drives forward at 30° until the speed settles, then returns to upright at the rider's
/// pace; returns the outputs of the return, until the command is zero (or 4 s).
fn drive_then_stop(device: Device) -> (Rig, Vec<Output>) {
    let mut rig = Rig::with_device(device, Some(&ProfileFile::neutral(5)));
    let o = rig.drive(30.0, FORWARD);
    assert!(o.v > 0.99, "{o:?}");
    let mut out = Vec::new();
    for _ in 0..400 {
        let o = rig.step(&Frame::new(0.0, FORWARD));
        let done = o.v == 0.0;
        out.push(o);
        if done {
            break;
        }
    }
    (rig, out)
}

#[test]
fn saf_9_stop_assist_stops_sooner_but_never_beats_the_decel_limit() {
    let lim = common::device().safety;
    let (_, paper) = drive_then_stop(common::device());
    let (rig, assisted) = drive_then_stop(stop_assist());
    assert_eq!(assisted.last().map(|o| o.v), Some(0.0));
    // Both reach the dead zone at the same moment (the rider's pace): the assisted command
    // reaches zero sooner.
    assert!(
        assisted.len() + 5 < paper.len(),
        "assisted {} steps, paper {} steps",
        assisted.len(),
        paper.len()
    );
    let mut prev = 1.0f64;
    for o in &assisted {
        let decel = prev - o.v;
        assert!(
            decel <= lim.max_decel_mps2 * rig.dt + 1e-9,
            "decel {} m/s² beyond the limit",
            decel / rig.dt
        );
        assert!(o.v >= 0.0, "braked through zero: {o:?}");
        prev = o.v;
    }
    // And the supervisor limited it at least once: the assist asks for more than it may.
    assert!(
        assisted
            .iter()
            .any(|o| o.v_smooth < o.v - lim.max_decel_mps2 * rig.dt * 0.5),
        "the stop assist never asked for more braking than the limit"
    );
}

#[test]
fn stop_assist_target_is_exactly_zero_after_the_dead_zone_time() {
    let (rig, out) = drive_then_stop(stop_assist());
    let dz = common::device().thresholds.ft;
    let first_in = out
        .iter()
        .position(|o| o.theta_b.is_some_and(|t| t <= dz))
        .unwrap();
    // zero_after_s = 0.1 s: from the 10th step in the dead zone on, the target is zero.
    let after = (0.1 / rig.dt).round() as usize;
    // (One step of slack: the step times are sums of 10 ms and may fall just short.)
    for o in &out[first_in + after + 1..] {
        assert_eq!((o.v_smooth, o.w_smooth), (0.0, 0.0), "{o:?}");
    }
    // Just before, it was not (the EMA never reaches zero that fast by itself).
    assert!(out[first_in + after - 2].v_smooth > 0.0);
}

#[test]
fn stop_assist_does_not_change_the_rising_edge() {
    let rise = |device: Device| {
        let mut rig = Rig::with_device(device, Some(&ProfileFile::neutral(5)));
        rig.arm();
        rig.hold(&Frame::new(30.0, FORWARD), 1.0)
            .iter()
            .map(|o| o.v_smooth)
            .collect::<Vec<_>>()
    };
    assert_eq!(rise(common::device()), rise(stop_assist()));
}

fn one_euro(beta: f64) -> Device {
    device_with(|c| {
        c.mapping.smoothing = SmoothingMode::OneEuro;
        c.mapping.one_euro.min_cutoff_hz = 1.0;
        c.mapping.one_euro.beta = beta;
    })
}

/// Time (s) from the start of a lean to 30° until the smoothed command first reaches 63 % of
/// its final value, and the largest step-to-step increase of the command sent (m/s).
fn lean_response(device: Device) -> (f64, f64) {
    let mut rig = Rig::with_device(device, Some(&ProfileFile::neutral(5)));
    rig.arm();
    let out = rig.hold(&Frame::new(30.0, FORWARD), 3.0);
    let last = out.last().unwrap().v_smooth;
    let k = out.iter().position(|o| o.v_smooth >= 0.63 * last).unwrap();
    let rise = out.windows(2).map(|w| w[1].v - w[0].v).fold(0.0, f64::max);
    ((k + 1) as f64 * rig.dt, rise)
}

#[test]
fn one_euro_on_the_inputs_responds_sooner_than_the_papers_ema() {
    let (ema, _) = lean_response(common::device());
    let (euro, rise) = lean_response(one_euro(1.0));
    let (none, _) = lean_response(device_with(|c| c.mapping.smoothing = SmoothingMode::None));
    assert!(euro + 0.03 < ema, "one euro {euro} s vs ema {ema} s");
    assert!(
        euro >= none,
        "the filter cannot beat no filter: {euro} vs {none}"
    );
    // The supervisor still acts last: the command rises at most max_accel·dt per step.
    let lim = common::device().safety;
    assert!(rise <= lim.max_accel_mps2 * 0.01 + 1e-12, "{rise}");
}

#[test]
fn one_euro_smooths_a_trembling_posture() {
    // A rider holding 10° with a 0.4° tremor at 6 Hz, pressing left of centre with a
    // flickering pressure: the mapping's command jitters less with the filter.
    let jitter = |device: Device| {
        let mut rig = Rig::with_device(device, Some(&ProfileFile::neutral(5)));
        rig.arm();
        rig.hold(&Frame::new(10.0, LEFT_ARC), 2.0);
        let mut v = Vec::new();
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let s = (std::f64::consts::TAU * 6.0 * t).sin();
            let lambda = [0.0, 0.0, 20.0 + 10.0 * s, 40.0 - 10.0 * s, 0.0];
            let mut f = Frame::new(10.0 + 0.4 * s, lambda);
            f.jump = true;
            v.push(rig.step(&f).w_smooth);
        }
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    };
    let none = jitter(device_with(|c| c.mapping.smoothing = SmoothingMode::None));
    let euro = jitter(one_euro(1.0));
    assert!(euro < 0.5 * none, "one euro sd {euro} vs unfiltered {none}");
}

fn profiles() -> Device {
    device_with(|c| {
        for (name, v, w, a) in [
            ("indoor", 0.4, 0.5, 0.5),
            ("normal", 0.8, 0.8, 0.8),
            ("outdoor", 1.0, 1.0, 1.0),
        ] {
            c.mapping
                .drive_profiles
                .push(DriveProfileSection {
                    name: name.try_into().unwrap(),
                    v_max_mps: v,
                    w_max_radps: w,
                    max_accel_mps2: a,
                })
                .unwrap();
        }
        c.mapping.drive_profile_hold_s = 3.0;
    })
}

/// Holds the button for `secs` with the rider in `frame`'s posture; the outputs.
fn press(rig: &mut Rig, frame: Frame, secs: f64) -> Vec<Output> {
    let mut f = frame;
    f.button = true;
    let mut out = rig.hold(&f, secs);
    f.button = false;
    out.push(rig.step(&f));
    out
}

fn notices(out: &[Output]) -> Vec<Notice> {
    out.iter().filter_map(|o| o.notice.clone()).collect()
}

#[test]
fn a_hold_at_rest_selects_the_next_profile_announces_it_and_its_limits_apply() {
    let mut rig = Rig::with_device(profiles(), Some(&ProfileFile::neutral(5)));
    let o = rig.arm();
    assert_eq!(o.drive_profile, Some(0));
    // The indoor profile: at most 0.4 m/s, accelerating at 0.5 m/s².
    let out = rig.hold(&Frame::new(30.0, FORWARD), 3.0);
    assert!(out.iter().all(|o| o.v <= 0.4 + 1e-12));
    assert!((out.last().unwrap().v - 0.4).abs() < 1e-9);
    let up = out.windows(2).map(|w| w[1].v - w[0].v).fold(0.0, f64::max);
    assert!(up <= 0.5 * rig.dt + 1e-12 && up > 0.4 * rig.dt, "{up}");
    // Back to rest, then a 3.5 s hold: the next profile, announced by the cue.
    rig.hold(&Frame::new(0.0, FORWARD), 2.0);
    let out = press(&mut rig, Frame::new(0.0, FORWARD), 3.5);
    let n = notices(&out);
    assert_eq!(n.len(), 1, "{n:?}");
    assert!(
        matches!(&n[0], Notice::DriveProfile { index: 1, name } if name.as_str() == "normal"),
        "{n:?}"
    );
    let at = out.iter().position(|o| o.notice.is_some()).unwrap();
    assert!(
        (at as f64 * rig.dt - 3.0).abs() < 0.02,
        "recognised while held, at 3 s"
    );
    assert!(out[at..].iter().all(|o| o.cue.drive_profile == Some(2)));
    assert!(out.iter().all(|o| o.event.is_none()), "no calibration");
    assert_eq!(out.last().unwrap().drive_profile, Some(1));
    // The announcement ends after ANNOUNCE_S.
    let later = rig.hold(&Frame::new(0.0, FORWARD), 2.5);
    assert_eq!(later.last().unwrap().cue.drive_profile, None);
    // The new limits: 0.8 m/s at 0.8 m/s².
    let out = rig.hold(&Frame::new(30.0, FORWARD), 3.0);
    assert!(out.iter().all(|o| o.v <= 0.8 + 1e-12));
    assert!((out.last().unwrap().v - 0.8).abs() < 1e-9);
    let up = out.windows(2).map(|w| w[1].v - w[0].v).fold(0.0, f64::max);
    assert!(up <= 0.8 * rig.dt + 1e-12, "{up}");
    // Two more holds wrap around to indoor.
    rig.hold(&Frame::new(0.0, FORWARD), 3.0);
    press(&mut rig, Frame::new(0.0, FORWARD), 3.2);
    rig.hold(&Frame::new(0.0, FORWARD), 0.5);
    let out = press(&mut rig, Frame::new(0.0, FORWARD), 3.2);
    assert_eq!(out.last().unwrap().drive_profile, Some(0));
}

#[test]
fn saf_9_a_profile_change_while_moving_is_refused() {
    let mut rig = Rig::with_device(profiles(), Some(&ProfileFile::neutral(5)));
    rig.arm();
    rig.hold(&Frame::new(30.0, FORWARD), 2.0);
    // Holding the button while driving: refused, the profile and the command stay.
    let out = press(&mut rig, Frame::new(30.0, FORWARD), 3.5);
    let n = notices(&out);
    assert_eq!(
        n,
        vec![Notice::DriveProfileRefused {
            state: State::Driving
        }]
    );
    assert!(out.iter().all(|o| o.drive_profile == Some(0)));
    assert!(
        out.iter()
            .all(|o| o.v <= 0.4 + 1e-12 && o.state == State::Driving)
    );
    assert!(out.iter().all(|o| o.cue.drive_profile.is_none()));
    // During a calibration (the direction calibration runs 35 s) it is refused too.
    rig.hold(&Frame::new(0.0, FORWARD), 2.0);
    press(&mut rig, Frame::new(0.0, FORWARD), 0.15);
    rig.hold(&Frame::new(0.0, FORWARD), 0.2);
    let out = press(&mut rig, Frame::new(0.0, FORWARD), 0.15);
    assert_eq!(
        out.last().unwrap().event,
        Some(CalibrationEvent::Started(CalibrationKind::Direction))
    );
    let out = press(&mut rig, Frame::new(0.0, FORWARD), 3.5);
    assert_eq!(
        notices(&out),
        vec![Notice::DriveProfileRefused {
            state: State::Calibrating
        }]
    );
    assert_eq!(
        rig.c.drive_profile().map(|p| p.name.as_str()),
        Some("indoor")
    );
}

#[test]
fn a_profile_change_never_raises_the_command_beyond_the_limits_within_a_step() {
    // From the fastest profile (while at rest) to the slowest and back: every step of the
    // following drive stays within the profile in force, and the command starts from rest.
    let mut rig = Rig::with_device(profiles(), Some(&ProfileFile::neutral(5)));
    rig.arm();
    for round in 0..6 {
        rig.hold(&Frame::new(0.0, FORWARD), 1.5);
        let out = press(&mut rig, Frame::new(0.0, FORWARD), 3.2);
        let o = out.last().unwrap();
        assert_eq!((o.v, o.w), (0.0, 0.0), "round {round}");
        let p = rig.c.drive_profile().unwrap().clone();
        let drive = rig.hold(&Frame::new(30.0, LEFT_ARC), 1.5);
        let mut prev = (0.0f64, 0.0f64);
        for o in &drive {
            assert!(o.v.abs() <= p.v_max + 1e-12 && o.w.abs() <= p.w_max + 1e-12);
            assert!(o.v.abs() - prev.0.abs() <= p.max_accel_mps2 * rig.dt + 1e-12);
            prev = (o.v, o.w);
        }
        rig.hold(&Frame::new(0.0, FORWARD), 2.0);
    }
}

/// The button presses of each gesture, as (start offset, length) in seconds.
fn gesture_presses(kind: usize) -> &'static [(f64, f64)] {
    match kind {
        0 => &[(0.0, 0.8)],                // long press: neutral calibration
        1 => &[(0.0, 0.15), (0.35, 0.15)], // double press: direction calibration
        _ => &[(0.0, 3.4)],                // hold: next drive profile
    }
}

#[test]
fn the_profile_hold_is_told_apart_from_the_calibration_gestures_in_every_order() {
    let orders = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
        [2, 2, 0],
        [0, 0, 2],
    ];
    for order in orders {
        let mut rig = Rig::with_device(profiles(), Some(&ProfileFile::neutral(5)));
        rig.arm();
        let mut seen = Vec::new();
        for &kind in &order {
            // Wait until the device is at rest and no calibration runs (a direction
            // calibration without the postures ends rejected after 35 s).
            let mut waited = 0;
            let at_rest = |rig: &Rig| {
                let state = rig.last.as_ref().map(|o| o.state);
                matches!(state, Some(State::Armed | State::Disarmed)) && !rig.c.calibrating()
            };
            while !at_rest(&rig) {
                rig.step(&Frame::new(0.0, FORWARD));
                waited += 1;
                assert!(waited < 5000);
            }
            rig.hold(&Frame::new(0.0, FORWARD), 0.6);
            let start = rig.t;
            let list = gesture_presses(kind);
            let end = list.iter().map(|p| p.0 + p.1).fold(0.0, f64::max) + 0.3;
            let mut got = Vec::new();
            while rig.t - start < end {
                let rel = rig.t + rig.dt - start;
                let mut f = Frame::new(0.0, FORWARD);
                f.button = list.iter().any(|&(a, l)| rel >= a && rel < a + l);
                let o = rig.step(&f);
                if let Some(e) = &o.event {
                    got.push(match e {
                        CalibrationEvent::Started(CalibrationKind::Neutral) => 0,
                        CalibrationEvent::Started(CalibrationKind::Direction) => 1,
                        other => panic!("unexpected {other:?}"),
                    });
                }
                if let Some(n) = &o.notice {
                    assert!(matches!(n, Notice::DriveProfile { .. }), "{n:?}");
                    got.push(2);
                }
            }
            assert_eq!(got, vec![kind], "order {order:?}");
            seen.push(kind);
        }
        assert_eq!(seen, order);
    }
}

#[test]
fn without_drive_profiles_a_very_long_press_is_still_a_neutral_calibration() {
    let mut rig = Rig::calibrated();
    rig.arm();
    let out = press(&mut rig, Frame::new(0.0, FORWARD), 3.5);
    assert!(
        out.iter()
            .all(|o| o.notice.is_none() && o.drive_profile.is_none())
    );
    assert_eq!(
        out.last().unwrap().event,
        Some(CalibrationEvent::Started(CalibrationKind::Neutral))
    );
}

fn backward_turning() -> Device {
    device_with(|c| {
        c.mapping.backward_turning = true;
        c.mapping.backward_turn_max_radps = 0.3;
    })
}

#[test]
fn backward_turning_gives_a_small_limited_turn_only_when_enabled() {
    let reverse_left = [0.0, 0.0, 0.0, 0.0, 50.0];
    let mut rig = Rig::calibrated();
    let o = rig.drive(-15.0, reverse_left);
    assert!(o.v < -0.7 && o.w == 0.0, "off by default: {o:?}");
    let mut rig = Rig::with_device(backward_turning(), Some(&ProfileFile::neutral(5)));
    rig.arm();
    let out = rig.hold(&Frame::new(-15.0, reverse_left), 3.0);
    let o = out.last().unwrap();
    assert!(o.v < -0.7, "{o:?}");
    assert!((o.w - 0.3).abs() < 1e-6, "{o:?}");
    assert!(out.iter().all(|o| o.w.abs() <= 0.3 + 1e-12));
}

// --- Offset tracking --------------------------------------------------------------------

/// Calibrated offsets of a rider resting on the support (µS).
const CAL: [f64; 5] = [1.0, 6.0, 20.0, 6.0, 1.0];

fn tracked_profile() -> ProfileFile {
    let mut p = ProfileFile::neutral(5);
    p.calibration.fsr_offsets_us = heapless::Vec::from_slice(&CAL).unwrap();
    p
}

fn tracking(quiet_s: f64) -> Device {
    device_with(|c| {
        let t = &mut c.fsr.offset_tracking;
        t.enabled = true;
        t.quiet_s = quiet_s;
        t.max_sd_us = 0.5;
        t.gain = 0.5;
        t.max_shift_fraction = 0.25;
        t.max_shift_us = 1.0;
    })
}

fn bound(i: usize) -> f64 {
    (0.25 * CAL[i]).max(1.0)
}

#[test]
fn resting_offsets_follow_creep_within_their_bounds_and_each_step_is_a_notice() {
    let mut rig = Rig::with_device(tracking(2.0), Some(&tracked_profile()));
    rig.arm();
    // The rest reading crept up by 10 % on every channel.
    let crept = CAL.map(|g| g * 1.1);
    let out = rig.hold(&Frame::new(0.0, crept), 30.0);
    let off = rig.c.fsr_offsets().unwrap();
    for i in 0..5 {
        let target = (crept[i] - CAL[i]).min(bound(i));
        assert!(
            (off[i] - CAL[i] - target).abs() < 0.01,
            "FSR {}: {} vs {}",
            i + 1,
            off[i],
            CAL[i] + target
        );
    }
    // The step's λ (what a display shows) is against the offsets in force, not the calibrated.
    let last = out.last().unwrap();
    for i in 0..5 {
        let want = (crept[i] - off[i]).max(0.0);
        assert!(
            (last.lambda[i] - want).abs() < 1e-9 && (want - (crept[i] - CAL[i])).abs() > 0.05,
            "FSR {}: λ {} vs {want}",
            i + 1,
            last.lambda[i]
        );
    }
    // Calibrated values are kept apart (a saved profile keeps them).
    assert_eq!(rig.c.calibrated_fsr_offsets().unwrap().as_slice(), &CAL);
    assert_eq!(
        rig.c
            .profile()
            .unwrap()
            .calibration
            .fsr_offsets_us
            .as_slice(),
        &CAL
    );
    let adjusted = notices(&out)
        .iter()
        .filter(|n| matches!(n, Notice::OffsetsAdjusted { .. }))
        .count();
    // One adjustment per 2 s quiet stretch, until they caught up.
    assert!((5..=15).contains(&adjusted), "{adjusted}");
    assert!(out.iter().all(|o| o.state == State::Armed && o.v == 0.0));
}

#[test]
fn a_large_resting_change_asks_for_neutral_calibration_and_moves_nothing() {
    let mut rig = Rig::with_device(tracking(2.0), Some(&tracked_profile()));
    rig.arm();
    let mut big = CAL;
    big[2] += 10.0; // beyond the 5 µS bound of FSR 3
    let out = rig.hold(&Frame::new(0.0, big), 10.0);
    let n = notices(&out);
    assert_eq!(n.len(), 1, "asked once: {n:?}");
    // At the end of the third steady 2 s stretch beyond the bound (the first stretch, begun
    // while arming on another reading, is not steady), not before.
    let at = out.iter().position(|o| o.notice.is_some()).unwrap() as f64 * rig.dt;
    assert!((at - 7.85).abs() < 0.05, "asked at {at} s");
    assert!(
        matches!(n[0], Notice::NeedsNeutral { channel: 2, off_by_us, bound_us }
            if (off_by_us - 10.0).abs() < 1e-6 && (bound_us - 5.0).abs() < 1e-12),
        "{n:?}"
    );
    assert_eq!(rig.c.fsr_offsets().unwrap().as_slice(), &CAL);
}

#[test]
fn one_rest_off_the_neutral_posture_does_not_ask_for_a_calibration() {
    let mut rig = Rig::with_device(tracking(2.0), Some(&tracked_profile()));
    rig.arm();
    let mut off = CAL;
    off[1] += 4.0; // resting a little to one side: beyond FSR 2's 1.5 µS bound
    let mut out = Vec::new();
    for _ in 0..4 {
        out.extend(rig.hold(&Frame::new(0.0, off), 4.5));
        out.extend(rig.hold(&Frame::new(0.0, CAL), 2.5));
    }
    assert!(
        !notices(&out)
            .iter()
            .any(|n| matches!(n, Notice::NeedsNeutral { .. })),
        "{:?}",
        notices(&out)
    );
}

#[test]
fn an_unsteady_rest_is_not_followed() {
    let mut rig = Rig::with_device(tracking(2.0), Some(&tracked_profile()));
    rig.arm();
    let mut out = Vec::new();
    for k in 0..1000 {
        // Within the bounds on average, but fidgeting by ±2 µS.
        let wobble = if k % 20 < 10 { 2.0 } else { -2.0 };
        let mut l = CAL.map(|g| g + 0.5);
        l[2] += wobble;
        out.push(rig.step(&Frame::new(0.0, l)));
    }
    assert!(notices(&out).is_empty());
    assert_eq!(rig.c.fsr_offsets().unwrap().as_slice(), &CAL);
}

/// A stretch of a random session: the rider rests (in the dead zone or just outside it),
/// drives, leans hard to one side, or gets off; the resting reading drifts by `drift` times
/// each channel's tracking bound.
#[derive(Debug, Clone)]
struct Stretch {
    steps: usize,
    theta_deg: f64,
    drift: [f64; 5],
    noise: f64,
    press: usize,
}

fn stretch() -> impl Strategy<Value = Stretch> {
    (
        20usize..400,
        prop_oneof![
            3 => Just(0.0),
            1 => -2.5f64..2.5,
            2 => 5.0f64..35.0,
            1 => -15.0f64..-4.0,
        ],
        // Drift as a fraction of each channel's bound: mostly inside, sometimes beyond.
        prop_oneof![
            4 => prop::array::uniform5(-0.95f64..0.95),
            1 => prop::array::uniform5(-1.6f64..1.6),
        ],
        prop_oneof![Just(0.0), 0.0f64..0.3, 0.0f64..3.0],
        0usize..4,
    )
        .prop_map(|(steps, theta_deg, drift, noise, press)| Stretch {
            steps,
            theta_deg,
            drift,
            noise,
            press,
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    /// Offset tracking never moves an offset outside its bound around the calibrated value
    /// (nor below zero), never acts unless the device is armed and at rest with `θ_b` in the
    /// dead zone, and reports every adjustment.
    #[test]
    fn offset_tracking_stays_in_bounds_and_never_acts_while_driving(
        stretches in prop::collection::vec(stretch(), 2..12),
        quiet_s in 0.2f64..2.0,
        seed in 0u64..1000,
    ) {
        let device = tracking(quiet_s);
        let dz = device.thresholds;
        let mut rig = Rig::with_device(device, Some(&tracked_profile()));
        rig.arm();
        let mut offsets = rig.c.fsr_offsets().unwrap();
        let mut moved_at_rest = 0usize;
        let mut x = seed;
        let mut noise = || {
            // A small deterministic pseudo-random sequence in [-1, 1].
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        // First a steady rest with a drift inside the bounds, so tracking has acted before the
        // random stretches begin.
        let settle = Stretch { steps: 400, theta_deg: 0.0, drift: [0.2, 0.3, 0.2, 0.3, 0.2], noise: 0.0, press: 0 };
        for s in std::iter::once(&settle).chain(&stretches) {
            for _ in 0..s.steps {
                let mut l = [0.0; 5];
                for i in 0..5 {
                    l[i] = (CAL[i] + s.drift[i] * bound(i) + s.noise * noise()).max(0.0);
                }
                match s.press {
                    1 => l[3] += 40.0,
                    2 => l = [0.0; 5],
                    _ => {}
                }
                let o = rig.step(&Frame::new(s.theta_deg, l));
                let now = rig.c.fsr_offsets().unwrap();
                for i in 0..5 {
                    let shift = now[i] - CAL[i];
                    prop_assert!(shift.abs() <= bound(i) + 1e-12, "FSR {} shifted {}", i + 1, shift);
                    prop_assert!(now[i] >= 0.0);
                }
                if now != offsets {
                    let th = o.theta_b.unwrap();
                    prop_assert_eq!(o.state, State::Armed);
                    prop_assert_eq!((o.v, o.w), (0.0, 0.0));
                    prop_assert!(th >= dz.bt && th <= dz.ft);
                    let adjusted = matches!(o.notice, Some(Notice::OffsetsAdjusted { .. }));
                    prop_assert!(adjusted, "an adjustment without a notice: {:?}", o.notice);
                    moved_at_rest += 1;
                } else {
                    let adjusted = matches!(o.notice, Some(Notice::OffsetsAdjusted { .. }));
                    prop_assert!(!adjusted, "a notice without an adjustment");
                }
                if matches!(o.state, State::Driving | State::Stopping) {
                    prop_assert_eq!(&now, &offsets, "offsets moved while {:?}", o.state);
                }
                offsets = now;
            }
        }
        // Not a vacuous pass: tracking did act.
        prop_assert!(moved_at_rest > 0);
    }
}

#[test]
fn tracking_is_off_by_default() {
    let mut rig = Rig::with_profile(Some(&tracked_profile()));
    rig.arm();
    let out = rig.hold(&Frame::new(0.0, CAL.map(|g| g * 1.1)), 20.0);
    assert!(notices(&out).is_empty());
    assert_eq!(rig.c.fsr_offsets().unwrap().as_slice(), &CAL);
}

#[test]
fn a_new_neutral_calibration_restarts_tracking_from_its_offsets() {
    let mut rig = Rig::with_device(tracking(1.0), Some(&tracked_profile()));
    rig.arm();
    let crept = CAL.map(|g| g * 1.1);
    rig.hold(&Frame::new(0.0, crept), 10.0);
    assert_ne!(rig.c.fsr_offsets().unwrap().as_slice(), &CAL);
    // Long press: the neutral calibration averages 2 s of the crept reading.
    press(&mut rig, Frame::new(0.0, crept), 0.8);
    let out = rig.hold(&Frame::new(0.0, crept), 2.5);
    assert!(
        out.iter()
            .any(|o| o.event == Some(CalibrationEvent::Accepted(CalibrationKind::Neutral)))
    );
    let cal = rig.c.calibrated_fsr_offsets().unwrap().clone();
    assert_eq!(rig.c.fsr_offsets().unwrap(), cal);
    for i in 0..5 {
        assert!((cal[i] - crept[i]).abs() < 1e-6, "{cal:?}");
    }
    let _ = RIDER_RATE_DEG_S;
}
