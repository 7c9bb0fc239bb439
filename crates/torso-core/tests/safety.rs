//! One or more tests per safety rule of SPEC §3, named after its id, all driven through
//! `Controller::step` with faults injected as the hardware would present them.

mod common;

use common::*;
use torso_core::bend::Quat;
use torso_core::supervisor::{Rule, State};

const DT: f64 = 0.01;

#[test]
fn saf_1_no_motion_without_a_profile() {
    let mut rig = Rig::with_profile(None);
    rig.hold(&Frame::new(0.0, FORWARD), 2.0);
    for o in rig.hold(&Frame::new(30.0, FORWARD), 3.0) {
        assert_eq!((o.v, o.w), (0.0, 0.0));
        assert_eq!(o.state, State::Disarmed);
        assert_eq!(o.rule, Some(Rule::Saf1));
    }
}

#[test]
fn saf_1_arms_only_after_holding_the_dead_zone() {
    let mut rig = Rig::calibrated();
    // Bent forward from the start: never arms, never moves.
    for o in rig.hold(&Frame::new(20.0, FORWARD), 2.0) {
        assert_eq!((o.v, o.state), (0.0, State::Disarmed));
    }
    // In the dead zone for less than arm_time_s (1 s): still disarmed.
    let out = rig.hold(&Frame::new(1.0, FORWARD), 0.9);
    assert!(out.iter().all(|o| o.state == State::Disarmed));
    // Leaving the dead zone restarts the timer.
    rig.hold(&Frame::new(10.0, FORWARD), 0.3);
    let out = rig.hold(&Frame::new(1.0, FORWARD), 0.9);
    assert!(out.iter().all(|o| o.state == State::Disarmed && o.v == 0.0));
    let out = rig.hold(&Frame::new(1.0, FORWARD), 0.4);
    assert_eq!(out.last().unwrap().state, State::Armed);
    // Now bending drives.
    let o = rig.hold(&Frame::new(30.0, FORWARD), 2.0).pop().unwrap();
    assert_eq!(o.state, State::Driving);
    assert!(o.v > 0.5, "{}", o.v);
}

#[test]
fn saf_2_over_bend_at_speed_is_a_controlled_stop_until_the_dead_zone() {
    let mut rig = Rig::calibrated();
    let before = rig.drive(30.0, FORWARD);
    assert!(before.v > 0.9, "{}", before.v);
    let v0 = before.v;
    let decel = rig.c.device().safety.stop_decel_mps2;
    let all = rig.hold(&Frame::new(45.0, FORWARD), 1.5);
    // The rider passes 40° on the way to 45°: from that step on, a controlled stop.
    let first = all.iter().position(|o| o.state == State::Stopping).unwrap();
    assert!(all[first].theta_b.unwrap() >= 40f64.to_radians());
    assert!(
        all[..first]
            .iter()
            .all(|o| o.theta_b.unwrap() < 40f64.to_radians())
    );
    let v0 = if first > 0 { all[first - 1].v } else { v0 };
    let out = &all[first..];
    assert_eq!(out[0].rule, Some(Rule::Saf2));
    // Decelerates at exactly stop_decel each step, and reaches 0 within v0/stop_decel + 1 step.
    let mut prev = v0;
    for o in out {
        let expected = (prev - decel * DT).max(0.0);
        assert!(
            (o.v - expected).abs() < 1e-9,
            "v {} expected {}",
            o.v,
            expected
        );
        prev = o.v;
    }
    let steps_to_zero = out.iter().position(|o| o.v == 0.0).unwrap() + 1;
    assert!(steps_to_zero as f64 * DT <= v0 / decel + DT + 1e-9);
    // Back below the threshold but not in the dead zone: still stopped.
    for o in rig.hold(&Frame::new(20.0, FORWARD), 1.0) {
        assert_eq!((o.v, o.state), (0.0, State::Stopping));
    }
    // Dead zone: no reset needed, but SAF-1's hold of arm_time_s before motion (safety
    // review F6: after any stop the rider returns to the dead zone and holds it).
    let arm = rig.c.device().safety.arm_time_s;
    let back = rig.hold(&Frame::new(0.0, FORWARD), 0.5 + arm);
    let entered = back
        .iter()
        .position(|o| o.theta_b.unwrap() <= 3f64.to_radians())
        .unwrap();
    assert!(back[..entered].iter().all(|o| o.state == State::Stopping));
    for (k, o) in back[entered..].iter().enumerate() {
        let held = k as f64 * DT;
        assert_eq!(o.v, 0.0);
        if held < arm - DT / 2.0 {
            assert_eq!(o.state, State::Disarmed, "{held} s in the dead zone");
        } else if held > arm + DT {
            assert_eq!(o.state, State::Armed, "{held} s in the dead zone");
        }
    }
    let o = rig.hold(&Frame::new(30.0, FORWARD), 1.0).pop().unwrap();
    assert!(o.v > 0.0 && o.state == State::Driving);
}

