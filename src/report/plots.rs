//! SVG line plots (plotters' SVG backend: no font libraries needed).

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::error::{Error, Result};
use crate::shape::Domain;

/// One curve.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// (x, y) points in plot units.
    pub points: Vec<(f64, f64)>,
    /// Dashed (a model) or solid (a measurement).
    pub dashed: bool,
}

pub(super) const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(0, 0, 0),
];

pub(super) fn bounds<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// A shaded range of x behind the curves (the θ range a contact swept).
pub struct Band {
    /// Start of the band, in x units.
    pub from: f64,
    /// End of the band, in x units.
    pub to: f64,
}

/// Font sizes in px of the plot, drawn at 1:1 in the report's column: readable
/// on a laptop screen and when printed (tick labels ≈ 9 pt on A4).
pub(super) const CAPTION_PX: u32 = 22;
pub(super) const AXIS_LABEL_PX: u32 = 18;
pub(super) const TICK_PX: u32 = 16;
const LEGEND_PX: u32 = 16;

/// Most points drawn per curve: a long run's plot stays a few hundred kB
/// (the full series is in the CSV).
pub const MAX_PLOT_POINTS: usize = 4000;

/// The finite points of a curve, thinned to at most [`MAX_PLOT_POINTS`] by
/// keeping the lowest and highest point of each of `MAX_PLOT_POINTS / 2`
/// runs, in order, so peaks survive.
pub fn thin(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if finite.len() <= MAX_PLOT_POINTS {
        return finite;
    }
    let buckets = MAX_PLOT_POINTS / 2;
    let size = finite.len().div_ceil(buckets);
    finite
        .chunks(size)
        .flat_map(|c| {
            let lo = c
                .iter()
                .enumerate()
                .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1));
            let hi = c
                .iter()
                .enumerate()
                .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1));
            match (lo, hi) {
                (Some((i, a)), Some((j, b))) if i < j => vec![*a, *b],
                (Some((i, a)), Some((j, b))) if i > j => vec![*b, *a],
                (Some((_, a)), _) => vec![*a],
                _ => Vec::new(),
            }
        })
        .collect()
}

/// An SVG document with the given curves; axis labels carry the units.
pub fn line_plot(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> Result<String> {
    line_plot_with_bands(title, x_label, y_label, series, &[], "")
}

/// The plot's size in px: as wide as the report's column, so it is drawn
/// at 1:1 there (the page scales it down on a narrow screen).
pub const PLOT_WIDTH: u32 = 1060;
pub(super) const PLOT_HEIGHT: u32 = 440;
/// One legend line's height and the swatch's length, px.
pub(super) const LEGEND_LINE_PX: u32 = 26;
const SWATCH_PX: i32 = 32;

/// What a legend entry shows beside its label.
#[derive(Clone, Copy)]
pub(super) enum Swatch {
    Line { colour: RGBColor, dashed: bool },
    Band,
}

/// Legend entries laid out left to right below the chart, wrapping at the
/// plot's width: (label, swatch, x, line). Widths are estimated from the
/// label's length (0.52 em a character), which the SVG's sans-serif stays under.
pub(super) fn legend_layout<'a>(entries: &[(&'a str, Swatch)]) -> Vec<(&'a str, Swatch, i32, u32)> {
    let (mut x, mut line) = (12i32, 0u32);
    let mut out = Vec::new();
    for (label, swatch) in entries {
        let width =
            SWATCH_PX + 8 + (label.chars().count() as f64 * LEGEND_PX as f64 * 0.52) as i32 + 24;
        if x > 12 && x + width > PLOT_WIDTH as i32 {
            x = 12;
            line += 1;
        }
        out.push((*label, *swatch, x, line));
        x += width;
    }
    out
}

/// Draw the legend `layout` on `area` (below the chart, outside the data).
pub(super) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    layout: &[(&str, Swatch, i32, u32)],
    shade: RGBAColor,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", LEGEND_PX)
        .into_font()
        .into_text_style(area)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (label, swatch, x, line) in layout {
        let y = (*line * LEGEND_LINE_PX + LEGEND_LINE_PX / 2) as i32;
        match swatch {
            Swatch::Band => area.draw(&Rectangle::new(
                [(*x, y - 8), (x + SWATCH_PX, y + 8)],
                shade.filled(),
            ))?,
            Swatch::Line { colour, dashed } => {
                let pieces: Vec<(i32, i32)> = if *dashed {
                    vec![(0, 8), (12, 20), (24, SWATCH_PX)]
                } else {
                    vec![(0, SWATCH_PX)]
                };
                for (a, b) in pieces {
                    area.draw(&PathElement::new(
                        vec![(x + a, y), (x + b, y)],
                        colour.stroke_width(2),
                    ))?;
                }
            }
        }
        area.draw(&Text::new(
            label.to_string(),
            (x + SWATCH_PX + 8, y),
            font.clone(),
        ))?;
    }
    Ok(())
}

