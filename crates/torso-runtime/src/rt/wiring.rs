//! From `[hardware]` to the drivers' settings, and back from the drive's volts to a command:
//! the ADS1256 configuration, the drive mapping, and the inverse of the mapping (what the JWX1
//! makes of the volts on its input, used by the emulation to move the simulated device).

use crate::hardware::{DriveMode, HardwareSection};
use torso_core::config::Device;
use torso_io::adda::ads1256::{self, DataRate, Gain};
use torso_io::adda::{DriveMapping, DriveVolts, JoystickMapping, WheelMapping};

const GAINS: [Gain; 7] = [
    Gain::X1,
    Gain::X2,
    Gain::X4,
    Gain::X8,
    Gain::X16,
    Gain::X32,
    Gain::X64,
];

const RATES: [DataRate; 16] = [
    DataRate::Sps30000,
    DataRate::Sps15000,
    DataRate::Sps7500,
    DataRate::Sps3750,
    DataRate::Sps2000,
    DataRate::Sps1000,
    DataRate::Sps500,
    DataRate::Sps100,
    DataRate::Sps60,
    DataRate::Sps50,
    DataRate::Sps30,
    DataRate::Sps25,
    DataRate::Sps15,
    DataRate::Sps10,
    DataRate::Sps5,
    DataRate::Sps2_5,
];

/// The ADS1256 settings of a validated `[hardware]` (`None`: a gain or rate the chip lacks,
/// which validation has already refused).
pub fn adc_config(h: &HardwareSection) -> Option<ads1256::Config> {
    let gain = GAINS
        .into_iter()
        .find(|g| g.factor() == u32::from(h.adc_pga))?;
    let data_rate = RATES
        .into_iter()
        .find(|r| r.samples_per_second() == h.adc_rate_sps)?;
    Some(ads1256::Config {
        gain,
        data_rate,
        vref_volts: h.adc_vref,
        drdy_timeout_us: (h.adc_drdy_timeout_s * 1e6).round() as u32,
        ..ads1256::Config::default()
    })
}

/// The drive mapping `[hardware.drive]` describes, for the device's speed limits.
pub fn drive_mapping(h: &HardwareSection, device: &Device) -> DriveMapping {
    let d = &h.drive;
    match d.mode {
        DriveMode::Joystick => DriveMapping::Joystick(JoystickMapping {
            v_centre_volts: d.v_centre_volts,
            v_span_volts: d.v_span_volts,
            w_centre_volts: d.w_centre_volts,
            w_span_volts: d.w_span_volts,
            v_max_mps: device.v_max,
            w_max_radps: device.w_max,
            invert_v: d.invert_v,
            invert_w: d.invert_w,
        }),
        DriveMode::Wheels => DriveMapping::WheelSpeeds(WheelMapping {
            track_width_m: d.track_width_m,
            wheel_radius_m: d.wheel_radius_m,
            mv_per_rpm: d.mv_per_rpm,
            max_rpm: d.max_rpm,
        }),
    }
}

/// What the drive controller makes of the volts on its input: the inverse of the mapping.
pub fn command_from_volts(m: &DriveMapping, out: DriveVolts) -> (f64, f64) {
    match m {
        DriveMapping::Joystick(j) => {
            let sv = if j.invert_v { -1.0 } else { 1.0 };
            let sw = if j.invert_w { -1.0 } else { 1.0 };
            (
                sv * (out.a - j.v_centre_volts) / j.v_span_volts * j.v_max_mps,
                sw * (out.b - j.w_centre_volts) / j.w_span_volts * j.w_max_radps,
            )
        }
        DriveMapping::WheelSpeeds(wm) => {
            let mps = |volts: f64, reverse: bool| {
                let rpm = volts * 1000.0 / wm.mv_per_rpm;
                let s = rpm * std::f64::consts::TAU / 60.0 * wm.wheel_radius_m;
                if reverse { -s } else { s }
            };
            let (l, r) = (mps(out.a, out.left_reverse), mps(out.b, out.right_reverse));
            ((l + r) / 2.0, (r - l) / wm.track_width_m)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use torso_core::config::DeviceConfig;

    #[test]
    fn the_inverse_of_each_mapping_gives_the_command_back_inside_the_limits() {
        let device = DeviceConfig::default().validate().unwrap();
        let mut h = HardwareSection::default();
        for mode in [DriveMode::Joystick, DriveMode::Wheels] {
            h.drive.mode = mode;
            let m = drive_mapping(&h, &device);
            for (v, w) in [(0.0, 0.0), (0.5, 0.0), (-0.3, 0.2), (0.2, -0.9), (0.0, 0.7)] {
                let (v2, w2) = command_from_volts(&m, m.volts(v, w));
                assert!(
                    (v2 - v).abs() < 1e-9 && (w2 - w).abs() < 1e-9,
                    "{mode:?} {v},{w}"
                );
            }
            assert_eq!(command_from_volts(&m, m.neutral()), (0.0, 0.0), "{mode:?}");
        }
    }

    #[test]
    fn every_rate_and_gain_the_config_accepts_has_a_chip_setting() {
        let mut h = HardwareSection::default();
        for r in crate::hardware::ADS1256_RATES {
            h.adc_rate_sps = r;
            for g in [1, 2, 4, 8, 16, 32, 64] {
                h.adc_pga = g;
                assert_eq!(h.validate(5), Ok(()));
                let c = adc_config(&h).expect("a setting");
                assert_eq!(c.gain.factor(), u32::from(g));
                assert_eq!(c.data_rate.samples_per_second(), r);
            }
        }
    }
}
