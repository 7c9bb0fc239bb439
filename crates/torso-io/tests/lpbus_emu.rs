//! The driver against the emulated LPMS-B2 over a pseudo-terminal: configuration, streamed
//! samples equal to what was fed, garbage in the stream, NACK and silence, and the port dying
//! mid-run. Tests wait by receiving samples (with a generous failure timeout), never by
//! sleeping.

use std::sync::mpsc::{self, Receiver};
use std::time::Duration;

use torso_io::lpbus::{
    Frame, ImuFeed, ImuSample, LpmsConfig, LpmsEmulator, LpmsPort, LpmsReader, Outputs, PortError,
    ReaderExit, StreamFreq, cmd,
};

/// Bounds every wait, so a broken driver fails the test instead of hanging it.
const PATIENCE: Duration = Duration::from_secs(20);

const Q1: [f64; 4] = [0.5, 0.5, 0.5, 0.5];
const G1: [f64; 3] = [0.25, -0.125, 1.5];
// Exactly representable in f32 and at 1e-4 resolution; norm within a few 1e-3 of 1.
const Q2: [f64; 4] = [0.875, 0.25, -0.375, 0.1875];
const G2: [f64; 3] = [-1.0, 0.0, 2.0];

fn config(freq: StreamFreq) -> LpmsConfig {
    LpmsConfig {
        stream_freq: freq,
        reply_timeout: Duration::from_secs(5),
        ..LpmsConfig::default()
    }
}

fn open(emu: &LpmsEmulator) -> LpmsPort {
    LpmsPort::open(emu.slave_path(), 115_200, Duration::from_millis(50)).unwrap()
}

fn start(emu: &LpmsEmulator, cfg: &LpmsConfig) -> (LpmsReader, Receiver<ImuSample>) {
    let mut port = open(emu);
    port.configure(cfg).unwrap();
    let (tx, rx) = mpsc::channel();
    let reader = port
        .into_reader(move |s| {
            let _ = tx.send(s);
        })
        .unwrap();
    (reader, rx)
}

fn recv(rx: &Receiver<ImuSample>) -> ImuSample {
    rx.recv_timeout(PATIENCE)
        .expect("no sample from the reader")
}

/// Receives until a sample carries `q`; every sample before it must carry `before`.
fn wait_for(rx: &Receiver<ImuSample>, before: [f64; 4], q: [f64; 4]) -> ImuSample {
    for _ in 0..10_000 {
        let s = recv(rx);
        if s.quaternion == q {
            return s;
        }
        assert_eq!(s.quaternion, before, "unexpected orientation");
    }
    panic!("the new orientation never arrived");
}

/// Joins the reader, failing (not hanging) if it does not end.
fn join_within(reader: LpmsReader) -> ReaderExit {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(reader.join());
    });
    rx.recv_timeout(PATIENCE)
        .expect("the reader did not end after the port closed")
}

#[test]
fn configured_stream_delivers_the_fed_orientation() {
    let feed = ImuFeed::new(Q1, G1);
    let emu = LpmsEmulator::start(1, feed.clone()).unwrap();
    let (reader, rx) = start(&emu, &config(StreamFreq::Hz400));
    assert!(reader.is_alive());

    let first: Vec<ImuSample> = (0..5).map(|_| recv(&rx)).collect();
    for (i, s) in first.iter().enumerate() {
        assert_eq!(s.quaternion, Q1);
        assert_eq!(s.gyro, Some(G1));
        assert_eq!(
            s.sensor_ts,
            first[0].sensor_ts + i as u32,
            "timestamps count up"
        );
    }

    feed.set(Q2, G2);
    let s = wait_for(&rx, Q1, Q2);
    assert_eq!(s.gyro, Some(G2));
    for _ in 0..3 {
        assert_eq!(recv(&rx).quaternion, Q2);
    }
    // Five set-up commands reached the sensor: command mode, transmit data, GET_CONFIG,
    // stream frequency, stream mode.
    assert_eq!(emu.stats().commands, 5);
    assert!(matches!(reader.stop(), ReaderExit::Stopped));
}

#[test]
fn low_precision_stream_is_decoded() {
    let feed = ImuFeed::new(Q2, G2);
    let emu = LpmsEmulator::start(1, feed).unwrap();
    let cfg = LpmsConfig {
        outputs: Outputs {
            low_precision: true,
            ..Outputs::QUATERNION_GYRO
        },
        ..config(StreamFreq::Hz200)
    };
    let (reader, rx) = start(&emu, &cfg);
    for _ in 0..3 {
        let s = recv(&rx);
        assert_eq!(s.quaternion, Q2);
        assert_eq!(s.gyro, Some(G2));
    }
    drop(reader);
}

#[test]
fn angular_velocity_can_stand_in_for_the_gyro() {
    let emu = LpmsEmulator::start(1, ImuFeed::new(Q1, G1)).unwrap();
    let cfg = LpmsConfig {
        outputs: Outputs {
            quaternion: true,
            angular_velocity: true,
            ..Outputs::default()
        },
        ..config(StreamFreq::Hz200)
    };
    let (_reader, rx) = start(&emu, &cfg);
    assert_eq!(recv(&rx).gyro, Some(G1));
}

