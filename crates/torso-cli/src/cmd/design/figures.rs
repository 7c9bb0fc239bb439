//! Figures of `torso design`: the kinematics curves and the force–angle figure of the
//! support check (measurement, linear regression, body-weight equivalent, as in the paper).

use plotters::coord::Shift;
use plotters::prelude::*;
use torso_plot::padded_range as range;
use torso_plot::{DrawResult, FAMILY, Figure, Flow, Swatch, style};
use torso_sim::kinematics::KinematicsTable;
use torso_sim::support::{Measurement, Phase, SupportReport};

/// theta and r3 against theta_b.
pub struct KinematicsFigure<'a> {
    /// The table to draw.
    pub table: &'a KinematicsTable,
}

impl Figure for KinematicsFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 500)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (left, right) = root.split_horizontally(600);
        let rows = &self.table.rows;
        let (x0, x1) = range(rows.iter().map(|r| r.theta_b_deg));
        let (y0, y1) = range(rows.iter().map(|r| r.theta_deg));
        let mut c = ChartBuilder::on(&left)
            .caption("(a) torso angle θ", (FAMILY, style::TITLE))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        torso_plot::axes(&mut c, "bending angle θ_b (deg)", "θ (deg)")?;
        let c0 = style::series(0);
        let c1 = style::series(1);
        c.draw_series(LineSeries::new(
            rows.iter().map(|r| (r.theta_b_deg, r.theta_deg)),
            c0.stroke_width(2),
        ))?
        .label("θ(θ_b)")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], c0.stroke_width(2)));
        let k = self.table.slope;
        c.draw_series(LineSeries::new(
            rows.iter().map(|r| (r.theta_b_deg, k * r.theta_b_deg)),
            c1.stroke_width(1),
        ))?
        .label(format!("linear, slope {k:.3}"))
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], c1.stroke_width(1)));
        torso_plot::legend(&mut c, SeriesLabelPosition::UpperLeft)?;

        // r3 in metres, the table's unit.
        let (y0, y1) = range(rows.iter().map(|r| r.r3_m));
        let mut c = ChartBuilder::on(&right)
            .caption("(b) hip-to-contact distance r3", (FAMILY, style::TITLE))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        torso_plot::axes(&mut c, "bending angle θ_b (deg)", "r3 (m)")?;
        c.draw_series(LineSeries::new(
            rows.iter().map(|r| (r.theta_b_deg, r.r3_m)),
            c0.stroke_width(2),
        ))?;
        Ok(())
    }
}

/// Measured force, regression and body-weight equivalent against angle.
pub struct SupportFigure<'a> {
    /// The readings.
    pub measurements: &'a [Measurement],
    /// The analysis.
    pub report: &'a SupportReport,
}

impl Figure for SupportFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 640)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let ms = self.measurements;
        let r = self.report;
        // The data's own angle range: the regression is drawn over it and nowhere else.
        let lo = ms.iter().map(|m| m.angle_deg).fold(f64::INFINITY, f64::min);
        let hi = ms
            .iter()
            .map(|m| m.angle_deg)
            .fold(f64::NEG_INFINITY, f64::max);
        let (x0, x1) = range(ms.iter().map(|m| m.angle_deg));
        let mut required: Vec<(f64, f64)> = r
            .shares
            .iter()
            .map(|s| (s.angle_deg, s.required_force_n))
            .collect();
        // No support is needed upright (the rows skip |angle| < 1 degree).
        if lo <= 0.0 && hi >= 0.0 {
            required.push((0.0, 0.0));
            required.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let (y0, y1) = range(
            ms.iter()
                .map(|m| m.force_n)
                .chain(required.iter().map(|p| p.1))
                .chain([r.regression.at(lo), r.regression.at(hi)]),
        );
        let (_, h) = root.dim_in_pixel();
        let (top, bottom) = root.split_vertically(h.saturating_sub(60));
        let mut c = ChartBuilder::on(&top)
            .caption(
                "Compliant segment: force against bending angle",
                (FAMILY, style::TITLE),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        torso_plot::axes(&mut c, "bending angle (deg)", "force (N)")?;
        let blue = style::series(0);
        let load_c = style::series(1);
        let unload_c = style::series(3);
        let green = style::series(2);
        let mut entries: Vec<(Swatch, String)> = Vec::new();
        c.draw_series(LineSeries::new(
            required.iter().copied(),
            blue.stroke_width(2),
        ))?;
        entries.push((
            Swatch::Line(blue, 2),
            format!(
                "body weight equivalent m g sin θ ({:.1} kg upper body)",
                r.upper_body_mass_kg
            ),
        ));
        c.draw_series(LineSeries::new(
            [(lo, r.regression.at(lo)), (hi, r.regression.at(hi))],
            green.stroke_width(2),
        ))?;
        entries.push((
            Swatch::Line(green, 2),
            format!(
                "linear regression ({:.3} N/deg); supports {:.0} %",
                r.regression.slope_n_per_deg,
                100.0 * r.overall_share
            ),
        ));
        // Loading: solid line and filled dots; unloading: dashed line and open circles, in
        // another colour, so the two branches stay apart in print and in greyscale.
        for phase in [Phase::Load, Phase::Unload] {
            let pts: Vec<(f64, f64)> = ms
                .iter()
                .filter(|m| m.phase == phase)
                .map(|m| (m.angle_deg, m.force_n))
                .collect();
            if pts.is_empty() {
                continue;
            }
            match phase {
                Phase::Load => {
                    c.draw_series(LineSeries::new(pts.iter().copied(), load_c.stroke_width(2)))?;
                    c.draw_series(pts.iter().map(|&p| Circle::new(p, 3, load_c.filled())))?;
                    entries.push((Swatch::Dot(load_c), "loading (bending further)".into()));
                }
                Phase::Unload => {
                    c.draw_series(DashedLineSeries::new(
                        pts.iter().copied(),
                        8,
                        5,
                        unload_c.stroke_width(2),
                    ))?;
                    c.draw_series(
                        pts.iter()
                            .map(|&p| Circle::new(p, 4, unload_c.stroke_width(2))),
                    )?;
                    entries.push((Swatch::Ring(unload_c), "unloading (returning)".into()));
                }
            }
        }
        let (row1, row2) = bottom.split_vertically(28);
        torso_plot::legend_strip(&row1, &entries[..2.min(entries.len())], Flow::Row, 80)?;
        torso_plot::legend_strip(&row2, &entries[2.min(entries.len())..], Flow::Row, 80)
    }
}
