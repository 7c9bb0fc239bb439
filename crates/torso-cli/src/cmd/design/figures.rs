//! Figures of `torso design`: the kinematics curves and the force–angle figure of the
//! support check (measurement, linear regression, body-weight equivalent, as in the paper).

use plotters::coord::Shift;
use plotters::prelude::*;
use torso_plot::padded_range as range;
use torso_plot::{DrawResult, FAMILY, Figure, style};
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

        let (y0, y1) = range(rows.iter().map(|r| 1000.0 * r.r3_m));
        let mut c = ChartBuilder::on(&right)
            .caption("(b) hip-to-contact distance r3", (FAMILY, style::TITLE))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        torso_plot::axes(&mut c, "bending angle θ_b (deg)", "r3 (mm)")?;
        c.draw_series(LineSeries::new(
            rows.iter().map(|r| (r.theta_b_deg, 1000.0 * r.r3_m)),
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
        (900, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let ms = self.measurements;
        let r = self.report;
        let (x0, x1) = range(ms.iter().map(|m| m.angle_deg));
        let mut required: Vec<(f64, f64)> = r
            .shares
            .iter()
            .map(|s| (s.angle_deg, s.required_force_n))
            .collect();
        // No support is needed upright (the rows skip |angle| < 1 degree).
        if x0 <= 0.0 && x1 >= 0.0 {
            required.push((0.0, 0.0));
            required.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let (y0, y1) = range(
            ms.iter()
                .map(|m| m.force_n)
                .chain(required.iter().map(|p| p.1))
                .chain([r.regression.at(x0), r.regression.at(x1)]),
        );
        let mut c = ChartBuilder::on(root)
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
        let brown = style::series(1);
        let green = style::series(2);
        c.draw_series(LineSeries::new(
            required.iter().copied(),
            blue.stroke_width(2),
        ))?
        .label(format!(
            "body weight equivalent ({:.1} kg upper body)",
            r.upper_body_mass_kg
        ))
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], blue.stroke_width(2)));
        for (phase, dash) in [(Phase::Load, false), (Phase::Unload, true)] {
            let pts: Vec<(f64, f64)> = ms
                .iter()
                .filter(|m| m.phase == phase)
                .map(|m| (m.angle_deg, m.force_n))
                .collect();
            if pts.is_empty() {
                continue;
            }
            let name = if dash {
                "measurement (unload)"
            } else {
                "measurement (load)"
            };
            let s = if dash {
                brown.mix(0.6).stroke_width(2)
            } else {
                brown.stroke_width(2)
            };
            c.draw_series(LineSeries::new(pts.iter().copied(), s))?
                .label(name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], s));
            c.draw_series(pts.iter().map(|&p| Circle::new(p, 2, brown.filled())))?;
        }
        c.draw_series(LineSeries::new(
            [(x0, r.regression.at(x0)), (x1, r.regression.at(x1))],
            green.stroke_width(2),
        ))?
        .label(format!(
            "linear regression ({:.3} N/deg); supports {:.0} %",
            r.regression.slope_n_per_deg,
            100.0 * r.overall_share
        ))
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], green.stroke_width(2)));
        torso_plot::legend(&mut c, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    }
}
