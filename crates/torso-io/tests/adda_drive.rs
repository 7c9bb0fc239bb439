//! Drive mapping at its corners, and `DacDrive` on scripted and logging buses: exact DAC
//! frames, direction-line order, neutral on every error path.

use std::cell::RefCell;
use std::f64::consts::PI;
use std::rc::Rc;

use embedded_hal::digital::{self, OutputPin};
use embedded_hal::spi::{self, Operation, SpiDevice};
use embedded_hal_mock::eh1::digital::{Mock as PinMock, State, Transaction as P};
use embedded_hal_mock::eh1::spi::{Mock as SpiMock, Transaction as S};
use torso_io::adda::{
    Dac8532, DacDrive, DirectionLines, Drive, DriveError, DriveMapping, DriveVolts,
    JoystickMapping, RecordingDrive, Wheel, WheelMapping,
};

fn joystick() -> DriveMapping {
    DriveMapping::Joystick(JoystickMapping::default())
}

fn dv(a: f64, b: f64, left_reverse: bool, right_reverse: bool) -> DriveVolts {
    DriveVolts {
        a,
        b,
        left_reverse,
        right_reverse,
    }
}

fn close(got: DriveVolts, want: DriveVolts) {
    let ok = (got.a - want.a).abs() < 1e-12
        && (got.b - want.b).abs() < 1e-12
        && got.left_reverse == want.left_reverse
        && got.right_reverse == want.right_reverse;
    assert!(ok, "got {got:?}, want {want:?}");
}

#[test]
fn joystick_mapping_at_its_corners() {
    // 2.5 V centres, 1 V spans, 1 m/s and 1 rad/s at full deflection.
    let m = joystick();
    let cases = [
        ((0.0, 0.0), (2.5, 2.5)),
        ((1.0, 0.0), (3.5, 2.5)),
        ((-1.0, 0.0), (1.5, 2.5)),
        ((0.0, 1.0), (2.5, 3.5)),
        ((0.0, -1.0), (2.5, 1.5)),
        ((1.0, 1.0), (3.5, 3.5)),
        ((-1.0, 1.0), (1.5, 3.5)),
        ((1.0, -1.0), (3.5, 1.5)),
        ((0.5, -0.25), (3.0, 2.25)),
        ((2.0, -5.0), (3.5, 1.5)), // beyond the limits: clamped
        ((-1e9, 1e9), (1.5, 3.5)),
    ];
    for ((v, w), (a, b)) in cases {
        close(m.volts(v, w), dv(a, b, false, false));
    }
    close(m.neutral(), dv(2.5, 2.5, false, false));
}

#[test]
fn joystick_mapping_inverts_and_scales() {
    let m = DriveMapping::Joystick(JoystickMapping {
        v_centre_volts: 2.0,
        v_span_volts: 1.5,
        w_centre_volts: 3.0,
        w_span_volts: 0.5,
        v_max_mps: 0.5,
        w_max_radps: 2.0,
        invert_v: true,
        invert_w: false,
    });
    close(m.volts(0.25, 1.0), dv(2.0 - 0.75, 3.25, false, false));
    close(m.volts(-0.5, -2.0), dv(3.5, 2.5, false, false));
}

#[test]
fn non_finite_commands_give_neutral() {
    let wheels = DriveMapping::WheelSpeeds(WheelMapping::default());
    for m in [joystick(), wheels] {
        for (v, w) in [
            (f64::NAN, 0.0),
            (0.0, f64::NAN),
            (f64::INFINITY, 0.0),
            (0.5, f64::NEG_INFINITY),
        ] {
            assert_eq!(m.volts(v, w), m.neutral(), "{m:?} ({v}, {w})");
        }
    }
    assert_eq!(
        DriveMapping::WheelSpeeds(WheelMapping::default()).neutral(),
        dv(0.0, 0.0, false, false)
    );
}

fn wheels(max_rpm: f64) -> DriveMapping {
    DriveMapping::WheelSpeeds(WheelMapping {
        track_width_m: 0.5,
        wheel_radius_m: 0.25,
        mv_per_rpm: 5000.0 / 1200.0,
        max_rpm,
    })
}

