//! SVG line plots (plotters' SVG backend: no font libraries needed).

use plotters::prelude::*;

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

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(0, 0, 0),
];

fn bounds<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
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

/// Font sizes in px of the 720 px wide plot: readable at the report's width
/// on a laptop screen and when printed (tick labels ≈ 9 pt on A4).
const CAPTION_PX: u32 = 22;
const AXIS_LABEL_PX: u32 = 18;
const TICK_PX: u32 = 16;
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

/// [`line_plot`] with x ranges shaded behind the curves, named in the legend
/// by `band_label`.
pub fn line_plot_with_bands(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    bands: &[Band],
    band_label: &str,
) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 420)).into_drawing_area();
        let fail = |e: &dyn std::fmt::Display| Error::Numerical(format!("plot '{title}': {e}"));
        root.fill(&WHITE).map_err(|e| fail(&e))?;
        let xs = bounds(series.iter().flat_map(|s| s.points.iter().map(|p| &p.0)));
        let ys = bounds(series.iter().flat_map(|s| s.points.iter().map(|p| &p.1)));
        let mut chart = ChartBuilder::on(&root)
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
        let shade = RGBColor(255, 200, 120).mix(0.35);
        for (i, b) in bands.iter().enumerate() {
            let (from, to) = (b.from.max(xs.0), b.to.min(xs.1));
            if to <= from {
                continue;
            }
            let drawn = chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(from, ys.0), (to, ys.1)],
                    shade.filled(),
                )))
                .map_err(|e| fail(&e))?;
            if i == 0 && !band_label.is_empty() {
                drawn.label(band_label).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 18, y + 6)], shade.filled())
                });
            }
        }
        for (i, s) in series.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let points = thin(&s.points).into_iter();
            let drawn = if s.dashed {
                chart.draw_series(DashedLineSeries::new(points, 6, 4, colour.stroke_width(2)))
            } else {
                chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))
            };
            drawn
                .map_err(|e| fail(&e))?
                .label(s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", LEGEND_PX))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| fail(&e))?;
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
}
