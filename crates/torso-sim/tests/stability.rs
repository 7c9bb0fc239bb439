//! The simulated riders steer like human operators, not like a loop near its stability limit:
//! every rider drawn keeps a phase margin of at least 20° in the linearised loop (rider,
//! controller, device) of each interface and each smoothing mode, and a long straight shows no
//! sustained oscillation. Each check is also run on a rider that does oscillate (the old
//! pure-pursuit gains, or a 5° margin), so it is seen to fail where it should.

use torso_core::config::{Device, DeviceConfig};
use torso_core::smoothing::SmoothingMode;
use torso_sim::ride::chain::Chain;
use torso_sim::ride::law::Gains;
use torso_sim::ride::stability::{phase_margin, steering};
use torso_sim::ride::{Interface, Session, SessionSpec, Task, Traits, World, run};

fn device(mode: SmoothingMode) -> Device {
    let mut c = DeviceConfig::default();
    c.mapping.smoothing = mode;
    c.validate().expect("device")
}

#[test]
fn every_rider_drawn_keeps_a_phase_margin_of_at_least_20_degrees() {
    let w = World::default();
    let modes = [
        SmoothingMode::Ema,
        SmoothingMode::Fir,
        SmoothingMode::None,
        SmoothingMode::OneEuro,
    ];
    let mut worst = f64::INFINITY;
    for mode in modes {
        let d = device(mode);
        for seed in 1..=6 {
            for i in 0..40 {
                let t = Traits::draw(&w, seed, i);
                for iface in [Interface::Torso, Interface::Joystick] {
                    let s = steering(&w, &d, &t, iface).expect("a margin");
                    let pm = s.margin.phase_margin_deg;
                    assert!(
                        pm >= 20.0,
                        "{mode:?} seed {seed} {} {}: {pm:.1}° ({s:?})",
                        t.id,
                        iface.name()
                    );
                    // The rider aims at the drawn margin and gets close to it.
                    assert!((pm - t.phase_margin_deg).abs() < 4.0, "{pm} vs {t:?}");
                    worst = worst.min(pm);
                }
            }
        }
    }
    assert!(worst < 32.0, "the draw reaches the low end: {worst}");
}

#[test]
fn the_old_pure_pursuit_gains_fail_the_margin_through_the_torso_chain() {
    // Pure pursuit with a 1 s look-ahead is a heading loop of gain 2/T_p = 2 rad/s with the
    // lateral loop at half of it: through the torso chain that is unstable.
    let w = World::default();
    let d = device(SmoothingMode::Ema);
    let mut t = Traits::ideal("P01");
    t.correction_interval_s = 0.0;
    let old = Gains {
        heading_radps: 2.0,
        lateral_ratio: 0.5,
        integral_ratio: 0.0,
        effective_delay_s: 0.0,
        target_margin_deg: 0.0,
    };
    let torso = phase_margin(&Chain::of(&w, &d, &t, Interface::Torso, 0.9), &old).unwrap();
    assert!(torso.phase_margin_deg < 0.0, "{torso:?}");
    // The same gains through the joystick chain are marginal, below the 20° required.
    let joy = phase_margin(&Chain::of(&w, &d, &t, Interface::Joystick, 0.9), &old).unwrap();
    assert!(joy.phase_margin_deg < 20.0, "{joy:?}");
}

/// A world whose stop task is one long straight (60 m to the line).
fn long_straight(margin: Option<f64>) -> World {
    let mut w = World::default();
    w.tasks.stop_line_m = 60.0;
    w.tasks.stop_trials = 1;
    if let Some(m) = margin {
        w.rider.phase_margin_deg = [m, m];
    }
    w
}

/// `ω` (odometry) while the device drives the straight from 10 m to 55 m.
fn straight_w(s: &Session) -> Vec<f64> {
    s.rows
        .iter()
        .filter(|r| r.x > 10.0 && r.x < 55.0 && r.v > 0.1)
        .map(|r| r.w)
        .collect()
}

