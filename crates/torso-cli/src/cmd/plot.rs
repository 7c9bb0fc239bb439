//! `torso plot`: figures for papers. `velocity-space` draws the reachable `(w, v)` sets of the
//! joystick and of the torso mapping side by side (the paper's velocity-space figure, panels a
//! and c), computed by running the real mappings over densely sampled inputs.

use crate::inputs::DeviceArgs;
use anyhow::Result;
use clap::{Args, Subcommand};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeSet;
use std::path::PathBuf;
use torso_core::joystick::Joystick;
use torso_core::mapping::Mapping;
use torso_plot::{DrawResult, FAMILY, Figure, style};

/// `torso plot` subcommands.
#[derive(Subcommand)]
pub enum PlotCmd {
    /// Reachable velocity sets of the joystick and the torso mapping (SVG or PNG).
    VelocitySpace(VelocitySpaceArgs),
}

/// Arguments of `torso plot velocity-space`.
#[derive(Args)]
pub struct VelocitySpaceArgs {
    #[command(flatten)]
    device: DeviceArgs,
    /// Output file, .svg or .png.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

/// Runs a `torso plot` subcommand.
pub fn run(cmd: PlotCmd) -> Result<()> {
    match cmd {
        PlotCmd::VelocitySpace(a) => {
            let (_, mapping) = a.device.load()?;
            let fig = VelocitySpace::compute(&mapping);
            torso_plot::save(&fig, &a.out)?;
            eprintln!("wrote {}", a.out.display());
            Ok(())
        }
    }
}

/// Grid resolution of the reachable-set raster, in normalised units.
const CELL: f64 = 0.02;

/// Normalised reachable sets, as raster cells `(w/w_max, v/v_max)` plus outlines.
pub struct VelocitySpace {
    joystick: Vec<(f64, f64)>,
    joystick_outline: Vec<(f64, f64)>,
    torso_forward: Vec<(f64, f64)>,
    torso_backward: Vec<(f64, f64)>,
    torso_outline: Vec<(f64, f64)>,
    gate: String,
}

fn cells(points: impl Iterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    let set: BTreeSet<(i64, i64)> = points
        .map(|(x, y)| ((x / CELL).round() as i64, (y / CELL).round() as i64))
        .collect();
    set.into_iter()
        .map(|(i, j)| (i as f64 * CELL, j as f64 * CELL))
        .collect()
}

/// Conductances whose weighted centre of pressure is exactly `delta` (two neighbouring
/// sensors share the pressure), scaled well above the contact threshold.
fn lambda_for(mapping: &Mapping, delta: f64) -> Vec<f64> {
    let s = &mapping.device().locations;
    let alpha = &mapping.profile().alpha;
    let n = s.len();
    let mut l = vec![0.0; n];
    let k = (0..n - 1).find(|&k| delta <= s[k + 1]).unwrap_or(n - 2);
    let (a, b) = (s[k], s[k + 1]);
    let d = delta.clamp(a, b);
    let scale = 100.0 * mapping.device().contact_threshold_us;
    l[k] = scale * (b - d) / (b - a) / alpha[k];
    l[k + 1] = scale * (d - a) / (b - a) / alpha[k + 1];
    l
}

impl VelocitySpace {
    /// Samples both mappings.
    pub fn compute(mapping: &Mapping) -> Self {
        let dev = mapping.device();
        let js: Joystick = dev.joystick;
        let norm = |(v, w): (f64, f64)| (w / dev.w_max, v / dev.v_max);
        let steps = 100;
        let stick = |i: i32| i as f64 / steps as f64;
        let joystick = cells(
            (-steps..=steps)
                .flat_map(|i| (-steps..=steps).map(move |j| (stick(i), stick(j))))
                .map(|(x, y)| norm(js.command(x, y))),
        );
        let joystick_outline: Vec<(f64, f64)> = (0..=360)
            .map(|k| {
                let a = (k as f64).to_radians();
                // Push the stick to the gate edge in every direction.
                let (x, y) = (a.cos(), a.sin());
                let m = x.abs().max(y.abs());
                let (x, y) = match js.gate {
                    torso_core::joystick::Gate::Circle => (x, y),
                    torso_core::joystick::Gate::Square => (x / m, y / m),
                };
                norm(js.command(x, y))
            })
            .collect();

        let t = &dev.thresholds;
        let (s_min, s_max) = (dev.locations[0], dev.locations[dev.fsr_count() - 1]);
        let deltas: Vec<f64> = (0..=600)
            .map(|k| s_min + (s_max - s_min) * k as f64 / 600.0)
            .collect();
        let thetas: Vec<f64> = (0..=800)
            .map(|k| t.bst + (t.fst - t.bst) * k as f64 / 800.0)
            .collect();
        let lambdas: Vec<Vec<f64>> = deltas.iter().map(|&d| lambda_for(mapping, d)).collect();
        let mut fwd = Vec::new();
        let mut back = Vec::new();
        for &th in &thetas {
            for l in &lambdas {
                let o = mapping.map(th, l);
                if th >= 0.0 {
                    fwd.push(norm((o.v, o.w)));
                } else {
                    back.push(norm((o.v, o.w)));
                }
            }
        }
        // Outer edge: full magnitude (just below the safety threshold) across all postures.
        let edge = t.fst - 1e-6;
        let mut torso_outline = vec![(0.0, 0.0)];
        torso_outline.extend(lambdas.iter().map(|l| {
            let o = mapping.map(edge, l);
            norm((o.v, o.w))
        }));
        torso_outline.push((0.0, 0.0));
        VelocitySpace {
            joystick,
            joystick_outline,
            torso_forward: cells(fwd.into_iter()),
            torso_backward: cells(back.into_iter()),
            torso_outline,
            gate: format!("{:?}", js.gate).to_lowercase(),
        }
    }
}

/// One filled layer of a panel: its raster cells, colour and legend label.
type Layer<'a> = (&'a [(f64, f64)], RGBColor, &'a str);

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    layers: &[Layer<'_>],
    outline: &[(f64, f64)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, style::TITLE))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(-1.15..1.15, -1.15..1.15)?;
    torso_plot::axes(
        &mut chart,
        "ω / ω_max (angular, + = left)",
        "v / v_max (linear)",
    )?;
    let h = CELL / 2.0;
    for (pts, colour, label) in layers {
        let c = *colour;
        chart
            .draw_series(pts.iter().map(|&(x, y)| {
                Rectangle::new([(x - h, y - h), (x + h, y + h)], c.mix(0.45).filled())
            }))?
            .label(*label)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 12, y + 6)], c.mix(0.6).filled())
            });
    }
    chart
        .draw_series(LineSeries::new(
            outline.iter().copied(),
            BLACK.stroke_width(2),
        ))?
        .label("boundary")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 12, y)], BLACK.stroke_width(2)));
    torso_plot::legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    Ok(())
}