#[test]
fn wheel_mapping_from_differential_drive() {
    let m = wheels(1200.0);
    // 1 m/s on a 0.25 m wheel: 1 / (2π · 0.25) rev/s = 120/π rpm; 1200 rpm is 5 V.
    let one = 120.0 / PI * 5.0 / 1200.0;
    close(m.volts(1.0, 0.0), dv(one, one, false, false));
    close(m.volts(-1.0, 0.0), dv(one, one, true, true));
    // Turning on the spot at 2 rad/s: each wheel at 2 · 0.25 = 0.5 m/s, left backwards.
    close(m.volts(0.0, 2.0), dv(one / 2.0, one / 2.0, true, false));
    close(m.volts(0.0, -2.0), dv(one / 2.0, one / 2.0, false, true));
    // 1 m/s and 1 rad/s: left 0.75 m/s, right 1.25 m/s.
    close(m.volts(1.0, 1.0), dv(0.75 * one, 1.25 * one, false, false));
}

#[test]
fn wheel_mapping_scales_both_wheels_past_max_rpm() {
    let m = wheels(100.0);
    let full = 100.0 * 5.0 / 1200.0;
    close(m.volts(10.0, 0.0), dv(full, full, false, false));
    // Left 7.5 m/s, right 12.5 m/s: the right wheel is capped, the left keeps the ratio 0.6.
    close(m.volts(10.0, 10.0), dv(0.6 * full, full, false, false));
    close(m.volts(-10.0, 10.0), dv(full, 0.6 * full, true, true));
}

#[test]
fn mappings_that_leave_the_dac_range_are_refused() {
    let high = DriveMapping::Joystick(JoystickMapping {
        v_centre_volts: 4.5,
        ..JoystickMapping::default()
    });
    assert!(high.validate(5.0).is_err());
    assert!(joystick().validate(5.0).is_ok());
    assert!(joystick().validate(3.0).is_err());
    let fast = DriveMapping::WheelSpeeds(WheelMapping {
        max_rpm: 1300.0,
        ..WheelMapping::default()
    });
    assert!(fast.validate(5.0).is_err());
    assert!(wheels(1200.0).validate(5.0).is_ok());
}

fn frame(bytes: [u8; 3]) -> [S<u8>; 3] {
    [
        S::transaction_start(),
        S::write_vec(bytes.to_vec()),
        S::transaction_end(),
    ]
}

fn script(frames: &[[u8; 3]]) -> Vec<S<u8>> {
    frames.iter().flat_map(|&f| frame(f)).collect()
}

// 2.5 V of 5 V: 32767.5 rounds to 32768.
const A_CENTRE: [u8; 3] = [0x30, 0x80, 0x00];
const B_CENTRE: [u8; 3] = [0x34, 0x80, 0x00];

#[test]
fn dac_joystick_drive_writes_neutral_first_then_commands() {
    let spi = SpiMock::new(&script(&[
        A_CENTRE,
        B_CENTRE,
        [0x30, 0x99, 0x99], // v 0.5: 3.0 V = 0.6 · 65535 = 39321
        [0x34, 0x66, 0x66], // w −0.5: 2.0 V = 0.4 · 65535 = 26214
        A_CENTRE,           // NaN: neutral
        B_CENTRE,
        A_CENTRE, // neutral()
        B_CENTRE,
    ]));
    let mut check = spi.clone();
    let dac = Dac8532::new(spi, 5.0).expect("dac");
    let mut drive = DacDrive::joystick(dac, JoystickMapping::default()).expect("drive");
    assert_eq!(drive.last(), Some(dv(2.5, 2.5, false, false)));
    drive.send(0.5, -0.5).expect("send");
    assert_eq!(drive.last(), Some(dv(3.0, 2.0, false, false)));
    drive.send(f64::NAN, 0.0).expect("send");
    drive.neutral().expect("neutral");
    check.done();
}

