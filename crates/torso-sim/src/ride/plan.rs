//! The tasks as sequences of legs: what the rider sets out to do, in order (calibrate, arm,
//! follow a path, stand still at a table, spin, be put back at the start).

use super::course::{Course, Path, Segment};
use super::params::World;
use super::record::{SessionSpec, Task};
use super::rider::Guide;
use super::vehicle::Vehicle;
use std::f64::consts::PI;
use torso_core::config::Device;

/// One thing the rider sets out to do.
pub(crate) enum Leg {
    /// Neutral, then direction calibration by the button and the cue (torso).
    Calibrate,
    /// Stay in the dead zone until the device is armed.
    Arm,
    /// Follow a path: over a finish line (path task) or to a stop (`stop_at`), carrying a mass.
    Follow {
        guide: Box<Guide>,
        finish: Option<f64>,
        stop_at: Option<f64>,
        carrying: f64,
    },
    /// Mean to stand still for a while, reaching to a table when `reach`; `carrying` is when
    /// the object is taken (`+0.5`: from mid-way) or put down (`-0.5`: until mid-way) and its mass.
    Still {
        duration: f64,
        reach: bool,
        carrying: (f64, f64),
    },
    /// Turn on the spot to a heading.
    Spin { heading: f64 },
    /// The experimenter puts the device, at rest, at a pose.
    Place { pose: (f64, f64, f64) },
}

/// A task's legs, each with its label, and the reference path (path task).
pub(crate) struct Plan {
    /// The legs in order.
    pub(crate) legs: Vec<(String, Leg)>,
    /// The reference path of the laps, empty for the other tasks.
    pub(crate) reference: Vec<(f64, f64)>,
}

fn straight(from: (f64, f64, f64), length: f64, spacing: f64) -> Path {
    Path::from_segments(
        from,
        &[Segment::Straight {
            length,
            tiles: None,
        }],
        spacing,
    )
}

