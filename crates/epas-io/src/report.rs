//! The HTML report of `check --report DIR`: one self-contained page (inline SVG, no scripts, no
//! external files) with the plots a tuner looks at — the hysteresis loop over its baseline, the
//! metric bars against their target bands, the sweep's frequency responses and the
//! sine-with-dwell yaw rates — and the verdict table. It opens in any browser.

use std::fmt::Write as _;

use crate::check::{CheckReport, MetricCheck, xml_escape as escape};
use epas_core::plot_data::{PlotData, Series};

/// Plot size in SVG user units (CSS pixels).
const WIDTH: f64 = 560.0;
const HEIGHT: f64 = 320.0;
const MARGIN_LEFT: f64 = 64.0;
const MARGIN_RIGHT: f64 = 16.0;
const MARGIN_TOP: f64 = 28.0;
const MARGIN_BOTTOM: f64 = 44.0;
/// The working setup's colour and the baseline's.
const CURRENT: &str = "#1f77b4";
const BASELINE: &str = "#999999";
const FAIL: &str = "#d62728";
const PASS: &str = "#2ca02c";

/// One drawn line of an x–y plot.
struct Line<'a> {
    points: &'a [[f64; 2]],
    colour: &'a str,
    label: String,
    dashed: bool,
}

/// Round tick steps (1, 2, 5 × 10ⁿ) giving about `count` ticks over `[lo, hi]`.
fn ticks(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return vec![lo];
    }
    let raw = span / count.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// The finite range of `values`, widened by 5 % (and around a single value).
fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    Some((lo - pad, hi + pad))
}

/// An x–y plot with axes, ticks, labels and a legend; `log_x` for frequency axes.
fn xy_plot(title: &str, x_label: &str, y_label: &str, lines: &[Line<'_>], log_x: bool) -> String {
    let fx = |x: f64| if log_x { x.max(1e-12).log10() } else { x };
    let xr = range(lines.iter().flat_map(|l| l.points.iter().map(|p| fx(p[0]))));
    let yr = range(lines.iter().flat_map(|l| l.points.iter().map(|p| p[1])));
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{HEIGHT}\" \
         viewBox=\"0 0 {WIDTH} {HEIGHT}\" role=\"img\" aria-label=\"{}\">\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\
         <text x=\"{}\" y=\"18\" font-size=\"14\" font-weight=\"bold\" text-anchor=\"middle\">{}</text>",
        escape(title),
        WIDTH / 2.0,
        escape(title)
    );
    let (Some((x0, x1)), Some((y0, y1))) = (xr, yr) else {
        let _ = write!(
            svg,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" fill=\"{FAIL}\">no data</text></svg>",
            WIDTH / 2.0,
            HEIGHT / 2.0
        );
        return svg;
    };
    let (pw, ph) = (
        WIDTH - MARGIN_LEFT - MARGIN_RIGHT,
        HEIGHT - MARGIN_TOP - MARGIN_BOTTOM,
    );
    let sx = |x: f64| MARGIN_LEFT + (fx(x) - x0) / (x1 - x0) * pw;
    let sy = |y: f64| MARGIN_TOP + (y1 - y) / (y1 - y0) * ph;
    let _ = write!(
        svg,
        "<rect x=\"{MARGIN_LEFT}\" y=\"{MARGIN_TOP}\" width=\"{pw}\" height=\"{ph}\" \
         fill=\"none\" stroke=\"#444\"/>"
    );
    let x_ticks: Vec<f64> = if log_x {
        // 1, 2, 5 × 10ⁿ inside the decades shown (x0, x1 are log10 values here).
        let decades = (x0.floor() as i32)..=(x1.ceil() as i32);
        decades
            .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(e)))
            .filter(|x| (x0..=x1).contains(&x.log10()))
            .collect()
    } else {
        ticks(x0, x1, 6)
    };
    for x in x_ticks {
        let px = sx(x);
        let _ = write!(
            svg,
            "<line x1=\"{px:.1}\" y1=\"{MARGIN_TOP}\" x2=\"{px:.1}\" y2=\"{:.1}\" stroke=\"#eee\"/>\
             <text x=\"{px:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{}</text>",
            MARGIN_TOP + ph,
            MARGIN_TOP + ph + 14.0,
            tick_text(x)
        );
    }
    for y in ticks(y0, y1, 5) {
        let py = sy(y);
        let _ = write!(
            svg,
            "<line x1=\"{MARGIN_LEFT}\" y1=\"{py:.1}\" x2=\"{:.1}\" y2=\"{py:.1}\" stroke=\"#eee\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\">{}</text>",
            MARGIN_LEFT + pw,
            MARGIN_LEFT - 4.0,
            py + 4.0,
            tick_text(y)
        );
    }
    let _ = write!(
        svg,
        "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">{}</text>\
         <text transform=\"translate(14 {:.1}) rotate(-90)\" font-size=\"12\" text-anchor=\"middle\">{}</text>",
        MARGIN_LEFT + pw / 2.0,
        HEIGHT - 8.0,
        escape(x_label),
        MARGIN_TOP + ph / 2.0,
        escape(y_label)
    );
    for (i, line) in lines.iter().enumerate() {
        let mut d = String::new();
        for (k, p) in line.points.iter().enumerate() {
            if p[0].is_finite() && p[1].is_finite() {
                let _ = write!(
                    d,
                    "{}{:.1},{:.1}",
                    if k == 0 { "M" } else { " L" },
                    sx(p[0]),
                    sy(p[1])
                );
            }
        }
        let dash = if line.dashed {
            " stroke-dasharray=\"5 3\""
        } else {
            ""
        };
        let _ = write!(
            svg,
            "<path d=\"{d}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"{dash}/>",
            line.colour
        );
        if !line.label.is_empty() {
            let ly = MARGIN_TOP + 14.0 + 14.0 * i as f64;
            let _ = write!(
                svg,
                "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{}\" stroke-width=\"2\"{dash}/>\
                 <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">{}</text>",
                MARGIN_LEFT + 8.0,
                ly - 4.0,
                MARGIN_LEFT + 28.0,
                ly - 4.0,
                line.colour,
                MARGIN_LEFT + 32.0,
                ly,
                escape(&line.label)
            );
        }
    }
    svg.push_str("</svg>");
    svg
}

