//! # torso-core: the pure torso-control pipeline
//!
//! This crate turns what the torso support senses into a velocity command for a standing
//! mobility device. It is `#![no_std]`, allocates nothing, reads no clock and does no I/O:
//! time comes in as an argument and every buffer has a fixed capacity
//! ([`MAX_FSRS`] force-sensitive resistors).
//!
//! ## The three spaces
//!
//! The paper maps *sensor space* → *pointer space* → *robot motion space*:
//!
//! | space | quantities | module |
//! |---|---|---|
//! | sensor | FSR voltages → conductances `λ_i` (µS), IMU quaternions → bending angle `θ_b` | [`fsr`], [`bend`] |
//! | pointer | centre of pressure `δ`, velocity magnitude `P(θ_b)` | [`cop`], [`magnitude`], [`posture`] |
//! | robot motion | direction weights `W_v`, `W_w`, command `(v, w)`, smoothing | [`weights`], [`mapping`], [`smoothing`] |
//!
//! [`mapping::Mapping`] composes the unsmoothed steps (SPEC §1 steps 3 and 5–8);
//! [`smoothing::Smoother`] is step 9. [`joystick`] is the baseline the paper compares against.
//!
//! ## Units and conventions
//!
//! SI inside (m, s, rad, µS for conductance); degrees only at the file boundary ([`config`]),
//! where keys end in `_deg`. `w > 0` turns counter-clockwise (left, ROS REP 103); forward bending
//! is `θ_b > 0`.
//!
//! ## What it does not guarantee
//!
//! The mapping alone is not a safety function: it zeroes the command on non-finite input, on no
//! contact and on over-bend, but limits, stale-input detection and latching stops belong to the
//! supervisor, which has the last word on every command.
#![no_std]
#![deny(missing_docs)]
#![forbid(unsafe_code)]
// `!(x > 0.0)` is deliberate throughout: it is true for NaN, so bad numbers take the safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Small fixed-size numeric loops read best with indices.
#![allow(clippy::needless_range_loop)]

pub mod bend;
pub mod calibration;
pub mod config;
pub mod controller;
pub mod cop;
pub mod fsr;
pub mod gesture;
pub mod joystick;
pub mod magnitude;
pub mod mapping;
pub mod posture;
pub mod profile;
pub mod rate;
pub mod shared_control;
pub mod smoothing;
pub mod supervisor;
pub mod timing;
pub mod weights;

/// Largest number of FSR channels any configuration may declare.
pub const MAX_FSRS: usize = 16;

/// A fixed-capacity list of per-channel values (one per FSR).
pub type Channels = heapless::Vec<f64, MAX_FSRS>;

/// Degrees to radians.
#[inline]
pub fn rad_from_deg(deg: f64) -> f64 {
    deg * (core::f64::consts::PI / 180.0)
}

/// Radians to degrees.
#[inline]
pub fn deg_from_rad(rad: f64) -> f64 {
    rad * (180.0 / core::f64::consts::PI)
}