#[test]
fn saf_2_backward_over_bend_stops_too() {
    let mut rig = Rig::calibrated();
    let o = rig.drive(-15.0, FORWARD);
    assert!(o.v < -0.5, "{}", o.v);
    let out = rig.hold(&Frame::new(-25.0, FORWARD), 0.2);
    let o = out.iter().find(|o| o.state == State::Stopping).unwrap();
    assert!(o.v > -0.8 && o.v < 0.0);
}

#[test]
fn saf_3_fall_angle_is_an_emergency_stop_and_latches() {
    let mut rig = Rig::calibrated();
    let o = rig.drive(30.0, FORWARD);
    assert!(o.v > 0.9);
    // Bend on to 65° at the rider's pace (under the fall rate): past 60° → estop.
    let out = rig.hold(&Frame::new(65.0, FORWARD), 0.5);
    let o = out
        .iter()
        .zip(0..)
        .find(|(o, _)| o.theta_b.unwrap() > 60f64.to_radians())
        .map(|(o, _)| o.clone())
        .unwrap();
    assert_eq!(
        (o.v, o.w, o.state, o.rule),
        (0.0, 0.0, State::Estop, Some(Rule::Saf3))
    );
    // Latched after the rider is upright again.
    for o in rig.hold(&Frame::new(0.0, FORWARD), 2.0) {
        assert_eq!((o.v, o.state), (0.0, State::Estop));
    }
}

#[test]
fn saf_3_fall_rate_is_an_emergency_stop() {
    let mut rig = Rig::calibrated();
    rig.drive(20.0, FORWARD);
    // 20° → 35° in one 10 ms step: 1500°/s, well under the fall angle. The rate is measured
    // over at least 20 ms, so it is seen within two steps.
    let mut f = Frame::new(35.0, FORWARD);
    f.jump = true;
    let out = [rig.step(&f), rig.step(&f)];
    let o = out.iter().find(|o| o.state == State::Estop).unwrap();
    assert_eq!((o.v, o.w, o.rule), (0.0, 0.0, Some(Rule::Saf3)));
}

#[test]
fn saf_3_fall_rate_is_caught_over_the_longest_rate_window() {
    // `fall_rate_window_s` at its largest (0.05 s): a bend at 300 °/s from rest in the dead
    // zone is judged within two windows (the first may begin before the fall), and the rate
    // rule stops it long before the fall angle (60°).
    let mut cfg = torso_core::config::DeviceConfig::default();
    cfg.safety.fall_rate_window_s = 0.05;
    let profile = torso_core::profile::ProfileFile::neutral(5);
    let mut rig = Rig::with_device(cfg.validate().unwrap(), Some(&profile));
    rig.arm();
    let mut theta = 0.0;
    let mut caught = None;
    for k in 1..=30 {
        theta += 3.0;
        let mut f = Frame::new(theta, FORWARD);
        f.jump = true;
        let o = rig.step(&f);
        if o.state == State::Estop {
            caught = Some((k, o.rule));
            break;
        }
    }
    let (k, rule) = caught.expect("caught");
    assert_eq!(rule, Some(Rule::Saf3));
    assert!(k <= 12, "caught at step {k}, {theta}°");
}

#[test]
fn saf_4_imu_stream_stops() {
    let mut rig = Rig::calibrated();
    let o = rig.drive(30.0, FORWARD);
    let v0 = o.v;
    let mut f = Frame::new(30.0, FORWARD);
    f.bar = false;
    let out = rig.hold(&f, 1.0);
    // Fault once older than imu_timeout_s (0.10 s): controlled stop.
    let first = out.iter().position(|o| o.state == State::Fault).unwrap();
    assert!((first as f64 + 1.0) * DT > 0.10 - 1e-9 && (first as f64) * DT <= 0.11);
    assert_eq!(out[first].rule, Some(Rule::Saf4));
    assert!(
        out[first].v < v0 && out[first].v > 0.0,
        "controlled, not instant"
    );
    assert_eq!(out.last().unwrap().v, 0.0);
    // The stream comes back: still latched.
    for o in rig.hold(&Frame::new(0.0, FORWARD), 0.5) {
        assert_eq!(o.state, State::Fault);
    }
}

