//! Fuzzes the recorded-frame CSV reader and feeds whatever it accepts through the controller:
//! neither may panic, and every command must be finite and within the limits.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use torso_core::config::DeviceConfig;
use torso_core::controller::{Controller, Inputs};
use torso_core::profile::ProfileFile;
use torso_runtime::frames::FrameReader;

fuzz_target!(|data: &[u8]| {
    let Ok(device) = DeviceConfig::default().validate() else { return };
    let Ok(reader) = FrameReader::new(data, Path::new("fuzz.csv"), device.fsr_count()) else {
        return;
    };
    let Ok(mut c) = Controller::new(device.clone(), Some(&ProfileFile::neutral(5))) else {
        return;
    };
    for frame in reader.take(10_000) {
        let Ok(f) = frame else { break };
        let inputs = Inputs {
            fsr_volts: f.fsr.as_deref(),
            bar: f.bar,
            base: f.base,
            button: f.button,
            estop: f.estop,
            reset: f.reset,
        };
        let o = c.step(&inputs, f.t);
        assert!(o.v.is_finite() && o.w.is_finite());
        assert!(o.v.abs() <= device.v_max && o.w.abs() <= device.w_max);
    }
});
