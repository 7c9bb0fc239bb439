//! `torso map`: the unsmoothed mapping of SPEC §1 (steps 3 and 5–8) as a filter from JSON lines
//! on stdin to JSON lines on stdout, for checking the maths against other implementations.

use crate::inputs::DeviceArgs;
use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufWriter, Write};
use torso_core::{deg_from_rad, rad_from_deg};

/// Arguments of `torso map`.
#[derive(Args)]
pub struct MapArgs {
    #[command(flatten)]
    device: DeviceArgs,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Input {
    theta_b_deg: f64,
    lambda_us: Vec<f64>,
}

#[derive(Serialize)]
struct Output {
    delta: Option<f64>,
    p: f64,
    theta_fm_deg: f64,
    w_v: f64,
    w_w: f64,
    v: f64,
    w: f64,
    over_bend: bool,
    contact: bool,
}

/// serde_json's message without its " at line L column C" suffix (each input is one line, so
/// its line number means nothing; the caller gives the column), with Rust type names in words.
fn json_message(e: &serde_json::Error) -> String {
    let full = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    torso_runtime::plain_type_names(full.strip_suffix(&suffix).unwrap_or(&full))
}

/// Runs `torso map`.
pub fn run(args: MapArgs) -> Result<()> {
    let (_, mapping) = args.device.load()?;
    let n = mapping.device().fsr_count();
    let stdin = std::io::stdin().lock();
    let mut out = BufWriter::new(std::io::stdout().lock());
    for (i, line) in stdin.lines().enumerate() {
        let lineno = i + 1;
        let line = line.with_context(|| format!("stdin line {lineno}: cannot read"))?;
        if line.trim().is_empty() {
            continue;
        }
        let input: Input = serde_json::from_str(&line).map_err(|e| {
            anyhow!(
                "stdin line {lineno}{}: {} (expected {{\"theta_b_deg\": number, \"lambda_us\": [{n} numbers]}})",
                match e.column() {
                    0 => String::new(),
                    c => format!(", column {c}"),
                },
                json_message(&e)
            )
        })?;
        if input.lambda_us.len() != n {
            bail!(
                "stdin line {lineno}: `lambda_us` has {} values, expected {n} (one per FSR in fsr.locations)",
                input.lambda_us.len()
            );
        }
        if let Some(k) = input.lambda_us.iter().position(|l| *l < 0.0) {
            bail!(
                "stdin line {lineno}: lambda_us[{k}] (FSR {}) = {}: expected an offset-corrected conductance >= 0",
                k + 1,
                input.lambda_us[k]
            );
        }
        let o = mapping.map(rad_from_deg(input.theta_b_deg), &input.lambda_us);
        let rec = Output {
            delta: o.delta,
            p: o.p,
            theta_fm_deg: deg_from_rad(o.theta_fm),
            w_v: o.w_v,
            w_w: o.w_w,
            v: o.v,
            w: o.w,
            over_bend: o.over_bend,
            contact: o.contact,
        };
        serde_json::to_writer(&mut out, &rec).context("stdout: cannot write")?;
        out.write_all(b"\n").context("stdout: cannot write")?;
    }
    out.flush().context("stdout: cannot write")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    /// JSON numbers on stdin must read exactly like the same digits in `torso.toml` (which go
    /// through Rust's correctly rounded parser): a bending angle given exactly at a threshold
    /// must fall on the same side of it. serde_json is only exact with `float_roundtrip`.
    #[test]
    fn json_numbers_parse_exactly_like_rust() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut mismatches = Vec::new();
        for _ in 0..20_000 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            // 17 significant digits, like a threshold printed at full precision.
            let mantissa = seed % 100_000_000_000_000_000;
            let text = format!(
                "{}.{:016}",
                mantissa / 10_000_000_000_000_000,
                mantissa % 10_000_000_000_000_000
            );
            let json: f64 = serde_json::from_str(&text).expect("a JSON number");
            let rust: f64 = text.parse().expect("a number");
            if json.to_bits() != rust.to_bits() {
                mismatches.push(text);
            }
        }
        assert!(
            mismatches.is_empty(),
            "{} differ, e.g. {:?}",
            mismatches.len(),
            mismatches.first()
        );
    }
}
