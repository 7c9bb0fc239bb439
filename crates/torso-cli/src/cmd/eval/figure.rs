//! The study figure of one task, like the paper's results figure: one panel per metric with a
//! box plot per interface (box = quartiles, line = median, whiskers = furthest values within
//! 1.5 IQR) and every participant drawn once (a dot, or an open circle when an outlier), and a
//! bracket with the Wilcoxon p-value and its significance stars; and the preference counts as
//! grouped bars.

use plotters::coord::Shift;
use plotters::prelude::*;
use torso_eval::preference::TaskPreference;
use torso_eval::report::fmt_p;
use torso_eval::stats::{BoxStats, stars};
use torso_eval::study::{Study, metric_label};
use torso_plot::{DrawResult, FAMILY, Figure, Flow, Swatch, style};

/// One panel's data.
struct Panel {
    label: String,
    names: [String; 2],
    values: [Vec<f64>; 2],
    boxes: [BoxStats; 2],
    p: Option<f64>,
}

/// The figure of one task.
pub struct StudyFigure {
    title: String,
    panels: Vec<Panel>,
}

/// Panel width in pixels.
const PANEL_W: u32 = 330;

impl StudyFigure {
    /// Collects the panels of `task`.
    pub fn new(task: &str, study: &Study) -> Self {
        let panels = study
            .comparisons
            .iter()
            .filter(|c| c.task == task)
            .map(|c| Panel {
                label: metric_label(&c.metric),
                names: [c.groups[0].interface.clone(), c.groups[1].interface.clone()],
                values: [c.groups[0].values.clone(), c.groups[1].values.clone()],
                boxes: [c.groups[0].boxplot.clone(), c.groups[1].boxplot.clone()],
                p: c.test.as_ref().map(|t| t.pvalue),
            })
            .collect();
        StudyFigure {
            title: format!("Task: {task}"),
            panels,
        }
    }
}

fn panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let all = p.values.iter().flatten().copied();
    let lo = all.clone().fold(f64::INFINITY, f64::min);
    let hi = all.fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
    let (y0, y1) = (lo - 0.08 * span, hi + 0.35 * span);
    let names = p.names.clone();
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(62)
        .build_cartesian_2d(-0.6f64..1.6f64, y0..y1)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(WHITE)
        .x_labels(3)
        .x_label_formatter(&move |x: &f64| {
            if (x - 0.0).abs() < 1e-9 {
                names[0].clone()
            } else if (x - 1.0).abs() < 1e-9 {
                names[1].clone()
            } else {
                String::new()
            }
        })
        .y_desc(p.label.as_str())
        .axis_desc_style((FAMILY, style::LABEL - 2))
        .label_style((FAMILY, style::TICK))
        .draw()?;
    let half = 0.25;
    for k in 0..2 {
        let b = &p.boxes[k];
        let x = k as f64;
        let c = style::series(k);
        chart.draw_series([Rectangle::new(
            [(x - half, b.q1), (x + half, b.q3)],
            c.mix(0.35).filled(),
        )])?;
        chart.draw_series([Rectangle::new(
            [(x - half, b.q1), (x + half, b.q3)],
            c.stroke_width(2),
        )])?;
        chart.draw_series([PathElement::new(
            [(x - half, b.median), (x + half, b.median)],
            BLACK.stroke_width(3),
        )])?;
        for (from, to) in [(b.q1, b.lo), (b.q3, b.hi)] {
            chart.draw_series([PathElement::new(
                [(x, from), (x, to)],
                BLACK.stroke_width(1),
            )])?;
            chart.draw_series([PathElement::new(
                [(x - half / 2.0, to), (x + half / 2.0, to)],
                BLACK.stroke_width(1),
            )])?;
        }
        // Participants, spread deterministically across the box, each drawn once: a filled dot,
        // or an open circle when the value lies beyond the whiskers (an outlier).
        let n = p.values[k].len().max(1) as f64;
        let outlier = |v: f64| v < b.lo || v > b.hi;
        chart.draw_series(p.values[k].iter().enumerate().map(|(i, &v)| {
            let dx = (i as f64 + 0.5) / n * 1.2 * half - 0.6 * half;
            let style = if outlier(v) {
                BLACK.stroke_width(2)
            } else {
                c.filled()
            };
            Circle::new((x + dx, v), if outlier(v) { 4 } else { 3 }, style)
        }))?;
    }
    if let Some(pv) = p.p {
        let top = hi + 0.12 * span;
        let tick = 0.04 * span;
        chart.draw_series([PathElement::new(
            [(0.0, top - tick), (0.0, top), (1.0, top), (1.0, top - tick)],
            BLACK.stroke_width(1),
        )])?;
        let text = format!("p = {}  {}", fmt_p(pv).trim_start_matches("< "), stars(pv));
        let text = if pv < 0.0001 {
            format!("p < 0.0001  {}", stars(pv))
        } else {
            text
        };
        let st = TextStyle::from((FAMILY, style::TICK).into_font()).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Bottom,
            ),
        );
        chart.draw_series([Text::new(text, (0.5, top + 0.02 * span), st)])?;
    }
    Ok(())
}

