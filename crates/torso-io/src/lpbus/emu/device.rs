//! The emulated sensor's state and answers, without I/O: command mode / stream mode, the output
//! bitset, the stream frequency and the sample counter.

use super::super::commands::{StreamFreq, cmd, u32_payload};
use super::super::data::{DataError, SensorData, encode_sensor_data};
use super::super::frame::Frame;
use super::super::outputs::Outputs;

/// The emulated LPMS-B2.
#[derive(Debug, Clone)]
pub(super) struct Device {
    id: u16,
    streaming: bool,
    outputs: Outputs,
    freq: StreamFreq,
    timestamp: u32,
}

impl Device {
    /// A sensor with bus id `id`, in command mode, quaternion + gyro at 100 Hz.
    pub fn new(id: u16) -> Self {
        Self {
            id,
            streaming: false,
            outputs: Outputs::QUATERNION_GYRO,
            freq: StreamFreq::Hz100,
            timestamp: 0,
        }
    }

    /// Whether the sensor is in stream mode.
    pub fn streaming(&self) -> bool {
        self.streaming
    }

    /// The stream frequency in force.
    pub fn freq(&self) -> StreamFreq {
        self.freq
    }

    fn reply(&self, command: u16) -> Option<Frame> {
        Some(Frame::empty(self.id, command))
    }

    /// The answer to `req`; frames for other ids are ignored. `sample` gives the current
    /// orientation and gyro for a one-shot GET_SENSOR_DATA.
    pub fn handle(&mut self, req: &Frame, sample: ([f64; 4], [f64; 3])) -> Option<Frame> {
        if req.sensor_id != self.id {
            return None;
        }
        match req.command {
            cmd::GOTO_COMMAND_MODE => {
                self.streaming = false;
                self.reply(cmd::ACK)
            }
            cmd::GOTO_STREAM_MODE => {
                self.streaming = true;
                self.reply(cmd::ACK)
            }
            cmd::SET_TRANSMIT_DATA => match u32_payload(req) {
                Some(word) => {
                    self.outputs = Outputs::from_bits(word);
                    self.reply(cmd::ACK)
                }
                None => self.reply(cmd::NACK),
            },
            cmd::SET_STREAM_FREQ => match u32_payload(req).map(StreamFreq::from_hz) {
                Some(Ok(f)) => {
                    self.freq = f;
                    self.reply(cmd::ACK)
                }
                _ => self.reply(cmd::NACK),
            },
            cmd::GET_CONFIG => Some(Frame::new(
                self.id,
                cmd::GET_CONFIG,
                self.outputs.bits().to_le_bytes().to_vec(),
            )),
            cmd::GET_SENSOR_DATA => match self.sample(sample.0, sample.1) {
                Ok(frame) => Some(frame),
                Err(_) => self.reply(cmd::NACK),
            },
            _ => self.reply(cmd::NACK),
        }
    }

    /// The next GET_SENSOR_DATA frame: the quaternion and gyro given (the gyro fills both raw
    /// gyro and angular velocity), gravity on +z for the accelerometer, zero elsewhere. The
    /// timestamp counts samples.
    pub fn sample(&mut self, q: [f64; 4], gyro: [f64; 3]) -> Result<Frame, DataError> {
        let o = self.outputs;
        let on3 = |on: bool, v: [f64; 3]| on.then_some(v);
        let on1 = |on: bool| on.then_some(0.0);
        let d = SensorData {
            timestamp: self.timestamp,
            gyro_raw: on3(o.raw_gyro, gyro),
            acc_raw: on3(o.raw_acc, [0.0, 0.0, 1.0]),
            mag_raw: on3(o.raw_mag, [0.0; 3]),
            angular_velocity: on3(o.angular_velocity, gyro),
            quaternion: o.quaternion.then_some(q),
            euler: on3(o.euler, [0.0; 3]),
            linear_acc: on3(o.linear_acc, [0.0; 3]),
            pressure: on1(o.pressure),
            altitude: on1(o.altitude),
            temperature: on1(o.temperature),
            heave: on1(o.heave),
        };
        let payload = encode_sensor_data(&d, o)?;
        self.timestamp = self.timestamp.wrapping_add(1);
        Ok(Frame::new(self.id, cmd::GET_SENSOR_DATA, payload))
    }
}
