//! The stop task's trials: position along the straight against time.

use super::*;

/// One stop trial: label, polylines (time since the leg's start, x) and the scored error.
type Trial = (String, Vec<Pts>, Option<f64>);

pub(super) struct StopPanel {
    title: String,
    trials: Vec<Trial>,
}

/// Position along the straight against time for each stop trial, a panel per interface.
pub(super) struct Stops {
    panels: Vec<StopPanel>,
    line: f64,
    t: (f64, f64),
    x: (f64, f64),
    trials: usize,
    raster: bool,
}

impl Stops {
    pub(super) fn new(sessions: &[Session], world: &World, raster: bool) -> Option<Self> {
        let mut panels = Vec::new();
        let mut t_end: f64 = 0.0;
        let mut trials = 0;
        for iface in ORDER {
            let Some(s) = sessions
                .iter()
                .find(|s| s.spec.task == Task::Stop && s.spec.interface == iface)
            else {
                continue;
            };
            let mut list = Vec::new();
            for (idx, leg) in s.legs.iter().enumerate() {
                let Some(k) = leg.label.strip_prefix("stop") else {
                    continue;
                };
                if k.parse::<u32>().is_err() {
                    continue;
                }
                let Some(set) = leg_set(s, idx) else {
                    continue;
                };
                t_end = t_end.max(set.duration());
                let pts = lines(set.rows.iter().map(|r| (set.time(r), r.x)));
                list.push((format!("trial {k}"), pts, leg.stop_error));
            }
            if list.is_empty() {
                continue;
            }
            trials = trials.max(list.len());
            panels.push(StopPanel {
                title: panel_title(panels.len(), iface.name()),
                trials: list,
            });
        }
        if panels.is_empty() {
            return None;
        }
        let line = world.tasks.stop_line_m;
        let data = extent(
            panels
                .iter()
                .flat_map(|p| p.trials.iter().flat_map(|t| t.1.iter())),
            false,
        );
        let x = pad(union(union(data, (0.0, 0.0)), (line, line)));
        Some(Stops {
            panels,
            line,
            t: time_axis(t_end, 0.01),
            x,
            trials,
            raster,
        })
    }
}

impl Figure for Stops {
    fn size(&self) -> (u32, u32) {
        (650 * self.panels.len().max(1) as u32, 520)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (_, h) = root.dim_in_pixel();
        let (top, strip) = root.split_vertically(h.saturating_sub(STRIP));
        let areas = top.split_evenly((1, self.panels.len().max(1)));
        for (area, p) in areas.iter().zip(&self.panels) {
            let mut c = chart(area, &p.title, self.t, self.x)?;
            torso_plot::axes(
                &mut c,
                "time since the trial's start (s)",
                "position along the straight x (m)",
            )?;
            if self.line.is_finite() {
                hline(&mut c, self.t, self.line, SAFETY.stroke_width(2))?;
            }
            for (k, (_, pts, _)) in p.trials.iter().enumerate() {
                polylines(&mut c, pts, style::series(k).stroke_width(2), self.raster)?;
            }
            // Stop errors, lower right (the curves rise to the line, leaving it empty).
            let st = text_style(style::TICK).pos(Pos::new(HPos::Right, VPos::Bottom));
            let errors: Vec<String> = std::iter::once("stop error (+ = past the line)".to_string())
                .chain(p.trials.iter().map(|(label, _, e)| match e {
                    Some(e) if e.is_finite() => format!("{label}: {e:+.2} m"),
                    _ => format!("{label}: not scored"),
                }))
                .collect();
            let x = self.t.1 - 0.02 * (self.t.1 - self.t.0);
            let dy = (self.x.1 - self.x.0) * 0.065;
            for (j, text) in errors.iter().rev().enumerate() {
                let y = self.x.0 + 0.03 * (self.x.1 - self.x.0) + j as f64 * dy;
                c.draw_series(std::iter::once(Text::new(text.clone(), (x, y), st.clone())))?;
            }
        }
        let mut keys: Vec<(Key, String)> = (0..self.trials)
            .map(|k| (Key::Line(style::series(k), 2), format!("trial {}", k + 1)))
            .collect();
        keys.push((
            Key::Dashed(SAFETY, 2),
            format!("stop line ({} m)", torso_plot::tick(&self.line)),
        ));
        key_strip(&strip, &keys)
    }
}
