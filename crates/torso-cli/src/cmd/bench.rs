//! `torso bench`: times the unsmoothed mapping step over a million varied inputs on this
//! machine and prints the median time per step, so users can see their headroom.

use crate::inputs::{DeviceArgs, Format};
use anyhow::Result;
use clap::Args;
use std::hint::black_box;
use std::time::Instant;
use torso_core::rad_from_deg;

/// Arguments of `torso bench`.
#[derive(Args)]
pub struct BenchArgs {
    #[command(flatten)]
    device: DeviceArgs,
    /// Number of mapping steps (at least 1,000,000).
    #[arg(long, default_value_t = 1_000_000, value_parser = clap::value_parser!(u64).range(1_000_000..))]
    steps: u64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Steps per timed batch; the median over batches is reported.
const BATCH: usize = 1000;

/// Runs `torso bench`.
pub fn run(args: BenchArgs) -> Result<()> {
    let (_, mapping) = args.device.load()?;
    let n = mapping.device().fsr_count();
    let steps = args.steps as usize;
    // Varied inputs: bending from past the backward to past the forward safety threshold,
    // pressures anywhere from none to firm, from a fixed xorshift sequence.
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let thetas: Vec<f64> = (0..steps)
        .map(|_| rad_from_deg(next() * 70.0 - 25.0))
        .collect();
    let lambdas: Vec<f64> = (0..steps * n).map(|_| next() * 40.0).collect();

    let mut per_step = Vec::with_capacity(steps / BATCH + 1);
    let mut sink = 0.0;
    for (b, chunk) in thetas.chunks(BATCH).enumerate() {
        let start = Instant::now();
        for (k, &th) in chunk.iter().enumerate() {
            let i = b * BATCH + k;
            let o = mapping.map(black_box(th), black_box(&lambdas[i * n..(i + 1) * n]));
            sink += o.v + o.w;
        }
        per_step.push(start.elapsed().as_nanos() as f64 / chunk.len() as f64);
    }
    black_box(sink);
    per_step.sort_by(f64::total_cmp);
    let median = per_step[per_step.len() / 2];
    match args.format {
        Format::Json => println!(
            "{}",
            serde_json::json!({ "map_step_ns": median, "steps": steps })
        ),
        Format::Table => {
            println!("mapping step: {median:.1} ns median over {steps} varied inputs");
            println!(
                "  at {} Hz the step uses {:.5} % of one core",
                mapping.device().rate_hz,
                median * mapping.device().rate_hz * 1e-7
            );
        }
    }
    Ok(())
}