#[test]
fn garbage_in_the_stream_is_survived() {
    let feed = ImuFeed::new(Q1, G1);
    let emu = LpmsEmulator::start(1, feed.clone()).unwrap();
    let (reader, rx) = start(&emu, &config(StreamFreq::Hz400));
    assert_eq!(recv(&rx).quaternion, Q1);
    emu.garbage(700).unwrap();
    // Every sample taken after garbage() returned follows the junk in the stream.
    feed.set(Q2, G2);
    wait_for(&rx, Q1, Q2);
    assert_eq!(recv(&rx).quaternion, Q2);
    assert!(reader.stats().bad_frames > 0, "{:?}", reader.stats());
    assert!(reader.is_alive());
}

#[test]
fn closing_the_port_mid_run_ends_the_reader_with_an_error() {
    let mut emu = LpmsEmulator::start(1, ImuFeed::new(Q1, G1)).unwrap();
    let (reader, rx) = start(&emu, &config(StreamFreq::Hz100));
    let alive = reader.alive();
    for _ in 0..3 {
        recv(&rx);
    }
    emu.close().unwrap();
    match join_within(reader) {
        ReaderExit::Io(e) => assert_eq!(e.kind(), std::io::ErrorKind::BrokenPipe, "{e}"),
        other => panic!("expected an I/O error, got {other:?}"),
    }
    assert!(!alive.load(std::sync::atomic::Ordering::Acquire));
    // The emulator is gone: no more control.
    assert!(emu.garbage(1).is_err());
}

#[test]
fn a_silent_sensor_times_out_naming_port_and_command() {
    // The emulated sensor has id 2; the driver addresses id 1, which nobody answers.
    let emu = LpmsEmulator::start(2, ImuFeed::default()).unwrap();
    let mut port = open(&emu);
    let cfg = LpmsConfig {
        reply_timeout: Duration::from_millis(200),
        ..LpmsConfig::default()
    };
    let err = port.configure(&cfg).unwrap_err();
    assert!(
        matches!(
            err,
            PortError::Timeout {
                command: "GOTO_COMMAND_MODE",
                ..
            }
        ),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(msg.contains(emu.slave_path()), "{msg}");
    assert!(msg.contains("GOTO_COMMAND_MODE"), "{msg}");
    // Without a successful configuration there is no reader.
    assert!(matches!(
        port.into_reader(|_| {}),
        Err(PortError::BadConfig { .. })
    ));
}

#[test]
fn nack_is_an_error_naming_the_command() {
    let emu = LpmsEmulator::start(1, ImuFeed::default()).unwrap();
    let mut port = open(&emu);
    // 7 Hz is not a sensor rate: the emulator answers NACK.
    let bad = Frame::new(1, cmd::SET_STREAM_FREQ, 7u32.to_le_bytes().to_vec());
    let err = port.request(&bad, PATIENCE).unwrap_err();
    assert!(
        matches!(
            err,
            PortError::Nack {
                command: "SET_STREAM_FREQ",
                ..
            }
        ),
        "{err:?}"
    );
    // The port still works afterwards.
    let cfg = port
        .request(&Frame::empty(1, cmd::GET_CONFIG), PATIENCE)
        .unwrap();
    assert_eq!(cfg.data, Outputs::QUATERNION_GYRO.bits().to_le_bytes());
}

#[test]
fn configuration_without_quaternion_is_refused() {
    let emu = LpmsEmulator::start(1, ImuFeed::default()).unwrap();
    let mut port = open(&emu);
    let cfg = LpmsConfig {
        outputs: Outputs {
            raw_gyro: true,
            ..Outputs::default()
        },
        ..LpmsConfig::default()
    };
    assert!(matches!(
        port.configure(&cfg),
        Err(PortError::BadConfig { .. })
    ));
    assert_eq!(emu.stats().commands, 0);
}

#[test]
fn reconfiguring_a_streaming_sensor_works() {
    let emu = LpmsEmulator::start(1, ImuFeed::new(Q1, G1)).unwrap();
    let mut port = open(&emu);
    port.configure(&config(StreamFreq::Hz400)).unwrap();
    // Streaming now: GOTO_COMMAND_MODE's ACK arrives among data frames.
    port.configure(&config(StreamFreq::Hz50)).unwrap();
    assert_eq!(
        port.configured().map(|c| c.stream_freq),
        Some(StreamFreq::Hz50)
    );
}

#[test]
fn opening_a_missing_device_names_it() {
    let err = LpmsPort::open(
        "/dev/torso-no-such-rfcomm",
        115_200,
        Duration::from_millis(10),
    )
    .unwrap_err();
    assert!(matches!(err, PortError::Open { .. }));
    assert!(err.to_string().contains("/dev/torso-no-such-rfcomm"));
}
