//! The closed-loop ride simulation end to end: determinism, a rider without noise or delay, the
//! course geometry, the safety rules acting through the controller the device runs, and the
//! sensor models seen through a calibration.

use torso_core::config::{Device, DeviceConfig};
use torso_core::supervisor::State;
use torso_eval::path::{Point, TrackSample, Window, evaluate};
use torso_sim::ride::course::{Course, figure_eight_lap};
use torso_sim::ride::{Interface, Session, SessionSpec, Task, Traits, World, run};

fn device() -> Device {
    DeviceConfig::default().validate().expect("default device")
}

fn spec(world: &World, seed: u64, rider: usize, interface: Interface, task: Task) -> SessionSpec {
    SessionSpec {
        traits: Traits::draw(world, seed, rider),
        interface,
        task,
        seed,
    }
}

/// A world whose riders have no delay, noise, sway or perception error, and whose sensors are
/// ideal and always on time.
fn quiet_world() -> World {
    let mut w = World::default();
    w.joystick_rider.delay_s = 0.0;
    w.rider.remnant_fraction = 0.0;
    w.joystick_rider.remnant_floor = 0.0;
    w.torso_rider.delay_s = 0.0;
    w.torso_rider.sway_theta_deg = 0.0;
    w.torso_rider.sway_delta = 0.0;
    w.torso_rider.delta_error_sd = 0.0;
    w.rider.perception_sd_m = 0.0;
    w.imu.loss = 0.0;
    w.imu.gap_every_s = 0.0;
    w.imu.noise_deg = 0.0;
    w.imu.bias_walk_deg_per_sqrt_s = 0.0;
    w.fsr.repeatability = 0.0;
    w.fsr.adc_noise_v = 0.0;
    w
}

fn fingerprint(s: &Session) -> Vec<u64> {
    s.rows
        .iter()
        .flat_map(|r| {
            [
                r.x.to_bits(),
                r.y.to_bits(),
                r.v_cmd.to_bits(),
                r.w_cmd.to_bits(),
            ]
        })
        .chain(s.fsr_volts.iter().map(|v| v.to_bits()))
        .collect()
}

fn distance(s: &Session) -> f64 {
    s.rows
        .windows(2)
        .map(|w| libm::hypot(w[1].x - w[0].x, w[1].y - w[0].y))
        .sum()
}

fn cross_error(s: &Session, leg: &str) -> f64 {
    let l = s.legs.iter().find(|l| l.label == leg).expect("leg");
    let reference: Vec<Point> = s.reference.iter().map(|&(x, y)| Point { x, y }).collect();
    let track: Vec<TrackSample> = s
        .rows
        .iter()
        .filter(|r| r.t >= l.start && r.t <= l.finish.expect("finished"))
        .map(|r| TrackSample {
            t: r.t,
            x: r.x,
            y: r.y,
        })
        .collect();
    evaluate(&reference, &track, Window::default())
        .expect("metrics")
        .cross_error_mean_m
}

#[test]
fn same_seed_same_session_different_seed_differs() {
    let w = World::default();
    let d = device();
    let a = run(&w, &d, &spec(&w, 7, 0, Interface::Torso, Task::Stop), None);
    let b = run(&w, &d, &spec(&w, 7, 0, Interface::Torso, Task::Stop), None);
    let c = run(&w, &d, &spec(&w, 8, 0, Interface::Torso, Task::Stop), None);
    assert!(!a.rows.is_empty());
    assert_eq!(fingerprint(&a), fingerprint(&b));
    assert_ne!(fingerprint(&a), fingerprint(&c));
    let r1 = Traits::draw(&w, 7, 0);
    let r2 = Traits::draw(&w, 7, 1);
    assert_ne!(r1, r2, "riders differ from each other");
}

