//! Figures of `torso ride` for the first simulated rider, like the panels of the paper's
//! Fig. 16:
//!
//! - `trajectories.<ext>`: the path task's slow set, one panel per interface (joystick left,
//!   torso right, equal aspect): the reference course, the device's track, the stretch driven on
//!   tiles and the start.
//! - `velocity.<ext>`: odometry `v(t)` and `ω(t)` of the slow set per interface, grey where the
//!   device is on tiles (the paper's "gray area indicates the path with obstacles").
//! - `fsr-heatmap.<ext>`: the torso slow set's normalised FSR values `α_i (G_i − G0_i)` (time ×
//!   sensor) with the controller's centre of pressure on top.
//! - `bending.<ext>`: the torso slow set's bending angle, measured and true, against the
//!   thresholds of `P(θ_b)` with the dead zone shaded.
//! - `stop.<ext>`: the stop task's trials, position along the straight against time, with the
//!   stop line.
//!
//! A figure whose sessions are missing (an interface or a task not ridden) is skipped.

use anyhow::{Context, Result};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use torso_core::config::Device;
use torso_core::fsr::Reading;
use torso_plot::{DrawResult, FAMILY, Figure, style};
use torso_sim::ride::session::Row;
use torso_sim::ride::{Interface, Session, Task, World};

/// Most points drawn per line series (longer series are thinned evenly).
const MAX_POINTS: usize = 2000;
/// Most time columns of the heatmap.
const MAX_COLUMNS: usize = 400;
/// Chart margin (px).
const MARGIN: u32 = 10;
/// Height of the x label area (px).
const X_AREA: u32 = 48;
/// Width of the y label area (px).
const Y_AREA: u32 = 68;
/// Height of the legend strip under a figure (px).
const STRIP: u32 = 40;

/// A polyline in data coordinates.
type Pts = Vec<(f64, f64)>;

/// The light grey of the "on tiles" shading.
const TILE_GREY: RGBColor = RGBColor(215, 215, 215);
/// The grey of the reference course.
const REF_GREY: RGBColor = RGBColor(110, 110, 110);
/// Colour of the safety thresholds and the stop line.
const SAFETY: RGBColor = RGBColor(200, 30, 30);

/// Writes the ride figures for the sessions of the first rider into `out` (as `.ext`, `svg` or
/// `png`) and returns the files written. Figures whose sessions are absent are skipped.
pub fn write(
    out: &Path,
    sessions: &[Session],
    device: &Device,
    world: &World,
    ext: &str,
) -> Result<Vec<PathBuf>> {
    // Raster backends fill a thick polyline as one polygon, which leaves holes and spikes where
    // a dense, noisy line doubles back: for PNG, thick lines are drawn segment by segment.
    let raster = !ext.eq_ignore_ascii_case("svg");
    let mut written = Vec::new();
    let mut save = |name: &str, fig: &dyn Save| -> Result<()> {
        let path = out.join(format!("{name}.{ext}"));
        fig.save(&path)
            .with_context(|| format!("writing the ride figure {}", path.display()))?;
        written.push(path);
        Ok(())
    };
    let path_sets = sets(sessions, Task::Path, "slow");
    if let Some(fig) = Trajectories::new(&path_sets, raster) {
        save("trajectories", &fig)?;
    }
    if let Some(fig) = Velocity::new(&path_sets, raster) {
        save("velocity", &fig)?;
    }
    let torso = path_sets
        .iter()
        .find(|(i, _)| *i == Interface::Torso)
        .map(|(_, s)| s);
    if let Some(fig) = torso.and_then(|s| Heatmap::new(s, device, raster)) {
        save("fsr-heatmap", &fig)?;
    }
    if let Some(fig) = torso.and_then(|s| Bending::new(s, device, raster)) {
        save("bending", &fig)?;
    }
    if let Some(fig) = Stops::new(sessions, world, raster) {
        save("stop", &fig)?;
    }
    Ok(written)
}

