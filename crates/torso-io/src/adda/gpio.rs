//! The button and LED lines, generic over embedded-hal pins.
//!
//! On the Jetson the lines are opened by gpiochip and line offset (see
//! [`linux`](crate::adda::linux)); the header's pin numbers and the Raspberry Pi BCM numbers in
//! Waveshare's code do not apply there.

use embedded_hal::digital::{InputPin, OutputPin};

/// A push button on an input line.
#[derive(Debug)]
pub struct Button<P> {
    pin: P,
    active_low: bool,
}

impl<P: InputPin> Button<P> {
    /// A button on `pin`; `active_low` when pressing pulls the line low (a button to ground
    /// with a pull-up, the usual wiring).
    pub fn new(pin: P, active_low: bool) -> Self {
        Self { pin, active_low }
    }

    /// Whether the button is pressed now (no debouncing).
    pub fn pressed(&mut self) -> Result<bool, P::Error> {
        if self.active_low {
            self.pin.is_low()
        } else {
            self.pin.is_high()
        }
    }

    /// Gives back the pin.
    pub fn release(self) -> P {
        self.pin
    }
}

/// An LED on an output line.
#[derive(Debug)]
pub struct Led<P> {
    pin: P,
    active_low: bool,
}

impl<P: OutputPin> Led<P> {
    /// An LED on `pin`; `active_low` when the low level lights it. The LED is not touched.
    pub fn new(pin: P, active_low: bool) -> Self {
        Self { pin, active_low }
    }

    /// Lights the LED (`true`) or puts it out.
    pub fn set(&mut self, on: bool) -> Result<(), P::Error> {
        if on != self.active_low {
            self.pin.set_high()
        } else {
            self.pin.set_low()
        }
    }

    /// Gives back the pin.
    pub fn release(self) -> P {
        self.pin
    }
}