impl Figure for VelocitySpace {
    fn size(&self) -> (u32, u32) {
        (1200, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (left, right) = root.split_horizontally(600);
        let js_title = format!("(a) Joystick ({} gate)", self.gate);
        panel(
            &left,
            &js_title,
            &[(&self.joystick, style::series(0), "reachable")],
            &self.joystick_outline,
        )?;
        panel(
            &right,
            "(c) Torso control",
            &[
                (&self.torso_forward, style::series(2), "forward (θ_b ≥ 0)"),
                (&self.torso_backward, style::series(1), "backward (θ_b < 0)"),
            ],
            &self.torso_outline,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use torso_core::config::DeviceConfig;
    use torso_core::profile::ProfileFile;

    fn mapping() -> Mapping {
        let d = DeviceConfig::default().validate().unwrap();
        let p = ProfileFile::neutral(5).validate(&d).unwrap();
        Mapping::new(d, p)
    }

    #[test]
    fn lambda_for_produces_the_requested_cop() {
        let m = mapping();
        for d in [-1.0, -0.73, -0.5, 0.0, 0.31, 1.0] {
            let o = m.map(0.5, &lambda_for(&m, d));
            assert!((o.delta.unwrap() - d).abs() < 1e-12, "{d}: {:?}", o.delta);
        }
    }

    #[test]
    fn torso_forward_set_is_the_diamond_and_backward_a_segment() {
        let vs = VelocitySpace::compute(&mapping());
        // Forward: |w| + v <= 1 (W_v + |W_w| = 1, P <= 1), with the corners reached.
        for &(w, v) in &vs.torso_forward {
            assert!(v >= -1e-9 && v + w.abs() <= 1.0 + CELL, "({w}, {v})");
        }
        for corner in [(0.0, 1.0), (1.0, 0.0), (-1.0, 0.0)] {
            assert!(
                vs.torso_forward
                    .iter()
                    .any(|&p| (p.0 - corner.0).abs() < 1e-9 && (p.1 - corner.1).abs() < 1e-9)
            );
        }
        // Backward: w = 0 and v down to the backward weight.
        assert!(vs.torso_backward.iter().all(|&(w, _)| w == 0.0));
        let vmin = vs.torso_backward.iter().map(|p| p.1).fold(0.0, f64::min);
        assert!((vmin + 0.8).abs() < CELL, "{vmin}");
    }

    #[test]
    fn joystick_set_fills_the_circle() {
        let vs = VelocitySpace::compute(&mapping());
        for &(w, v) in &vs.joystick {
            assert!(w.hypot(v) <= 1.0 + CELL);
        }
        // Backward and diagonal reachable with a joystick, unlike the torso.
        assert!(vs.joystick.iter().any(|&(w, v)| v < -0.9 && w.abs() < 0.05));
    }
}
