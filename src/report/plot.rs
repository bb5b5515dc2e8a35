//! The error ladder's SVG plot: error against frame time on log-log axes, a series per setting,
//! with ticks a reader can read.

use std::ops::Range;
use std::path::Path;

use plotters::prelude::*;

use super::Rung;

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(23, 60, 120),
    RGBColor(255, 127, 14),
    RGBColor(140, 70, 20),
    RGBColor(44, 160, 44),
    RGBColor(20, 100, 60),
    RGBColor(120, 120, 120),
    RGBColor(214, 39, 40),
];

/// A log axis has no 0: values are held at 1e-6 or above.
fn positive(v: f64) -> f64 {
    v.max(1e-6)
}

/// The time and error axes: every rung's fastest to slowest frame and its RMSE, with a margin.
fn axis_ranges(rungs: &[Rung]) -> (Range<f64>, Range<f64>) {
    let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for r in rungs {
        let (fastest, slowest) = r.spread_ms();
        let y = positive(r.whole.rmse);
        (x_lo, x_hi) = (x_lo.min(positive(fastest)), x_hi.max(positive(slowest)));
        (y_lo, y_hi) = (y_lo.min(y), y_hi.max(y));
    }
    ((x_lo / 1.3)..(x_hi * 1.3), (y_lo / 1.3)..(y_hi * 1.3))
}

/// Each renderer and setting once, in the order the rungs first name them: one series each.
fn settings(rungs: &[Rung]) -> Vec<(String, String)> {
    let mut settings: Vec<(String, String)> = Vec::new();
    for r in rungs {
        let setting = (r.renderer.clone(), r.setting.clone());
        if !settings.contains(&setting) {
            settings.push(setting);
        }
    }
    settings
}

/// The caption's key to the points, `; hollow 80x60, filled 160x120`; empty for one size.
fn size_note(rungs: &[Rung]) -> String {
    let mut sizes: Vec<(u32, u32)> = Vec::new();
    for r in rungs {
        if !sizes.contains(&r.size) {
            sizes.push(r.size);
        }
    }
    sizes.sort_by_key(|&(w, h)| u64::from(w) * u64::from(h));
    match sizes.split_first() {
        Some((smallest, rest)) if !rest.is_empty() => format!(
            "; hollow {}x{}, filled {}",
            smallest.0,
            smallest.1,
            rest.iter()
                .map(|(w, h)| format!("{w}x{h}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        _ => String::new(),
    }
}

/// Error against time on log-log axes. Each setting has a colour and a line through its sizes;
/// a hollow point is the smallest size and a filled one each larger, at the median frame time,
/// with a whisker from the fastest to the slowest frame.
pub fn plot_ladder(rungs: &[Rung], path: &Path) -> Result<(), String> {
    let (x_range, y_range) = axis_ranges(rungs);
    let root = SVGBackend::new(path, (1000, 620)).into_drawing_area();
    let fail = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "error against run time; whiskers: fastest to slowest frame{}",
                size_note(rungs)
            ),
            ("sans-serif", 17),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            x_range
                .clone()
                .log_scale()
                .with_key_points(one_two_five_ticks(x_range.start, x_range.end)),
            y_range
                .clone()
                .log_scale()
                .with_key_points(one_two_five_ticks(y_range.start, y_range.end)),
        )
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("time per frame (ms)")
        .y_desc("RMSE against the reference, whole frame")
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(|e| fail(&e))?;
    for (i, (renderer, setting)) in settings(rungs).iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let mut ours: Vec<&Rung> = rungs
            .iter()
            .filter(|r| &r.renderer == renderer && &r.setting == setting)
            .collect();
        ours.sort_by_key(|r| u64::from(r.size.0) * u64::from(r.size.1));
        let point = |r: &Rung| (positive(r.median_ms()), positive(r.whole.rmse));
        chart
            .draw_series(LineSeries::new(
                ours.iter().map(|r| point(r)),
                colour.stroke_width(1),
            ))
            .map_err(|e| fail(&e))?;
        chart
            .draw_series(ours.iter().map(|r| {
                let (fastest, slowest) = r.spread_ms();
                let y = positive(r.whole.rmse);
                PathElement::new(
                    vec![(positive(fastest), y), (positive(slowest), y)],
                    colour.stroke_width(2),
                )
            }))
            .map_err(|e| fail(&e))?;
        let who = if renderer.starts_with("GPU") {
            "GPU"
        } else {
            "reference"
        };
        chart
            .draw_series(ours.iter().enumerate().map(|(k, r)| {
                let style = if k == 0 {
                    colour.stroke_width(2)
                } else {
                    colour.filled()
                };
                Circle::new(point(r), 5, style)
            }))
            .map_err(|e| fail(&e))?
            .label(format!("{who}: {setting}"))
            .legend(move |(x, y)| Circle::new((x, y), 5, colour.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

/// A tick of a log axis as a reader writes it: 0.01, 0.2, 15, 3e-5.
fn tick(value: f64) -> String {
    if value == 0.0 || !value.is_finite() {
        return format!("{value}");
    }
    let magnitude = value.abs().log10().floor();
    if !(-3.0..=5.0).contains(&magnitude) {
        return format!("{value:.0e}");
    }
    // Two significant digits, with no trailing zeros: 0.0100000000000001 reads 0.01.
    let decimals = (1.0 - magnitude).max(0.0) as usize;
    let text = format!("{value:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// Ticks at 1, 2 and 5 of every decade between `lo` and `hi`, so a log axis always reads.
fn one_two_five_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut ticks = Vec::new();
    let mut decade = 10f64.powf(lo.log10().floor());
    while decade <= hi {
        for step in [1.0, 2.0, 5.0] {
            let value = decade * step;
            if (lo..=hi).contains(&value) {
                ticks.push(value);
            }
        }
        decade *= 10.0;
    }
    ticks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_read_as_a_person_writes_them() {
        assert_eq!(
            one_two_five_ticks(0.3, 60.0),
            [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0]
        );
        let labels: Vec<String> = one_two_five_ticks(0.0009, 0.03)
            .into_iter()
            .map(tick)
            .collect();
        assert_eq!(labels, ["0.001", "0.002", "0.005", "0.01", "0.02"]);
        assert_eq!(tick(0.0100000000000001), "0.01");
        assert_eq!(tick(3e-5), "3e-5");
    }
}
