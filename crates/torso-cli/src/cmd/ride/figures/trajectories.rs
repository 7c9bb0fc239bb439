//! The path task's slow set against the course, one panel per interface.

use super::*;

pub(super) struct TrackPanel {
    title: String,
    name: &'static str,
    colour: RGBColor,
    track: Vec<Pts>,
    tiles: Vec<Pts>,
    start: Option<(f64, f64)>,
}

/// The path task's slow set in the plane, one panel per interface.
pub(super) struct Trajectories {
    reference: Vec<Pts>,
    panels: Vec<TrackPanel>,
    x: (f64, f64),
    y: (f64, f64),
    raster: bool,
}

/// Width of one trajectory panel (px).
const TRACK_W: u32 = 700;

impl Trajectories {
    pub(super) fn new(sets: &[(Interface, Set<'_>)], raster: bool) -> Option<Self> {
        if sets.is_empty() {
            return None;
        }
        let reference = sets
            .iter()
            .map(|(_, s)| &s.session.reference)
            .find(|r| !r.is_empty())
            .map(|r| lines(r.iter().copied()))
            .unwrap_or_default();
        let panels: Vec<TrackPanel> = sets
            .iter()
            .enumerate()
            .map(|(k, (iface, s))| {
                let track = lines(s.rows.iter().map(|r| (r.x, r.y)));
                // The tiled stretches, as polylines of the rows on tiles.
                let tiles = lines(s.rows.iter().map(|r| {
                    if r.tiles {
                        (r.x, r.y)
                    } else {
                        (f64::NAN, f64::NAN)
                    }
                }));
                let start = s
                    .rows
                    .iter()
                    .map(|r| (r.x, r.y))
                    .find(|p| p.0.is_finite() && p.1.is_finite());
                TrackPanel {
                    title: panel_title(k, iface.name()),
                    name: iface.name(),
                    colour: colour(*iface),
                    track,
                    tiles,
                    start,
                }
            })
            .collect();
        let all = || {
            reference
                .iter()
                .chain(panels.iter().flat_map(|p| p.track.iter()))
        };
        let x = pad(extent(all(), true));
        let y = pad(extent(all(), false));
        Some(Trajectories {
            reference,
            panels,
            x,
            y,
            raster,
        })
    }

    /// The height of a panel's plot area for the data's aspect (px).
    fn plot_height(&self) -> u32 {
        let pw = f64::from(TRACK_W - 2 * MARGIN - Y_AREA);
        let aspect = (self.y.1 - self.y.0) / (self.x.1 - self.x.0);
        if aspect.is_finite() {
            (pw * aspect).clamp(250.0, 700.0) as u32
        } else {
            400
        }
    }
}

impl Figure for Trajectories {
    fn size(&self) -> (u32, u32) {
        let n = self.panels.len().max(1) as u32;
        (
            TRACK_W * n,
            self.plot_height() + 2 * MARGIN + X_AREA + 36 + STRIP,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (_, h) = root.dim_in_pixel();
        let (top, strip) = root.split_vertically(h.saturating_sub(STRIP));
        let areas = top.split_evenly((1, self.panels.len().max(1)));
        for (area, p) in areas.iter().zip(&self.panels) {
            let area = area.titled(&p.title, (FAMILY, style::TITLE))?;
            // Equal aspect: widen one range so a metre is as long on both axes.
            let (w, h) = area.dim_in_pixel();
            let pw = f64::from(w.saturating_sub(2 * MARGIN + Y_AREA).max(1));
            let ph = f64::from(h.saturating_sub(2 * MARGIN + X_AREA).max(1));
            let (dx, dy) = (self.x.1 - self.x.0, self.y.1 - self.y.0);
            let scale = (dx / pw).max(dy / ph);
            let (cx, cy) = (0.5 * (self.x.0 + self.x.1), 0.5 * (self.y.0 + self.y.1));
            let x = (cx - 0.5 * pw * scale, cx + 0.5 * pw * scale);
            let y = (cy - 0.5 * ph * scale, cy + 0.5 * ph * scale);
            let mut c = chart(&area, "", x, y)?;
            torso_plot::axes(&mut c, "x (m)", "y (m)")?;
            polylines(&mut c, &p.tiles, TILE_GREY.stroke_width(12), self.raster)?;
            polylines(&mut c, &p.track, p.colour.stroke_width(2), self.raster)?;
            for r in self.reference.iter().filter(|r| r.len() > 1) {
                c.draw_series(std::iter::once(DashedPathElement::new(
                    r.clone(),
                    6,
                    5,
                    REF_GREY.stroke_width(1),
                )))?;
            }
            if let Some(s) = p.start {
                c.draw_series(std::iter::once(Circle::new(s, 6, BLACK.filled())))?;
            }
        }
        let mut keys = vec![(Key::Dashed(REF_GREY, 1), "reference course".to_string())];
        for p in &self.panels {
            keys.push((
                Key::Line(p.colour, 2),
                format!("{} track (slow set)", p.name),
            ));
        }
        keys.push((Key::Patch(TILE_GREY), "on tiles (obstacles)".to_string()));
        keys.push((Key::Dot(BLACK), "start".to_string()));
        key_strip(&strip, &keys)
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Velocity.