/// Object-safe saving, so `write` can treat the figures alike.
trait Save {
    fn save(&self, path: &Path) -> Result<()>;
}

impl<F: Figure> Save for F {
    fn save(&self, path: &Path) -> Result<()> {
        torso_plot::save(self, path)?;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Data selection.

/// The rows of one leg of a session.
struct Set<'a> {
    session: &'a Session,
    rows: &'a [Row],
    /// Index of `rows[0]` in `session.rows`.
    first: usize,
    /// Start of the leg (s).
    t0: f64,
}

impl Set<'_> {
    /// Time since the leg's start (s).
    fn time(&self, r: &Row) -> f64 {
        r.t - self.t0
    }

    /// Duration covered by the rows (s).
    fn duration(&self) -> f64 {
        self.rows
            .iter()
            .map(|r| self.time(r))
            .filter(|t| t.is_finite())
            .fold(0.0, f64::max)
    }

    /// Time intervals (since the leg's start) during which the device is on tiles.
    fn tile_spans(&self) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        let mut open: Option<f64> = None;
        let mut last = 0.0;
        for r in self.rows {
            let t = self.time(r);
            if !t.is_finite() {
                continue;
            }
            match (r.tiles, open) {
                (true, None) => open = Some(t),
                (false, Some(a)) => {
                    out.push((a, t));
                    open = None;
                }
                _ => {}
            }
            last = t;
        }
        if let Some(a) = open {
            out.push((a, last));
        }
        out
    }
}

/// The rows of leg `idx` of `s`, if it has any (rows of a leg are contiguous).
fn leg_set(s: &Session, idx: usize) -> Option<Set<'_>> {
    let first = s.rows.iter().position(|r| r.leg as usize == idx)?;
    let last = s.rows.iter().rposition(|r| r.leg as usize == idx)?;
    let leg = s.legs.get(idx)?;
    let t0 = if leg.start.is_finite() {
        leg.start
    } else {
        s.rows[first].t
    };
    Some(Set {
        session: s,
        rows: &s.rows[first..=last],
        first,
        t0,
    })
}

/// The interfaces in panel order: joystick left, torso right.
const ORDER: [Interface; 2] = [Interface::Joystick, Interface::Torso];

/// Per interface (in panel order), the leg labelled `label` of the session of `task`.
fn sets<'a>(sessions: &'a [Session], task: Task, label: &str) -> Vec<(Interface, Set<'a>)> {
    ORDER
        .iter()
        .filter_map(|&iface| {
            let s = sessions
                .iter()
                .find(|s| s.spec.task == task && s.spec.interface == iface)?;
            let idx = s.legs.iter().position(|l| l.label == label)?;
            Some((iface, leg_set(s, idx)?))
        })
        .collect()
}

/// The colour of an interface's series.
fn colour(iface: Interface) -> RGBColor {
    match iface {
        Interface::Joystick => style::series(0),
        Interface::Torso => style::series(1),
    }
}

/// Panel title: `(a) joystick`, `(b) torso`, …
fn panel_title(k: usize, what: &str) -> String {
    let letter = (b'a' + (k % 26) as u8) as char;
    format!("({letter}) {what}")
}

/// Splits `pts` at non-finite points into polylines and thins them to [`MAX_POINTS`] in all.
fn lines(pts: impl IntoIterator<Item = (f64, f64)>) -> Vec<Pts> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for p in pts {
        if p.0.is_finite() && p.1.is_finite() {
            cur.push(p);
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    thin(out)
}

/// Keeps every k-th point (and each polyline's last) so that at most about [`MAX_POINTS`] remain.
fn thin(runs: Vec<Pts>) -> Vec<Pts> {
    let total: usize = runs.iter().map(Vec::len).sum();
    let stride = total.div_ceil(MAX_POINTS).max(1);
    if stride == 1 {
        return runs;
    }
    runs.into_iter()
        .map(|r| {
            let last = r.last().copied();
            let mut v: Pts = r.iter().step_by(stride).copied().collect();
            if let Some(l) = last
                && v.last() != Some(&l)
            {
                v.push(l);
            }
            v
        })
        .collect()
}

/// Finite range of many polylines' coordinates (`x` when `first`, else `y`).
fn extent<'a>(runs: impl Iterator<Item = &'a Pts>, first: bool) -> (f64, f64) {
    runs.flatten()
        .map(|p| if first { p.0 } else { p.1 })
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        })
}

