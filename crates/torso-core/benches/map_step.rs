//! Criterion benchmark of one unsmoothed mapping step (SPEC §1 steps 3, 5–8) on varied inputs.
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use torso_core::config::DeviceConfig;
use torso_core::mapping::Mapping;
use torso_core::profile::ProfileFile;

fn bench(c: &mut Criterion) {
    let device = DeviceConfig::default()
        .validate()
        .expect("default config is valid");
    let profile = ProfileFile::neutral(5)
        .validate(&device)
        .expect("neutral profile is valid");
    let mapping = Mapping::new(device, profile);
    // A fixed pseudo-random set of inputs covering every region of P and every posture.
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let inputs: Vec<(f64, [f64; 5])> = (0..4096)
        .map(|_| {
            let theta = (next() * 70.0 - 25.0).to_radians();
            let l = [
                next() * 40.0,
                next() * 40.0,
                next() * 40.0,
                next() * 40.0,
                next() * 40.0,
            ];
            (theta, l)
        })
        .collect();
    let mut i = 0usize;
    c.bench_function("map_step", |b| {
        b.iter(|| {
            let (theta, l) = &inputs[i & 4095];
            i = i.wrapping_add(1);
            black_box(mapping.map(black_box(*theta), black_box(l)))
        })
    });
}

/// One full `Controller::step` (timing, sensor checks, mapping, smoothing, supervisor) while
/// driving.
fn bench_controller(c: &mut Criterion) {
    use torso_core::bend::Quat;
    use torso_core::controller::{Controller, Inputs};
    let device = DeviceConfig::default()
        .validate()
        .expect("default config is valid");
    let mut ctl = Controller::new(device.clone(), Some(&ProfileFile::neutral(5)))
        .expect("neutral profile is valid");
    let volts = [0.0, 10.0, 50.0, 10.0, 0.0].map(|g| device.divider.volts_from_conductance_us(g));
    let mut t = 0.0;
    let mut step = |theta: f64| {
        t += 0.01;
        let inputs = Inputs {
            fsr_volts: Some(&volts[..]),
            bar: Some(Quat::from_axis_angle([0.0, 1.0, 0.0], theta)),
            base: Some(Quat::IDENTITY),
            ..Inputs::default()
        };
        ctl.step(&inputs, t)
    };
    for _ in 0..150 {
        step(0.0);
    }
    let mut k = 0u32;
    c.bench_function("controller_step", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            black_box(step(black_box(0.3 + 0.05 * f64::from(k % 8) / 8.0)))
        })
    });
}

criterion_group!(benches, bench, bench_controller);
criterion_main!(benches);
