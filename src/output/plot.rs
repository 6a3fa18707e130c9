//! PNG line plots for validation and studies (plotters, bitmap backend).

use plotters::prelude::*;
use std::path::Path;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Connected line.
    Line,
    /// Markers only (reference data).
    Points,
}

/// One named series of (x, y) points.
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
}

impl Series {
    /// Reference data drawn as points, those with x ≤ `x_max` (the range of the plot).
    pub fn reference(name: String, points: &[(f64, f64)], x_max: f64) -> Self {
        Series {
            name,
            points: points.iter().copied().filter(|p| p.0 <= x_max).collect(),
            style: Style::Points,
        }
    }
}

/// Axis scaling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear axes.
    Linear,
    /// Logarithmic x and y.
    LogLog,
}

/// Writes a plot of `series` to `path` (PNG, 900 × 600).
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    scale: Scale,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("plot {}: {e}", path.display());
    let pts = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !(x1 > x0) || !(y1 >= y0) {
        return Err(format!("plot {}: nothing to draw", path.display()));
    }
    if y1 == y0 {
        y1 = y0 + 1.0;
    }
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    use plotters::style::full_palette::{CYAN_800, GREEN_800, ORANGE_800};
    let palette = [BLUE, RED, GREEN_800, MAGENTA, CYAN_800, BLACK, ORANGE_800];
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .draw()
                .map_err(|e| err(&e))?;
            for (i, s) in series.iter().enumerate() {
                let color = palette[i % palette.len()];
                let data: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .collect();
                match s.style {
                    Style::Line => chart
                        .draw_series(LineSeries::new(data, color.stroke_width(2)))
                        .map_err(|e| err(&e))?
                        .label(s.name.clone())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        }),
                    Style::Points => chart
                        .draw_series(data.into_iter().map(|p| Circle::new(p, 4, color.filled())))
                        .map_err(|e| err(&e))?
                        .label(s.name.clone())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled())),
                };
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|e| err(&e))?;
        }};
    }
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60);
    match scale {
        Scale::Linear => {
            let pad = 0.05 * (y1 - y0);
            draw!(
                builder
                    .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
                    .map_err(|e| err(&e))?
            )
        }
        Scale::LogLog => {
            if !(x0 > 0.0 && y0 > 0.0) {
                return Err(format!(
                    "plot {}: log axes need positive values",
                    path.display()
                ));
            }
            draw!(
                builder
                    .build_cartesian_2d(
                        (x0 * 0.8..x1 * 1.25).log_scale(),
                        (y0 * 0.8..y1 * 1.25).log_scale()
                    )
                    .map_err(|e| err(&e))?
            )
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// One group of a scatter plot: legend label, colour and points.
pub struct Group {
    /// Legend label.
    pub name: String,
    /// Fill colour (RGB).
    pub color: (u8, u8, u8),
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
}

/// Writes a scatter plot of `groups` to `path` (PNG, the data's longer side 1100–1500 px, both
/// axes at one scale so that lengths are drawn alike), each point a disc whose diameter is `size`
/// in data units (at least one pixel).
pub fn scatter_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: &[Group],
    size: f64,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("plot {}: {e}", path.display());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in groups.iter().flat_map(|g| g.points.iter()) {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !(x1 >= x0 && y1 >= y0) {
        return Err(format!("plot {}: nothing to draw", path.display()));
    }
    let pad = size.max(1e-12);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    // One scale for both axes, the larger side at most 1100 (x) or 1500 (y) pixels.
    let (margin_x, margin_y) = (100.0, 110.0);
    let scale = (1100.0 / (x1 - x0)).min(1500.0 / (y1 - y0));
    let width = ((x1 - x0) * scale + margin_x).max(300.0) as u32;
    let height = ((y1 - y0) * scale + margin_y).max(300.0) as u32;
    let radius = ((size * scale / 2.0).round() as i32).max(1);
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()
        .map_err(|e| err(&e))?;
    for g in groups.iter().filter(|g| !g.points.is_empty()) {
        let color = RGBColor(g.color.0, g.color.1, g.color.2);
        chart
            .draw_series(
                g.points
                    .iter()
                    .map(|&p| Circle::new(p, radius, color.filled())),
            )
            .map_err(|e| err(&e))?
            .label(format!("{} ({})", g.name, g.points.len()))
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