impl Figure for StudyFigure {
    fn size(&self) -> (u32, u32) {
        let w = PANEL_W * self.panels.len().max(1) as u32;
        // The legend takes a row under a wide figure, three lines under a narrow one.
        (w, if w >= 900 { 520 } else { 566 })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        // A margin above the title keeps it clear of the top edge; a strip at the bottom says
        // what the marks are.
        // One row under a wide figure; under a one- or two-panel figure, one entry per line.
        let (w, h) = root.dim_in_pixel();
        let (flow, strip) = if w >= 900 {
            (Flow::Row, 30)
        } else {
            (Flow::Column, 76)
        };
        let (top, bottom) = root.split_vertically(h.saturating_sub(strip));
        let body = top
            .margin(10, 0, 0, 0)
            .titled(&self.title, (FAMILY, style::TITLE))?;
        let areas = body.split_evenly((1, self.panels.len().max(1)));
        for (area, p) in areas.iter().zip(&self.panels) {
            panel(area, p)?;
        }
        let entries = [
            (Swatch::Dot(style::series(0)), "one participant".to_string()),
            (Swatch::Ring(BLACK), "outlier (beyond 1.5 IQR)".to_string()),
            (
                Swatch::Line(BLACK, 3),
                "median; box: quartiles; whiskers ≤ 1.5 IQR".to_string(),
            ),
        ];
        torso_plot::legend_strip(&bottom, &entries, flow, 20)
    }
}

/// The experiment-specific questions (the paper's panel c): per task, one group of two bars per
/// question, the height being the number of participants who gave that interface the higher
/// (or an equal) score.
pub struct PreferenceFigure {
    tasks: Vec<TaskPreference>,
}

impl PreferenceFigure {
    /// The figure of all tasks.
    pub fn new(tasks: &[TaskPreference]) -> Self {
        PreferenceFigure {
            tasks: tasks.to_vec(),
        }
    }
}

fn preference_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &TaskPreference,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let nq = t.questions.len();
    let title = if t.task.is_empty() {
        "Experiment-specific questions".to_string()
    } else {
        format!("Task: {}", t.task)
    };
    let labels: Vec<String> = t.questions.iter().map(|q| q.question.clone()).collect();
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, style::LABEL))
        .margin(12)
        .margin_top(20)
        .x_label_area_size(55)
        .y_label_area_size(62)
        .build_cartesian_2d(
            -0.6f64..(nq as f64 - 0.4),
            0.0..(t.participants as f64 * 1.15),
        )?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(WHITE)
        .x_labels(nq.max(2) * 2 + 1)
        .x_label_formatter(&move |x: &f64| {
            let k = x.round();
            if (x - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < labels.len() {
                labels[k as usize].clone()
            } else {
                String::new()
            }
        })
        .y_label_formatter(&|y: &f64| format!("{y:.0}"))
        .x_desc("question (q4, q5 negatively worded: a point means more agreement)")
        .y_desc("participants scoring it higher (ties: both)")
        .axis_desc_style((FAMILY, style::TICK))
        .label_style((FAMILY, style::TICK))
        .draw()?;
    let w = 0.35;
    for k in 0..2 {
        let c = style::series(k);
        chart
            .draw_series(t.questions.iter().enumerate().map(|(q, qc)| {
                let x = q as f64 + if k == 0 { -w } else { 0.0 };
                Rectangle::new(
                    [(x + 0.02, 0.0), (x + w - 0.02, qc.counts[k].count as f64)],
                    c.mix(0.8).filled(),
                )
            }))?
            .label(t.interfaces[k].as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 12, y + 6)], c.filled()));
    }
    torso_plot::legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    Ok(())
}

impl Figure for PreferenceFigure {
    fn size(&self) -> (u32, u32) {
        (560 * self.tasks.len().max(1) as u32, 420)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let areas = root.split_evenly((1, self.tasks.len().max(1)));
        for (area, t) in areas.iter().zip(&self.tasks) {
            preference_panel(area, t)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use torso_eval::study::{MetricRow, build};
    use torso_eval::wilcoxon::Options;

    fn rows() -> Vec<MetricRow> {
        // Ten riders; torso rider P10 is far out (an outlier), joystick values are ordinary.
        let torso = [
            120.0, 121.0, 122.0, 122.5, 123.0, 123.5, 124.0, 124.5, 125.0, 160.0,
        ];
        let joystick = [
            110.0, 111.0, 112.0, 113.0, 114.0, 115.0, 116.0, 117.0, 118.0, 119.0,
        ];
        let mut out = Vec::new();
        for (interface, values) in [("torso", torso), ("joystick", joystick)] {
            for (i, v) in values.into_iter().enumerate() {
                out.push(MetricRow {
                    participant: format!("P{i:02}"),
                    interface: interface.into(),
                    task: "path".into(),
                    metric: "CT".into(),
                    value: v,
                    file: PathBuf::from("m.csv"),
                    row: out.len(),
                    line: out.len() as u64 + 2,
                });
            }
        }
        out
    }

    #[test]
    fn every_participant_is_drawn_once_and_outliers_are_open_circles() {
        let study = build(&rows(), Options::default()).unwrap();
        let b = &study.comparisons[0].groups[0].boxplot;
        assert_eq!(b.outliers, vec![160.0]);
        let dir = tempfile::tempdir().unwrap();
        let svg = dir.path().join("path.svg");
        torso_plot::save(&StudyFigure::new("path", &study), &svg).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        // 20 participants, plus the legend's dot and ring: no second mark per outlier.
        assert_eq!(text.matches("<circle").count(), 22, "{text}");
        // The outlier is the one open circle among the data (the legend's ring is the other).
        let open = text
            .matches("<circle")
            .zip(text.split("<circle").skip(1))
            .filter(|(_, rest)| {
                rest.split('>')
                    .next()
                    .is_some_and(|c| c.contains("fill=\"none\""))
            })
            .count();
        assert_eq!(open, 2, "{text}");
        assert!(text.contains("CT: completion time (s)"));
    }
}
