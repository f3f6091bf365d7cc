//! What every PNG plot of the CLI shares (plotters' bitmap backend): the font — egui's bundled
//! Ubuntu Light through ab_glyph, so no system fonts or fontconfig are needed —, the colours
//! and horizontal grouped bars.

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};

/// The font family plots use.
pub const FONT: &str = "sans-serif";
/// The first series' colour.
pub const BLUE: RGBColor = RGBColor(31, 119, 180);
/// The second series' colour.
pub const ORANGE: RGBColor = RGBColor(255, 127, 14);

/// Registers the bundled font under [`FONT`]; call before drawing.
pub fn register_plot_font() -> Result<()> {
    register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT).map_err(|_| anyhow!("the bundled plot font is invalid"))
}

/// A plotters error as the CLI reports it.
pub fn plot_error(error: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("cannot draw the plot: {error}")
}

/// Horizontal grouped bars, one row per name: `values[i]` = (first, second) bar.
pub fn grouped_bars(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    x_desc: &str,
    names: &[String],
    values: &[(Option<f64>, Option<f64>)],
    legend: [&str; 2],
    x_range: (f64, f64),
) -> Result<()> {
    area.fill(&WHITE).map_err(plot_error)?;
    let n = names.len().max(1) as f64;
    let mut chart = ChartBuilder::on(area)
        .margin(20)
        .margin_left(260)
        .x_label_area_size(45)
        .caption(title, (FONT, 22))
        .build_cartesian_2d(x_range.0..x_range.1, n..0.0)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .disable_y_axis()
        .x_desc(x_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(plot_error)?;
    let clamp = |v: f64| v.clamp(x_range.0, x_range.1);
    // A bar beyond the axis is cut at its end and labelled with its true value.
    let clipped_style = TextStyle::from((FONT, 13).into_font()).color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, (first, second)) in values.iter().enumerate() {
        let y = i as f64;
        for (value, (top, bottom), colour) in [(first, (0.1, 0.45), BLUE), (second, (0.5, 0.85), ORANGE)] {
            let Some(v) = value else { continue };
            chart
                .draw_series(std::iter::once(Rectangle::new([(clamp(0.0), y + top), (clamp(*v), y + bottom)], colour.filled())))
                .map_err(plot_error)?;
            if *v < x_range.0 || *v > x_range.1 {
                let (px, py) = chart.backend_coord(&(clamp(*v), y + f64::midpoint(top, bottom)));
                let offset = if *v < x_range.0 { 4 } else { -70 };
                area.draw(&Text::new(format!("cut: {v:.2}"), (px + offset, py), clipped_style.clone())).map_err(plot_error)?;
            }
        }
    }
    let style = TextStyle::from((FONT, 15).into_font()).pos(Pos::new(HPos::Right, VPos::Center));
    for (i, name) in names.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(x_range.0, i as f64 + 0.5));
        area.draw(&Text::new(name.clone(), (px - 8, py), style.clone())).map_err(plot_error)?;
    }
    // The legend sits in the bottom-left corner, clear of the caption and the axis title.
    let legend_style = TextStyle::from((FONT, 16).into_font());
    let bottom = i32::try_from(area.dim_in_pixel().1).unwrap_or(i32::MAX) - 26;
    for (k, (label, colour)) in (0i32..).zip(legend.iter().zip([BLUE, ORANGE])) {
        let x = 20 + 230 * k;
        area.draw(&Rectangle::new([(x, bottom + 2), (x + 18, bottom + 18)], colour.filled())).map_err(plot_error)?;
        area.draw(&Text::new((*label).to_owned(), (x + 24, bottom + 1), legend_style.clone())).map_err(plot_error)?;
    }
    Ok(())
}

/// The height of a grouped-bar plot with `count` rows.
pub fn rows_height(count: usize) -> u32 {
    (140 + 26 * count) as u32
}
