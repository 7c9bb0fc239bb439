//! Property test over random and adversarial input streams through `Controller::step`: the
//! command is always finite and within the limits, acceleration never exceeds `max_accel`,
//! deceleration never exceeds `max_decel` except in the emergency stops of SAF-3/SAF-7, bad
//! steps never increase motion, and nothing moves before the supervisor has armed. The same
//! holds with every option beyond the paper turned on (stop assist, One Euro, drive profiles,
//! offset tracking, backward turning). Remote inputs mixed into the stream (a remote e-stop
//! link's heartbeat going silent and coming back, calibration requests from the display): a
//! silent link never lets motion grow, and a request starts a calibration only at rest.

use proptest::prelude::*;
use torso_core::bend::Quat;
use torso_core::config::{Device, DeviceConfig, DriveProfileSection};
use torso_core::controller::{CalibrationKind, Controller, Inputs, RemoteLink};
use torso_core::profile::ProfileFile;
use torso_core::rad_from_deg;
use torso_core::smoothing::SmoothingMode;
use torso_core::supervisor::State;

#[derive(Debug, Clone)]
struct Segment {
    steps: usize,
    theta_deg: f64,
    pattern: usize,
    button: bool,
    estop: bool,
    reset: bool,
    /// The remote e-stop link is silent during this segment (when the stream uses one).
    silent: bool,
    /// The display asks for a calibration at the segment's first step.
    calibrate: Option<CalibrationKind>,
}

#[derive(Debug, Clone, Copy)]
enum Glitch {
    None,
    Dt(f64),
    DropFsr,
    DropBar,
    DropBase,
    NanBar,
    BigQuat,
    FsrVolts(f64),
}

const PATTERNS: [[f64; 5]; 5] = [
    [0.0, 0.0, 50.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 50.0, 0.0],
    [50.0, 0.0, 0.0, 0.0, 0.0],
    [0.0; 5],
    [10.0, 20.0, 5.0, 30.0, 2.0],
];

fn segment() -> impl Strategy<Value = Segment> {
    (
        10usize..150,
        prop_oneof![
            Just(0.0),
            Just(1.0),
            -5.0f64..45.0,
            Just(30.0),
            Just(-15.0),
            Just(70.0)
        ],
        0usize..5,
        prop::bool::weighted(0.05),
        prop::bool::weighted(0.05),
        prop::bool::weighted(0.1),
        prop::bool::weighted(0.1),
        prop_oneof![
            18 => Just(None),
            1 => Just(Some(CalibrationKind::Neutral)),
            1 => Just(Some(CalibrationKind::Direction)),
        ],
    )
        .prop_map(
            |(steps, theta_deg, pattern, button, estop, reset, silent, calibrate)| Segment {
                steps,
                theta_deg,
                pattern,
                button,
                estop,
                reset,
                silent,
                calibrate,
            },
        )
}

fn glitch() -> impl Strategy<Value = Glitch> {
    prop_oneof![
        400 => Just(Glitch::None),
        1 => prop_oneof![Just(0.0), Just(-0.02), Just(0.2), Just(f64::NAN), Just(5.0)].prop_map(Glitch::Dt),
        1 => Just(Glitch::DropFsr),
        1 => Just(Glitch::DropBar),
        1 => Just(Glitch::DropBase),
        1 => Just(Glitch::NanBar),
        1 => Just(Glitch::BigQuat),
        1 => prop_oneof![Just(-1.0), Just(5.0), Just(7.0), Just(f64::INFINITY)].prop_map(Glitch::FsrVolts),
    ]
}

fn stream() -> impl Strategy<Value = (Vec<Segment>, Vec<Glitch>, bool)> {
    (
        prop::collection::vec(segment(), 3..12),
        prop::collection::vec(glitch(), 1500),
        prop::bool::ANY,
    )
}

/// Every option beyond the paper on (the drive-profile hold at its shortest, 1.5 s, so the
/// random button presses reach it).
fn every_option() -> Device {
    let mut c = DeviceConfig::default();
    c.mapping.smoothing = SmoothingMode::OneEuro;
    c.mapping.stop_assist.enabled = true;
    c.mapping.backward_turning = true;
    c.mapping.drive_profile_hold_s = 1.5;
    for (name, v, a) in [("indoor", 0.4, 0.5), ("outdoor", 1.0, 1.0)] {
        c.mapping
            .drive_profiles
            .push(DriveProfileSection {
                name: name.try_into().unwrap(),
                v_max_mps: v,
                w_max_radps: v,
                max_accel_mps2: a,
            })
            .unwrap();
    }
    c.fsr.offset_tracking.enabled = true;
    c.fsr.offset_tracking.quiet_s = 0.5;
    c.validate().unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn commands_stay_safe_on_any_stream((segments, glitches, remote) in stream()) {
        check_stream(DeviceConfig::default().validate().unwrap(), &segments, &glitches, remote)?;
    }

    #[test]
    fn commands_stay_safe_on_any_stream_with_every_option((segments, glitches, remote) in stream()) {
        check_stream(every_option(), &segments, &glitches, remote)?;
    }
}