#[test]
fn course_geometry_is_as_documented() {
    let w = World::default();
    let p = &w.course;
    let course = Course::new(p, 0.0);
    let lap = 4.0 * p.straight_m + 4.0 * std::f64::consts::PI * p.radius_m;
    assert!((course.lap_length - lap).abs() < 1e-9);
    // The polyline's own length (sum of chords) matches the analytic length.
    let pts = &course.path.points;
    let chords: f64 = pts
        .windows(2)
        .map(|w| libm::hypot(w[1].x - w[0].x, w[1].y - w[0].y))
        .sum();
    let expected = lap * f64::from(p.laps);
    assert!(
        (chords - expected).abs() / expected < 1e-3,
        "{chords} vs {expected}"
    );
    // Three straights and four half-circles per lap, turning left, right, right, left.
    let segs = figure_eight_lap(p);
    assert_eq!(segs.len(), 8);
    // A lap ends where it started, heading the same way.
    let end = course.path.at(lap);
    assert!(end.x.abs() < 1e-6 && end.y.abs() < 1e-6, "{end:?}");
    assert!((end.heading.rem_euclid(2.0 * std::f64::consts::PI)).abs() < 1e-6);
    // Mid-way through the first half-circle: on a circle of the radius around (L, R).
    let mid = course
        .path
        .at(p.straight_m + std::f64::consts::PI * p.radius_m / 2.0);
    let r = libm::hypot(mid.x - p.straight_m, mid.y - p.radius_m);
    assert!((r - p.radius_m).abs() < 1e-3, "{r}");
    assert!((mid.curvature - 1.0 / p.radius_m).abs() < 1e-12);
    // The straights lie 2R apart: the highest point is 4R.
    let top = pts.iter().map(|q| q.y).fold(f64::MIN, f64::max);
    assert!((top - 4.0 * p.radius_m).abs() < 1e-6);
}

#[test]
fn a_rider_without_noise_or_delay_follows_the_course_closely() {
    let w = quiet_world();
    let d = device();
    let mut s = spec(&w, 3, 0, Interface::Joystick, Task::Path);
    s.traits = Traits::ideal("P01");
    let joy = run(&w, &d, &s, None);
    assert!(joy.abandoned.is_none(), "{:?}", joy.abandoned);
    let e = cross_error(&joy, "slow");
    assert!(e < 0.03, "joystick cross error {e} m");
    s.interface = Interface::Torso;
    let torso = run(&w, &d, &s, None);
    assert!(torso.abandoned.is_none(), "{:?}", torso.abandoned);
    assert!(torso.calibrated);
    let e = cross_error(&torso, "slow");
    assert!(e < 0.08, "torso cross error {e} m");
}

#[test]
fn saf_3_a_simulated_fall_stops_the_device() {
    let mut w = World::default();
    w.imu.gap_every_s = 0.0;
    w.faults.fall_at_s = Some(52.0);
    let d = device();
    let s = run(&w, &d, &spec(&w, 1, 0, Interface::Torso, Task::Stop), None);
    assert_eq!((s.falls, s.saf3_trips), (1, 1), "{:?}", s.safety_stops);
    let stop = s
        .safety_stops
        .iter()
        .find(|x| x.rule == "SAF-3")
        .expect("SAF-3");
    assert_eq!(stop.state, State::Estop);
    // From the fall on, the command is zero at once and the device comes to rest.
    let after: Vec<_> = s.rows.iter().filter(|r| r.t >= stop.t).collect();
    assert!(after.iter().all(|r| r.v_cmd == 0.0 && r.w_cmd == 0.0));
    assert!(after.last().expect("rows").v.abs() < 1e-3);
    assert!(s.abandoned.is_some());
}

#[test]
fn a_fall_is_the_trunk_s_not_the_fall_rule_s() {
    // The joystick rider has no fall rule between them and the device: a fall of their trunk
    // is a fall all the same, and no SAF-3 trip.
    let mut w = World::default();
    w.faults.fall_at_s = Some(20.0);
    let d = device();
    let s = run(
        &w,
        &d,
        &spec(&w, 1, 0, Interface::Joystick, Task::Stop),
        None,
    );
    assert_eq!((s.falls, s.saf3_trips), (1, 0), "{:?}", s.abandoned);
    assert!(
        s.abandoned.as_deref().is_some_and(|a| a.contains("fell")),
        "{:?}",
        s.abandoned
    );
}

/// `examples/worlds/quick-trunk-gaps.toml`: a 50 ms trunk up to 150 °/s, link gaps of 50–60 ms
/// every 2 s (the README's rerun of the rate-window measurements uses the same file).
fn quick_trunk_gaps() -> World {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/worlds/quick-trunk-gaps.toml"
    );
    let text = std::fs::read_to_string(path).expect("the example world");
    let w = World::from_toml(&text).expect("a valid world");
    assert_eq!(w.torso_rider.max_lean_rate_deg_s, 150.0);
    w
}