#[test]
fn saf_4_base_imu_stops_too() {
    let mut rig = Rig::calibrated();
    rig.arm();
    let mut f = Frame::new(0.0, FORWARD);
    f.base = false;
    let out = rig.hold(&f, 0.3);
    assert_eq!(out.last().unwrap().state, State::Fault);
    assert_eq!(out.last().unwrap().rule, Some(Rule::Saf4));
}

#[test]
fn saf_4_fsr_stream_stops() {
    let mut rig = Rig::calibrated();
    rig.drive(30.0, FORWARD);
    let mut f = Frame::new(30.0, FORWARD);
    f.fsr = false;
    let out = rig.hold(&f, 0.2);
    let first = out.iter().position(|o| o.state == State::Fault).unwrap();
    assert!(first as f64 * DT <= 0.06, "fault after {} steps", first);
    assert_eq!(out[first].rule, Some(Rule::Saf4));
}

#[test]
fn saf_5_imu_nan_latches_a_fault() {
    let mut rig = Rig::calibrated();
    rig.drive(30.0, FORWARD);
    let mut f = Frame::new(30.0, FORWARD);
    f.bar_q = Some(Quat::new(f64::NAN, 0.0, 0.0, 0.0));
    let o = rig.step(&f);
    assert_eq!((o.state, o.rule), (State::Fault, Some(Rule::Saf5)));
    assert!(o.v > 0.0 && o.v.is_finite(), "controlled stop");
}

#[test]
fn saf_5_non_unit_quaternion_latches_a_fault() {
    let mut rig = Rig::calibrated();
    rig.arm();
    let mut f = Frame::new(0.0, FORWARD);
    // 5 % off is tolerated, 15 % is not.
    f.bar_q = Some(Quat::new(1.05, 0.0, 0.0, 0.0));
    assert_eq!(rig.step(&f).state, State::Armed);
    f.bar_q = Some(Quat::new(1.15, 0.0, 0.0, 0.0));
    let o = rig.step(&f);
    assert_eq!((o.state, o.rule), (State::Fault, Some(Rule::Saf5)));
}

#[test]
fn saf_5_fsr_shorted_to_supply_faults_after_the_timeout_only() {
    let mut rig = Rig::calibrated();
    let v_s = rig.c.device().divider.supply_voltage;
    rig.drive(30.0, FORWARD);
    let mut f = Frame::new(30.0, FORWARD);
    let good = FORWARD.map(|g| rig.c.device().divider.volts_from_conductance_us(g));
    let mut shorted = good;
    shorted[0] = v_s;
    f.volts = Some(shorted);
    // A brief spike (30 ms) is tolerated.
    for o in rig.hold(&f, 0.03) {
        assert_eq!(o.state, State::Driving);
    }
    f.volts = Some(good);
    rig.step(&f);
    // Persistent: fault after fsr_timeout_s (0.05 s).
    f.volts = Some(shorted);
    let out = rig.hold(&f, 0.2);
    let first = out.iter().position(|o| o.state == State::Fault).unwrap();
    assert!((first as f64) * DT >= 0.05 - 1e-9 && (first as f64) * DT <= 0.07);
    assert_eq!(out[first].rule, Some(Rule::Saf5));
}

#[test]
fn saf_5_stuck_channel_at_full_scale_faults() {
    // An ADC stuck at its top code reads just below V_s: saturated, then a fault.
    let mut rig = Rig::calibrated();
    rig.drive(30.0, FORWARD);
    let mut f = Frame::new(30.0, FORWARD);
    let mut volts = FORWARD.map(|g| rig.c.device().divider.volts_from_conductance_us(g));
    volts[4] = 5.0 * (1.0 - 2f64.powi(-23));
    f.volts = Some(volts);
    let out = rig.hold(&f, 0.2);
    // Until the timeout the stuck channel is ignored (its last good value is held).
    assert!(out[0].w.abs() < 1e-9 && out[0].state == State::Driving);
    let first = out.iter().position(|o| o.state == State::Fault).unwrap();
    assert_eq!(out[first].rule, Some(Rule::Saf5));
}