/// The smallest range holding both `a` and `b` (ignores non-finite ends).
fn union(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let lo = [a.0, b.0]
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(f64::INFINITY, f64::min);
    let hi = [a.1, b.1]
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    (lo, hi)
}

/// Pads a finite range by 5 % (unit range when empty).
fn pad(r: (f64, f64)) -> (f64, f64) {
    torso_plot::padded_range([r.0, r.1].into_iter())
}

/// A time axis from 0 to `end` plus `extra` (a fraction); a unit axis when there is no time.
fn time_axis(end: f64, extra: f64) -> (f64, f64) {
    (0.0, if end > 0.0 { end * (1.0 + extra) } else { 1.0 })
}

// ---------------------------------------------------------------------------------------------
// Drawing helpers.

/// A legend key drawn in a strip under the panels.
#[derive(Clone, Copy)]
enum Key {
    /// A solid line of this colour and width.
    Line(RGBColor, u32),
    /// A dashed line.
    Dashed(RGBColor, u32),
    /// A filled circle.
    Dot(RGBColor),
    /// A filled patch.
    Patch(RGBColor),
    /// A white line on a black halo.
    Halo,
    /// The heatmap's colour scale.
    Gradient,
}

fn text_style(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font())
}

/// Draws `keys` centred in one row of `area`.
fn key_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    keys: &[(Key, String)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    const SAMPLE: i32 = 30;
    const GAP: i32 = 8;
    const BETWEEN: i32 = 30;
    let font = text_style(style::TICK).pos(Pos::new(HPos::Left, VPos::Center));
    let widths: Vec<i32> = keys
        .iter()
        .map(|(_, l)| {
            area.estimate_text_size(l, &font)
                .map(|s| s.0 as i32)
                .unwrap_or(8 * l.chars().count() as i32)
        })
        .collect();
    let total: i32 = widths.iter().map(|w| SAMPLE + GAP + w).sum::<i32>()
        + BETWEEN * (keys.len() as i32 - 1).max(0);
    let (w, h) = area.dim_in_pixel();
    let mut x = ((w as i32 - total) / 2).max(4);
    let y = h as i32 / 2;
    for ((key, label), tw) in keys.iter().zip(widths) {
        match *key {
            Key::Line(c, width) => {
                area.draw(&PathElement::new(
                    [(x, y), (x + SAMPLE, y)],
                    c.stroke_width(width),
                ))?;
            }
            Key::Dashed(c, width) => {
                area.draw(&DashedPathElement::new(
                    [(x, y), (x + SAMPLE, y)],
                    7,
                    4,
                    c.stroke_width(width),
                ))?;
            }
            Key::Dot(c) => {
                area.draw(&Circle::new((x + SAMPLE / 2, y), 5, c.filled()))?;
            }
            Key::Patch(c) => {
                area.draw(&Rectangle::new(
                    [(x + 4, y - 8), (x + SAMPLE - 4, y + 8)],
                    c.filled(),
                ))?;
                area.draw(&Rectangle::new(
                    [(x + 4, y - 8), (x + SAMPLE - 4, y + 8)],
                    RGBColor(150, 150, 150).stroke_width(1),
                ))?;
            }
            Key::Halo => {
                area.draw(&PathElement::new(
                    [(x, y), (x + SAMPLE, y)],
                    BLACK.stroke_width(4),
                ))?;
                area.draw(&PathElement::new(
                    [(x + 1, y), (x + SAMPLE - 1, y)],
                    WHITE.stroke_width(2),
                ))?;
            }
            Key::Gradient => {
                let steps = 10;
                for k in 0..steps {
                    let x0 = x + SAMPLE * k / steps;
                    let x1 = x + SAMPLE * (k + 1) / steps;
                    let c = viridis((f64::from(k) + 0.5) / f64::from(steps));
                    area.draw(&Rectangle::new([(x0, y - 8), (x1, y + 8)], c.filled()))?;
                }
            }
        }
        area.draw(&Text::new(
            label.clone(),
            (x + SAMPLE + GAP, y),
            font.clone(),
        ))?;
        x += SAMPLE + GAP + tw + BETWEEN;
    }
    Ok(())
}

