//! Small SVG charts for the evaluation report: grouped bars and lines.

use std::fmt::Write as _;

const W: f64 = 720.0;
const H: f64 = 400.0;
const LEFT: f64 = 60.0;
const RIGHT: f64 = 170.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 70.0;
const COLOURS: [&str; 8] =
    ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// A nice upper bound for an axis.
fn ceiling(max: f64) -> f64 {
    if !(max.is_finite() && max > 0.0) {
        return 1.0;
    }
    let step = 10f64.powf(max.log10().floor());
    (max / step).ceil() * step
}

fn frame(s: &mut String, title: &str, y_label: &str, y_max: f64) {
    let _ = write!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" viewBox=\"0 0 {W} {H}\" font-family=\"sans-serif\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{LEFT}\" y=\"24\" font-size=\"15\">{}</text>\n",
        escape(title)
    );
    let (x0, x1, y0, y1) = (LEFT, W - RIGHT, H - BOTTOM, TOP);
    for k in 0..=5 {
        let v = y_max * f64::from(k) / 5.0;
        let y = y0 - (y0 - y1) * f64::from(k) / 5.0;
        let _ = writeln!(
            s,
            "<line x1=\"{x0}\" y1=\"{y:.1}\" x2=\"{x1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\">{v:.0}</text>",
            x0 - 6.0,
            y + 4.0
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"14\" y=\"{:.1}\" font-size=\"12\" transform=\"rotate(-90 14 {:.1})\" text-anchor=\"middle\">{}</text>",
        0.5 * (y0 + y1),
        0.5 * (y0 + y1),
        escape(y_label)
    );
}

fn legend(s: &mut String, names: &[String]) {
    for (i, n) in names.iter().enumerate() {
        let y = TOP + 18.0 * i as f64;
        let _ = writeln!(
            s,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"12\" height=\"12\" fill=\"{}\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\">{}</text>",
            W - RIGHT + 12.0,
            y,
            COLOURS[i % COLOURS.len()],
            W - RIGHT + 30.0,
            y + 10.0,
            escape(n)
        );
    }
}

/// Grouped bars: one group per category, one bar per series (`None` = no bar).
pub(crate) fn bars(
    title: &str,
    y_label: &str,
    categories: &[String],
    series: &[(String, Vec<Option<f64>>)],
) -> String {
    let max = series.iter().flat_map(|(_, v)| v.iter().flatten()).fold(0.0f64, |a, b| a.max(*b));
    let y_max = ceiling(max);
    let mut s = String::new();
    frame(&mut s, title, y_label, y_max);
    let (x0, x1, y0, y1) = (LEFT, W - RIGHT, H - BOTTOM, TOP);
    let group = (x1 - x0) / categories.len().max(1) as f64;
    let bar = 0.8 * group / series.len().max(1) as f64;
    for (c, name) in categories.iter().enumerate() {
        let gx = x0 + group * c as f64 + 0.1 * group;
        for (k, (_, values)) in series.iter().enumerate() {
            if let Some(Some(v)) = values.get(c) {
                let h = (y0 - y1) * v / y_max;
                let _ = writeln!(
                    s,
                    "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{h:.1}\" fill=\"{}\"><title>{v:.1}</title></rect>",
                    gx + bar * k as f64,
                    y0 - h,
                    bar * 0.95,
                    COLOURS[k % COLOURS.len()]
                );
            }
        }
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\" transform=\"rotate(-30 {:.1} {:.1})\">{}</text>",
            gx + 0.4 * group,
            y0 + 16.0,
            gx + 0.4 * group,
            y0 + 16.0,
            escape(name)
        );
    }
    legend(&mut s, &series.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>());
    s.push_str("</svg>\n");
    s
}