/// [`line_plot`] with x ranges shaded behind the curves, named in the legend
/// by `band_label`. The legend sits below the axes, so it covers no data.
pub fn line_plot_with_bands(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    bands: &[Band],
    band_label: &str,
) -> Result<String> {
    let shade = RGBColor(255, 200, 120).mix(0.35);
    let mut entries: Vec<(&str, Swatch)> = series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let colour = COLOURS[i % COLOURS.len()];
            (
                s.label,
                Swatch::Line {
                    colour,
                    dashed: s.dashed,
                },
            )
        })
        .collect();
    if !bands.is_empty() && !band_label.is_empty() {
        entries.push((band_label, Swatch::Band));
    }
    let layout = legend_layout(&entries);
    let legend_lines = layout.last().map_or(0, |e| e.3 + 1);
    let mut svg = String::new();
    {
        let size = (PLOT_WIDTH, PLOT_HEIGHT + legend_lines * LEGEND_LINE_PX + 8);
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let fail = |e: &dyn std::fmt::Display| Error::Numerical(format!("plot '{title}': {e}"));
        root.fill(&WHITE).map_err(|e| fail(&e))?;
        let (plot_area, legend_area) = root.split_vertically(PLOT_HEIGHT);
        let xs = bounds(series.iter().flat_map(|s| s.points.iter().map(|p| &p.0)));
        let ys = bounds(series.iter().flat_map(|s| s.points.iter().map(|p| &p.1)));
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(title, ("sans-serif", CAPTION_PX))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(84)
            .build_cartesian_2d(xs.0..xs.1, ys.0..ys.1)
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", TICK_PX))
            .axis_desc_style(("sans-serif", AXIS_LABEL_PX))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| fail(&e))?;
        for b in bands {
            let (from, to) = (b.from.max(xs.0), b.to.min(xs.1));
            if to > from {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(from, ys.0), (to, ys.1)],
                        shade.filled(),
                    )))
                    .map_err(|e| fail(&e))?;
            }
        }
        for (i, s) in series.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let points = thin(&s.points).into_iter();
            if s.dashed {
                chart.draw_series(DashedLineSeries::new(points, 6, 4, colour.stroke_width(2)))
            } else {
                chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))
            }
            .map_err(|e| fail(&e))?;
        }
        draw_legend(&legend_area, &layout, shade).map_err(|e| fail(&e))?;
        root.present().map_err(|e| fail(&e))?;
    }
    Ok(svg)
}

/// The contact-angle range `[from, to]` (rad, unwrapped) folded onto the
/// shape's `domain`: the whole domain once a closed wheel turns a full turn,
/// two intervals when the arc crosses the domain's end, clamped on an open
/// shape. Empty when nothing lies on the domain.
pub fn fold_onto(domain: &Domain, from: f64, to: f64) -> Vec<Band> {
    if !(from.is_finite() && to.is_finite()) || to < from {
        return Vec::new();
    }
    if !domain.closed {
        let (a, b) = (from.max(domain.from), to.min(domain.to));
        return if a <= b {
            vec![Band { from: a, to: b }]
        } else {
            Vec::new()
        };
    }
    let span = domain.span();
    if to - from >= span {
        return vec![Band {
            from: domain.from,
            to: domain.to,
        }];
    }
    let a = domain.wrap(from);
    let b = a + (to - from);
    if b <= domain.to {
        vec![Band { from: a, to: b }]
    } else {
        vec![
            Band {
                from: a,
                to: domain.to,
            },
            Band {
                from: domain.from,
                to: b - span,
            },
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_the_peaks_and_the_order() {
        let points: Vec<(f64, f64)> = (0..100_000)
            .map(|i| {
                (
                    i as f64,
                    if i == 54_321 {
                        9.0
                    } else {
                        (i as f64 * 1e-3).sin()
                    },
                )
            })
            .collect();
        let thinned = thin(&points);
        assert!(thinned.len() <= MAX_PLOT_POINTS);
        assert!(thinned.iter().any(|p| p.1 == 9.0), "the spike survives");
        assert!(thinned.windows(2).all(|w| w[0].0 < w[1].0), "in order");
        let short = vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0)];
        assert_eq!(thin(&short), vec![(0.0, 1.0), (2.0, 3.0)]);
    }

    /// The y of the `<text>` element holding `label` in an SVG document.
    fn text_y(svg: &str, label: &str) -> f64 {
        let end = svg.find(label).expect("label drawn");
        let open = svg[..end].rfind("<text").expect("in a text element");
        let tag = &svg[open..end];
        let y = tag.find(" y=\"").expect("y attribute") + 4;
        tag[y..y + tag[y..].find('"').expect("closed")]
            .parse()
            .expect("a number")
    }

    #[test]
    fn the_legend_sits_below_the_axes_and_wraps_within_the_width() {
        let labels: Vec<String> = (0..9)
            .map(|i| format!("achieved under load case number {i}"))
            .collect();
        let series: Vec<Series> = labels
            .iter()
            .map(|l| Series {
                label: l,
                points: vec![(0.0, 0.0), (1.0, 1.0)],
                dashed: true,
            })
            .collect();
        let svg = line_plot("t", "x", "y", &series).expect("plot");
        for l in &labels {
            assert!(text_y(&svg, l) > PLOT_HEIGHT as f64, "{l} below the axes");
        }
        let layout = legend_layout(
            &labels
                .iter()
                .map(|l| (l.as_str(), Swatch::Band))
                .collect::<Vec<_>>(),
        );
        assert!(
            layout.last().expect("entries").3 >= 2,
            "nine long labels take several lines"
        );
        assert!(
            layout.iter().all(|e| e.2 + 300 < PLOT_WIDTH as i32),
            "each starts inside the width"
        );
    }
}
