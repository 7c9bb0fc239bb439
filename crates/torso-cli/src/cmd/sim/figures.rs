//! Figures of `torso sim stiffness`: theta(t) and xdot(t) per stiffness (the paper's
//! stiffness figure) with a zoom on one force step, and A_aa and delay against k_s for a sweep.

use plotters::coord::Shift;
use plotters::prelude::*;
use torso_plot::padded_range as padded;
use torso_plot::{DrawResult, FAMILY, Figure, Flow, Swatch, style};
use torso_sim::stiffness::Trace;

/// One simulated stiffness for the time figure.
pub struct TimeRun {
    /// Spring stiffness, N/m.
    pub k_s: f64,
    /// `(t, theta_deg, xdot)` samples.
    pub trace: Trace,
    /// The run's `A_aa` (`None` if it stopped early).
    pub a_aa: Option<f64>,
}

/// theta(t) and xdot(t) for a few stiffnesses, and a zoom on one force step.
pub struct TimeFigure {
    /// The runs with the chosen integrator.
    pub runs: Vec<TimeRun>,
    /// The same stiffnesses with the accurate integrator, drawn dashed in the zoom; empty when
    /// `runs` are accurate already.
    pub reference: Vec<TimeRun>,
    /// Which integrator made `runs`.
    pub integrator: String,
    /// Unit of `A_aa` (`rad/s^2` or `deg/s^2`).
    pub units: &'static str,
    /// The zoom on one force step; `None` when the profile has no step.
    pub zoom: Option<Zoom>,
}

/// A time window around one force step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zoom {
    /// Start of the window, s.
    pub from_s: f64,
    /// End of the window, s.
    pub to_s: f64,
    /// When the force steps, s.
    pub step_s: f64,
}

/// Width of the overview's time bins in pixels: wide enough that a bin holds a whole period
/// of the ringing (about 0.5–0.7 s, 0.2 s per pixel at the paper's 110 s), so that the band is
/// its envelope and the line its mean.
const BIN_PX: f64 = 4.0;

/// One overview bin: `(t_mid, min, mean, max)`.
type Bin = (f64, f64, f64, f64);

/// Per time bin of width `width` from `t0`: the middle time, min, mean and max of `pts`.
fn envelope(pts: &[(f64, f64)], t0: f64, width: f64) -> Vec<Bin> {
    let mut out: Vec<Bin> = Vec::new();
    // (bin, min, sum, max, count)
    let mut current: Option<(i64, f64, f64, f64, u32)> = None;
    let close = |(b, lo, sum, hi, n): (i64, f64, f64, f64, u32)| {
        (t0 + (b as f64 + 0.5) * width, lo, sum / f64::from(n), hi)
    };
    for &(t, y) in pts {
        let bin = ((t - t0) / width).floor() as i64;
        current = match current {
            Some((b, lo, sum, hi, n)) if b == bin => {
                Some((b, lo.min(y), sum + y, hi.max(y), n + 1))
            }
            Some(c) => {
                out.push(close(c));
                Some((bin, y, y, y, 1))
            }
            None => Some((bin, y, y, y, 1)),
        };
    }
    if let Some(c) = current {
        out.push(close(c));
    }
    out
}

fn chart_on<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<torso_plot::F64Chart<'a, 'a, DB>, Box<dyn std::error::Error + Send + Sync>>
where
    DB::ErrorType: 'static,
{
    Ok(ChartBuilder::on(area)
        .caption(title, (FAMILY, style::TITLE))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?)
}

/// Splits off a legend strip of `h` pixels at the bottom of `area`.
fn with_legend_below<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    h: u32,
) -> (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>) {
    let (_, total) = area.dim_in_pixel();
    area.split_vertically(total.saturating_sub(h))
}

fn label(k: f64) -> String {
    format!("k_s = {k} N/m")
}