#[test]
fn dac_wheel_drive_switches_direction_lines_around_zero() {
    // per_mps = 60 / (2π r) = 100 rpm per m/s; 8 mV/rpm: 1 m/s is 0.8 V, 0.5 m/s 0.4 V.
    let mapping = DriveMapping::WheelSpeeds(WheelMapping {
        track_width_m: 0.5,
        wheel_radius_m: 0.3 / PI,
        mv_per_rpm: 8.0,
        max_rpm: 400.0,
    });
    let zero_a = [0x30, 0x00, 0x00];
    let zero_b = [0x34, 0x00, 0x00];
    let a_08 = [0x30, 0x28, 0xF6]; // 0.16 · 65535 = 10485.6 → 10486
    let b_08 = [0x34, 0x28, 0xF6];
    let a_04 = [0x30, 0x14, 0x7B]; // 0.08 · 65535 = 5242.8 → 5243
    let b_04 = [0x34, 0x14, 0x7B];
    let spi = SpiMock::new(&script(&[
        zero_a, zero_b, // construction: neutral
        a_08, b_08, // (1, 0): forward, no line change
        zero_a, a_04, b_04, // (0, 2): left stops, reverses, runs; right unchanged
        a_08, zero_b, // (−1, 0): left reverse already; right stops, its line fails
        zero_a, zero_b, // neutral after the failure
    ]));
    // Reverse is the high level.
    let left = PinMock::new(&[P::set(State::Low), P::set(State::High), P::set(State::Low)]);
    let right = PinMock::new(&[
        P::set(State::Low),
        P::set(State::High).with_error(embedded_hal_mock::eh1::MockError::Io(
            std::io::ErrorKind::BrokenPipe,
        )),
        P::set(State::Low),
    ]);
    let (mut c_spi, mut c_left, mut c_right) = (spi.clone(), left.clone(), right.clone());
    let dac = Dac8532::new(spi, 5.0).expect("dac");
    let dirs = DirectionLines {
        left,
        right,
        reverse_high: true,
    };
    let mut drive = DacDrive::new(dac, mapping, Some(dirs)).expect("drive");
    drive.send(1.0, 0.0).expect("forward");
    drive.send(0.0, 2.0).expect("spin");
    assert_eq!(
        drive.last().map(|d| (d.left_reverse, d.right_reverse)),
        Some((true, false))
    );
    match drive.send(-1.0, 0.0) {
        Err(DriveError::Direction { wheel, .. }) => assert_eq!(wheel, Wheel::Right),
        other => panic!("expected a direction error, got {other:?}"),
    }
    assert_eq!(drive.last(), Some(dv(0.0, 0.0, false, false)));
    c_spi.done();
    c_left.done();
    c_right.done();
}

#[test]
fn wheel_mapping_without_direction_lines_is_refused() {
    let spi = SpiMock::<u8>::new(&[]);
    let mut check = spi.clone();
    let dac = Dac8532::new(spi, 5.0).expect("dac");
    let r = DacDrive::<_, PinMock>::new(dac, wheels(1200.0), None);
    assert!(matches!(r, Err(DriveError::Config(_))));
    check.done();
}

// A bus and pins that log into one list, so the order across them is visible, and fail on
// request.

