//! The ROS 2 message types the log and the ROS 2 node carry, as CDR-serialisable
//! structs, with their `ros2msg` schema text in the concatenated form rosbag2 writes.

use byteorder::LittleEndian;
use serde::{Deserialize, Serialize};

/// The CDR little-endian encapsulation header that precedes every ROS 2 payload.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// `geometry_msgs/msg/Vector3`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

/// `geometry_msgs/msg/Twist`: the command.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity (m/s); the device uses `x`.
    pub linear: Vector3,
    /// Angular velocity (rad/s); the device uses `z`.
    pub angular: Vector3,
}

impl Twist {
    /// A planar command `(v, w)`.
    pub fn planar(v: f64, w: f64) -> Twist {
        Twist {
            linear: Vector3 {
                x: v,
                y: 0.0,
                z: 0.0,
            },
            angular: Vector3 {
                x: 0.0,
                y: 0.0,
                z: w,
            },
        }
    }
}

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Time {
    /// From nanoseconds since the UNIX epoch.
    pub fn from_ns(ns: u64) -> Time {
        Time {
            sec: (ns / 1_000_000_000).min(i32::MAX as u64) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Time stamp.
    pub stamp: Time,
    /// Frame of reference.
    pub frame_id: String,
}

/// `sensor_msgs/msg/Imu`: one IMU orientation sample (the IMUs' gyro and acceleration are not
/// used by the controller; their covariances say so with `-1` in element 0).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct Imu {
    pub header: Header,
    pub orientation: Quaternion,
    pub orientation_covariance: [f64; 9],
    pub angular_velocity: Vector3,
    pub angular_velocity_covariance: [f64; 9],
    pub linear_acceleration: Vector3,
    pub linear_acceleration_covariance: [f64; 9],
}

impl Imu {
    /// An orientation-only sample (`w, x, y, z`) stamped `ns` in frame `frame`.
    pub fn orientation(ns: u64, frame: &str, q: [f64; 4]) -> Imu {
        let unknown = {
            let mut c = [0.0; 9];
            c[0] = -1.0;
            c
        };
        Imu {
            header: Header {
                stamp: Time::from_ns(ns),
                frame_id: frame.to_string(),
            },
            orientation: Quaternion {
                w: q[0],
                x: q[1],
                y: q[2],
                z: q[3],
            },
            orientation_covariance: [0.0; 9],
            angular_velocity: Vector3::default(),
            angular_velocity_covariance: unknown,
            linear_acceleration: Vector3::default(),
            linear_acceleration_covariance: unknown,
        }
    }
}

/// `std_msgs/msg/String`: `/torso/state` on ROS 2 carries the log's JSON in it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

/// `std_msgs/msg/Bool`: `/torso/estop`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BoolMsg {
    /// The value.
    pub data: bool,
}

/// `std_msgs/msg/MultiArrayDimension`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    /// The dimension's name.
    pub label: String,
    /// Its length.
    pub size: u32,
    /// Its stride (elements).
    pub stride: u32,
}

/// `std_msgs/msg/MultiArrayLayout`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    /// The dimensions, outermost first.
    pub dim: Vec<MultiArrayDimension>,
    /// Elements before the data starts.
    pub data_offset: u32,
}

/// `std_msgs/msg/Float32MultiArray`: `/torso/fsr` on ROS 2, the FSR divider volts.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Float32MultiArray {
    /// The layout (one dimension, `fsr`).
    pub layout: MultiArrayLayout,
    /// The values.
    pub data: Vec<f32>,
}

impl Float32MultiArray {
    /// One FSR scan (volts, one per channel) as a one-dimensional array labelled `fsr`.
    pub fn fsr(volts: &[f64]) -> Float32MultiArray {
        let n = u32::try_from(volts.len()).unwrap_or(u32::MAX);
        Float32MultiArray {
            layout: MultiArrayLayout {
                dim: vec![MultiArrayDimension {
                    label: "fsr".into(),
                    size: n,
                    stride: n,
                }],
                data_offset: 0,
            },
            data: volts.iter().map(|&v| v as f32).collect(),
        }
    }
}