impl TimeFigure {
    /// An overview over the whole run of trace column `col` (1 = θ, 2 = ẋ): per few pixels
    /// the range of the values as a light band (the ringing after each step, too fast to draw
    /// as a line at this scale, is shown in the zoom) and their mean as a line. Returns the
    /// bin width in seconds.
    fn overview<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        title: &str,
        y_desc: &str,
        col: usize,
    ) -> Result<f64, Box<dyn std::error::Error + Send + Sync>>
    where
        DB::ErrorType: 'static,
    {
        let value = |p: &(f64, f64, f64)| if col == 1 { p.1 } else { p.2 };
        let x = padded(self.runs.iter().flat_map(|r| r.trace.iter().map(|p| p.0)));
        let y = padded(self.runs.iter().flat_map(|r| r.trace.iter().map(value)));
        let mut chart = chart_on(area, title, x, y)?;
        torso_plot::axes(&mut chart, "time t (s)", y_desc)?;
        if let (Some(z), 1) = (self.zoom, col) {
            chart.draw_series([Rectangle::new(
                [(z.from_s, y.0), (z.to_s, y.1)],
                BLACK.mix(0.07).filled(),
            )])?;
        }
        let (px, _) = chart.plotting_area().dim_in_pixel();
        let width = (x.1 - x.0) / f64::from(px.max(1)) * BIN_PX;
        for (i, run) in self.runs.iter().enumerate() {
            let c = style::series(i);
            let pts: Vec<(f64, f64)> = run.trace.iter().map(|p| (p.0, value(p))).collect();
            let env = envelope(&pts, x.0, width);
            let band: Vec<(f64, f64)> = env
                .iter()
                .map(|e| (e.0, e.3))
                .chain(env.iter().rev().map(|e| (e.0, e.1)))
                .collect();
            chart.draw_series([Polygon::new(band, c.mix(0.3).filled())])?;
            chart.draw_series(LineSeries::new(
                env.iter().map(|e| (e.0, e.2)),
                c.stroke_width(2),
            ))?;
        }
        Ok(width)
    }

    /// θ(t) over the zoom window: the ringing after one force step, with the accurate
    /// solution dashed when the runs used a fixed-step integrator.
    fn zoom_panel<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, z: Zoom) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (chart_area, legend_area) = area.split_horizontally(800);
        let inside = |r: &TimeRun| -> Vec<(f64, f64)> {
            r.trace
                .iter()
                .filter(|p| p.0 >= z.from_s && p.0 <= z.to_s)
                .map(|p| (p.0, p.1))
                .collect()
        };
        let y = padded(
            self.runs
                .iter()
                .chain(&self.reference)
                .flat_map(|r| inside(r).into_iter().map(|p| p.1)),
        );
        let title = format!("(c) θ(t) after the force step at t = {} s", z.step_s);
        let mut chart = chart_on(&chart_area, &title, (z.from_s, z.to_s), y)?;
        torso_plot::axes(&mut chart, "time t (s)", "torso angle θ (deg)")?;
        let units = self.units.replace("^2", "²");
        let value = |a: Option<f64>| a.map_or_else(|| "-".to_string(), |a| format!("{a:.4}"));
        let mut entries = vec![(
            Swatch::Shade(WHITE.mix(0.0)),
            format!("solid: {}", self.integrator),
        )];
        if !self.reference.is_empty() {
            entries.push((Swatch::Dashed(BLACK, 1), "dashed: DOPRI5 (accurate)".into()));
        }
        for (i, run) in self.runs.iter().enumerate() {
            let c = style::series(i);
            chart.draw_series(LineSeries::new(inside(run), c.stroke_width(2)))?;
            let mut text = format!("{}: A_aa {} {units}", label(run.k_s), value(run.a_aa));
            if let Some(r) = self.reference.iter().find(|r| r.k_s == run.k_s) {
                chart.draw_series(DashedLineSeries::new(
                    inside(r),
                    7,
                    5,
                    BLACK.stroke_width(1),
                ))?;
                text.push_str(&format!(" (accurate {})", value(r.a_aa)));
            }
            entries.push((Swatch::Line(c, 2), text));
        }
        let legend_area = legend_area.margin(70, 0, 0, 0);
        torso_plot::legend_strip(&legend_area, &entries, Flow::Column, 0)
    }
}

