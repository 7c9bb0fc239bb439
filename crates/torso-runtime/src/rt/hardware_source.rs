//! The `hardware` source: the paper's device as `[hardware]` wires it. The ADS1256 is read on
//! the FSR reader thread, each LPMS-B2 on its driver's reader thread, the button (and the
//! optional reset and e-stop inputs) on the loop; the command goes out through the DAC8532 behind the
//! watchdog, and the LED shows the state (on: armed or driving; blinking: calibrating or
//! latched fault; off: otherwise). Nothing here can be tested without the board: the same
//! drivers run end to end against emulated chips in the `emulated` source.

use super::device::{
    FsrReader, GuardedDrive, ImuLink, SlotInputs, Slots, drive_report, fsr_report, slots,
};
use super::source::{Ended, Source};
use super::wiring::{adc_config, drive_mapping};
use crate::frames::Frame;
use crate::hardware::HardwareSection;
use linux_embedded_hal::{CdevPin, SpidevBus};
use std::path::Path;
use std::time::Duration;
use torso_core::config::Device;
use torso_core::controller::Output;
use torso_core::profile::ProfileFile;
use torso_core::supervisor::State;
use torso_io::adda::linux::{BoardLines, open_board, open_button, open_led, open_output};
use torso_io::adda::{Button, DacDrive, DirectionLines, DriveMapping, Led, SleepDelay};

type HwSpi = embedded_hal_bus::spi::MutexDevice<'static, SpidevBus, CdevPin, SleepDelay>;
type HwDrive = DacDrive<HwSpi, CdevPin>;

/// The `hardware` source.
pub struct HardwareSource {
    slots: Slots,
    fsr: FsrReader,
    imus: [ImuLink; 2],
    drive: GuardedDrive<HwDrive>,
    mapping: DriveMapping,
    button: Button<CdevPin>,
    reset: Option<Button<CdevPin>>,
    estop: Option<Button<CdevPin>>,
    led: Led<CdevPin>,
    led_on: Option<bool>,
    /// Loop time of the last read (s), for the LED's blinking.
    t: f64,
    button_errors: u64,
}

impl HardwareSource {
    /// Opens every device `[hardware]` names; an error names the device and what failed.
    pub fn open(device: &Device, h: &HardwareSection) -> Result<HardwareSource, String> {
        let chip = Path::new(&h.gpiochip);
        let settings =
            adc_config(h).ok_or("hardware.adc_pga or adc_rate_sps: not an ADS1256 setting")?;
        let board = open_board(
            &BoardLines {
                spidev: h.spi_device.clone().into(),
                speed_hz: h.spi_speed_hz,
                no_kernel_cs: true,
                gpiochip: chip.to_path_buf(),
                drdy: h.drdy_line,
                reset: h.reset_line,
                ads_cs: h.ads_cs_line,
                dac_cs: h.dac_cs_line,
            },
            settings,
            h.drive.dac_vref,
        )
        .map_err(|e| e.to_string())?;
        let mut adc = board.adc;
        adc.init()
            .map_err(|e| format!("ADS1256 on {}: {e}", h.spi_device))?;
        let mapping = drive_mapping(h, device);
        // The direction lines start at "forward".
        let forward = if h.drive.reverse_high {
            embedded_hal::digital::PinState::Low
        } else {
            embedded_hal::digital::PinState::High
        };
        let lines = match mapping {
            DriveMapping::WheelSpeeds(_) => Some(DirectionLines {
                left: open_output(chip, h.drive.left_dir_line, "left direction", forward)
                    .map_err(|e| e.to_string())?,
                right: open_output(chip, h.drive.right_dir_line, "right direction", forward)
                    .map_err(|e| e.to_string())?,
                reverse_high: h.drive.reverse_high,
            }),
            DriveMapping::Joystick(_) => None,
        };
        let dac_drive =
            DacDrive::new(board.dac, mapping, lines).map_err(|e| format!("drive: {e}"))?;
        let drive = GuardedDrive::new(dac_drive, Duration::from_secs_f64(h.drive.watchdog_s))
            .map_err(|e| format!("watchdog: {e}"))?;
        let (ins, slots) = slots();
        let SlotInputs { fsr, bar, base } = ins;
        let channels = h.adc_channels.clone();
        let fsr = FsrReader::spawn(
            channels.len(),
            move |buf| adc.read_volts(&channels, buf).map_err(|e| e.to_string()),
            None,
            fsr,
        )
        .map_err(|e| format!("FSR reader: {e}"))?;
        let imus = [
            ImuLink::open("bar", &h.imu_bar_port, 1, h, bar)?,
            ImuLink::open("base", &h.imu_base_port, 1, h, base)?,
        ];
        let button =
            open_button(chip, h.button_line, h.button_active_low).map_err(|e| e.to_string())?;
        let reset = h
            .reset_input_line
            .map(|l| open_button(chip, l, true).map_err(|e| e.to_string()))
            .transpose()?;
        // Reads "pressed" when the line is high: pressed, or a broken wire.
        let estop = h
            .estop_input_line
            .map(|l| open_button(chip, l, false).map_err(|e| e.to_string()))
            .transpose()?;
        let led = open_led(chip, h.led_line, false).map_err(|e| e.to_string())?;
        Ok(HardwareSource {
            slots,
            fsr,
            imus,
            drive,
            mapping,
            button,
            reset,
            estop,
            led,
            led_on: None,
            t: 0.0,
            button_errors: 0,
        })
    }
}

impl Source for HardwareSource {
    fn name(&self) -> &'static str {
        "hardware"
    }

    fn read(&mut self, t: f64) -> Result<Frame, Ended> {
        self.t = t;
        let pressed = match self.button.pressed() {
            Ok(p) => p,
            Err(_) => {
                self.button_errors += 1;
                false
            }
        };
        let mut frame = self.slots.frame(t, pressed);
        if let Some(r) = &mut self.reset {
            frame.reset = r.pressed().unwrap_or(false);
        }
        if let Some(e) = &mut self.estop {
            // A line that cannot be read is a stop.
            frame.estop = e.pressed().unwrap_or(true);
        }
        Ok(frame)
    }

    fn apply(&mut self, output: &Output, _profile: Option<&ProfileFile>) {
        self.drive.send(output.v, output.w);
        // Blinking: on for the first half of every half second.
        let blink = (self.t * 2.0).fract() < 0.5;
        let on = match output.state {
            State::Armed | State::Driving => true,
            State::Calibrating | State::Fault | State::Estop => blink,
            State::Disarmed | State::Stopping => false,
        };
        if self.led_on != Some(on) {
            let _ = self.led.set(on);
            self.led_on = Some(on);
        }
    }

    fn neutral(&mut self) {
        self.drive.shutdown();
        let _ = self.led.set(false);
    }

    fn sample_age(&self) -> Option<f64> {
        self.slots.newest().map(|at| at.elapsed().as_secs_f64())
    }

    fn report(&self) -> Vec<String> {
        let mut out = vec![fsr_report(&self.fsr)];
        out.extend(self.imus.iter().map(ImuLink::report));
        let last = self.drive.with(|d| d.last()).flatten();
        out.push(drive_report(&self.drive, &self.mapping, last));
        if self.button_errors > 0 {
            out.push(format!("button: {} failed reads", self.button_errors));
        }
        out
    }
}

impl Drop for HardwareSource {
    fn drop(&mut self) {
        self.drive.shutdown();
    }
}
