//! Fuzzes the recorded-frame CSV reader and feeds whatever it accepts through the controller:
//! neither may panic, and every command must be finite and within the limits.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use torso_core::config::DeviceConfig;
use torso_core::controller::Controller;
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
        let o = c.step(&f.inputs(), f.t);
        assert!(o.v.is_finite() && o.w.is_finite());
        assert!(o.v.abs() <= device.v_max && o.w.abs() <= device.w_max);
    }
});