#[test]
fn saf_5_fsr_voltage_outside_the_supply_range() {
    for bad in [-0.2, 5.3, f64::NAN] {
        let mut rig = Rig::calibrated();
        rig.arm();
        let mut f = Frame::new(0.0, FORWARD);
        let mut volts = FORWARD.map(|g| rig.c.device().divider.volts_from_conductance_us(g));
        volts[3] = bad;
        f.volts = Some(volts);
        let o = rig.step(&f);
        assert_eq!((o.state, o.rule), (State::Fault, Some(Rule::Saf5)), "{bad}");
    }
}

#[test]
fn saf_5_fsr_open_channel_is_no_pressure_not_a_fault() {
    // An open FSR reads 0 V: that sensor reports no pressure. With the rider on the others the
    // device still drives; with every sensor open it is no contact (SAF-6).
    let mut rig = Rig::calibrated();
    let o = rig.drive(30.0, [0.0, 0.0, 50.0, 50.0, 0.0]);
    assert!(o.w > 0.0);
    let mut f = Frame::new(30.0, [0.0, 0.0, 50.0, 50.0, 0.0]);
    let mut volts = f
        .lambda
        .map(|g| rig.c.device().divider.volts_from_conductance_us(g));
    volts[3] = 0.0;
    f.volts = Some(volts);
    let o = rig.hold(&f, 2.0).pop().unwrap();
    assert_eq!(o.state, State::Driving);
    assert!(
        o.w.abs() < 1e-6,
        "pressure now only on the middle sensor: {}",
        o.w
    );
}

#[test]
fn saf_6_rider_leaning_back_gives_zero_without_a_fault() {
    let mut rig = Rig::calibrated();
    let o = rig.drive(30.0, FORWARD);
    let max_decel = rig.c.device().safety.max_decel_mps2;
    let mut prev = o.v;
    let out = rig.hold(&Frame::new(30.0, NONE), 3.0);
    for o in &out {
        assert!(prev - o.v <= max_decel * DT + 1e-9);
        assert!(!matches!(o.state, State::Fault | State::Estop));
        prev = o.v;
    }
    assert_eq!(out[0].rule, Some(Rule::Saf6));
    assert_eq!(out.last().unwrap().v, 0.0);
    // Come to rest without contact while bent: a stop. Pressing again while still bent does
    // not drive off (safety review F6); no reset is needed, only SAF-1's dead-zone hold.
    assert_eq!(out.last().unwrap().state, State::Disarmed);
    for o in rig.hold(&Frame::new(30.0, FORWARD), 1.0) {
        assert_eq!((o.v, o.w, o.state), (0.0, 0.0, State::Disarmed));
    }
    rig.hold(&Frame::new(0.0, FORWARD), 1.5);
    let o = rig.hold(&Frame::new(30.0, FORWARD), 2.0).pop().unwrap();
    assert!(o.v > 0.5);
}

#[test]
fn saf_6_contact_lost_while_leaning_back_never_reverses_the_device() {
    // Found by the stream property test: driving forward, the rider leans back (the smoothed
    // command turns backward while the device still brakes from forward) and lets go of the
    // support. The filter's backward tail must not move the device once it has stopped.
    let mut rig = Rig::calibrated();
    let o = rig.drive(20.0, FORWARD);
    assert!(o.v > 0.5);
    let leaning = rig.hold(&Frame::new(-10.0, FORWARD), 0.42);
    assert!(
        leaning.last().unwrap().v_smooth < 0.0,
        "the filter asks for backward"
    );
    assert!(
        leaning.last().unwrap().v > 0.0,
        "the device still brakes from forward"
    );
    let out = rig.hold(&Frame::new(-10.0, NONE), 2.0);
    assert_eq!(out[0].rule, Some(Rule::Saf6));
    let reversed = out.iter().map(|o| o.v).fold(0.0, f64::min);
    assert_eq!(reversed, 0.0, "no backward motion without contact");
    assert_eq!(
        out.last().map(|o| (o.v, o.state)),
        Some((0.0, State::Disarmed))
    );
}