impl Figure for TimeFigure {
    fn size(&self) -> (u32, u32) {
        if self.zoom.is_some() {
            (1200, 900)
        } else {
            (1200, 500)
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (top, bottom) = root.split_vertically(500);
        let (charts, strip) = top.split_vertically(470);
        let (left, right) = charts.split_horizontally(600);
        let title = format!("(a) θ(t), {}", self.integrator);
        let bin = self.overview(&left, &title, "torso angle θ (deg)", 1)?;
        self.overview(&right, "(b) ẋ(t)", "robot velocity ẋ (m/s)", 2)?;
        let mut entries: Vec<(Swatch, String)> = self
            .runs
            .iter()
            .enumerate()
            .map(|(i, r)| (Swatch::Line(style::series(i), 2), label(r.k_s)))
            .collect();
        entries.push((
            Swatch::Shade(BLACK.mix(0.25)),
            format!("shade: range over {bin:.2} s (ringing); line: mean"),
        ));
        if self.zoom.is_some() {
            entries.push((Swatch::Shade(BLACK.mix(0.07)), "zoomed in (c)".into()));
        }
        torso_plot::legend_strip(&strip, &entries, Flow::Row, 90)?;
        if let Some(zoom) = self.zoom {
            self.zoom_panel(&bottom, zoom)?;
        }
        Ok(())
    }
}

/// Why a swept run has no (trustworthy) numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStatus {
    /// Stable at rest and ran to the end.
    Ok,
    /// The loop linearised at rest is unstable.
    Unstable,
    /// Stable at rest, but the upper body fell under a larger force.
    Fell,
    /// The fixed step is beyond the integrator's stability limit.
    Diverged,
}

/// One swept stiffness.
pub struct SweepPoint {
    /// Spring stiffness, N/m.
    pub k_s: f64,
    /// `A_aa`, if measured.
    pub a_aa: Option<f64>,
    /// Delay, s, if measured.
    pub delay_s: Option<f64>,
    /// How the run went.
    pub status: RunStatus,
}

/// A_aa and delay against k_s.
pub struct SweepFigure {
    /// The swept runs (any order).
    pub points: Vec<SweepPoint>,
    /// Units of A_aa.
    pub units: &'static str,
    /// `m g / l`, N/m.
    pub min_support: f64,
    /// Which integrator.
    pub integrator: String,
}

/// The colour of the band that marks a run status.
fn status_colour(s: RunStatus) -> RGBColor {
    match s {
        RunStatus::Ok => WHITE,
        RunStatus::Unstable => RGBColor(170, 170, 170),
        RunStatus::Fell => RGBColor(240, 170, 140),
        RunStatus::Diverged => RGBColor(200, 170, 220),
    }
}

fn status_label(s: RunStatus) -> &'static str {
    match s {
        RunStatus::Ok => "",
        RunStatus::Unstable => "unstable at rest",
        RunStatus::Fell => "upper body fell",
        RunStatus::Diverged => "integrator diverged (dt too large)",
    }
}

impl SweepFigure {
    /// The points sorted by stiffness.
    fn sorted(&self) -> Vec<&SweepPoint> {
        let mut v: Vec<&SweepPoint> = self.points.iter().collect();
        v.sort_by(|a, b| a.k_s.total_cmp(&b.k_s));
        v
    }