#[test]
fn saf_3_held_imu_samples_after_link_gaps_are_not_falls() {
    // A quick trunk (lag 0.05 s, up to 150 °/s: below the 200 °/s fall rate) over a link that
    // goes silent for 50–60 ms every 2 s: the held samples arrive at the gap's end, spread over
    // the jitter, and the loop takes the newest each step. Measured from an old one, a 20 ms
    // window of arrival time spans up to the gap of bending (before torso_core::rate, seed 1's
    // first rider tripped SAF-3 on the stop task, and two of its first ten on the path task).
    let w = quick_trunk_gaps();
    let d = device();
    let mut true_rate: f64 = 0.0;
    for (rider, task) in (0..10).map(|r| (r, Task::Path)).chain([(0, Task::Stop)]) {
        let s = run(&w, &d, &spec(&w, 1, rider, Interface::Torso, task), None);
        assert_eq!(
            (s.saf3_trips, s.falls),
            (0, 0),
            "rider {rider}: {:?}",
            s.safety_stops
        );
        assert!(s.abandoned.is_none(), "rider {rider}: {:?}", s.abandoned);
        true_rate = s
            .rows
            .windows(2)
            .map(|r| ((r[1].theta_true_deg - r[0].theta_true_deg) / (r[1].t - r[0].t)).abs())
            .fold(true_rate, f64::max);
    }
    // The riders do lean fast (so the test can fail), and never as fast as a fall.
    assert!(true_rate > 100.0 && true_rate < 200.0, "{true_rate} °/s");
}

#[test]
fn saf_3_a_longer_rate_window_reads_a_jittery_link_without_false_trips() {
    // The same quick trunk over the default link's 15 ms of jitter, delivered in order: its
    // lateness can shrink over consecutive samples without a silence, and over one to two
    // windows of 20 ms a rider leaning at about 122 °/s can read as 200 °/s (seed 2's fourth
    // rider on the stop task trips at the default 0.02 s). Over 40 ms it does not.
    let w = quick_trunk_gaps();
    let mut cfg = DeviceConfig::default();
    cfg.safety.fall_rate_window_s = 0.04;
    let d = cfg.validate().expect("a 40 ms window is valid");
    for rider in 0..10 {
        let s = run(
            &w,
            &d,
            &spec(&w, 2, rider, Interface::Torso, Task::Stop),
            None,
        );
        assert_eq!(
            (s.saf3_trips, s.falls),
            (0, 0),
            "rider {rider}: {:?}",
            s.safety_stops
        );
    }
}

#[test]
fn saf_4_an_imu_dropout_faults_and_stops_the_device() {
    let mut w = World::default();
    w.imu.gap_every_s = 0.0;
    w.faults.bar_imu_dropout_at_s = Some(50.0);
    w.tasks.timeout_s = 60.0;
    let d = device();
    let s = run(&w, &d, &spec(&w, 1, 0, Interface::Torso, Task::Stop), None);
    let stop = s
        .safety_stops
        .iter()
        .find(|x| x.rule == "SAF-4")
        .expect("SAF-4");
    assert_eq!(stop.state, State::Fault);
    assert!(stop.t > 50.0 && stop.t < 50.0 + 0.2, "{}", stop.t);
    let last = s.rows.last().expect("rows");
    assert_eq!(last.state, Some(State::Fault), "the fault stays latched");
    assert!(last.v.abs() < 1e-3);
}

#[test]
fn saf_1_a_rider_who_never_calibrates_never_moves() {
    let mut w = World::default();
    w.faults.skip_calibration = true;
    w.tasks.timeout_s = 60.0;
    let d = device();
    let s = run(&w, &d, &spec(&w, 1, 0, Interface::Torso, Task::Stop), None);
    assert!(!s.calibrated);
    assert!(s.rows.len() > 1000);
    assert!(s.rows.iter().all(|r| r.v_cmd == 0.0 && r.w_cmd == 0.0));
    assert_eq!(distance(&s), 0.0);
    assert!(s.abandoned.is_some());
}