/// The RMS of `w` and the largest normalised autocorrelation at lags of 1.5 to 10 s (a
/// sustained oscillation of a period in that range correlates strongly at its period).
fn rms_and_periodicity(w: &[f64], dt: f64) -> (f64, f64) {
    let n = w.len();
    let mean = w.iter().sum::<f64>() / n as f64;
    let d: Vec<f64> = w.iter().map(|x| x - mean).collect();
    let var = d.iter().map(|x| x * x).sum::<f64>() / n as f64;
    let rms = (w.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
    if var == 0.0 {
        // Not a single turn: nothing oscillates.
        return (rms, 0.0);
    }
    let lags = ((1.5 / dt) as usize)..((10.0 / dt) as usize).min(n / 2);
    let peak = lags
        .map(|k| d.iter().zip(&d[k..]).map(|(a, b)| a * b).sum::<f64>() / ((n - k) as f64 * var))
        .fold(f64::MIN, f64::max);
    (rms, peak)
}

fn ride_straight(w: &World, rider: usize, iface: Interface) -> (f64, f64, f64) {
    let d = device(SmoothingMode::Ema);
    let spec = SessionSpec {
        traits: Traits::draw(w, 1, rider),
        interface: iface,
        task: Task::Stop,
        seed: 1,
    };
    let s = run(w, &d, &spec, None);
    assert!(s.abandoned.is_none(), "{:?}", s.abandoned);
    let ws = straight_w(&s);
    assert!(ws.len() > 3000, "{} rows on the straight", ws.len());
    let (rms, peak) = rms_and_periodicity(&ws, 1.0 / d.rate_hz);
    let y = s
        .rows
        .iter()
        .filter(|r| r.x > 10.0 && r.x < 55.0)
        .map(|r| r.y.abs())
        .fold(0.0, f64::max);
    (rms, peak, y)
}

#[test]
fn a_long_straight_shows_no_sustained_oscillation() {
    let w = long_straight(None);
    for rider in 0..4 {
        for iface in [Interface::Torso, Interface::Joystick] {
            let (rms, peak, y) = ride_straight(&w, rider, iface);
            let what = format!("rider {rider} {}", iface.name());
            eprintln!("{what}: ω RMS {rms:.3} rad/s, autocorrelation {peak:.2}, {y:.2} m off");
            // Small corrections: the old rider weaved with an ω RMS of 0.2–0.3 rad/s.
            assert!(rms < 0.1, "{what}: ω RMS {rms:.3} rad/s");
            // Not periodic: a weave correlates with itself one period later.
            assert!(peak < 0.5, "{what}: autocorrelation {peak:.2} at 1.5–10 s");
            assert!(y < 0.4, "{what}: {y:.2} m off the line");
        }
    }
}

#[test]
fn a_rider_with_a_5_degree_margin_weaves_and_the_check_sees_it() {
    let w = long_straight(Some(5.0));
    let (rms, peak, y) = ride_straight(&w, 0, Interface::Torso);
    eprintln!("5° margin: ω RMS {rms:.3} rad/s, autocorrelation {peak:.2}, {y:.2} m off");
    assert!(
        rms > 0.1 || peak > 0.5,
        "ω RMS {rms:.3}, autocorrelation {peak:.2}"
    );
}

/// The long straight with its line 0.3 m to the left of the start: a disturbance every rider
/// must deal with. Returns `ω` RMS and the autocorrelation peak from 25 m to 55 m (after the
/// correction, if any), and the largest lateral error there.
fn ride_disturbed(w: &World, rider: usize, iface: Interface) -> (f64, f64, f64) {
    let mut w = w.clone();
    w.tasks.stop_offset_m = 0.3;
    let d = device(SmoothingMode::Ema);
    let spec = SessionSpec {
        traits: Traits::draw(&w, 1, rider),
        interface: iface,
        task: Task::Stop,
        seed: 1,
    };
    let s = run(&w, &d, &spec, None);
    assert!(s.abandoned.is_none(), "{:?}", s.abandoned);
    let late: Vec<f64> = s
        .rows
        .iter()
        .filter(|r| r.x > 25.0 && r.x < 55.0 && r.v > 0.1)
        .map(|r| r.w)
        .collect();
    assert!(late.len() > 2000, "{} rows", late.len());
    let (rms, peak) = rms_and_periodicity(&late, 1.0 / d.rate_hz);
    let y = s
        .rows
        .iter()
        .filter(|r| r.x > 25.0 && r.x < 55.0)
        .map(|r| (r.y - 0.3).abs())
        .fold(0.0, f64::max);
    (rms, peak, y)
}

#[test]
fn a_disturbed_long_straight_shows_no_sustained_oscillation_and_a_low_margin_weaves() {
    // Measured (seed 1, riders 0–3): default margins ω RMS ≤ 0.031 rad/s, autocorrelation
    // ≤ 0.29; a 5° margin 0.13–0.22 rad/s or 0.42–0.81. Not asserted, a finding (issue 17):
    // three of the four torso riders never steer back to the line (ω RMS 0.000, still
    // 0.24–0.30 m off after 25 m): a 0.3 m error does not get their corrections past the
    // mapping's no-turn band and the rider's "stable" test.
    for rider in 0..4 {
        for iface in [Interface::Torso, Interface::Joystick] {
            let (rms, peak, y) = ride_disturbed(&long_straight(None), rider, iface);
            let what = format!("rider {rider} {}", iface.name());
            eprintln!("{what}: ω RMS {rms:.3} rad/s, autocorrelation {peak:.2}, {y:.2} m off");
            assert!(
                rms < 0.1 && peak < 0.5,
                "{what}: ω RMS {rms:.3}, autocorrelation {peak:.2}"
            );
        }
    }
    for iface in [Interface::Torso, Interface::Joystick] {
        let (rms, peak, _) = ride_disturbed(&long_straight(Some(5.0)), 0, iface);
        assert!(
            rms > 0.1 || peak > 0.5,
            "5° {}: ω RMS {rms:.3}, {peak:.2}",
            iface.name()
        );
    }
}