fn tick_text(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".to_owned()
        } else {
            s.to_owned()
        }
    }
}

/// The metric bars: per metric a row with its target band (green), the value (a dot: red when
/// it fails the gate, blue when it passes) and the baseline (a grey tick).
fn bars_plot(metrics: &[MetricCheck]) -> String {
    let row = 18.0;
    let (label_w, plot_w) = (210.0, 300.0);
    let height = MARGIN_TOP + row * metrics.len() as f64 + 10.0;
    let width = label_w + plot_w + 120.0;
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" \
         viewBox=\"0 0 {width} {height}\" role=\"img\" aria-label=\"Metric bars\">\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\
         <text x=\"{}\" y=\"18\" font-size=\"14\" font-weight=\"bold\" text-anchor=\"middle\">Metrics against their target bands</text>",
        width / 2.0
    );
    for (i, m) in metrics.iter().enumerate() {
        let y = MARGIN_TOP + row * i as f64;
        let values = [m.target_min, m.target_max, m.value, m.baseline];
        let Some((lo, hi)) = range(values.iter().flatten().copied()) else {
            continue;
        };
        let sx = |v: f64| label_w + (v - lo) / (hi - lo) * plot_w;
        let name: String = m.name.chars().take(30).collect();
        let _ = write!(
            svg,
            "<text x=\"4\" y=\"{:.1}\" font-size=\"11\">{} {}</text>\
             <line x1=\"{label_w}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"#ddd\"/>",
            y + 12.0,
            escape(&m.id),
            escape(&name),
            y + 8.0,
            label_w + plot_w,
            y + 8.0
        );
        let band_lo = m.target_min.unwrap_or(lo);
        let band_hi = m.target_max.unwrap_or(hi);
        if m.target_min.is_some() || m.target_max.is_some() {
            let _ = write!(
                svg,
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"12\" fill=\"{PASS}\" fill-opacity=\"0.25\"/>",
                sx(band_lo),
                y + 2.0,
                (sx(band_hi) - sx(band_lo)).max(1.0)
            );
        }
        if let Some(b) = m.baseline {
            let _ = write!(
                svg,
                "<line x1=\"{0:.1}\" y1=\"{1:.1}\" x2=\"{0:.1}\" y2=\"{2:.1}\" stroke=\"{BASELINE}\" stroke-width=\"3\"/>",
                sx(b),
                y + 1.0,
                y + 15.0
            );
        }
        let colour = if m.failures.is_empty() { CURRENT } else { FAIL };
        let text = match m.value {
            Some(v) => {
                let _ = write!(
                    svg,
                    "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"5\" fill=\"{colour}\"/>",
                    sx(v),
                    y + 8.0
                );
                format!("{} {}", tick_text(v), m.unit)
            }
            None => "refused".to_owned(),
        };
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" fill=\"{colour}\">{}</text>",
            label_w + plot_w + 6.0,
            y + 12.0,
            escape(&text)
        );
    }
    svg.push_str("</svg>");
    svg
}

