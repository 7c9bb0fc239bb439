//! The torso slow set's normalised FSR values with the centre of pressure.

use super::*;
use torso_core::fsr::Reading;

/// A heatmap cell.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Cell {
    /// Normalised value in [0, 1].
    Value(f64),
    /// Only saturated readings in this bin.
    Saturated,
    /// No plausible reading.
    Missing,
}

/// The torso slow set's normalised FSR values with the centre of pressure.
pub(super) struct Heatmap {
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
pub(super) fn viridis(v: f64) -> RGBColor {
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
pub(super) fn cop_to_index(delta: f64, s: &[f64]) -> f64 {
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
    pub(super) fn new(set: &Set<'_>, device: &Device, raster: bool) -> Option<Self> {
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
