//! Odometry `v(t)` and `ω(t)` of the slow set, grey where the device is on tiles.

use super::*;

pub(super) struct VelocityColumn {
    name: &'static str,
    colour: RGBColor,
    v: Vec<Pts>,
    w: Vec<Pts>,
    tiles: Vec<(f64, f64)>,
}

/// `v(t)` and `ω(t)` of the slow set: per interface (joystick first) a `v` panel over an `ω`
/// panel, all on the same time axis.
pub(super) struct Velocity {
    columns: Vec<VelocityColumn>,
    t: (f64, f64),
    v: (f64, f64),
    w: (f64, f64),
    raster: bool,
}

/// Height of one velocity panel without its x label area (px).
const VELOCITY_PANEL_H: u32 = 200;

impl Velocity {
    pub(super) fn new(sets: &[(Interface, Set<'_>)], raster: bool) -> Option<Self> {
        if sets.is_empty() {
            return None;
        }
        let columns: Vec<VelocityColumn> = sets
            .iter()
            .map(|(iface, s)| VelocityColumn {
                name: iface.name(),
                colour: colour(*iface),
                v: lines(s.rows.iter().map(|r| (s.time(r), r.v))),
                w: lines(s.rows.iter().map(|r| (s.time(r), r.w))),
                tiles: s.tile_spans(),
            })
            .collect();
        let t_end = sets.iter().map(|(_, s)| s.duration()).fold(0.0, f64::max);
        let v = pad(union(
            extent(columns.iter().flat_map(|c| c.v.iter()), false),
            (0.0, 0.0),
        ));
        let w = pad(extent(columns.iter().flat_map(|c| c.w.iter()), false));
        Some(Velocity {
            columns,
            t: time_axis(t_end, 0.01),
            v,
            w,
            raster,
        })
    }

    fn panels(&self) -> u32 {
        2 * self.columns.len().max(1) as u32
    }
}

impl Figure for Velocity {
    fn size(&self) -> (u32, u32) {
        (
            1400,
            self.panels() * (VELOCITY_PANEL_H + 30) + (X_AREA - 30) + STRIP,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (_, h) = root.dim_in_pixel();
        let (mut rest, strip) = root.split_vertically(h.saturating_sub(STRIP));
        let total = self.panels() as usize;
        let mut k = 0;
        for c in &self.columns {
            for (series, range, desc, what) in [
                (&c.v, self.v, "v (m/s)", "linear velocity v"),
                (&c.w, self.w, "ω (rad/s)", "angular velocity ω"),
            ] {
                let last = k + 1 == total;
                let x_area = if last { X_AREA } else { 30 };
                let (area, below) = rest.split_vertically(VELOCITY_PANEL_H + x_area);
                rest = below;
                let title = panel_title(k, &format!("{}: {what}", c.name));
                k += 1;
                let mut b = ChartBuilder::on(&area);
                b.margin(MARGIN)
                    .margin_top(2)
                    .x_label_area_size(x_area)
                    .y_label_area_size(Y_AREA)
                    .caption(title, (FAMILY, style::LABEL));
                let mut ch = b.build_cartesian_2d(self.t.0..self.t.1, range.0..range.1)?;
                let t_desc = if last {
                    "time since the start of the slow set (s)"
                } else {
                    ""
                };
                torso_plot::axes(&mut ch, t_desc, desc)?;
                shade(&mut ch, &c.tiles, range)?;
                if range.0 < 0.0 && range.1 > 0.0 {
                    ch.draw_series(std::iter::once(PathElement::new(
                        [(self.t.0, 0.0), (self.t.1, 0.0)],
                        RGBColor(120, 120, 120).stroke_width(1),
                    )))?;
                }
                polylines(&mut ch, series, c.colour.stroke_width(2), self.raster)?;
            }
        }
        let mut keys: Vec<(Key, String)> = self
            .columns
            .iter()
            .map(|c| (Key::Line(c.colour, 2), format!("{} (odometry)", c.name)))
            .collect();
        keys.push((
            Key::Patch(TILE_GREY),
            "gray area: path with obstacles (tiles)".to_string(),
        ));
        key_strip(&strip, &keys)
    }
}

// ---------------------------------------------------------------------------------------------
// 3. FSR heatmap.
