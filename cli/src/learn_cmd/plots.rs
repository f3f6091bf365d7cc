//! PNG plots of the learning report with plotters' bitmap backend. Text uses egui's bundled
//! Ubuntu Light font through ab_glyph, so no system fonts or fontconfig are needed.

use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;
use umbra_library::report::{DomainReport, LearnReport, ModelSummary, SimilarityMatrix, Timeline};

use crate::plots::{BLUE, FONT, grouped_bars, plot_error, register_plot_font, rows_height};

const RED_LINE: RGBColor = RGBColor(214, 39, 40);
const GREEN_LINE: RGBColor = RGBColor(44, 160, 44);

/// Draws every plot the report has data for into `directory`; returns (domain, kind, file).
pub fn write_all(report: &LearnReport, directory: &Path) -> Result<Vec<(String, String, String)>> {
    register_plot_font()?;
    let mut written = Vec::new();
    for domain in &report.domains {
        let mut emit = |kind: &str, draw: &dyn Fn(&Path) -> Result<()>| -> Result<()> {
            let file = format!("{}_{kind}.png", domain.name);
            draw(&directory.join(&file))?;
            written.push((domain.name.clone(), kind.to_owned(), file));
            Ok(())
        };
        if let Some(timeline) = domain.discretization.as_ref().and_then(|d| d.timeline.as_ref()) {
            emit("label_timeline", &|path| label_timeline(timeline, path))?;
        }
        if let Some(matrix) = &domain.similarity {
            emit("similarity_matrix", &|path| similarity_matrix(matrix, path))?;
        }
        if domain.action_models.iter().any(|m| m.r2_mean.is_some()) {
            emit("r2_bars", &|path| r2_bars(domain, path))?;
        }
        if domain.action_models.iter().any(|m| m.tree_accuracy.is_some()) {
            emit("precondition_accuracy", &|path| precondition_bars(domain, path))?;
        }
    }
    Ok(written)
}

