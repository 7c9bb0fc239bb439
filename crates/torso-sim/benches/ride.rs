//! Criterion benchmarks of the ride simulation: one whole session (calibration included for
//! torso) of the stop task and of the path task, per interface, on one core. Simulated time
//! divided by the measured time is the speed-up over real time.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use torso_core::config::DeviceConfig;
use torso_sim::ride::{Interface, SessionSpec, Task, Traits, World, run};

fn sessions(c: &mut Criterion) {
    let world = World::default();
    let Ok(device) = DeviceConfig::default().validate() else {
        return;
    };
    let mut g = c.benchmark_group("ride_session");
    g.sample_size(10);
    for task in [Task::Stop, Task::Path] {
        for interface in [Interface::Torso, Interface::Joystick] {
            let spec = SessionSpec {
                traits: Traits::draw(&world, 1, 0),
                interface,
                task,
                seed: 1,
            };
            let simulated = run(&world, &device, &spec, None)
                .rows
                .last()
                .map_or(0.0, |r| r.t);
            g.bench_function(
                format!(
                    "{}_{}_{simulated:.0}s_simulated",
                    task.name(),
                    interface.name()
                ),
                |b| b.iter(|| black_box(run(&world, &device, black_box(&spec), None))),
            );
        }
    }
    g.finish();
}

criterion_group!(benches, sessions);
criterion_main!(benches);
