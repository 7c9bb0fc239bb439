//! [`RecordingDrive`]: a [`Drive`] test double that records what it was told, for this
//! crate's tests and other crates'.

use crate::adda::{Drive, DriveError, DriveMapping, DriveVolts};

/// Records the last output (through a [`DriveMapping`]), the last command and counts;
/// it can be told to fail.
#[derive(Clone, Debug, Default)]
pub struct RecordingDrive {
    mapping: DriveMapping,
    last: Option<DriveVolts>,
    last_command: Option<(f64, f64)>,
    sends: u64,
    neutrals: u64,
    fail_send: bool,
    fail_neutral: bool,
}

impl RecordingDrive {
    /// A drive that maps commands with `mapping`; nothing recorded yet.
    pub fn new(mapping: DriveMapping) -> Self {
        Self {
            mapping,
            ..Self::default()
        }
    }

    /// The mapping.
    pub fn mapping(&self) -> &DriveMapping {
        &self.mapping
    }

    /// The last output set by `send` or `neutral`.
    pub fn last(&self) -> Option<DriveVolts> {
        self.last
    }

    /// The last `(v, w)` given to a successful `send`.
    pub fn last_command(&self) -> Option<(f64, f64)> {
        self.last_command
    }

    /// Successful `send` calls.
    pub fn sends(&self) -> u64 {
        self.sends
    }

    /// Successful `neutral` calls.
    pub fn neutrals(&self) -> u64 {
        self.neutrals
    }

    /// Whether the last output is the mapping's neutral.
    pub fn is_neutral(&self) -> bool {
        self.last == Some(self.mapping.neutral())
    }

    /// From now on `send` fails (recording nothing) while `fail` holds.
    pub fn fail_send(&mut self, fail: bool) {
        self.fail_send = fail;
    }

    /// From now on `neutral` fails (recording nothing) while `fail` holds.
    pub fn fail_neutral(&mut self, fail: bool) {
        self.fail_neutral = fail;
    }
}

impl Drive for RecordingDrive {
    fn send(&mut self, v: f64, w: f64) -> Result<(), DriveError> {
        if self.fail_send {
            return Err(DriveError::Other("injected send fault".into()));
        }
        self.last = Some(self.mapping.volts(v, w));
        self.last_command = Some((v, w));
        self.sends += 1;
        Ok(())
    }

    fn neutral(&mut self) -> Result<(), DriveError> {
        if self.fail_neutral {
            return Err(DriveError::Other("injected neutral fault".into()));
        }
        self.last = Some(self.mapping.neutral());
        self.neutrals += 1;
        Ok(())
    }
}
