//! Opening the real board: without the hardware only the failures can be checked, and each
//! must name the device or line that failed.

#![cfg(target_os = "linux")]

use std::path::{Path, PathBuf};

use embedded_hal::digital::PinState;
use torso_io::adda::ads1256;
use torso_io::adda::linux::{BoardLines, LinuxError, open_board, open_button, open_output};

fn lines(spidev: &str, gpiochip: &str) -> BoardLines {
    BoardLines {
        spidev: PathBuf::from(spidev),
        speed_hz: 1_000_000,
        no_kernel_cs: true,
        gpiochip: PathBuf::from(gpiochip),
        drdy: 17,
        reset: 18,
        ads_cs: 22,
        dac_cs: 23,
    }
}

#[test]
fn a_missing_spidev_is_named() {
    let r = open_board(
        &lines("/nonexistent/spidev9.9", "/nonexistent/gpiochip9"),
        ads1256::Config::default(),
        5.0,
    );
    match r {
        Err(e @ LinuxError::SpiOpen { .. }) => {
            assert!(e.to_string().contains("/nonexistent/spidev9.9"), "{e}");
        }
        Err(other) => panic!("expected SpiOpen, got {other}"),
        Ok(_) => panic!("opened a device that does not exist"),
    }
}

#[test]
fn a_missing_gpiochip_is_named() {
    let chip = Path::new("/nonexistent/gpiochip9");
    match open_button(chip, 4, true) {
        Err(e @ LinuxError::GpioChip { .. }) => {
            assert!(e.to_string().contains("/nonexistent/gpiochip9"), "{e}");
        }
        Err(other) => panic!("expected GpioChip, got {other}"),
        Ok(_) => panic!("opened a chip that does not exist"),
    }
    assert!(matches!(
        open_output(chip, 5, "left direction", PinState::Low),
        Err(LinuxError::GpioChip { .. })
    ));
}