/// A chart with the paper's margins on `area`.
fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<torso_plot::F64Chart<'a, 'a, DB>, Box<dyn std::error::Error + Send + Sync>>
where
    DB::ErrorType: 'static,
{
    let mut b = ChartBuilder::on(area);
    b.margin(MARGIN)
        .x_label_area_size(X_AREA)
        .y_label_area_size(Y_AREA);
    if !title.is_empty() {
        b.caption(title, (FAMILY, style::TITLE));
    }
    Ok(b.build_cartesian_2d(x.0..x.1, y.0..y.1)?)
}

/// Grey bands over the whole height of the chart for each time span.
fn shade<DB: DrawingBackend>(
    chart: &mut torso_plot::F64Chart<'_, '_, DB>,
    spans: &[(f64, f64)],
    y: (f64, f64),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    chart.draw_series(
        spans
            .iter()
            .map(|&(a, b)| Rectangle::new([(a, y.0), (b, y.1)], TILE_GREY.filled())),
    )?;
    Ok(())
}

/// Draws polylines in one style. With `raster`, thick lines are drawn one segment at a time
/// (with round joints when wide), so that the rasteriser's polygon fill cannot leave holes.
fn polylines<DB: DrawingBackend>(
    chart: &mut torso_plot::F64Chart<'_, '_, DB>,
    runs: &[Pts],
    st: ShapeStyle,
    raster: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    for r in runs.iter().filter(|r| r.len() > 1) {
        if raster && st.stroke_width > 1 {
            chart.draw_series(r.windows(2).map(|w| PathElement::new(vec![w[0], w[1]], st)))?;
            if st.stroke_width >= 6 {
                let radius = (st.stroke_width / 2) as i32;
                let fill = ShapeStyle {
                    filled: true,
                    stroke_width: 0,
                    ..st
                };
                chart.draw_series(r.iter().map(|&p| Circle::new(p, radius, fill)))?;
            }
        } else {
            chart.draw_series(std::iter::once(PathElement::new(r.clone(), st)))?;
        }
    }
    Ok(())
}

