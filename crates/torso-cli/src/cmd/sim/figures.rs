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

use torso_plot::padded_range as padded;

fn series_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[(String, Vec<(f64, f64)>)],
    legend_at: SeriesLabelPosition,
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
    torso_plot::axes(&mut chart, x_desc, y_desc)?;
    for (i, (label, pts)) in series.iter().enumerate() {
        let c = style::series(i);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    if series.len() > 1 || series.iter().any(|s| !s.0.is_empty()) {
        torso_plot::legend(&mut chart, legend_at)?;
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
            SeriesLabelPosition::UpperRight,
        )?;
        series_panel(
            &right,
            "(b) ẋ – t",
            "time t (s)",
            "robot velocity ẋ (m/s)",
            &xdot,
            SeriesLabelPosition::LowerRight,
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
            SeriesLabelPosition::UpperRight,
        )?;
        series_panel(
            &right,
            &format!("(b) delay (m g / l = {:.0} N/m)", self.min_support),
            "spring stiffness k_s (N/m)",
            "delay to 63 % of the velocity step (s)",
            &[(String::new(), delay)],
            SeriesLabelPosition::UpperRight,
        )?;
        Ok(())
    }
}
