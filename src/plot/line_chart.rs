//! Line charts: one line with markers per series, a legend beside the plot, optionally a
//! logarithmic x axis and a label at each point (the resolution that made it).

use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use super::{Canvas, Picture, SANS, header, pretty, snap, tick_label};

/// Distinct series colours (Okabe and Ito's colour-blind-safe palette).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

/// A line chart of one or more series.
#[derive(Clone, Debug, Default)]
pub struct LineChart {
    /// Title above the chart.
    pub title: String,
    /// Label of the x axis, with its unit.
    pub x_label: String,
    /// Label of the y axis, with its unit.
    pub y_label: String,
    /// Logarithmic x axis (positive x only).
    pub log_x: bool,
    /// The series: a legend label and its (x, y) points, in drawing order.
    pub series: Vec<(String, Vec<(f64, f64)>)>,
    /// A second line under the title (what the figures were computed with), if any.
    pub caption: String,
    /// A label at each point of a series, in the series' order (e.g. "20 um"); none where
    /// empty.
    pub point_labels: Vec<Vec<String>>,
    /// Said in the plot when no series has a point.
    pub empty_note: String,
}

/// The legend's width: enough for the longest series name at the legend's 13 px text
/// (about 7 px a character), within bounds.
fn legend_px(series: &[(String, Vec<(f64, f64)>)]) -> u32 {
    let longest = series
        .iter()
        .map(|(n, _)| pretty(n).chars().count())
        .max()
        .unwrap_or(0);
    (44 + 7 * longest as u32).clamp(150, 340)
}

impl LineChart {
    /// Draws the chart (PNG with [`Canvas::save_png`](super::Canvas::save_png)).
    pub fn render(&self) -> Canvas {
        super::render(self)
    }

    fn finite(&self, points: &[(f64, f64)]) -> Vec<(f64, f64)> {
        let mut p: Vec<(f64, f64)> = points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite() && (!self.log_x || *x > 0.0))
            .collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        p
    }

    fn plot<DB: DrawingBackend, X>(
        &self,
        area: &DrawingArea<DB, Shift>,
        x: X,
        x_span: f64,
        y: std::ops::Range<f64>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
    where
        X: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
    {
        let span = y.end - y.start;
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(78)
            .build_cartesian_2d(x, y)?;
        chart
            .configure_mesh()
            .x_desc(pretty(&self.x_label))
            .y_desc(pretty(&self.y_label))
            .x_label_formatter(&|v| tick_label(snap(*v, x_span)))
            .y_label_formatter(&|v| tick_label(snap(*v, span)))
            .label_style((SANS, 13))
            .axis_desc_style((SANS, 14))
            .bold_line_style(RGBColor(225, 225, 225))
            .light_line_style(RGBColor(245, 245, 245))
            .draw()?;
        for (i, (_, points)) in self.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let p = self.finite(points);
            chart.draw_series(LineSeries::new(p.clone(), color.stroke_width(2)))?;
            chart.draw_series(p.iter().map(|&q| Circle::new(q, 4, color.filled())))?;
            if let Some(labels) = self.point_labels.get(i) {
                // Labels in the series' order, before sorting by x: match them by value.
                let raw: Vec<&(f64, f64)> = points.iter().collect();
                for (k, label) in labels.iter().enumerate() {
                    if let Some(&&q) = raw.get(k)
                        && q.0.is_finite()
                        && q.1.is_finite()
                    {
                        // Beside the marker, up and to the right of it.
                        chart.draw_series(std::iter::once(
                            EmptyElement::at(q)
                                + Text::new(
                                    pretty(label),
                                    (6, -15),
                                    (SANS, 11).into_font().color(&color),
                                ),
                        ))?;
                    }
                }
            }
        }
        Ok(())
    }
}