fn check_stream(
    device: Device,
    segments: &[Segment],
    glitches: &[Glitch],
    remote: bool,
) -> Result<(), TestCaseError> {
    {
        let lim = device.safety;
        let nominal = 1.0 / device.rate_hz;
        let mut c = Controller::new(device.clone(), Some(&ProfileFile::neutral(5))).unwrap();
        let mut t = 50.0;
        let mut theta = 0.0f64;
        let (mut pv, mut pw) = (0.0f64, 0.0f64);
        let mut armed_since_disarm = false;
        let mut k = 0usize;
        // Start with an arming hold and a drive so the random part begins in motion.
        let start = [
            Segment {
                steps: 130,
                theta_deg: 0.0,
                pattern: 0,
                button: false,
                estop: false,
                reset: false,
                silent: false,
                calibrate: None,
            },
            Segment {
                steps: 100,
                theta_deg: 30.0,
                pattern: 1,
                button: false,
                estop: false,
                reset: false,
                silent: false,
                calibrate: None,
            },
        ];
        let mut driven = 0usize;
        let mut prev = State::Disarmed;
        for (i, seg) in start.iter().chain(segments).enumerate() {
            let clean = i < start.len();
            for n in 0..seg.steps {
                let g = if clean {
                    Glitch::None
                } else {
                    glitches[k % glitches.len()]
                };
                k += 1;
                let dt = match g {
                    Glitch::Dt(d) => d,
                    _ => 0.01,
                };
                t += dt;
                theta += (seg.theta_deg - theta).clamp(-0.8, 0.8);
                let mut volts =
                    PATTERNS[seg.pattern].map(|l| device.divider.volts_from_conductance_us(l));
                if let Glitch::FsrVolts(v) = g {
                    volts[1] = v;
                }
                let mut bar = Quat::from_axis_angle([0.0, 1.0, 0.0], rad_from_deg(theta));
                if let Glitch::NanBar = g {
                    bar.x = f64::NAN;
                }
                if let Glitch::BigQuat = g {
                    bar = Quat::new(bar.w * 1.3, bar.x * 1.3, bar.y * 1.3, bar.z * 1.3);
                }
                let inputs = Inputs {
                    fsr_volts: (!matches!(g, Glitch::DropFsr)).then_some(&volts[..]),
                    bar: (!matches!(g, Glitch::DropBar)).then_some(bar),
                    base: (!matches!(g, Glitch::DropBase)).then_some(Quat::IDENTITY),
                    button: seg.button,
                    estop: seg.estop,
                    reset: seg.reset,
                    remote_link: match (remote, seg.silent) {
                        (false, _) => RemoteLink::Unused,
                        (true, false) => RemoteLink::Alive,
                        (true, true) => RemoteLink::Silent,
                    },
                    calibrate: seg.calibrate.filter(|_| n == 0),
                };
                let o = c.step(&inputs, t);
                prop_assert!(o.v.is_finite() && o.w.is_finite());
                prop_assert!(
                    o.v.abs() <= device.v_max + 1e-12 && o.w.abs() <= device.w_max + 1e-12
                );
                let good_dt = dt.is_finite() && dt > 0.0 && dt <= lim.max_dt_s;
                let step_dt = if good_dt { dt } else { nominal };
                let (dv, dw) = (o.v.abs() - pv.abs(), o.w.abs() - pw.abs());
                if !good_dt {
                    prop_assert!(dv <= 1e-12 && dw <= 1e-12, "bad dt increased motion");
                }
                if inputs.remote_link == RemoteLink::Silent {
                    prop_assert!(
                        dv <= 1e-12 && dw <= 1e-12,
                        "motion grew with the link silent"
                    );
                }
                if inputs.calibrate.is_some() && !matches!(prev, State::Disarmed | State::Armed) {
                    prop_assert!(
                        o.event.is_none(),
                        "a request started a calibration in {prev:?}"
                    );
                }
                if inputs.estop {
                    prop_assert_eq!((o.v, o.w), (0.0, 0.0));
                }
                prop_assert!(
                    dv <= lim.max_accel_mps2 * step_dt + 1e-9,
                    "accel {}",
                    dv / step_dt
                );
                prop_assert!(dw <= lim.max_angular_accel_radps2 * step_dt + 1e-9);
                // Across a sign change the braking counts too.
                let decel = (pv - o.v).abs().min(pv.abs());
                if o.state != State::Estop {
                    prop_assert!(
                        decel <= lim.max_decel_mps2 * step_dt + 1e-9,
                        "decel {}",
                        decel / step_dt
                    );
                }
                match o.state {
                    State::Armed | State::Driving => armed_since_disarm = true,
                    State::Disarmed | State::Calibrating if o.v == 0.0 && o.w == 0.0 => {
                        armed_since_disarm = false
                    }
                    _ => {}
                }
                if dv > 0.0 || dw > 0.0 {
                    prop_assert!(
                        o.state == State::Driving && armed_since_disarm,
                        "motion increase in {:?}",
                        o.state
                    );
                }
                if matches!(o.state, State::Calibrating | State::Estop) {
                    prop_assert_eq!((o.v, o.w), (0.0, 0.0));
                }
                driven += usize::from(o.state == State::Driving);
                prev = o.state;
                pv = o.v;
                pw = o.w;
            }
        }
        prop_assert!(driven > 50, "the stream must exercise driving");
    }
    Ok(())
}