#[derive(Debug, Clone, PartialEq)]
enum Ev {
    Frame(Vec<u8>),
    FailedFrame(Vec<u8>),
    Pin(&'static str, bool),
    FailedPin(&'static str),
}

type Log = Rc<RefCell<Vec<Ev>>>;

struct LogSpi {
    log: Log,
    /// Frames (counted from 0) that fail.
    fail: Vec<usize>,
    count: usize,
}

impl spi::ErrorType for LogSpi {
    type Error = spi::ErrorKind;
}

impl SpiDevice for LogSpi {
    fn transaction(&mut self, ops: &mut [Operation<'_, u8>]) -> Result<(), spi::ErrorKind> {
        let mut bytes = Vec::new();
        for op in ops.iter() {
            if let Operation::Write(w) = op {
                bytes.extend_from_slice(w);
            }
        }
        let n = self.count;
        self.count += 1;
        if self.fail.contains(&n) {
            self.log.borrow_mut().push(Ev::FailedFrame(bytes));
            Err(spi::ErrorKind::Other)
        } else {
            self.log.borrow_mut().push(Ev::Frame(bytes));
            Ok(())
        }
    }
}

struct LogPin {
    log: Log,
    name: &'static str,
    fail: bool,
}

impl digital::ErrorType for LogPin {
    type Error = digital::ErrorKind;
}

impl OutputPin for LogPin {
    fn set_low(&mut self) -> Result<(), digital::ErrorKind> {
        self.set(false)
    }
    fn set_high(&mut self) -> Result<(), digital::ErrorKind> {
        self.set(true)
    }
}

impl LogPin {
    fn set(&mut self, high: bool) -> Result<(), digital::ErrorKind> {
        if self.fail {
            self.log.borrow_mut().push(Ev::FailedPin(self.name));
            return Err(digital::ErrorKind::Other);
        }
        self.log.borrow_mut().push(Ev::Pin(self.name, high));
        Ok(())
    }
}

fn logged_drive(mapping: DriveMapping, fail: Vec<usize>) -> (DacDrive<LogSpi, LogPin>, Log) {
    let log: Log = Rc::default();
    let spi = LogSpi {
        log: log.clone(),
        fail,
        count: 0,
    };
    let pin = |name| LogPin {
        log: log.clone(),
        name,
        fail: false,
    };
    let dirs = DirectionLines {
        left: pin("left"),
        right: pin("right"),
        reverse_high: false,
    };
    let drive =
        DacDrive::new(Dac8532::new(spi, 5.0).expect("dac"), mapping, Some(dirs)).expect("drive");
    log.borrow_mut().clear();
    (drive, log)
}

fn f(b: [u8; 3]) -> Ev {
    Ev::Frame(b.to_vec())
}

#[test]
fn a_reversing_wheel_is_stopped_before_its_line_switches() {
    let (mut drive, log) = logged_drive(wheels(1200.0), vec![]);
    drive.send(-1.0, 0.0).expect("reverse");
    // 120/π rpm · 5/1200 V/rpm = 0.159155 V; · 65535/5 = 2086.0 → 0x0826.
    // Reverse is the low level here.
    let want = vec![
        f([0x30, 0x00, 0x00]),
        Ev::Pin("left", false),
        f([0x30, 0x08, 0x26]),
        f([0x34, 0x00, 0x00]),
        Ev::Pin("right", false),
        f([0x34, 0x08, 0x26]),
    ];
    assert_eq!(*log.borrow(), want);
}

#[test]
fn a_failed_dac_write_sends_neutral() {
    // Frames 0 and 1 are the construction's neutral; frame 3 (channel B) fails.
    let (mut drive, log) = logged_drive(joystick(), vec![3]);
    let r = drive.send(0.5, -0.5);
    assert!(matches!(r, Err(DriveError::Dac(_))), "{r:?}");
    let want = vec![
        f([0x30, 0x99, 0x99]),
        Ev::FailedFrame(vec![0x34, 0x66, 0x66]),
        f(A_CENTRE),
        f(B_CENTRE),
        Ev::Pin("left", true),
        Ev::Pin("right", true),
    ];
    assert_eq!(*log.borrow(), want);
    assert_eq!(drive.last(), Some(dv(2.5, 2.5, false, false)));
}

#[test]
fn neutral_tries_every_output_and_reports_the_first_failure() {
    // Frame 2 (neutral's channel A) fails; channel B and both lines are still set.
    let (mut drive, log) = logged_drive(joystick(), vec![2]);
    assert!(matches!(drive.neutral(), Err(DriveError::Dac(_))));
    let want = vec![
        Ev::FailedFrame(A_CENTRE.to_vec()),
        f(B_CENTRE),
        Ev::Pin("left", true),
        Ev::Pin("right", true),
    ];
    assert_eq!(*log.borrow(), want);
    assert_eq!(drive.last(), None);
}

#[test]
fn recording_drive_records_and_fails_on_request() {
    let mut d = RecordingDrive::new(joystick());
    assert_eq!(d.last(), None);
    d.send(1.0, -1.0).expect("send");
    assert_eq!(d.last(), Some(dv(3.5, 1.5, false, false)));
    assert_eq!(d.last_command(), Some((1.0, -1.0)));
    assert!(!d.is_neutral());
    d.neutral().expect("neutral");
    assert!(d.is_neutral());
    d.fail_send(true);
    assert!(d.send(0.2, 0.0).is_err());
    d.fail_neutral(true);
    assert!(d.neutral().is_err());
    assert_eq!((d.sends(), d.neutrals()), (1, 1));
    assert!(d.is_neutral());
}