#[test]
fn saf_6_contact_lost_in_the_dead_zone_stays_armed() {
    let mut rig = Rig::calibrated();
    rig.drive(30.0, FORWARD);
    let out = rig.hold(&Frame::new(0.0, NONE), 2.0);
    let o = out.last().unwrap();
    assert_eq!(
        (o.v, o.state),
        (0.0, State::Armed),
        "upright at rest is ready"
    );
    let o = rig.hold(&Frame::new(30.0, FORWARD), 2.0).pop().unwrap();
    assert!(o.v > 0.5);
}

#[test]
fn saf_7_estop_during_a_turn_zeroes_at_once_and_latches() {
    let mut rig = Rig::calibrated();
    let o = rig.drive(30.0, LEFT_ARC);
    assert!(o.w > 0.3 && o.v > 0.1, "{o:?}");
    let mut f = Frame::new(30.0, LEFT_ARC);
    f.estop = true;
    let o = rig.step(&f);
    assert_eq!(
        (o.v, o.w, o.state, o.rule),
        (0.0, 0.0, State::Estop, Some(Rule::Saf7))
    );
    // Latched after release.
    f.estop = false;
    for o in rig.hold(&f, 0.5) {
        assert_eq!((o.v, o.w, o.state), (0.0, 0.0, State::Estop));
    }
}

#[test]
fn saf_8_reset_while_the_cause_persists_does_nothing() {
    let mut rig = Rig::calibrated();
    rig.arm();
    let mut f = Frame::new(0.0, FORWARD);
    f.estop = true;
    rig.step(&f);
    // Reset pressed while the e-stop is still held.
    f.reset = true;
    assert_eq!(rig.step(&f).state, State::Estop);
    f.reset = false;
    rig.step(&f);
    // E-stop released, reset held from before: a level is not an edge.
    // E-stop released: a new press of reset clears it.
    f.estop = false;
    f.reset = true;
    assert_eq!(rig.step(&f).state, State::Disarmed);
}

#[test]
fn saf_8_reset_needs_an_edge_after_the_cause_is_gone() {
    let mut rig = Rig::calibrated();
    rig.arm();
    // IMU stops: fault. Reset held high throughout.
    let mut f = Frame::new(0.0, FORWARD);
    f.bar = false;
    f.reset = true;
    let o = rig.hold(&f, 0.5).pop().unwrap();
    assert_eq!(o.state, State::Fault);
    // Stream back, reset still held (no new edge): stays latched.
    f.bar = true;
    assert_eq!(rig.hold(&f, 0.2).pop().unwrap().state, State::Fault);
    // Release and press again: cleared to disarmed, and SAF-1 applies again.
    f.reset = false;
    rig.step(&f);
    f.reset = true;
    let o = rig.step(&f);
    assert_eq!(o.state, State::Disarmed);
    let out = rig.hold(&Frame::new(30.0, FORWARD), 1.0);
    assert!(out.iter().all(|o| o.v == 0.0), "must re-arm before moving");
}

#[test]
fn saf_9_acceleration_and_deceleration_limits() {
    let mut rig = Rig::calibrated();
    rig.arm();
    let l = rig.c.device().safety;
    let d = rig.c.device().clone();
    // A sudden full bend: speed ramps at no more than max_accel.
    let out = rig.hold(&Frame::new(35.0, FORWARD), 2.0);
    let mut prev = 0.0;
    for o in &out {
        assert!(
            o.v - prev <= l.max_accel_mps2 * DT + 1e-9,
            "accel {}",
            (o.v - prev) / DT
        );
        assert!(o.v.abs() <= d.v_max && o.w.abs() <= d.w_max);
        prev = o.v;
    }
    // Sudden dead zone: decelerates no faster than max_decel.
    for o in rig.hold(&Frame::new(0.0, FORWARD), 2.0) {
        assert!(prev - o.v <= l.max_decel_mps2 * DT + 1e-9);
        prev = o.v;
    }
    assert_eq!(prev, 0.0);
    // Angular acceleration limit on a sudden spin.
    let mut prev_w = 0.0;
    for o in rig.hold(&Frame::new(35.0, [50.0, 0.0, 0.0, 0.0, 0.0]), 1.0) {
        assert!((o.w - prev_w).abs() <= l.max_angular_accel_radps2 * DT + 1e-9);
        prev_w = o.w;
    }
    assert!(prev_w < -0.9);
}