fn series_line<'a>(s: &'a Series, colour: &'a str, label: &str, dashed: bool) -> Line<'a> {
    Line {
        points: &s.points,
        colour,
        label: label.to_owned(),
        dashed,
    }
}

/// The report page of `report`, with the plots of the checked setup and of its baseline.
pub fn html(report: &CheckReport, plots: &PlotData, baseline: Option<&PlotData>) -> String {
    let mut page = page_header(report);
    page.push_str("<div class=\"plots\">\n");
    push_plots(&mut page, report, plots, baseline);
    page.push_str("\n</div>\n");
    push_metrics_table(&mut page, report);
    push_failed_cases(&mut page, report);
    page.push_str("</body></html>\n");
    page
}

/// The page up to its plots: the head with the style, and the verdict line.
fn page_header(report: &CheckReport) -> String {
    let mut page = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>epas-tuner check</title>\
         <style>body{font-family:sans-serif;margin:16px;max-width:1200px}\
         .plots{display:flex;flex-wrap:wrap;gap:12px}\
         table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:2px 6px}\
         .fail{color:#d62728}.pass{color:#2ca02c}</style></head><body>\n",
    );
    let verdict = if report.passed {
        "<span class=\"pass\">passed</span>"
    } else {
        "<span class=\"fail\">FAILED</span>"
    };
    let _ = writeln!(
        page,
        "<h1>epas-tuner check: {verdict}</h1><p>Preset <b>{}</b>{}; {} of {} metrics and {} of {} \
         cases fail; J = {}.</p>",
        escape(&report.preset),
        report.baseline.as_ref().map_or(String::new(), |b| format!(
            ", baseline <b>{}</b>",
            escape(b)
        )),
        report.failed_metrics,
        report.metrics.len(),
        report.failed_cases,
        report.cases.len(),
        report.cost.map_or("—".to_owned(), |c| format!("{c:.5}"))
    );
    page
}

/// The plots, each checked over its baseline where there is one: the hysteresis, the metric
/// bars, the three frequency responses and the sine-with-dwell runs.
fn push_plots(
    page: &mut String,
    report: &CheckReport,
    plots: &PlotData,
    baseline: Option<&PlotData>,
) {
    // The hysteresis over its baseline.
    let mut loops = Vec::new();
    if let Some(b) = baseline.and_then(|b| b.hysteresis.as_ref()) {
        loops.push(series_line(b, BASELINE, "baseline", true));
    }
    if let Some(h) = &plots.hysteresis {
        loops.push(series_line(h, CURRENT, "checked", false));
    }
    page.push_str(&xy_plot(
        "Hysteresis OC-100-ay3 (SWT over SWA)",
        "SWA [deg]",
        "SWT [N·m]",
        &loops,
        false,
    ));
    page.push('\n');
    page.push_str(&bars_plot(&report.metrics));
    page.push('\n');
    for (title, unit, pick) in [
        (
            "Yaw-rate response FS-100-ay3 (gain)",
            "gain [(deg/s)/deg]",
            (|p: &PlotData| p.yaw_response.as_ref().map(|r| r.gain.clone()))
                as fn(&PlotData) -> Option<Vec<[f64; 2]>>,
        ),
        (
            "Yaw-rate response FS-100-ay3 (phase)",
            "phase [deg]",
            |p: &PlotData| p.yaw_response.as_ref().map(|r| r.phase_deg.clone()),
        ),
        (
            "Lateral-acceleration response FS-100-ay3 (gain)",
            "gain [g/100 deg]",
            |p: &PlotData| p.ay_response.as_ref().map(|r| r.gain.clone()),
        ),
    ] {
        let current = pick(plots);
        let base = baseline.and_then(pick);
        let mut lines = Vec::new();
        if let Some(b) = &base {
            lines.push(Line {
                points: b,
                colour: BASELINE,
                label: "baseline".to_owned(),
                dashed: true,
            });
        }
        if let Some(c) = &current {
            lines.push(Line {
                points: c,
                colour: CURRENT,
                label: "checked".to_owned(),
                dashed: false,
            });
        }
        page.push_str(&xy_plot(title, "frequency [Hz]", unit, &lines, true));
        page.push('\n');
    }
    let swd: Vec<Line<'_>> = plots
        .swd_yaw_rate
        .iter()
        .enumerate()
        .map(|(i, s)| Line {
            points: &s.points,
            colour: CURRENT,
            label: if i == 0 {
                format!("{} runs", plots.swd_yaw_rate.len())
            } else {
                String::new()
            },
            dashed: false,
        })
        .collect();
    page.push_str(&xy_plot(
        "Sine with dwell: yaw rate",
        "time [s]",
        "yaw rate [deg/s]",
        &swd,
        false,
    ));
}

