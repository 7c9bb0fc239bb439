//! `[ros2]` and `[display]` of `torso.toml`: the live views' settings. Both sections are
//! optional; their defaults keep everything on loopback.

use serde::{Deserialize, Serialize};
use std::net::IpAddr;

/// `[ros2]`: the ROS 2 node `torso run --ros2` starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ros2Section {
    /// DDS domain id (0-232). Without it: `ROS_DOMAIN_ID` from the environment, else 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub domain_id: Option<u16>,
    /// The addresses of the network interfaces DDS may use. Loopback unless named here.
    pub interfaces: Vec<String>,
    /// The node's name.
    pub node_name: String,
    /// The node's namespace (`/` or `/name`).
    pub namespace: String,
    /// Remote e-stop heartbeat (s): when set, no `/torso/estop` message for this long is a
    /// controlled stop (SAF-4), and the device does not arm before the first one. Off without.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estop_heartbeat_s: Option<f64>,
}

impl Default for Ros2Section {
    fn default() -> Self {
        Ros2Section {
            domain_id: None,
            interfaces: vec!["127.0.0.1".into()],
            node_name: "torso".into(),
            namespace: "/".into(),
            estop_heartbeat_s: None,
        }
    }
}

/// The highest DDS domain id (the RTPS port mapping's limit).
pub const MAX_DOMAIN_ID: u16 = 232;

/// A `[ros2]` or `[display]` value out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}`: expected {expected}, found {got}")]
pub struct LiveConfigError {
    /// The dotted key.
    pub key: String,
    /// What was expected.
    pub expected: String,
    /// What the file says.
    pub got: String,
}

fn bad(key: &str, expected: &str, got: impl std::fmt::Display) -> LiveConfigError {
    LiveConfigError {
        key: key.into(),
        expected: expected.into(),
        got: got.to_string(),
    }
}

/// A ROS 2 name part: letters, digits and underscores, not starting with a digit.
fn ros_name(s: &str) -> bool {
    !s.is_empty()
        && !s.starts_with(|c: char| c.is_ascii_digit())
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl Ros2Section {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), LiveConfigError> {
        if let Some(d) = self.domain_id
            && d > MAX_DOMAIN_ID
        {
            return Err(bad("ros2.domain_id", "0 to 232", d));
        }
        if self.interfaces.is_empty() {
            return Err(bad(
                "ros2.interfaces",
                "at least one interface address, e.g. [\"127.0.0.1\"]",
                "[]",
            ));
        }
        for (i, a) in self.interfaces.iter().enumerate() {
            if a.parse::<IpAddr>().is_err() {
                return Err(bad(
                    &format!("ros2.interfaces[{i}]"),
                    "the IP address of a network interface, e.g. \"127.0.0.1\"",
                    format!("{a:?}"),
                ));
            }
        }
        if !ros_name(&self.node_name) {
            return Err(bad(
                "ros2.node_name",
                "letters, digits and _, not starting with a digit",
                format!("{:?}", self.node_name),
            ));
        }
        let ns_ok = self.namespace == "/"
            || (self.namespace.starts_with('/') && self.namespace[1..].split('/').all(ros_name));
        if !ns_ok {
            return Err(bad(
                "ros2.namespace",
                "\"/\" or \"/name\" (parts of letters, digits and _)",
                format!("{:?}", self.namespace),
            ));
        }
        if let Some(h) = self.estop_heartbeat_s
            && !(h.is_finite() && (0.05..=60.0).contains(&h))
        {
            return Err(bad(
                "ros2.estop_heartbeat_s",
                "0.05 to 60 seconds (or leave it out: no heartbeat)",
                h,
            ));
        }
        Ok(())
    }

    /// The domain id in force: the file's, else `env` (`ROS_DOMAIN_ID`), else 0.
    pub fn domain(&self, env: Option<&str>) -> Result<u16, LiveConfigError> {
        if let Some(d) = self.domain_id {
            return Ok(d);
        }
        match env.map(str::trim).filter(|s| !s.is_empty()) {
            None => Ok(0),
            Some(s) => match s.parse::<u16>() {
                Ok(d) if d <= MAX_DOMAIN_ID => Ok(d),
                _ => Err(bad("ROS_DOMAIN_ID", "0 to 232", format!("{s:?}"))),
            },
        }
    }

    /// The interface addresses (validated).
    pub fn addresses(&self) -> Vec<IpAddr> {
        self.interfaces
            .iter()
            .filter_map(|a| a.parse().ok())
            .collect()
    }
}

/// `[display]`: the rider's display `torso run --display` serves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DisplaySection {
    /// Without a token the display is read-only; with one, a request carrying it may stop the
    /// device or start a calibration (nothing else).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub token: Option<String>,
    /// How often the page is updated (Hz, 20 to 60).
    pub rate_hz: f64,
}

impl Default for DisplaySection {
    fn default() -> Self {
        DisplaySection {
            token: None,
            rate_hz: 25.0,
        }
    }
}

impl DisplaySection {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), LiveConfigError> {
        if let Some(t) = &self.token
            && (t.len() < 8 || !t.chars().all(|c| c.is_ascii_graphic()))
        {
            return Err(bad(
                "display.token",
                "at least 8 printable ASCII characters without spaces",
                format!("a token of {} characters", t.chars().count()),
            ));
        }
        if !(self.rate_hz.is_finite() && (20.0..=60.0).contains(&self.rate_hz)) {
            return Err(bad("display.rate_hz", "20 to 60 (Hz)", self.rate_hz));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_on_loopback() {
        let r = Ros2Section::default();
        r.validate().unwrap();
        assert_eq!(r.addresses(), vec![IpAddr::from([127, 0, 0, 1])]);
        DisplaySection::default().validate().unwrap();
    }

    #[test]
    fn the_domain_id_comes_from_the_file_then_the_environment_then_zero() {
        let mut r = Ros2Section::default();
        assert_eq!(r.domain(None), Ok(0));
        assert_eq!(r.domain(Some("17")), Ok(17));
        assert!(
            r.domain(Some("300"))
                .unwrap_err()
                .to_string()
                .contains("ROS_DOMAIN_ID")
        );
        r.domain_id = Some(5);
        assert_eq!(r.domain(Some("17")), Ok(5));
    }

    #[test]
    fn bad_values_name_their_key() {
        let cases: Vec<(Ros2Section, &str)> = vec![
            (
                Ros2Section {
                    domain_id: Some(233),
                    ..Default::default()
                },
                "ros2.domain_id",
            ),
            (
                Ros2Section {
                    interfaces: vec!["127.0.0.1".into(), "eth0".into()],
                    ..Default::default()
                },
                "ros2.interfaces[1]",
            ),
            (
                Ros2Section {
                    node_name: "9lives".into(),
                    ..Default::default()
                },
                "ros2.node_name",
            ),
            (
                Ros2Section {
                    namespace: "robots".into(),
                    ..Default::default()
                },
                "ros2.namespace",
            ),
            (
                Ros2Section {
                    estop_heartbeat_s: Some(0.0),
                    ..Default::default()
                },
                "ros2.estop_heartbeat_s",
            ),
        ];
        for (r, key) in cases {
            let e = r.validate().unwrap_err();
            assert_eq!(e.key, key, "{e}");
        }
        let d = DisplaySection {
            token: Some("short".into()),
            ..Default::default()
        };
        assert_eq!(d.validate().unwrap_err().key, "display.token");
        let d = DisplaySection {
            rate_hz: 5.0,
            ..Default::default()
        };
        assert_eq!(d.validate().unwrap_err().key, "display.rate_hz");
    }
}
