//! Criterion benchmarks of the coupling simulation: the full 110 s paper run with the
//! accurate integrator (DOPRI5, rtol 1e-8, atol 1e-10, 1 kHz A_aa grid), the same with RK4 at
//! 1 kHz and explicit Euler at 9 ms, and a 100-point parallel stiffness sweep.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use torso_sim::run::Integrator;
use torso_sim::stiffness::Study;

fn full_runs(c: &mut Criterion) {
    let Ok(dopri) = Study::paper() else { return };
    let rk4 = Study {
        integrator: Integrator::Rk4 { dt: 0.001 },
        ..dopri.clone()
    };
    let euler = Study {
        integrator: Integrator::Euler { dt: 0.009 },
        ..dopri.clone()
    };
    let mut g = c.benchmark_group("paper_run_110s");
    g.sample_size(30);
    for (name, study) in [("dopri", &dopri), ("rk4_1khz", &rk4), ("euler_9ms", &euler)] {
        g.bench_function(name, |b| {
            b.iter(|| black_box(study.evaluate(black_box(2000.0)).ok()))
        });
    }
    g.finish();
}

fn sweep(c: &mut Criterion) {
    let Ok(study) = Study::paper() else { return };
    let ks: Vec<f64> = (0..100).map(|i| 1500.0 + 25.0 * i as f64).collect();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.bench_function("dopri_100_points", |b| {
        b.iter(|| black_box(study.sweep(black_box(&ks), &|| {}).ok()))
    });
    g.finish();
}

criterion_group!(benches, full_runs, sweep);
criterion_main!(benches);