/// The metrics table: value, target, weight, baseline and verdict of each.
fn push_metrics_table(page: &mut String, report: &CheckReport) {
    page.push_str(
        "<h2>Metrics</h2><table><tr><th>id</th><th>metric</th><th>value</th>\
         <th>target</th><th>weight</th><th>baseline</th><th>verdict</th></tr>\n",
    );
    let num = |v: Option<f64>| v.map_or("—".to_owned(), tick_text);
    for m in &report.metrics {
        let verdict = if m.failures.is_empty() {
            "<span class=\"pass\">ok</span>".to_owned()
        } else {
            format!(
                "<span class=\"fail\">{}</span>",
                escape(&m.failures.join("; "))
            )
        };
        let _ = writeln!(
            page,
            "<tr><td>{}</td><td>{}</td><td>{} {}</td><td>{} … {}</td><td>{}</td><td>{}</td><td>{verdict}</td></tr>",
            escape(&m.id),
            escape(&m.name)
                + &m.note
                    .as_deref()
                    .map_or_else(String::new, |n| format!("<br><small>{}</small>", escape(n))),
            num(m.value),
            escape(&m.unit),
            num(m.target_min),
            num(m.target_max),
            m.weight,
            num(m.baseline)
        );
    }
    page.push_str("</table>\n");
}

/// The cases that failed, with why (nothing when none did).
fn push_failed_cases(page: &mut String, report: &CheckReport) {
    let failed: Vec<_> = report.cases.iter().filter(|c| !c.ok).collect();
    if !failed.is_empty() {
        page.push_str("<h2>Failed cases</h2><ul>\n");
        for c in failed {
            let _ = writeln!(
                page,
                "<li>{}: {}</li>",
                escape(&c.id),
                escape(c.error.as_deref().unwrap_or("failed"))
            );
        }
        page.push_str("</ul>\n");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside_the_range() {
        assert_eq!(ticks(0.0, 10.0, 5), [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(ticks(-0.3, 0.3, 3), [-0.2, 0.0, 0.2]);
        let t = ticks(0.37, 4.1, 6);
        assert!(t.iter().all(|v| (0.37..=4.1).contains(v)), "{t:?}");
    }

    #[test]
    fn a_plot_maps_its_points_inside_the_frame_and_says_when_it_has_none() {
        let points = [[0.0, 0.0], [1.0, 2.0], [2.0, 1.0]];
        let svg = xy_plot(
            "t",
            "x",
            "y",
            &[Line {
                points: &points,
                colour: CURRENT,
                label: "l".into(),
                dashed: false,
            }],
            false,
        );
        let d = svg
            .split("<path d=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .unwrap();
        for pair in d.split(['M', 'L']).map(str::trim).filter(|p| !p.is_empty()) {
            let (x, y) = pair.split_once(',').unwrap();
            let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
            assert!((MARGIN_LEFT..=WIDTH - MARGIN_RIGHT).contains(&x), "{x}");
            assert!((MARGIN_TOP..=HEIGHT - MARGIN_BOTTOM).contains(&y), "{y}");
        }
        assert!(xy_plot("t", "x", "y", &[], false).contains("no data"));
    }
}
