//! Centre of pressure `δ` with the calibrated weights `α_i` (SPEC §1 step 3, erratum E1).
//!
//! `δ = Σ α_i λ_i s_i / Σ α_i λ_i`, defined only when `Σ λ_i >= contact_threshold_us`
//! (the threshold is applied to the conductances before `α`, so it keeps its unit).

/// Whether the rider presses the support, and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Contact {
    /// `Σ λ_i` is below the threshold: the rider leaned back or got off (SAF-6).
    None,
    /// The rider presses; `delta` is the weighted centre of pressure in sensor coordinates.
    At {
        /// Centre of pressure, inside `[min s, max s]`.
        delta: f64,
    },
}

impl Contact {
    /// The centre of pressure, if there is contact.
    pub fn delta(self) -> Option<f64> {
        match self {
            Contact::None => None,
            Contact::At { delta } => Some(delta),
        }
    }
}

/// Computes the centre of pressure of offset-corrected conductances `lambda_us` weighted by
/// `alpha` at the sensor `locations`.
///
/// All three slices must have the same length; a mismatch, a non-finite or negative value, or
/// a non-positive total weight yields [`Contact::None`] (never a direction the rider did not give).
pub fn centre_of_pressure(
    lambda_us: &[f64],
    alpha: &[f64],
    locations: &[f64],
    contact_threshold_us: f64,
) -> Contact {
    if lambda_us.len() != alpha.len() || lambda_us.len() != locations.len() {
        return Contact::None;
    }
    let mut sum = 0.0;
    let mut weighted = 0.0;
    let mut moment = 0.0;
    for ((&l, &a), &s) in lambda_us.iter().zip(alpha).zip(locations) {
        if !(l.is_finite() && a.is_finite() && s.is_finite()) || l < 0.0 {
            return Contact::None;
        }
        sum += l;
        weighted += a * l;
        moment += a * l * s;
    }
    if !(sum >= contact_threshold_us) || !(weighted > 0.0) || !sum.is_finite() {
        return Contact::None;
    }
    let delta = moment / weighted;
    if delta.is_finite() {
        Contact::At { delta }
    } else {
        Contact::None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: [f64; 5] = [-1.0, -0.5, 0.0, 0.5, 1.0];
    const ONES: [f64; 5] = [1.0; 5];

    #[test]
    fn single_sensor_gives_its_location() {
        let c = centre_of_pressure(&[0.0, 0.0, 0.0, 20.0, 0.0], &ONES, &S, 5.0);
        assert_eq!(c, Contact::At { delta: 0.5 });
    }

    #[test]
    fn alpha_is_in_numerator_and_denominator_e1() {
        // Two sensors at -1 and +1 with equal readings: with alpha = (1, 3) the weighted mean
        // is (−1·1 + 1·3)/(1 + 3) = 0.5. The printed formula (α only in the numerator) gives 1.0.
        let c = centre_of_pressure(&[10.0, 10.0], &[1.0, 3.0], &[-1.0, 1.0], 5.0);
        assert_eq!(c, Contact::At { delta: 0.5 });
    }

    #[test]
    fn threshold_is_inclusive_and_applies_before_alpha() {
        // Σλ = 5 exactly: contact. α scaled tiny must not remove contact.
        let c = centre_of_pressure(&[2.5, 2.5, 0.0, 0.0, 0.0], &[1e-3; 5], &S, 5.0);
        assert_eq!(c, Contact::At { delta: -0.75 });
        let c = centre_of_pressure(&[2.5, 2.49, 0.0, 0.0, 0.0], &[1e3; 5], &S, 5.0);
        assert_eq!(c, Contact::None);
    }

    #[test]
    fn malformed_inputs_give_no_contact() {
        assert_eq!(
            centre_of_pressure(&[10.0; 4], &ONES, &S, 5.0),
            Contact::None
        );
        let mut l = [10.0; 5];
        l[2] = f64::NAN;
        assert_eq!(centre_of_pressure(&l, &ONES, &S, 5.0), Contact::None);
        l[2] = -1.0;
        assert_eq!(centre_of_pressure(&l, &ONES, &S, 5.0), Contact::None);
        assert_eq!(
            centre_of_pressure(&[10.0; 5], &[0.0; 5], &S, 5.0),
            Contact::None
        );
    }
}