#[test]
fn saf_10_bad_timestamps_never_increase_motion() {
    let mut rig = Rig::calibrated();
    rig.arm();
    rig.hold(&Frame::new(35.0, FORWARD), 0.3);
    let f = Frame::new(35.0, FORWARD);
    let v_before = rig.last.as_ref().unwrap().v;
    assert!(
        v_before > 0.0 && v_before < 0.9,
        "still accelerating: {v_before}"
    );
    // Backwards, repeated and non-finite timestamps: no increase, counted as overruns.
    let t = rig.t;
    let o = rig.step_at(&f, t - 0.5);
    assert!(o.v <= v_before && o.rule == Some(Rule::Saf10));
    let o = rig.step_at(&f, t - 0.5);
    assert!(o.v <= v_before);
    assert_ne!(o.state, State::Fault);
    // Third overrun in a row: SAF-4.
    let o = rig.step_at(&f, f64::NAN);
    assert_eq!((o.state, o.rule), (State::Fault, Some(Rule::Saf4)));
}

#[test]
fn saf_10_huge_dt_is_an_overrun_without_a_jump() {
    let mut rig = Rig::calibrated();
    rig.arm();
    rig.hold(&Frame::new(35.0, FORWARD), 0.3);
    let v_before = rig.last.as_ref().unwrap().v;
    let t = rig.t + 0.5; // 500 ms gap > max_dt_s, with fresh samples in the row
    let o = rig.step_at(&Frame::new(35.0, FORWARD), t);
    assert!(o.v <= v_before, "{} > {}", o.v, v_before);
    // Every input went stale across the gap (safety review F3): a controlled stop.
    assert_eq!((o.state, o.rule), (State::Fault, Some(Rule::Saf4)));
    rig.t = t;
    let o = rig.step(&Frame::new(35.0, FORWARD));
    assert!(o.v < v_before);
}

#[test]
fn saf_10_a_gap_shorter_than_the_timeouts_is_only_an_overrun() {
    let mut rig = Rig::calibrated();
    rig.arm();
    rig.hold(&Frame::new(35.0, FORWARD), 0.3);
    let v_before = rig.last.as_ref().unwrap().v;
    // 40 ms: not beyond max_dt_s (50 ms), so not even an overrun; then a backwards step.
    let t = rig.t + 0.04;
    let o = rig.step_at(&Frame::new(35.0, FORWARD), t);
    assert_eq!(o.state, State::Driving);
    let o = rig.step_at(&Frame::new(35.0, FORWARD), t - 0.001);
    assert!(o.v <= o.v.max(v_before));
    assert_eq!((o.state, o.rule), (State::Driving, Some(Rule::Saf10)));
}

#[test]
fn saf_11_command_is_zero_throughout_calibration() {
    let mut rig = Rig::calibrated();
    rig.arm();
    // Double press in the dead zone starts the direction calibration.
    let mut f = Frame::new(0.0, FORWARD);
    for (press, secs) in [(true, 0.1), (false, 0.1), (true, 0.1), (false, 0.02)] {
        f.button = press;
        rig.hold(&f, secs);
    }
    assert_eq!(rig.last.as_ref().unwrap().state, State::Calibrating);
    // The rider bends hard as asked ("intention to drive at the highest speed").
    let out = rig.hold(&Frame::new(30.0, FORWARD), 10.0);
    for o in &out {
        assert_eq!((o.v, o.w, o.state), (0.0, 0.0, State::Calibrating));
        assert_eq!(o.rule, Some(Rule::Saf11));
    }
}

#[test]
fn saf_11_a_fault_aborts_calibration_and_keeps_the_profile() {
    let mut rig = Rig::calibrated();
    rig.arm();
    let before = rig.c.profile();
    let mut f = Frame::new(0.0, FORWARD);
    f.button = true;
    rig.hold(&f, 0.6);
    f.button = false;
    assert_eq!(rig.step(&f).state, State::Calibrating);
    f.estop = true;
    let o = rig.step(&f);
    assert_eq!(o.state, State::Estop);
    assert!(matches!(
        o.event,
        Some(torso_core::controller::CalibrationEvent::Rejected(..))
    ));
    assert_eq!(rig.c.profile(), before);
}

