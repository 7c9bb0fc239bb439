//! FSR voltage → conductance and zero offsets (SPEC §1 steps 1–2).
//!
//! Each FSR sits on the high side of a divider with `R_m` to ground, so
//! `V = V_s·R_m/(R_m + R_fsr)` and `G = 1/R_fsr = V/(R_m·(V_s − V))`, reported in µS.

/// What one divider reading means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// A plausible conductance in µS (0 when `V <= 0`, i.e. no contact on that sensor).
    Conductance(f64),
    /// `V >= V_s`: the channel is saturated or shorted (a fault if it persists).
    Saturated,
    /// The voltage is not a finite number, or is below 0 V (outside the divider's range).
    Implausible,
}

/// The divider a channel is wired into.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Divider {
    /// Supply voltage `V_s` in volts.
    pub supply_voltage: f64,
    /// Measuring resistor `R_m` in ohms.
    pub resistor_ohm: f64,
    /// Readings at or above this fraction of `V_s` count as saturated (shorted FSR or an ADC
    /// stuck at full scale, whose top code lies just below `V_s`).
    pub saturation_fraction: f64,
}

impl Divider {
    /// Converts a divider voltage to a conductance in microsiemens.
    ///
    /// `V == 0` is no contact (`G = 0`). Voltages outside `[0, V_s]` or non-finite are
    /// [`Reading::Implausible`] (SAF-5 decides what that means); `V >= saturation_fraction · V_s`
    /// is [`Reading::Saturated`].
    pub fn conductance_us(&self, volts: f64) -> Reading {
        if !volts.is_finite() || volts < 0.0 || volts > self.supply_voltage {
            return Reading::Implausible;
        }
        if volts == 0.0 {
            return Reading::Conductance(0.0);
        }
        if volts >= self.supply_voltage * self.saturation_fraction {
            return Reading::Saturated;
        }
        let siemens = volts / (self.resistor_ohm * (self.supply_voltage - volts));
        Reading::Conductance(siemens * 1e6)
    }

    /// The divider voltage that a given conductance (µS) produces; the inverse of
    /// [`Divider::conductance_us`], used by simulators and tests.
    pub fn volts_from_conductance_us(&self, g_us: f64) -> f64 {
        let g = g_us * 1e-6;
        // V = Vs * Rm / (Rm + 1/G) = Vs * Rm * G / (Rm * G + 1)
        let rg = self.resistor_ohm * g;
        self.supply_voltage * rg / (rg + 1.0)
    }
}

/// Offset-corrected conductance `λ_i = max(0, G_i − G0_i)` (SPEC §1 step 2).
#[inline]
pub fn offset_corrected(g_us: f64, offset_us: f64) -> f64 {
    let l = g_us - offset_us;
    if l > 0.0 { l } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    const D: Divider = Divider {
        supply_voltage: 5.0,
        resistor_ohm: 10_000.0,
        saturation_fraction: 0.995,
    };

    #[test]
    fn conductance_matches_divider_formula_at_half_supply() {
        // At V = Vs/2 the FSR equals R_m: G = 1/10 kΩ = 100 µS.
        match D.conductance_us(2.5) {
            Reading::Conductance(g) => assert!((g - 100.0).abs() < 1e-9, "{g}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn conductance_boundaries() {
        assert_eq!(D.conductance_us(0.0), Reading::Conductance(0.0));
        assert_eq!(D.conductance_us(5.0), Reading::Saturated);
        // The ADS1256's top code (2·Vref·(1 − 2⁻²³)) is just below V_s: still saturated.
        assert_eq!(
            D.conductance_us(5.0 * (1.0 - 2f64.powi(-23))),
            Reading::Saturated
        );
        assert_eq!(D.conductance_us(4.975), Reading::Saturated);
        assert!(matches!(D.conductance_us(4.97), Reading::Conductance(_)));
        assert_eq!(D.conductance_us(5.1), Reading::Implausible);
        assert_eq!(D.conductance_us(-0.01), Reading::Implausible);
        assert_eq!(D.conductance_us(f64::NAN), Reading::Implausible);
        assert_eq!(D.conductance_us(f64::INFINITY), Reading::Implausible);
    }

    #[test]
    fn voltage_round_trip() {
        for g in [0.5, 10.0, 100.0, 1234.0] {
            let v = D.volts_from_conductance_us(g);
            match D.conductance_us(v) {
                Reading::Conductance(back) => assert!((back - g).abs() < 1e-9 * g.max(1.0)),
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn offsets_clamp_at_zero() {
        assert_eq!(offset_corrected(3.0, 5.0), 0.0);
        assert_eq!(offset_corrected(5.0, 5.0), 0.0);
        assert!((offset_corrected(7.5, 5.0) - 2.5).abs() < 1e-12);
    }
}