/// A horizontal dashed line across the chart at `y`.
fn hline<DB: DrawingBackend>(
    chart: &mut torso_plot::F64Chart<'_, '_, DB>,
    x: (f64, f64),
    y: f64,
    st: ShapeStyle,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    chart.draw_series(std::iter::once(DashedPathElement::new(
        [(x.0, y), (x.1, y)],
        8,
        5,
        st,
    )))?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// 1. Trajectories.

struct TrackPanel {
    title: String,
    name: &'static str,
    colour: RGBColor,
    track: Vec<Pts>,
    tiles: Vec<Pts>,
    start: Option<(f64, f64)>,
}

/// The path task's slow set in the plane, one panel per interface.
struct Trajectories {
    reference: Vec<Pts>,
    panels: Vec<TrackPanel>,
    x: (f64, f64),
    y: (f64, f64),
    raster: bool,
}

/// Width of one trajectory panel (px).
const TRACK_W: u32 = 700;

impl Trajectories {
    fn new(sets: &[(Interface, Set<'_>)], raster: bool) -> Option<Self> {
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

struct VelocityColumn {
    name: &'static str,
    colour: RGBColor,
    v: Vec<Pts>,
    w: Vec<Pts>,
    tiles: Vec<(f64, f64)>,
}

/// `v(t)` and `ω(t)` of the slow set: per interface (joystick first) a `v` panel over an `ω`
/// panel, all on the same time axis.
struct Velocity {
    columns: Vec<VelocityColumn>,
    t: (f64, f64),
    v: (f64, f64),
    w: (f64, f64),
    raster: bool,
}

/// Height of one velocity panel without its x label area (px).
const VELOCITY_PANEL_H: u32 = 200;

impl Velocity {
    fn new(sets: &[(Interface, Set<'_>)], raster: bool) -> Option<Self> {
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

/// A heatmap cell.
#[derive(Clone, Copy, PartialEq)]
enum Cell {
    /// Normalised value in [0, 1].
    Value(f64),
    /// Only saturated readings in this bin.
    Saturated,
    /// No plausible reading.
    Missing,
}

/// The torso slow set's normalised FSR values with the centre of pressure.
struct Heatmap {
    /// `cells[j][i]`: column `j`, sensor `i`.
    cells: Vec<Vec<Cell>>,
    /// Column edges (s).
    edges: Vec<f64>,
    /// The COP on the sensor-index axis.
    cop: Vec<Pts>,
    /// Sensor locations, for the tick labels.
    locations: Vec<f64>,
    /// The normalising maximum (µS).
    max_us: f64,
    raster: bool,
}

/// Viridis, sampled at nine points.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of a normalised value.
fn viridis(v: f64) -> RGBColor {
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = v * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Colour of bins with only saturated readings.
const SATURATED: RGBColor = RGBColor(220, 30, 30);
/// Colour of bins without a plausible reading.
const MISSING: RGBColor = RGBColor(190, 190, 190);

/// Maps a centre of pressure onto the sensor-index axis (sensor `i` at `i + 1`), piecewise
/// linearly between the sensor locations, extrapolating the end segments.
fn cop_to_index(delta: f64, s: &[f64]) -> f64 {
    if !delta.is_finite() || s.len() < 2 {
        return f64::NAN;
    }
    let n = s.len();
    let k = (0..n - 1).find(|&k| delta <= s[k + 1]).unwrap_or(n - 2);
    let span = s[k + 1] - s[k];
    if span.abs() < 1e-12 {
        return (k + 1) as f64;
    }
    (k + 1) as f64 + (delta - s[k]) / span
}

impl Heatmap {
    fn new(set: &Set<'_>, device: &Device, raster: bool) -> Option<Self> {
        let n = device.fsr_count();
        let s = set.session;
        if n == 0 || set.rows.is_empty() || s.fsr_volts.len() < (set.first + 1) * n {
            return None;
        }
        let per_sensor = |pick: fn(&torso_core::profile::ProfileFile) -> &[f64], default: f64| {
            (0..n)
                .map(|i| {
                    s.profile
                        .as_ref()
                        .and_then(|p| pick(p).get(i).copied())
                        .filter(|g| g.is_finite())
                        .unwrap_or(default)
                })
                .collect::<Vec<f64>>()
        };
        let offsets = per_sensor(|p| &p.calibration.fsr_offsets_us[..], 0.0);
        let alpha = per_sensor(|p| &p.calibration.alpha[..], 1.0);
        let duration = set.duration();
        let columns = set.rows.len().clamp(1, MAX_COLUMNS);
        let width = if duration > 0.0 {
            duration / columns as f64
        } else {
            1.0
        };
        // Per column and sensor: sum, count, saturated count.
        let mut sum = vec![vec![0.0; n]; columns];
        let mut count = vec![vec![0usize; n]; columns];
        let mut saturated = vec![vec![0usize; n]; columns];
        for (j, r) in set.rows.iter().enumerate() {
            let t = set.time(r);
            let Some(volts) = s
                .fsr_volts
                .get((set.first + j) * n..(set.first + j + 1) * n)
            else {
                break;
            };
            if !t.is_finite() {
                continue;
            }
            let col = ((t / width).floor().max(0.0) as usize).min(columns - 1);
            for (i, &v) in volts.iter().enumerate() {
                match device.divider.conductance_us(v) {
                    Reading::Conductance(g) if g.is_finite() => {
                        sum[col][i] += alpha[i] * (g - offsets[i]).max(0.0);
                        count[col][i] += 1;
                    }
                    Reading::Saturated => saturated[col][i] += 1,
                    _ => {}
                }
            }
        }
        let mean = |j: usize, i: usize| {
            if count[j][i] > 0 {
                Some(sum[j][i] / count[j][i] as f64)
            } else {
                None
            }
        };
        let max_us = (0..columns)
            .flat_map(|j| (0..n).filter_map(move |i| mean(j, i)))
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let norm = if max_us > 0.0 { max_us } else { 1.0 };
        let cells = (0..columns)
            .map(|j| {
                (0..n)
                    .map(|i| match mean(j, i) {
                        Some(v) => Cell::Value(v / norm),
                        None if saturated[j][i] > 0 => Cell::Saturated,
                        None => Cell::Missing,
                    })
                    .collect()
            })
            .collect();
        let edges = (0..=columns).map(|j| j as f64 * width).collect();
        let locations: Vec<f64> = device.locations.iter().copied().collect();
        let cop = lines(
            set.rows
                .iter()
                .map(|r| (set.time(r), cop_to_index(r.delta, &locations))),
        );
        Some(Heatmap {
            cells,
            edges,
            cop,
            locations,
            max_us,
            raster,
        })
    }

    fn has(&self, what: Cell) -> bool {
        self.cells.iter().flatten().any(|&c| c == what)
    }
}

impl Figure for Heatmap {
    fn size(&self) -> (u32, u32) {
        (1300, 220 + 50 * self.locations.len().min(16) as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (w, h) = root.dim_in_pixel();
        let (top, strip) = root.split_vertically(h.saturating_sub(STRIP));
        let (left, bar) = top.split_horizontally(w.saturating_sub(150));
        let n = self.locations.len();
        let t_end = self.edges.last().copied().unwrap_or(1.0).max(1e-6);
        let y = (0.5, n as f64 + 0.5);
        let locations = self.locations.clone();
        let mut c = ChartBuilder::on(&left)
            .caption(
                "torso, slow set: normalised FSR values and centre of pressure",
                (FAMILY, style::TITLE),
            )
            .margin(MARGIN)
            .x_label_area_size(X_AREA)
            .y_label_area_size(Y_AREA + 40)
            .build_cartesian_2d(0.0..t_end, y.0..y.1)?;
        c.configure_mesh()
            .disable_mesh()
            .x_desc("time since the start of the slow set (s)")
            .y_desc("FSR i (location s_i)")
            .axis_desc_style((FAMILY, style::LABEL))
            .label_style((FAMILY, style::TICK))
            .x_label_formatter(&torso_plot::tick)
            .y_labels(4 * n + 1)
            .y_label_formatter(&move |v: &f64| {
                let k = v.round();
                if (v - k).abs() < 1e-6 && k >= 1.0 && k as usize <= locations.len() {
                    format!("{k:.0} ({})", torso_plot::tick(&locations[k as usize - 1]))
                } else {
                    String::new()
                }
            })
            .draw()?;
        c.draw_series(self.cells.iter().enumerate().flat_map(|(j, col)| {
            let (t0, t1) = (self.edges[j], self.edges[j + 1]);
            col.iter().enumerate().map(move |(i, cell)| {
                let colour = match *cell {
                    Cell::Value(v) => viridis(v),
                    Cell::Saturated => SATURATED,
                    Cell::Missing => MISSING,
                };
                let yc = i as f64 + 1.0;
                Rectangle::new([(t0, yc - 0.5), (t1, yc + 0.5)], colour.filled())
            })
        }))?;
        // The COP: white over a dark halo, readable on every colour of the map.
        polylines(&mut c, &self.cop, BLACK.stroke_width(4), self.raster)?;
        polylines(&mut c, &self.cop, WHITE.stroke_width(2), self.raster)?;

        // The colour bar.
        let mut b = ChartBuilder::on(&bar)
            .margin_top(44)
            .margin_bottom(MARGIN + X_AREA)
            .margin_left(10)
            .margin_right(10)
            .set_label_area_size(LabelAreaPosition::Right, 64)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
        b.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(format!("α_i (G_i − G0_i) / {:.0} µS", self.max_us))
            .axis_desc_style((FAMILY, style::TICK))
            .label_style((FAMILY, style::TICK))
            .y_labels(6)
            .y_label_formatter(&torso_plot::tick)
            .draw()?;
        let steps = 64;
        b.draw_series((0..steps).map(|k| {
            let (a, z) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
            Rectangle::new([(0.0, a), (1.0, z)], viridis(0.5 * (a + z)).filled())
        }))?;
        b.draw_series(std::iter::once(Rectangle::new(
            [(0.0, 0.0), (1.0, 1.0)],
            BLACK.stroke_width(1),
        )))?;

        let mut keys = vec![
            (
                Key::Gradient,
                "α_i (G_i − G0_i): conductance above the neutral offset, weighted, / maximum"
                    .to_string(),
            ),
            (Key::Halo, "centre of pressure δ (controller)".to_string()),
        ];
        if self.has(Cell::Saturated) {
            keys.push((Key::Patch(SATURATED), "saturated".to_string()));
        }
        if self.has(Cell::Missing) {
            keys.push((Key::Patch(MISSING), "no plausible reading".to_string()));
        }
        key_strip(&strip, &keys)
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Bending.

/// The torso slow set's bending angle against the thresholds of `P(θ_b)`.
struct Bending {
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
    fn new(set: &Set<'_>, device: &Device, raster: bool) -> Option<Self> {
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

/// One stop trial: label, polylines (time since the leg's start, x) and the scored error.
type Trial = (String, Vec<Pts>, Option<f64>);

struct StopPanel {
    title: String,
    trials: Vec<Trial>,
}

/// Position along the straight against time for each stop trial, a panel per interface.
struct Stops {
    panels: Vec<StopPanel>,
    line: f64,
    t: (f64, f64),
    x: (f64, f64),
    trials: usize,
    raster: bool,
}

impl Stops {
    fn new(sessions: &[Session], world: &World, raster: bool) -> Option<Self> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_split_at_nan_and_thin() {
        let pts = (0..10_000).map(|i| {
            let x = i as f64;
            (x, if i == 5000 { f64::NAN } else { x })
        });
        let runs = lines(pts);
        assert_eq!(runs.len(), 2);
        let total: usize = runs.iter().map(Vec::len).sum();
        assert!(total <= MAX_POINTS + 2, "{total}");
        assert_eq!(runs[1].last(), Some(&(9999.0, 9999.0)));
        assert!(lines([(f64::NAN, 1.0), (2.0, f64::INFINITY)]).is_empty());
    }

    #[test]
    fn cop_maps_onto_sensor_indices() {
        let s = [-1.0, -0.5, 0.0, 0.5, 1.0];
        assert_eq!(cop_to_index(-1.0, &s), 1.0);
        assert_eq!(cop_to_index(0.0, &s), 3.0);
        assert_eq!(cop_to_index(0.25, &s), 3.5);
        assert_eq!(cop_to_index(1.0, &s), 5.0);
        assert!(cop_to_index(f64::NAN, &s).is_nan());
    }

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
    }

    #[test]
    fn no_sessions_no_figures() {
        let dir = tempfile::tempdir().unwrap();
        let device = torso_core::config::DeviceConfig::default()
            .validate()
            .unwrap();
        let files = write(dir.path(), &[], &device, &World::default(), "svg").unwrap();
        assert!(files.is_empty());
    }
}