/// Serialises a ROS message as a CDR little-endian payload, header included.
pub fn to_cdr<T: Serialize>(msg: &T) -> Result<Vec<u8>, cdr_encoding::Error> {
    let body = cdr_encoding::to_vec::<T, LittleEndian>(msg)?;
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&CDR_LE_HEADER);
    out.extend_from_slice(&body);
    Ok(out)
}

/// Reads a CDR little-endian payload (header included).
pub fn from_cdr<T: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Option<T> {
    if bytes.len() < 4 || bytes[..2] != CDR_LE_HEADER[..2] {
        return None;
    }
    cdr_encoding::from_bytes::<T, LittleEndian>(&bytes[4..])
        .ok()
        .map(|(m, _)| m)
}

const SEP: &str =
    "================================================================================";

/// The `ros2msg` schema text of `geometry_msgs/msg/Twist`.
pub fn twist_schema() -> String {
    format!(
        "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n{SEP}\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
    )
}

/// The `ros2msg` schema text of `sensor_msgs/msg/Imu`.
pub fn imu_schema() -> String {
    format!(
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n\
geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n\
geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n\
{SEP}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
{SEP}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n\
{SEP}\nMSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n\
{SEP}\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twist_payload_is_header_then_six_little_endian_doubles() {
        let bytes = to_cdr(&Twist::planar(0.5, -0.25)).unwrap();
        assert_eq!(bytes.len(), 4 + 6 * 8);
        assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
        assert_eq!(&bytes[4..12], &0.5f64.to_le_bytes());
        assert_eq!(&bytes[44..52], &(-0.25f64).to_le_bytes());
        let back: Twist = from_cdr(&bytes).unwrap();
        assert_eq!(back, Twist::planar(0.5, -0.25));
    }

    #[test]
    fn imu_round_trips_and_aligns_the_quaternion_after_the_frame_id() {
        let m = Imu::orientation(1_500_000_000, "base", [0.5, 0.25, 0.0, 0.0]);
        let bytes = to_cdr(&m).unwrap();
        // sec, nanosec, string length 5 + "base\0", then padding to 8 for the doubles.
        assert_eq!(&bytes[4..8], &1i32.to_le_bytes());
        assert_eq!(&bytes[8..12], &500_000_000u32.to_le_bytes());
        assert_eq!(&bytes[12..16], &5u32.to_le_bytes());
        assert_eq!(&bytes[16..21], b"base\0");
        assert_eq!(
            &bytes[28..36],
            &0.25f64.to_le_bytes(),
            "x at offset 24 of the body"
        );
        let back: Imu = from_cdr(&bytes).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn std_msgs_payloads_are_the_plain_cdr_layouts() {
        let b = to_cdr(&BoolMsg { data: true }).unwrap();
        assert_eq!(b, vec![0, 1, 0, 0, 1]);
        let s = to_cdr(&StringMsg { data: "{}".into() }).unwrap();
        assert_eq!(&s[4..], &[3, 0, 0, 0, b'{', b'}', 0]);
        let f = to_cdr(&Float32MultiArray::fsr(&[0.5, 1.0])).unwrap();
        // dim: count 1, label "fsr" (len 4 + 4 bytes), size 2, stride 2; data_offset 0;
        // data: count 2, two f32.
        let mut want = vec![0, 1, 0, 0, 1, 0, 0, 0, 4, 0, 0, 0];
        want.extend_from_slice(b"fsr\0");
        for w in [2u32, 2, 0, 2] {
            want.extend_from_slice(&w.to_le_bytes());
        }
        want.extend_from_slice(&0.5f32.to_le_bytes());
        want.extend_from_slice(&1.0f32.to_le_bytes());
        assert_eq!(f, want);
        let back: Float32MultiArray = from_cdr(&f).unwrap();
        assert_eq!(back.data, vec![0.5, 1.0]);
    }
}