impl Picture for LineChart {
    fn size(&self) -> (u32, u32) {
        (880, 500)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let body = header(root, &self.title, &self.caption)?;
        let (w, _) = body.dim_in_pixel();
        let (plot, legend) = body.split_horizontally(w.saturating_sub(legend_px(&self.series)));
        let pts: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|(_, p)| self.finite(p))
            .collect();
        if pts.is_empty() {
            let note = if self.empty_note.is_empty() {
                "no points yet"
            } else {
                &self.empty_note
            };
            let (pw, ph) = plot.dim_in_pixel();
            plot.draw(&Text::new(
                pretty(note),
                (pw as i32 / 2 - 4 * note.len() as i32, ph as i32 / 2),
                (SANS, 15).into_font().color(&RGBColor(120, 120, 120)),
            ))?;
            return Ok(());
        }
        let fold = |f: fn(f64, f64) -> f64, init: f64, k: usize| {
            pts.iter()
                .map(|p| if k == 0 { p.0 } else { p.1 })
                .fold(init, f)
        };
        let (x0, x1) = (
            fold(f64::min, f64::INFINITY, 0),
            fold(f64::max, f64::NEG_INFINITY, 0),
        );
        let (y0, y1) = (
            fold(f64::min, f64::INFINITY, 1),
            fold(f64::max, f64::NEG_INFINITY, 1),
        );
        let y0 = y0.min(0.0);
        let y1 = if y1 > y0 {
            y1 + 0.06 * (y1 - y0)
        } else {
            y0 + 1.0
        };
        if self.log_x {
            let (a, b) = if x1 > x0 {
                (x0 / 1.15, x1 * 1.15)
            } else {
                (x0 / 2.0, x0 * 2.0)
            };
            // Ticks at 1, 2 and 5 of each decade, so a short range still has labels.
            let keys: Vec<f64> = (a.log10().floor() as i32..=b.log10().ceil() as i32)
                .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(e)))
                .filter(|v| *v >= a && *v <= b)
                .collect();
            // On a log axis no tick is a round-off away from zero.
            self.plot(&plot, (a..b).log_scale().with_key_points(keys), 0.0, y0..y1)?;
        } else {
            let pad = if x1 > x0 { 0.04 * (x1 - x0) } else { 0.5 };
            self.plot(&plot, (x0 - pad)..(x1 + pad), x1 - x0 + 2.0 * pad, y0..y1)?;
        }
        for (i, (name, _)) in self.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let y = 24 + 20 * i as i32;
            legend.draw(&Rectangle::new([(6, y - 4), (26, y + 2)], color.filled()))?;
            legend.draw(&Text::new(pretty(name), (34, y - 7), (SANS, 13)))?;
        }
        Ok(())
    }
}

/// Charts side by side, `columns` to a row, in one picture.
pub struct Panels<'a> {
    pub(crate) charts: &'a [LineChart],
    pub(crate) columns: usize,
}

impl Picture for Panels<'_> {
    fn size(&self) -> (u32, u32) {
        let (w, h) = LineChart::default().size();
        let columns = self.columns.max(1);
        let rows = self.charts.len().div_ceil(columns).max(1);
        (w * columns as u32, h * rows as u32)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let columns = self.columns.max(1);
        let rows = self.charts.len().div_ceil(columns).max(1);
        for (chart, area) in self.charts.iter().zip(root.split_evenly((rows, columns))) {
            chart.draw(&area)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chart_draws_its_series_and_writes_a_png_and_an_svg() {
        let chart = LineChart {
            title: "crater depth (um)".into(),
            x_label: "x".into(),
            y_label: "y (m^3)".into(),
            log_x: true,
            series: vec![("a".into(), vec![(0.1, 1.0), (1.0, 2.0), (3.0, 0.5)])],
            caption: "a caption".into(),
            point_labels: vec![vec!["60 um".into(), "40 um".into(), "20 um".into()]],
            ..Default::default()
        };
        let c = chart.render();
        // The first series' colour appears (markers and lines).
        let blue = [0u8, 114, 178];
        let found = (0..c.height).any(|y| (0..c.width).any(|x| c.pixel(x, y) == blue));
        assert!(found);
        let dir = std::env::temp_dir().join(format!("kerf-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("chart.png");
        super::super::save(&chart, &p, true).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let svg = std::fs::read_to_string(p.with_extension("svg")).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("µm") && svg.contains("m³"),
            "{svg}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn an_empty_chart_says_so() {
        let chart = LineChart {
            title: "nothing".into(),
            empty_note: "no finished cases in this group yet".into(),
            ..Default::default()
        };
        let svg = super::super::svg(&chart);
        assert!(svg.contains("no finished cases in this group yet"));
        // No axes: no tick labels.
        assert!(!svg.contains(">0.2<"));
    }
}