#[test]
fn calibration_recovers_the_sensor_sensitivities() {
    // Equal force in every posture, each centred on a sensor: the firmest reading of sensor i
    // is `us_per_n · sensitivity_i · F`, so alpha_i · sensitivity_i must be the same for all.
    // Tolerance: 3 % for the sensors whose posture is held at least twice; 10 % for the SCC
    // sensor, whose posture is held once (2 s of used samples, less than the top 10 % of the
    // 22 s used), so its mean takes in weaker samples from TL and alpha comes out high.
    let mut w = quiet_world();
    w.fsr.hysteresis = 0.0;
    w.fsr.creep = false;
    w.fsr.rest_force_n = 0.0;
    w.torso_rider.reach = 1.0;
    w.torso_rider.max_bend_deg = [20.0; 5];
    let d = device();
    let mut s = spec(&w, 5, 0, Interface::Torso, Task::Stop);
    s.traits = Traits::ideal("P01");
    let session = run(&w, &d, &s, None);
    let profile = session.profile.expect("calibrated");
    // The same parts the session drew (the array's seed depends on the run seed and rider).
    let mut parts = torso_sim::ride::rng::Rng::new(5, &["fsr-parts", "P01"]);
    let array =
        torso_sim::ride::sensors::FsrArray::new(&w.fsr, d.divider, &d.locations, &mut parts);
    let products: Vec<f64> = profile
        .calibration
        .alpha
        .iter()
        .zip(&array.sensitivity)
        .map(|(a, s)| a * s)
        .collect();
    let reference = products[..4].iter().sum::<f64>() / 4.0;
    for (i, p) in products.iter().enumerate() {
        let tol = if i == 4 { 0.10 } else { 0.03 };
        assert!(
            (p / reference - 1.0).abs() < tol,
            "sensor {i}: {products:?}"
        );
    }
    // And the sensitivities really differ, so this is not trivially true.
    let spread = array.sensitivity.iter().cloned().fold(f64::MIN, f64::max)
        - array.sensitivity.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 0.03, "{:?}", array.sensitivity);
}

/// The drift task (laps and rests for `duration` s, FSR creep on) of rider 0 of seed 1.
fn drift_session(duration: f64, tracking: bool, creep: bool) -> Session {
    let mut w = World::default();
    w.fsr.creep = creep;
    // Four times the datasheet's creep, so that its growth stands out of the lap-to-lap
    // spread within ten minutes.
    w.fsr.creep_per_decade = 0.2;
    w.tasks.drift_duration_s = duration;
    let mut c = DeviceConfig::default();
    c.fsr.offset_tracking.enabled = tracking;
    let d = c.validate().expect("device");
    run(&w, &d, &spec(&w, 1, 0, Interface::Torso, Task::Drift), None)
}

fn lap_errors(s: &Session) -> Vec<f64> {
    s.legs
        .iter()
        .filter(|l| l.label.starts_with("lap"))
        .filter_map(|l| l.direction_error)
        .collect()
}

#[test]
fn fsr_creep_grows_the_direction_error_and_offset_tracking_takes_it_out() {
    let plain = drift_session(600.0, false, true);
    assert!(plain.abandoned.is_none(), "{:?}", plain.abandoned);
    let laps = lap_errors(&plain);
    eprintln!("without tracking: {laps:?}");
    assert!(laps.len() >= 4, "{laps:?}");
    let (first, last) = (laps[0], laps[laps.len() - 1]);
    // Creep raises the resting readings above the offsets taken at the start (most of it in
    // the first minutes: creep grows with the logarithm of the time under load).
    assert!(last > first * 1.10, "without tracking: {laps:?}");
    let tracked = drift_session(600.0, true, true);
    let end = tracked.direction_error_end().expect("end");
    eprintln!("with tracking: {:?}", lap_errors(&tracked));
    assert!(end < last * 0.85, "tracking {end} vs {last}");
    assert!(
        tracked
            .events
            .iter()
            .any(|e| e.1.starts_with("FSR offsets followed drift")),
        "{:?}",
        tracked.events
    );
    // Without creep there is little to take out: the error stays where it started.
    let steady = lap_errors(&drift_session(600.0, false, false));
    let (a, b) = (steady[0], steady[steady.len() - 1]);
    assert!((b - a).abs() < 0.15 * a, "{steady:?}");
}
