//! `bpmg eval --plot`: response and TBF against threshold, one colour per method, filled marks
//! where a method connects every behaviour, hollow ones where some behaviour is unreachable.

use std::path::Path;

use anyhow::{Context, bail};
use bpmg_core::metrics::{Method, SteeringRow, ThresholdResult};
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

/// A chart that draws on any backend.
trait Chart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static;
}

/// Renders `chart` to `path` (`.svg`, or `.png`), `size` pixels, with the text in egui's bundled
/// font so the chart never depends on the system's fonts.
fn render(path: &Path, size: (u32, u32), chart: &impl Chart) -> anyhow::Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    plotters::style::register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
        .map_err(|_| anyhow::anyhow!("the bundled font did not load"))?;
    match ext.as_deref() {
        Some("svg") => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            chart.draw(&root)?;
            root.present().with_context(|| format!("writing {}", path.display()))?;
        }
        Some("png") => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            chart.draw(&root)?;
            root.present().with_context(|| format!("writing {}", path.display()))?;
        }
        _ => bail!("--plot {}: use a .svg or .png file name", path.display()),
    }
    Ok(())
}

/// Writes the chart to `path` (`.svg`, or `.png` with the text in egui's bundled font).
pub fn write(path: &Path, sweep: &[ThresholdResult], methods: &[Method]) -> anyhow::Result<()> {
    struct Table1<'a>(&'a [ThresholdResult], &'a [Method]);
    impl Chart for Table1<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
        where
            DB::ErrorType: 'static,
        {
            draw(root, self.0, self.1)
        }
    }
    render(path, SIZE, &Table1(sweep, methods))
}

/// `bpmg eval --steering --plot`: per method, the goal's heading and the facing over the stick
/// scenario (degrees from the facing at the start; the goal unwrapped, the facing drawn on the
/// turn nearest the goal's, so it follows the goal across ±180°).
pub fn steering(path: &Path, rows: &[SteeringRow]) -> anyhow::Result<()> {
    struct Headings<'a>(&'a [SteeringRow]);
    impl Chart for Headings<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
        where
            DB::ErrorType: 'static,
        {
            draw_headings(root, self.0)
        }
    }
    anyhow::ensure!(!rows.is_empty(), "--plot: no method was steered");
    render(path, (SIZE.0, 60 + 240 * rows.len() as u32), &Headings(rows))
}

fn method_colour(name: &str) -> RGBColor {
    match name {
        "smg" => colour(Method::Smg),
        "mm" => colour(Method::MotionMatching),
        _ => colour(Method::Bpmg),
    }
}

fn draw_headings<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows: &[SteeringRow],
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{e}");
    root.fill(&WHITE).map_err(err)?;
    let root = root
        .titled("Steering: the goal's heading and the facing (degrees)", ("sans-serif", 20))
        .map_err(err)?;
    let panels = root.split_evenly((rows.len(), 1));
    for (panel, row) in panels.iter().zip(rows) {
        // The goal unwrapped (a change reads as the turn it asks for, not as a jump across
        // ±180°), the facing on the turn nearest it.
        let wrap = |d: f32| (d + 180.0).rem_euclid(360.0) - 180.0;
        let mut goal: Vec<(f64, f64)> = Vec::with_capacity(row.trace.len());
        let mut facing: Vec<(f64, f64)> = Vec::with_capacity(row.trace.len());
        let mut last: Option<(f32, f32)> = None;
        for p in &row.trace {
            let g = last.map_or(p[1], |(raw, unwrapped)| unwrapped + wrap(p[1] - raw));
            last = Some((p[1], g));
            goal.push((f64::from(p[0]), f64::from(g)));
            facing.push((f64::from(p[0]), f64::from(g + wrap(p[2] - g))));
        }
        let t_max = goal.last().map_or(1.0, |p| p.0).max(1.0);
        let (lo, hi) = goal
            .iter()
            .chain(&facing)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
        let (lo, hi) = if lo.is_finite() { (lo - 10.0, hi + 10.0) } else { (-180.0, 180.0) };
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!(
                    "{}: error mean {:.1}°, p95 {:.1}°, warp {:.0} %",
                    row.method,
                    row.heading_error_mean_deg,
                    row.heading_error_p95_deg,
                    100.0 * row.warp_share
                ),
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t_max, lo..hi)
            .map_err(err)?;
        chart.configure_mesh().x_desc("seconds").label_style(("sans-serif", 13)).draw().map_err(err)?;
        chart
            .draw_series(LineSeries::new(goal, BLACK.mix(0.6).stroke_width(2)))
            .map_err(err)?
            .label("goal")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6).stroke_width(2)));
        let c = method_colour(&row.method);
        chart
            .draw_series(LineSeries::new(facing, c.stroke_width(2)))
            .map_err(err)?
            .label("facing")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(err)?;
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
