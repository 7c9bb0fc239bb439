//! Button and LED levels, active high and active low, on scripted pins.

use embedded_hal_mock::eh1::digital::{Mock as PinMock, State, Transaction as P};
use torso_io::adda::{Button, Led};

#[test]
fn an_active_low_button_is_pressed_when_its_line_is_low() {
    let pin = PinMock::new(&[P::get(State::Low), P::get(State::High)]);
    let mut check = pin.clone();
    let mut b = Button::new(pin, true);
    assert!(b.pressed().expect("read"));
    assert!(!b.pressed().expect("read"));
    check.done();
}

#[test]
fn an_active_high_button_is_pressed_when_its_line_is_high() {
    let pin = PinMock::new(&[P::get(State::Low), P::get(State::High)]);
    let mut check = pin.clone();
    let mut b = Button::new(pin, false);
    assert!(!b.pressed().expect("read"));
    assert!(b.pressed().expect("read"));
    check.done();
}

#[test]
fn leds_drive_the_level_that_lights_them() {
    let pin = PinMock::new(&[P::set(State::High), P::set(State::Low)]);
    let mut check = pin.clone();
    let mut led = Led::new(pin, false);
    led.set(true).expect("on");
    led.set(false).expect("off");
    check.done();

    let pin = PinMock::new(&[P::set(State::Low), P::set(State::High)]);
    let mut check = pin.clone();
    let mut led = Led::new(pin, true);
    led.set(true).expect("on");
    led.set(false).expect("off");
    check.done();
}