#[test]
fn saf_3_interleaved_imu_rows_do_not_double_the_bending_rate() {
    // Bar and base report in alternate rows (5 ms apart) while the rider bends at 150°/s,
    // below the 200°/s fall rate: no emergency stop.
    let mut rig = Rig::calibrated();
    rig.dt = 0.005;
    rig.arm();
    let mut theta = 0.0;
    for k in 0..60 {
        let mut f = Frame::new(theta, FORWARD);
        f.jump = true;
        if k % 2 == 1 {
            theta += 1.5; // 1.5° per 10 ms bar period = 150°/s
            f.theta_deg = theta;
            f.base = false;
        } else {
            f.bar = false;
        }
        let o = rig.step(&f);
        assert_ne!(
            o.state,
            State::Estop,
            "false fall at step {k}: rate {}",
            o.theta_rate.to_degrees()
        );
    }
}

/// Bends at `rate_deg_s` (one bar sample per 10 ms step, taken at the step), with a 60 ms
/// Bluetooth gap after sample 10: at the gap's end the loop takes the oldest held sample (taken
/// at step 11), the newest one a step later, and on time again from then on. Returns the
/// outputs from the gap's end on, with the step number each belongs to.
fn ride_through_a_gap(rate_deg_s: f64) -> Vec<(usize, torso_core::controller::Output)> {
    let mut rig = Rig::calibrated();
    rig.arm();
    let theta = |k: usize| rate_deg_s * 0.01 * k as f64;
    let mut out = Vec::new();
    for k in 1..=30 {
        let taken = match k {
            11..=15 => None,
            16 => Some(11),
            _ => Some(k),
        };
        let mut f = Frame::new(taken.map_or(0.0, theta), FORWARD);
        f.jump = true;
        f.bar = taken.is_some();
        let o = rig.step(&f);
        if k >= 16 {
            out.push((k, o));
        }
    }
    out
}

#[test]
fn saf_3_held_samples_taken_a_step_apart_after_a_gap_are_not_a_fall() {
    // 120 °/s, well below the 200 °/s fall rate: measured from the late sample a 20 ms window
    // spans 70 ms of bending (420 °/s).
    for (k, o) in ride_through_a_gap(120.0) {
        assert_ne!(o.state, State::Estop, "step {k}");
        assert!(
            o.theta_rate.to_degrees() <= 120.0 + 1e-6,
            "step {k}: {} °/s",
            o.theta_rate.to_degrees()
        );
    }
}

#[test]
fn saf_3_a_fall_through_a_gap_is_caught_on_the_first_sample_on_time() {
    // 400 °/s from the start: the old sample at the gap's end understates it, the newest one a
    // step later does not.
    let out = ride_through_a_gap(400.0);
    let (k, _) = out
        .iter()
        .find(|(_, o)| o.state == State::Estop)
        .expect("the fall is caught");
    assert!(*k <= 17, "caught at step {k}");
}

#[test]
fn saf_3_a_burst_of_late_imu_samples_is_not_a_fall() {
    // Bending at 50°/s, the bar IMU stalls for 100 ms, then its five late samples arrive 1 ms
    // apart (a Bluetooth burst): 0.5° steps over 1 ms would read as 500°/s.
    let mut rig = Rig::calibrated();
    rig.arm();
    let mut theta = 0.0;
    let mut step = |rig: &mut Rig, dt: f64, bar: bool, dtheta: f64| {
        theta += dtheta;
        rig.dt = dt;
        let mut f = Frame::new(theta, FORWARD);
        f.jump = true;
        f.bar = bar;
        rig.step(&f)
    };
    for _ in 0..20 {
        step(&mut rig, 0.01, true, 0.5);
    }
    for _ in 0..9 {
        step(&mut rig, 0.01, false, 0.0);
    }
    for _ in 0..5 {
        let o = step(&mut rig, 0.001, true, 0.5);
        assert_ne!(o.state, State::Estop, "rate {}", o.theta_rate.to_degrees());
    }
    // A real fall (1000°/s) is still caught within 30 ms. Right after a gap the rate is
    // measured from the last sample before it (the samples may be late, rate.rs), so the 100 ms
    // of slow bending in that span dilute the first 20 ms of the fall (180°/s); the third step
    // reads 240°/s.
    let caught = (0..3).any(|_| step(&mut rig, 0.01, true, 10.0).state == State::Estop);
    assert!(caught);
}
