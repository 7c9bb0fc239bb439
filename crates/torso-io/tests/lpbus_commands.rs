//! Legacy (V0) command frames and the output bitset, against bytes and bits worked out by hand
//! from the command table.

use torso_io::lpbus::commands::{self, get_config, goto_command_mode, parse_config};
use torso_io::lpbus::{CommandError, Frame, Outputs, Reply, StreamFreq, cmd, command_name, encode};

#[test]
fn command_ids_match_the_legacy_table() {
    let table = [
        (cmd::ACK, 0),
        (cmd::NACK, 1),
        (cmd::GET_CONFIG, 4),
        (cmd::GET_STATUS, 5),
        (cmd::GOTO_COMMAND_MODE, 6),
        (cmd::GOTO_STREAM_MODE, 7),
        (cmd::GET_SENSOR_DATA, 9),
        (cmd::SET_TRANSMIT_DATA, 10),
        (cmd::SET_STREAM_FREQ, 11),
        (cmd::WRITE_REGISTERS, 15),
        (cmd::RESTORE_FACTORY, 16),
        (cmd::SET_ORIENTATION_OFFSET, 18),
        (cmd::START_GYRO_CALIBRATION, 22),
        (cmd::SET_GYR_RANGE, 25),
        (cmd::SET_ACC_RANGE, 31),
        (cmd::SET_TIMESTAMP, 66),
        (cmd::RESET_ORIENTATION_OFFSET, 82),
        (cmd::GET_BATTERY_LEVEL, 87),
        (cmd::GET_BATTERY_VOLTAGE, 88),
        (cmd::GET_SERIAL_NUMBER, 90),
        (cmd::GET_DEVICE_NAME, 91),
        (cmd::GET_FIRMWARE_INFO, 92),
        (cmd::GET_PING, 98),
    ];
    for (id, want) in table {
        assert_eq!(id, want);
        assert_ne!(command_name(id), "UNKNOWN", "{id} has no name");
    }
    assert_eq!(command_name(cmd::SET_STREAM_FREQ), "SET_STREAM_FREQ");
    assert_eq!(command_name(3), "UNKNOWN");
}

#[test]
fn goto_command_mode_bytes() {
    // id 1, command 6, no data: LRC = 1 + 6 = 7.
    assert_eq!(
        encode(&goto_command_mode(1)).unwrap(),
        [
            0x3A, 0x01, 0x00, 0x06, 0x00, 0x00, 0x00, 0x07, 0x00, 0x0D, 0x0A
        ]
    );
    assert_eq!(get_config(3), Frame::empty(3, 4));
    assert_eq!(commands::goto_stream_mode(1), Frame::empty(1, 7));
    assert_eq!(commands::get_sensor_data(1), Frame::empty(1, 9));
}

#[test]
fn set_transmit_data_quaternion_and_gyro_bytes() {
    // Quaternion (bit 18) + raw gyro (bit 12) = 0x0004_1000, LE 00 10 04 00.
    // LRC = 0x01 + 0x0A + 0x04 + 0x10 + 0x04 = 0x23.
    let f = commands::set_transmit_data(1, Outputs::QUATERNION_GYRO);
    assert_eq!(
        encode(&f).unwrap(),
        [
            0x3A, 0x01, 0x00, 0x0A, 0x00, 0x04, 0x00, 0x00, 0x10, 0x04, 0x00, 0x23, 0x00, 0x0D,
            0x0A
        ]
    );
}

#[test]
fn stream_freq_accepts_only_the_sensor_rates() {
    for hz in [5, 10, 25, 50, 100, 200, 400] {
        let f = commands::set_stream_freq(1, hz).unwrap();
        assert_eq!(f.command, 11);
        assert_eq!(f.data, hz.to_le_bytes());
        assert_eq!(StreamFreq::from_hz(hz).unwrap().hz(), hz);
    }
    for hz in [0, 1, 4, 6, 20, 99, 101, 300, 500, 1000, u32::MAX] {
        assert_eq!(
            commands::set_stream_freq(1, hz),
            Err(CommandError::BadStreamFreq { hz })
        );
    }
    assert_eq!(StreamFreq::Hz400.period().as_micros(), 2500);
    assert_eq!(StreamFreq::Hz5.period().as_millis(), 200);
}

#[test]
fn output_bits_are_the_documented_positions() {
    let one = |o: Outputs| o.bits();
    let base = Outputs::default();
    assert_eq!(one(base), 0);
    assert_eq!(
        one(Outputs {
            pressure: true,
            ..base
        }),
        1 << 9
    );
    assert_eq!(
        one(Outputs {
            raw_mag: true,
            ..base
        }),
        1 << 10
    );
    assert_eq!(
        one(Outputs {
            raw_acc: true,
            ..base
        }),
        1 << 11
    );
    assert_eq!(
        one(Outputs {
            raw_gyro: true,
            ..base
        }),
        1 << 12
    );
    assert_eq!(
        one(Outputs {
            temperature: true,
            ..base
        }),
        1 << 13
    );
    assert_eq!(
        one(Outputs {
            heave: true,
            ..base
        }),
        1 << 14
    );
    assert_eq!(
        one(Outputs {
            angular_velocity: true,
            ..base
        }),
        1 << 16
    );
    assert_eq!(
        one(Outputs {
            euler: true,
            ..base
        }),
        1 << 17
    );
    assert_eq!(
        one(Outputs {
            quaternion: true,
            ..base
        }),
        1 << 18
    );
    assert_eq!(
        one(Outputs {
            altitude: true,
            ..base
        }),
        1 << 19
    );
    assert_eq!(
        one(Outputs {
            linear_acc: true,
            ..base
        }),
        1 << 21
    );
    assert_eq!(
        one(Outputs {
            low_precision: true,
            ..base
        }),
        1 << 22
    );
    assert_eq!(Outputs::QUATERNION_GYRO.bits(), 0x0004_1000);
}

#[test]
fn output_bits_round_trip_and_unknown_bits_are_ignored() {
    for word in [0u32, 0x0004_1000, 0x0067_7E00, 0x006F_7E00, 0x0040_0000] {
        assert_eq!(Outputs::from_bits(word).bits(), word);
    }
    // Bits 0..=8, 15, 20 and 23.. are not outputs.
    assert_eq!(Outputs::from_bits(0xFF90_81FF), Outputs::default());
}

#[test]
fn replies_are_recognised() {
    assert_eq!(Reply::of(&Frame::empty(1, 0)), Reply::Ack);
    assert_eq!(Reply::of(&Frame::empty(1, 1)), Reply::Nack);
    assert_eq!(Reply::of(&Frame::empty(1, 9)), Reply::Other);
    let cfg = Frame::new(1, 4, vec![0x00, 0x10, 0x04, 0x00]);
    assert_eq!(parse_config(&cfg), Ok(0x0004_1000));
    assert_eq!(
        parse_config(&Frame::new(1, 4, vec![0; 3])),
        Err(CommandError::BadReplyLength {
            command: "GET_CONFIG",
            len: 3,
            expected: 4
        })
    );
    assert_eq!(
        parse_config(&Frame::empty(1, 0)),
        Err(CommandError::UnexpectedReply {
            expected: "GET_CONFIG",
            got: 0
        })
    );
}