/// Lines over labelled x positions, one per series. With `cap`, the axis
/// stops there and larger values are drawn at the top as open circles,
/// labelled "off scale" (the ablation's first step diverges by orders of
/// magnitude).
pub(crate) fn lines(
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[String],
    series: &[(String, Vec<f64>)],
    cap: Option<f64>,
) -> String {
    let max = series
        .iter()
        .flat_map(|(_, v)| v.iter())
        .filter(|v| v.is_finite())
        .fold(0.0f64, |a, b| a.max(*b));
    let y_max = ceiling(cap.map_or(max, |c| max.min(c)));
    let mut s = String::new();
    frame(&mut s, title, y_label, y_max);
    let (x0, x1, y0, y1) = (LEFT, W - RIGHT, H - BOTTOM, TOP);
    let step = (x1 - x0) / xs.len().saturating_sub(1).max(1) as f64;
    let at = |i: usize, v: f64| (x0 + step * i as f64, y0 - (y0 - y1) * v / y_max);
    for (i, x) in xs.iter().enumerate() {
        let (px, _) = at(i, 0.0);
        let _ = writeln!(
            s,
            "<text x=\"{px:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{}</text>",
            y0 + 16.0,
            escape(x)
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">{}</text>",
        0.5 * (x0 + x1),
        H - 20.0,
        escape(x_label)
    );
    let mut labelled = Vec::new();
    for (k, (_, values)) in series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let points: Vec<String> = values
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .map(|(i, v)| {
                let (x, y) = at(i, v.min(y_max));
                format!("{x:.1},{y:.1}")
            })
            .collect();
        for (i, v) in values.iter().enumerate().filter(|(_, v)| v.is_finite() && **v > y_max) {
            let (x, y) = at(i, y_max);
            let _ = writeln!(
                s,
                "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"6\" fill=\"none\" stroke=\"{colour}\"><title>{v:.0}</title></circle>"
            );
            if !labelled.contains(&i) {
                labelled.push(i);
                let _ = writeln!(
                    s,
                    "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\">off scale</text>",
                    x + 8.0,
                    y - 6.0
                );
            }
        }
        let _ = writeln!(
            s,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"/>",
            points.join(" ")
        );
        for p in &points {
            let (x, y) = p.split_once(',').unwrap_or(("0", "0"));
            let _ = writeln!(s, "<circle cx=\"{x}\" cy=\"{y}\" r=\"3\" fill=\"{colour}\"/>");
        }
    }
    legend(&mut s, &series.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>());
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_draw_one_rect_per_value_and_scale_to_the_axis() {
        let svg = bars(
            "t",
            "mm",
            &["a".into(), "b".into()],
            &[
                ("ours".into(), vec![Some(50.0), Some(100.0)]),
                ("paper".into(), vec![Some(75.0), None]),
            ],
        );
        // Background, three bars, two legend swatches.
        assert_eq!(svg.matches("<rect").count(), 1 + 3 + 2);
        // The tallest bar reaches the top of the axis (y = TOP) for y_max = 100.
        assert!(svg.contains(&format!("y=\"{TOP:.1}\"")), "{svg}");
        assert!(svg.contains("<title>75.0</title>"));
    }

    #[test]
    fn lines_skip_non_finite_points() {
        let svg = lines(
            "t",
            "x",
            "y",
            &["1".into(), "2".into(), "3".into()],
            &[("s".into(), vec![1.0, f64::NAN, 3.0])],
            None,
        );
        assert_eq!(svg.matches("<circle").count(), 2);
        // Capped: the axis stops at the cap and the big value is marked.
        let svg = lines(
            "t",
            "x",
            "y",
            &["1".into(), "2".into()],
            &[("s".into(), vec![1e9, 80.0])],
            Some(300.0),
        );
        assert_eq!(svg.matches("off scale").count(), 1);
        assert!(svg.contains("\"end\">300<") && !svg.contains("\"end\">1000000000<"), "{svg}");
        assert_eq!(ceiling(87.0), 90.0);
        assert_eq!(ceiling(0.0), 1.0);
        assert_eq!(ceiling(120.0), 200.0);
    }
}
