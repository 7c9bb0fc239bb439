//! Figures of `torso sim stiffness`: theta(t) and xdot(t) per stiffness (the paper's
//! stiffness figure), and A_aa and delay against k_s for a sweep.

use plotters::coord::Shift;
use plotters::prelude::*;
use torso_plot::{DrawResult, FAMILY, Figure, style};
use torso_sim::stiffness::Trace;

/// theta(t) and xdot(t) for a few stiffnesses.
pub struct TimeFigure {
    /// `(k_s, trace)` per stiffness.
    pub traces: Vec<(f64, Trace)>,
    /// Which integrator made them.
    pub integrator: String,
}

/// `[lo, hi]` of `values` with 5 % padding (and a unit range when flat or empty).
fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
    (lo - pad, hi + pad)
}

/// Tick labels: up to four decimals, trailing zeros trimmed, no "-0".
pub fn tick(x: &f64) -> String {
    let x = if x.abs() < 1e-9 { 0.0 } else { *x };
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

fn series_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (x0, x1) = padded(series.iter().flat_map(|s| s.1.iter().map(|p| p.0)));
    let (y0, y1) = padded(series.iter().flat_map(|s| s.1.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, style::TITLE))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FAMILY, style::LABEL))
        .label_style((FAMILY, style::TICK))
        .light_line_style(WHITE)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw()?;
    for (i, (label, pts)) in series.iter().enumerate() {
        let c = style::series(i);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    if series.len() > 1 || series.iter().any(|s| !s.0.is_empty()) {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FAMILY, style::TICK))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
    }
    Ok(())
}

impl Figure for TimeFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 500)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (left, right) = root.split_horizontally(600);
        let label = |k: f64| format!("k_s = {k} N/m");
        let theta: Vec<(String, Vec<(f64, f64)>)> = self
            .traces
            .iter()
            .map(|(k, t)| (label(*k), t.iter().map(|p| (p.0, p.1)).collect()))
            .collect();
        let xdot: Vec<(String, Vec<(f64, f64)>)> = self
            .traces
            .iter()
            .map(|(k, t)| (label(*k), t.iter().map(|p| (p.0, p.2)).collect()))
            .collect();
        series_panel(
            &left,
            &format!("(a) θ – t ({})", self.integrator),
            "time t (s)",
            "torso angle θ (deg)",
            &theta,
        )?;
        series_panel(
            &right,
            "(b) ẋ – t",
            "time t (s)",
            "robot velocity ẋ (m/s)",
            &xdot,
        )?;
        Ok(())
    }
}

/// A_aa and delay against k_s.
pub struct SweepFigure {
    /// `(k_s, A_aa, delay)`.
    pub points: Vec<(f64, Option<f64>, Option<f64>)>,
    /// Units of A_aa.
    pub units: &'static str,
    /// `m g / l`, N/m.
    pub min_support: f64,
    /// Which integrator.
    pub integrator: String,
}

impl Figure for SweepFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 500)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (left, right) = root.split_horizontally(600);
        let aa: Vec<(f64, f64)> = self
            .points
            .iter()
            .filter_map(|&(k, a, _)| a.map(|a| (k, a)))
            .collect();
        let delay: Vec<(f64, f64)> = self
            .points
            .iter()
            .filter_map(|&(k, _, d)| d.map(|d| (k, d)))
            .collect();
        let units = self.units.replace("^2", "²");
        series_panel(
            &left,
            &format!("(a) A_aa ({})", self.integrator),
            "spring stiffness k_s (N/m)",
            &format!("A_aa ({units})"),
            &[(String::new(), aa)],
        )?;
        series_panel(
            &right,
            &format!("(b) delay (m g / l = {:.0} N/m)", self.min_support),
            "spring stiffness k_s (N/m)",
            "delay to 63 % of the velocity step (s)",
            &[(String::new(), delay)],
        )?;
        Ok(())
    }
}
