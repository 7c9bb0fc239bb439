//! The torso slow set's bending angle against the thresholds of `P(θ_b)`.

use super::*;

/// The torso slow set's bending angle against the thresholds of `P(θ_b)`.
pub(super) struct Bending {
    measured: Vec<Pts>,
    truth: Vec<Pts>,
    /// `(label, degrees, safety)`.
    thresholds: Vec<(&'static str, f64, bool)>,
    dead_zone: (f64, f64),
    t: (f64, f64),
    y: (f64, f64),
    raster: bool,
}

impl Bending {
    pub(super) fn new(set: &Set<'_>, device: &Device, raster: bool) -> Option<Self> {
        let measured = lines(set.rows.iter().map(|r| (set.time(r), r.theta_b_deg)));
        let truth = lines(set.rows.iter().map(|r| (set.time(r), r.theta_true_deg)));
        if measured.is_empty() && truth.is_empty() {
            return None;
        }
        let th = &device.thresholds;
        let thresholds: Vec<(&'static str, f64, bool)> = [
            ("θ_FST", th.fst, true),
            ("θ_FM", device.theta_fm_default, false),
            ("θ_FT", th.ft, false),
            ("θ_BT", th.bt, false),
            ("θ_BM", th.bm, false),
            ("θ_BST", th.bst, true),
        ]
        .into_iter()
        .map(|(l, r, s)| (l, r.to_degrees(), s))
        .filter(|t| t.1.is_finite())
        .collect();
        let data = union(extent(measured.iter(), false), extent(truth.iter(), false));
        let lim = thresholds
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
                (a.min(t.1), b.max(t.1))
            });
        Some(Bending {
            measured,
            truth,
            thresholds,
            dead_zone: (th.bt.to_degrees(), th.ft.to_degrees()),
            // 10 % more on the right for the threshold labels.
            t: time_axis(set.duration(), 0.1),
            y: pad(union(data, lim)),
            raster,
        })
    }
}

impl Figure for Bending {
    fn size(&self) -> (u32, u32) {
        (1300, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (_, h) = root.dim_in_pixel();
        let (top, strip) = root.split_vertically(h.saturating_sub(STRIP));
        let mut c = chart(
            &top,
            "torso, slow set: bending angle θ_b and the thresholds of P(θ_b)",
            self.t,
            self.y,
        )?;
        torso_plot::axes(
            &mut c,
            "time since the start of the slow set (s)",
            "bending angle θ_b (deg)",
        )?;
        let dz = self.dead_zone;
        let zone = style::series(2).mix(0.18);
        if dz.0.is_finite() && dz.1.is_finite() {
            c.draw_series(std::iter::once(Rectangle::new(
                [(self.t.0, dz.0), (self.t.1, dz.1)],
                zone.filled(),
            )))?;
        }
        for &(_, deg, safety) in &self.thresholds {
            let col = if safety { SAFETY } else { RGBColor(60, 60, 60) };
            hline(&mut c, self.t, deg, col.stroke_width(1))?;
        }
        polylines(
            &mut c,
            &self.measured,
            style::series(1).stroke_width(3),
            self.raster,
        )?;
        polylines(&mut c, &self.truth, BLACK.stroke_width(1), self.raster)?;
        // Labels at the right end (where the data stops short), above a forward threshold's
        // line and below a backward one's.
        let right = self.t.1 - 0.005 * (self.t.1 - self.t.0);
        for &(label, deg, safety) in &self.thresholds {
            let col = if safety { SAFETY } else { RGBColor(40, 40, 40) };
            let (v, dy) = if deg >= 0.0 {
                (VPos::Bottom, -2)
            } else {
                (VPos::Top, 2)
            };
            let value = torso_plot::tick(&((deg * 10.0).round() / 10.0));
            let st = text_style(style::TICK)
                .color(&col)
                .pos(Pos::new(HPos::Right, v));
            c.draw_series(std::iter::once(
                EmptyElement::at((right, deg))
                    + Text::new(format!("{label} = {value}°"), (0, dy), st),
            ))?;
        }
        let keys = vec![
            (
                Key::Line(style::series(1), 3),
                "θ_b measured by the controller".to_string(),
            ),
            (Key::Line(BLACK, 1), "true θ_b (trunk model)".to_string()),
            (
                Key::Patch(over_white(zone)),
                "dead zone [θ_BT, θ_FT] (P = 0)".to_string(),
            ),
            (
                Key::Dashed(RGBColor(60, 60, 60), 1),
                "thresholds".to_string(),
            ),
            (Key::Dashed(SAFETY, 1), "safety thresholds".to_string()),
        ];
        key_strip(&strip, &keys)
    }
}

/// The opaque colour a translucent one gives over white.
fn over_white(c: RGBAColor) -> RGBColor {
    let a = c.3.clamp(0.0, 1.0);
    let m = |v: u8| (f64::from(v) * a + 255.0 * (1.0 - a)).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

// ---------------------------------------------------------------------------------------------
// 5. Stop trials.
