//! Plots of a spread: curves over a shaded envelope (the p5–p95 band of a
//! channel across a tolerance analysis' samples), and a tornado chart of
//! each input's effect either way.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::plots::{
    bounds, draw_legend, legend_layout, thin, Series, Swatch, AXIS_LABEL_PX, CAPTION_PX, COLOURS,
    LEGEND_LINE_PX, PLOT_HEIGHT, PLOT_WIDTH, TICK_PX,
};
use crate::error::{Error, Result};

/// A shaded envelope between two curves over the same x values.
pub struct Envelope<'a> {
    /// Legend label.
    pub label: &'a str,
    /// x values.
    pub x: &'a [f64],
    /// The lower edge at each x.
    pub lower: &'a [f64],
    /// The upper edge at each x.
    pub upper: &'a [f64],
}

fn fail(title: &str, e: &dyn std::fmt::Display) -> Error {
    Error::Numerical(format!("plot '{title}': {e}"))
}

/// An SVG document: `series` over the shaded `envelope`; axis labels carry
/// the units, the legend sits below the axes.
pub fn envelope_plot(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    envelope: &Envelope,
) -> Result<String> {
    let shade = RGBColor(31, 119, 180).mix(0.22);
    let mut entries: Vec<(&str, Swatch)> = vec![(envelope.label, Swatch::Band)];
    entries.extend(series.iter().enumerate().map(|(i, s)| {
        let colour = COLOURS[i % COLOURS.len()];
        (
            s.label,
            Swatch::Line {
                colour,
                dashed: s.dashed,
            },
        )
    }));
    let layout = legend_layout(&entries);
    let legend_lines = layout.last().map_or(0, |e| e.3 + 1);
    let lower = envelope
        .x
        .iter()
        .copied()
        .zip(envelope.lower.iter().copied());
    let upper = envelope
        .x
        .iter()
        .copied()
        .zip(envelope.upper.iter().copied());
    let polygon: Vec<(f64, f64)> = lower
        .chain(upper.rev())
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let mut svg = String::new();
    {
        let size = (PLOT_WIDTH, PLOT_HEIGHT + legend_lines * LEGEND_LINE_PX + 8);
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(title, &e))?;
        let (plot_area, legend_area) = root.split_vertically(PLOT_HEIGHT);
        let all_x = series.iter().flat_map(|s| s.points.iter().map(|p| &p.0));
        let all_y = series.iter().flat_map(|s| s.points.iter().map(|p| &p.1));
        let xs = bounds(all_x.chain(polygon.iter().map(|p| &p.0)));
        let ys = bounds(all_y.chain(polygon.iter().map(|p| &p.1)));
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(title, ("sans-serif", CAPTION_PX))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(84)
            .build_cartesian_2d(xs.0..xs.1, ys.0..ys.1)
            .map_err(|e| fail(title, &e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", TICK_PX))
            .axis_desc_style(("sans-serif", AXIS_LABEL_PX))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| fail(title, &e))?;
        if polygon.len() >= 3 {
            chart
                .draw_series(std::iter::once(Polygon::new(polygon, shade.filled())))
                .map_err(|e| fail(title, &e))?;
        }
        for (i, s) in series.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let points = thin(&s.points).into_iter();
            if s.dashed {
                chart.draw_series(DashedLineSeries::new(points, 6, 4, colour.stroke_width(2)))
            } else {
                chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))
            }
            .map_err(|e| fail(title, &e))?;
        }
        draw_legend(&legend_area, &layout, shade).map_err(|e| fail(title, &e))?;
        root.present().map_err(|e| fail(title, &e))?;
    }
    Ok(svg)
}

/// One bar of a tornado chart: what moves the quantity, and by how much at
/// the input's low and high ends.
pub struct Bar {
    /// The input, with its swing (`μ_k ± 20 %`).
    pub label: String,
    /// The quantity's change at the low end.
    pub low: f64,
    /// The quantity's change at the high end.
    pub high: f64,
}

/// Height of one tornado bar and the space for labels, px.
const BAR_PX: u32 = 34;
const LABEL_AREA_PX: u32 = 330;

/// An SVG tornado chart: one horizontal bar per input, largest first, from
/// its low-end change to its high-end change around zero.
pub fn tornado_plot(title: &str, x_label: &str, bars: &[Bar]) -> Result<String> {
    let low_colour = RGBColor(31, 119, 180);
    let high_colour = RGBColor(214, 39, 40);
    let n = bars.len().max(1);
    let height = 120 + BAR_PX * n as u32;
    let values: Vec<f64> = bars.iter().flat_map(|b| [b.low, b.high, 0.0]).collect();
    let xs = bounds(values.iter());
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (PLOT_WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(title, &e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", CAPTION_PX))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(LABEL_AREA_PX)
            .build_cartesian_2d(xs.0..xs.1, 0.0..n as f64)
            .map_err(|e| fail(title, &e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .disable_y_mesh()
            .y_labels(0)
            .label_style(("sans-serif", TICK_PX))
            .axis_desc_style(("sans-serif", AXIS_LABEL_PX))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| fail(title, &e))?;
        for (i, b) in bars.iter().enumerate() {
            let y = (n - i) as f64;
            // The low end's bar in the row's upper half, the high end's in
            // its lower half: both stay visible when they point the same way.
            let halves = [
                (b.low, low_colour, (y - 0.5, y - 0.15)),
                (b.high, high_colour, (y - 0.85, y - 0.5)),
            ];
            for (value, colour, (bottom, top)) in halves {
                if value.is_finite() && value != 0.0 {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(0.0, bottom), (value, top)],
                            colour.mix(0.8).filled(),
                        )))
                        .map_err(|e| fail(title, &e))?;
                }
            }
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (0.0, n as f64)],
                BLACK.stroke_width(1),
            )))
            .map_err(|e| fail(title, &e))?;
        let font = ("sans-serif", TICK_PX)
            .into_font()
            .into_text_style(&root)
            .pos(Pos::new(HPos::Right, VPos::Center));
        let plot_height = height as f64 - 48.0 - 12.0 - 12.0 - CAPTION_PX as f64 - 12.0;
        let top = 12.0 + CAPTION_PX as f64 + 12.0;
        for (i, b) in bars.iter().enumerate() {
            let y = top + plot_height * (i as f64 + 0.5) / n as f64;
            root.draw(&Text::new(
                b.label.clone(),
                (LABEL_AREA_PX as i32, y as i32),
                font.clone(),
            ))
            .map_err(|e| fail(title, &e))?;
        }
        root.present().map_err(|e| fail(title, &e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_envelope_and_the_bars_are_drawn() {
        let x = [0.0, 1.0, 2.0];
        let svg = envelope_plot(
            "band",
            "t (s)",
            "x (m)",
            &[Series {
                label: "target",
                points: vec![(0.0, 0.0), (2.0, 2.0)],
                dashed: false,
            }],
            &Envelope {
                label: "p5–p95 of the samples",
                x: &x,
                lower: &[0.0, 0.5, 1.5],
                upper: &[0.1, 1.5, 2.5],
            },
        )
        .unwrap();
        assert!(svg.contains("<polygon") && svg.contains("p5–p95 of the samples"));
        let bars = vec![
            Bar {
                label: "μ_k ± 20 %".into(),
                low: -1.0,
                high: 2.0,
            },
            Bar {
                label: "cut offset ± 0.3 mm".into(),
                low: 0.5,
                high: -0.5,
            },
        ];
        let t = tornado_plot("tornado", "RMS error change (mm)", &bars).unwrap();
        assert!(t.contains("μ_k ± 20 %") && t.matches("<rect").count() >= 4);
    }
}
