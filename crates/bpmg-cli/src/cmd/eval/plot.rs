//! `bpmg eval --plot`: response and TBF against threshold, one colour per method, filled marks
//! where a method connects every behaviour, hollow ones where some behaviour is unreachable.

use std::path::Path;

use anyhow::{Context, bail};
use bpmg_core::metrics::{Method, ThresholdResult};
use plotters::coord::Shift;
use plotters::prelude::*;

const SIZE: (u32, u32) = (1100, 460);

/// Reads one measure out of a Table 1 row.
type Measure = fn(&bpmg_core::metrics::DatasetSummary) -> Option<f64>;

fn colour(m: Method) -> RGBColor {
    match m {
        Method::Smg => RGBColor(200, 60, 40),
        Method::Bpmg => RGBColor(30, 100, 200),
        Method::BpmgPaper => RGBColor(40, 150, 80),
        Method::MotionMatching => RGBColor(150, 90, 180),
    }
}

/// Writes the chart to `path` (`.svg`, or `.png` with the text in egui's bundled font).
pub fn write(path: &Path, sweep: &[ThresholdResult], methods: &[Method]) -> anyhow::Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    // Text layout needs a font even for SVG: register egui's (bundled in the binary), so the
    // chart never depends on the system's fonts.
    plotters::style::register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
        .map_err(|_| anyhow::anyhow!("the bundled font did not load"))?;
    match ext.as_deref() {
        Some("svg") => {
            let root = SVGBackend::new(path, SIZE).into_drawing_area();
            draw(&root, sweep, methods)?;
            root.present().with_context(|| format!("writing {}", path.display()))?;
        }
        Some("png") => {
            // Bitmap text needs a font: register egui's (bundled in the binary) once.
            plotters::style::register_font(
                "sans-serif",
                FontStyle::Normal,
                epaint_default_fonts::UBUNTU_LIGHT,
            )
            .map_err(|_| anyhow::anyhow!("the bundled font did not load"))?;
            let root = BitMapBackend::new(path, SIZE).into_drawing_area();
            draw(&root, sweep, methods)?;
            root.present().with_context(|| format!("writing {}", path.display()))?;
        }
        _ => bail!("--plot {}: use a .svg or .png file name", path.display()),
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    sweep: &[ThresholdResult],
    methods: &[Method],
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
    let panels = root.split_evenly((1, 2));
    let series: [(&str, Measure); 2] =
        [("Response (frames at 60 fps)", |s| s.response), ("TBF (frames at 60 fps)", |s| s.tbf)];
    let (t_lo, t_hi) = sweep
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), r| (a.min(r.threshold), b.max(r.threshold)));
    let pad = ((t_hi - t_lo) * 0.05).max(0.005);
    for (panel, (title, get)) in panels.iter().zip(series) {
        let y_max = sweep
            .iter()
            .flat_map(|r| r.methods.iter().filter_map(|m| get(&m.summary)))
            .fold(1.0f64, f64::max)
            * 1.1;
        let mut chart = ChartBuilder::on(panel)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d((t_lo - pad) as f64..(t_hi + pad) as f64, 0.0..y_max)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc("threshold (fraction of rest height)")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        for &m in methods {
            let c = colour(m);
            let points: Vec<(f64, f64, bool)> = sweep
                .iter()
                .filter_map(|r| {
                    let mr = r.get(m)?;
                    let full = mr.summary.connected == mr.requests.behaviours.len();
                    Some((f64::from(r.threshold), get(&mr.summary)?, full))
                })
                .collect();
            chart
                .draw_series(LineSeries::new(points.iter().map(|&(x, y, _)| (x, y)), c.stroke_width(2)))
                .map_err(|e| anyhow::anyhow!("{e}"))?
                .label(m.key())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            // Filled: every behaviour connected; hollow: some behaviour unreachable.
            chart
                .draw_series(points.iter().map(|&(x, y, full)| {
                    Circle::new((x, y), 4, if full { c.filled() } else { c.stroke_width(1) })
                }))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    Ok(())
}