    /// `(from, to, status)` bands of neighbouring runs with the same status other than
    /// [`RunStatus::Ok`], each run covering half the way to its neighbours.
    pub fn bands(&self) -> Vec<(f64, f64, RunStatus)> {
        let pts = self.sorted();
        let n = pts.len();
        let edge = |i: usize| -> (f64, f64) {
            let left = if i > 0 {
                0.5 * (pts[i - 1].k_s + pts[i].k_s)
            } else if n > 1 {
                pts[0].k_s - 0.5 * (pts[1].k_s - pts[0].k_s)
            } else {
                pts[0].k_s
            };
            let right = if i + 1 < n {
                0.5 * (pts[i].k_s + pts[i + 1].k_s)
            } else if n > 1 {
                pts[i].k_s + 0.5 * (pts[i].k_s - pts[i - 1].k_s)
            } else {
                pts[i].k_s
            };
            (left, right)
        };
        let mut out: Vec<(f64, f64, RunStatus)> = Vec::new();
        for (i, p) in pts.iter().enumerate() {
            if p.status == RunStatus::Ok {
                continue;
            }
            let (l, r) = edge(i);
            match out.last_mut() {
                Some(last) if last.2 == p.status && (last.1 - l).abs() < 1e-9 => last.1 = r,
                _ => out.push((l, r, p.status)),
            }
        }
        out
    }

    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        title: &str,
        y_desc: &str,
        values: &[(f64, Option<f64>)],
        x: (f64, f64),
        colour: RGBColor,
    ) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (top, bottom) = with_legend_below(area, 54);
        let y = padded(values.iter().filter_map(|v| v.1));
        let mut chart = chart_on(&top, title, x, y)?;
        torso_plot::axes(&mut chart, "spring stiffness k_s (N/m)", y_desc)?;
        let mut entries: Vec<(Swatch, String)> = Vec::new();
        let bands = self.bands();
        for status in [RunStatus::Unstable, RunStatus::Fell, RunStatus::Diverged] {
            let mine: Vec<_> = bands.iter().filter(|b| b.2 == status).collect();
            if mine.is_empty() {
                continue;
            }
            let c = status_colour(status);
            chart.draw_series(
                mine.iter()
                    .map(|b| Rectangle::new([(b.0, y.0), (b.1, y.1)], c.mix(0.6).filled())),
            )?;
            entries.push((Swatch::Shade(c.mix(0.6)), status_label(status).into()));
        }
        // Lines only between neighbouring runs that both have a value.
        let mut segment: Vec<(f64, f64)> = Vec::new();
        let mut segments = Vec::new();
        for &(k, v) in values {
            match v {
                Some(v) => segment.push((k, v)),
                None if !segment.is_empty() => segments.push(std::mem::take(&mut segment)),
                None => {}
            }
        }
        if !segment.is_empty() {
            segments.push(segment);
        }
        for s in &segments {
            chart.draw_series(LineSeries::new(s.iter().copied(), colour.stroke_width(2)))?;
            if s.len() == 1 {
                chart.draw_series(s.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
            }
        }
        let m = self.min_support;
        if m >= x.0 && m <= x.1 {
            chart.draw_series(DashedLineSeries::new(
                [(m, y.0), (m, y.1)],
                6,
                4,
                BLACK.stroke_width(2),
            ))?;
            entries.push((
                Swatch::Dashed(BLACK, 2),
                format!("m g / l = {m:.0} N/m (minimum)"),
            ));
        }
        let (row1, row2) = bottom.split_vertically(26);
        let split = entries.len().min(2);
        torso_plot::legend_strip(&row1, &entries[..split], Flow::Row, 20)?;
        torso_plot::legend_strip(&row2, &entries[split..], Flow::Row, 20)
    }
}

impl Figure for SweepFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 540)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (left, right) = root.split_horizontally(600);
        let pts = self.sorted();
        // Both panels over the whole swept range, whatever could be measured.
        let x = padded(pts.iter().map(|p| p.k_s));
        let aa: Vec<(f64, Option<f64>)> = pts.iter().map(|p| (p.k_s, p.a_aa)).collect();
        let delay: Vec<(f64, Option<f64>)> = pts.iter().map(|p| (p.k_s, p.delay_s)).collect();
        let units = self.units.replace("^2", "²");
        self.panel(
            &left,
            &format!("(a) A_aa, {}", self.integrator),
            &format!("A_aa ({units})"),
            &aa,
            x,
            style::series(0),
        )?;
        self.panel(
            &right,
            "(b) delay",
            "delay to 63 % of the velocity step (s)",
            &delay,
            x,
            style::series(0),
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(k_s: f64, status: RunStatus) -> SweepPoint {
        SweepPoint {
            k_s,
            a_aa: None,
            delay_s: None,
            status,
        }
    }

    #[test]
    fn bands_join_neighbours_with_the_same_status() {
        use RunStatus::*;
        let fig = SweepFigure {
            points: [
                (1300.0, Fell),
                (1000.0, Unstable),
                (1100.0, Unstable),
                (1200.0, Unstable),
                (1400.0, Ok),
                (1500.0, Diverged),
            ]
            .into_iter()
            .map(|(k, s)| point(k, s))
            .collect(),
            units: "rad/s^2",
            min_support: 1308.0,
            integrator: "x".into(),
        };
        assert_eq!(
            fig.bands(),
            vec![
                (950.0, 1250.0, Unstable),
                (1250.0, 1350.0, Fell),
                (1450.0, 1550.0, Diverged)
            ]
        );
    }

    #[test]
    fn envelope_keeps_each_bins_range_and_mean() {
        let pts = [(0.0, 1.0), (0.4, 3.0), (0.9, 2.0), (1.2, 5.0), (2.5, 0.0)];
        assert_eq!(
            envelope(&pts, 0.0, 1.0),
            vec![
                (0.5, 1.0, 2.0, 3.0),
                (1.5, 5.0, 5.0, 5.0),
                (2.5, 0.0, 0.0, 0.0)
            ]
        );
    }
}