/// Fig 5.5: per axis θ̂ (red), θ̄ (blue), ±h and ±l, and the labels scaled to the panel.
fn label_timeline(timeline: &Timeline, path: &Path) -> Result<()> {
    let root = BitMapBackend::new(path, (1400, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let (title, body) = root.split_vertically(50);
    title
        .draw(&Text::new(
            format!("Hysteresis thresholding (Alg 1) on {}: smoothed gradient blue, gradient red, ±h dashed, ±l dotted; labels: Alg 1 black, truth green", timeline.demo),
            (20, 15),
            (FONT, 20).into_font(),
        ))
        .map_err(plot_error)?;
    let panels = body.split_evenly((3, 1));
    let (t0, t1) = (timeline.time_secs.first().copied().unwrap_or(0.0), timeline.time_secs.last().copied().unwrap_or(1.0));
    for (axis, panel) in timeline.axes.iter().zip(&panels) {
        let name = ["x (depth)", "y (horizontal)", "z (vertical)"][panels.iter().position(|p| std::ptr::eq(p, panel)).unwrap_or(0)];
        let to_mm = |v: f64| v * 1000.0;
        let peak = axis.gradient.iter().chain(&axis.smoothed).fold(timeline.thresholds[0], |m, v| m.max(v.abs()));
        let y = to_mm(peak) * 1.3;
        let mut chart = ChartBuilder::on(panel)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .caption(name, (FONT, 18))
            .build_cartesian_2d(t0..t1, -y..y)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("mm per stride")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_error)?;
        let series = |values: &[f64]| -> Vec<(f64, f64)> { timeline.time_secs.iter().zip(values).map(|(t, v)| (*t, to_mm(*v))).collect() };
        chart.draw_series(LineSeries::new(series(&axis.gradient), RED_LINE.mix(0.6).stroke_width(1))).map_err(plot_error)?;
        chart.draw_series(LineSeries::new(series(&axis.smoothed), BLUE.stroke_width(2))).map_err(plot_error)?;
        for (threshold, dash) in [(timeline.thresholds[0], 10), (timeline.thresholds[1], 3)] {
            for sign in [1.0, -1.0] {
                let level = sign * to_mm(threshold);
                chart
                    .draw_series(DashedLineSeries::new(vec![(t0, level), (t1, level)], dash, dash, BLACK.mix(0.5).stroke_width(1)))
                    .map_err(plot_error)?;
            }
        }
        let labels = |values: &[i8], scale: f64| -> Vec<(f64, f64)> {
            timeline.time_secs.iter().zip(values).map(|(t, l)| (*t, f64::from(*l) * scale)).collect()
        };
        chart.draw_series(LineSeries::new(labels(&axis.truth, y * 0.85), GREEN_LINE.stroke_width(3))).map_err(plot_error)?;
        chart.draw_series(LineSeries::new(labels(&axis.predicted, y * 0.8), BLACK.stroke_width(2))).map_err(plot_error)?;
    }
    root.present().map_err(plot_error)?;
    Ok(())
}

/// A dark-to-bright colour map (black → purple → orange → yellow) for scores in [0, 1].
fn heat(value: f64) -> RGBColor {
    let stops = [(0.0, (0u8, 0u8, 4u8)), (0.3, (87, 16, 110)), (0.6, (188, 55, 84)), (0.8, (249, 142, 9)), (1.0, (252, 255, 164))];
    let v = value.clamp(0.0, 1.0);
    for pair in stops.windows(2) {
        let ((a, ca), (b, cb)) = (pair[0], pair[1]);
        if v <= b {
            let f = (v - a) / (b - a);
            let mix = |x: u8, y: u8| u8::try_from((f64::from(x) + f * (f64::from(y) - f64::from(x))).round() as i64).unwrap_or(u8::MAX);
            return RGBColor(mix(ca.0, cb.0), mix(ca.1, cb.1), mix(ca.2, cb.2));
        }
    }
    RGBColor(252, 255, 164)
}

/// Fig 5.13: the scoring matrix as a heat map with the best alignments drawn on it.
fn similarity_matrix(matrix: &SimilarityMatrix, path: &Path) -> Result<()> {
    let root = BitMapBackend::new(path, (1000, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_error)?;
    let (rows, cols) = (matrix.lengths[0] as f64, matrix.lengths[1] as f64);
    let mut chart = ChartBuilder::on(&root)
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .caption(format!("Scoring matrix H: {} (rows) vs {} (columns)", matrix.a, matrix.b), (FONT, 22))
        .build_cartesian_2d(0.0..cols, rows..0.0)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("action index in {}", matrix.b))
        .y_desc(format!("action index in {}", matrix.a))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(plot_error)?;
    let max = matrix.cells.iter().copied().max().unwrap_or(1).max(1);
    let (block_rows, block_cols) = (rows / matrix.shape[0] as f64, cols / matrix.shape[1] as f64);
    chart
        .draw_series(matrix.cells.iter().enumerate().map(|(index, &value)| {
            let (r, c) = ((index / matrix.shape[1]) as f64, (index % matrix.shape[1]) as f64);
            let colour = heat((f64::from(value) / f64::from(max)).sqrt());
            Rectangle::new([(c * block_cols, r * block_rows), ((c + 1.0) * block_cols, (r + 1.0) * block_rows)], colour.filled())
        }))
        .map_err(plot_error)?;
    for (score, start, end) in &matrix.alignments {
        chart
            .draw_series(LineSeries::new(
                vec![(start[1] as f64, start[0] as f64), (end[1] as f64, end[0] as f64)],
                RED_LINE.stroke_width(3),
            ))
            .map_err(plot_error)?
            .label(format!("score {score}"));
    }
    root.present().map_err(plot_error)?;
    Ok(())
}

/// Fig 5.19: mean and median R² of the effect regressions per action.
fn r2_bars(domain: &DomainReport, path: &Path) -> Result<()> {
    let models: Vec<&ModelSummary> = domain.action_models.iter().chain(domain.idle.iter()).filter(|m| m.r2_mean.is_some()).collect();
    let root = BitMapBackend::new(path, (1100, rows_height(models.len()))).into_drawing_area();
    let names: Vec<String> = models.iter().map(|m| m.name.clone()).collect();
    let values: Vec<(Option<f64>, Option<f64>)> = models.iter().map(|m| (m.r2_mean, m.r2_median)).collect();
    let low = values.iter().filter_map(|v| v.0.into_iter().chain(v.1).reduce(f64::min)).fold(0.0f64, f64::min).max(-1.0);
    grouped_bars(
        &root,
        &format!("Effect models of `{}`: R² over t = 1..t_max (test data)", domain.name),
        "R²",
        &names,
        &values,
        ["mean R²", "median R²"],
        (low, 1.0),
    )?;
    root.present().map_err(plot_error)?;
    Ok(())
}

/// Fig 5.17: balanced accuracy of decision trees and logistic regression per action.
fn precondition_bars(domain: &DomainReport, path: &Path) -> Result<()> {
    let models: Vec<&ModelSummary> = domain.action_models.iter().filter(|m| m.tree_accuracy.is_some()).collect();
    let root = BitMapBackend::new(path, (1100, rows_height(models.len()))).into_drawing_area();
    let names: Vec<String> = models.iter().map(|m| m.name.clone()).collect();
    let values: Vec<(Option<f64>, Option<f64>)> = models.iter().map(|m| (m.tree_accuracy, m.logistic_accuracy)).collect();
    grouped_bars(
        &root,
        &format!("Preconditions of `{}`: balanced accuracy (test data)", domain.name),
        "balanced accuracy",
        &names,
        &values,
        ["decision tree", "logistic regression"],
        (0.0, 1.0),
    )?;
    root.present().map_err(plot_error)?;
    Ok(())
}