pub(crate) fn plan(world: &World, device: &Device, spec: &SessionSpec, calibrate: bool) -> Plan {
    let mut legs: Vec<(String, Leg)> = Vec::new();
    if calibrate {
        legs.push(("calibrate".into(), Leg::Calibrate));
    }
    legs.push(("arm".into(), Leg::Arm));
    let tr = &spec.traits;
    let k = &world.tasks;
    let spacing = world.course.point_spacing_m;
    let fast = device.v_max * (world.rider.fast_fraction * tr.speed).min(1.0);
    let guide = |path: Path, cruise: f64, stop_at: Option<f64>| {
        Box::new(Guide::new(
            path,
            world,
            device,
            tr,
            spec.interface,
            cruise,
            stop_at,
        ))
    };
    let mut reference = Vec::new();
    match spec.task {
        Task::Path => {
            let course = Course::new(&world.course, k.runout_m);
            reference = course.reference();
            let slow = world.rider.slow_speed_mps * tr.speed;
            for (i, (label, cruise)) in [("slow", slow), ("fast", fast)].into_iter().enumerate() {
                if i > 0 {
                    legs.push((
                        "pause".into(),
                        Leg::Still {
                            duration: k.pause_s,
                            reach: false,
                            carrying: (0.0, 0.0),
                        },
                    ));
                    back_to_start(&mut legs);
                }
                legs.push((
                    label.into(),
                    Leg::Follow {
                        guide: guide(course.path.clone(), cruise, None),
                        finish: Some(course.finish),
                        stop_at: None,
                        carrying: 0.0,
                    },
                ));
            }
        }
        Task::Stop => {
            let line = k.stop_line_m;
            for trial in 1..=k.stop_trials {
                if trial > 1 {
                    back_to_start(&mut legs);
                }
                legs.push((
                    format!("stop{trial}"),
                    Leg::Follow {
                        guide: guide(
                            straight(
                                (0.0, k.stop_offset_m, 0.0),
                                line + k.runout_m + 2.0,
                                spacing,
                            ),
                            fast,
                            Some(line),
                        ),
                        finish: None,
                        stop_at: Some(line),
                        carrying: 0.0,
                    },
                ));
            }
        }
        Task::Drift => {
            // One lap a cycle, stopping at the finish line, then a rest; the device is put
            // back at the start. As many cycles as fill the duration at the slow speed.
            let one_lap = crate::ride::params::CourseParams {
                laps: 1,
                ..world.course.clone()
            };
            let course = Course::new(&one_lap, k.runout_m);
            let slow = world.rider.slow_speed_mps * tr.speed;
            let cycle = course.finish / slow + k.drift_rest_s + k.settle_s + 3.0;
            let cycles = (k.drift_duration_s / cycle).ceil().max(1.0) as u32;
            for lap in 1..=cycles {
                if lap > 1 {
                    back_to_start(&mut legs);
                }
                legs.push((
                    format!("lap{lap}"),
                    Leg::Follow {
                        guide: guide(course.path.clone(), slow, Some(course.finish)),
                        finish: None,
                        stop_at: Some(course.finish),
                        carrying: 0.0,
                    },
                ));
                legs.push((
                    format!("rest{lap}"),
                    Leg::Still {
                        duration: k.drift_rest_s.max(0.1),
                        reach: false,
                        carrying: (0.0, 0.0),
                    },
                ));
            }
        }
        Task::Transfer => {
            let d = k.table_distance_m;
            let cruise = world.rider.slow_speed_mps.max(0.6) * tr.speed;
            for obj in 1..=k.objects {
                let mass = if obj == 1 { k.box_kg } else { 1.0 };
                legs.push((
                    format!("pick{obj}"),
                    Leg::Still {
                        duration: k.handling_s,
                        reach: true,
                        carrying: (0.5, mass),
                    },
                ));
                legs.push((
                    format!("carry{obj}"),
                    Leg::Follow {
                        guide: guide(
                            straight((0.0, 0.0, 0.0), d + k.runout_m, spacing),
                            cruise,
                            Some(d),
                        ),
                        finish: None,
                        stop_at: Some(d),
                        carrying: mass,
                    },
                ));
                legs.push((
                    format!("put{obj}"),
                    Leg::Still {
                        duration: k.handling_s,
                        reach: true,
                        carrying: (-0.5, mass),
                    },
                ));
                legs.push((format!("turn{obj}a"), Leg::Spin { heading: PI }));
                legs.push((
                    format!("return{obj}"),
                    Leg::Follow {
                        guide: guide(
                            straight((d, 0.0, PI), d + k.runout_m, spacing),
                            cruise,
                            Some(d),
                        ),
                        finish: None,
                        stop_at: Some(d),
                        carrying: 0.0,
                    },
                ));
                legs.push((format!("turn{obj}b"), Leg::Spin { heading: 0.0 }));
            }
        }
    }
    Plan { legs, reference }
}

/// The experimenter puts the device back at the start; the rider arms again.
fn back_to_start(legs: &mut Vec<(String, Leg)>) {
    legs.push((
        "place".into(),
        Leg::Place {
            pose: (0.0, 0.0, 0.0),
        },
    ));
    legs.push(("arm".into(), Leg::Arm));
}

/// The heights under the front and rear axles when the leg follows a path with tiles.
pub(crate) fn tile_heights(world: &World, leg: &Leg, vehicle: &Vehicle) -> (f64, f64) {
    let Leg::Follow { guide, .. } = leg else {
        return (0.0, 0.0);
    };
    let c = &world.course;
    let z = |s: f64| {
        let p = guide.path.at(s);
        let on = p.tiles && (s / c.tile_length_m).floor() as i64 % 2 == 0;
        if on { c.tile_height_m } else { 0.0 }
    };
    let hw = vehicle.half_wheelbase();
    (z(guide.s + hw), z(guide.s - hw))
}

/// Whether the device is on tiles in this leg.
pub(crate) fn on_tiles(leg: &Leg) -> bool {
    match leg {
        Leg::Follow { guide, .. } => guide.path.at(guide.s).tiles,
        _ => false,
    }
}
