//! The search-quality plot: validation success against the training episodes spent, one
//! curve per search method, its median over seeds drawn as a line and its spread (lowest to
//! highest seed) as a band. SVG.

use super::fitness_plot::{BOTTOM, H, LEFT, RIGHT, TOP, W};
use std::fmt::Write as _;

/// The colours of the methods, in order (then again).
const PALETTE: [&str; 6] = [
    "#d9541e", "#2a7d2a", "#2b6fd6", "#8e44ad", "#7f6a00", "#c0392b",
];

/// One method's curve: at each budget, the median, lowest and highest success (0–1) of its
/// seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct MethodCurve {
    pub label: String,
    pub seeds: usize,
    /// `(episodes, median, lowest, highest)`, by episodes.
    pub points: Vec<(u64, f64, f64, f64)>,
}

/// The plot as SVG.
pub fn quality_svg(curves: &[MethodCurve], title: &str) -> String {
    let x1 = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.0 as f64))
        .fold(1.0, f64::max);
    let px = |x: f64| LEFT + x / x1 * (W - LEFT - RIGHT);
    let py = |y: f64| H - BOTTOM - y * (H - TOP - BOTTOM);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="Helvetica, Arial, sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{LEFT}" y="22" font-size="14">{}</text>"#,
        esc(title)
    );
    for k in 0..=10 {
        let y = f64::from(k) / 10.0;
        let _ = writeln!(
            s,
            r##"<line x1="{LEFT}" y1="{0:.1}" x2="{1:.1}" y2="{0:.1}" stroke="#e4e4e4"/><text x="{2:.1}" y="{3:.1}" text-anchor="end">{4}%</text>"##,
            py(y),
            W - RIGHT,
            LEFT - 6.0,
            py(y) + 4.0,
            k * 10
        );
    }
    for k in 0..=4 {
        let x = x1 * f64::from(k) / 4.0;
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{:.0}</text>"#,
            px(x),
            H - BOTTOM + 16.0,
            x
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">training episodes spent</text><text x="16" y="{:.1}" transform="rotate(-90 16 {:.1})" text-anchor="middle">validation success</text>"#,
        (LEFT + W - RIGHT) / 2.0,
        H - 12.0,
        (TOP + H - BOTTOM) / 2.0,
        (TOP + H - BOTTOM) / 2.0
    );
    for (i, c) in curves.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let band: Vec<String> = c
            .points
            .iter()
            .map(|p| format!("{:.1},{:.1}", px(p.0 as f64), py(p.3)))
            .chain(
                c.points
                    .iter()
                    .rev()
                    .map(|p| format!("{:.1},{:.1}", px(p.0 as f64), py(p.2))),
            )
            .collect();
        let line: Vec<String> = c
            .points
            .iter()
            .map(|p| format!("{:.1},{:.1}", px(p.0 as f64), py(p.1)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polygon points="{}" fill="{color}" fill-opacity="0.15"/><polyline points="{}" fill="none" stroke="{color}" stroke-width="2"/>"#,
            band.join(" "),
            line.join(" ")
        );
        let ly = TOP + 8.0 + 16.0 * i as f64;
        let _ = writeln!(
            s,
            r#"<line x1="{:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{color}" stroke-width="2"/><text x="{:.1}" y="{:.1}">{} (median of {} seeds, band: lowest to highest)</text>"#,
            LEFT + 10.0,
            LEFT + 30.0,
            LEFT + 36.0,
            ly + 4.0,
            esc(&c.label),
            c.seeds
        );
    }
    s.push_str("</svg>\n");
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_a_band_and_a_median_per_method() {
        let c = |label: &str| MethodCurve {
            label: label.into(),
            seeds: 5,
            points: vec![(3600, 0.1, 0.05, 0.2), (75600, 0.7, 0.4, 0.8)],
        };
        let svg = quality_svg(&[c("lexicase"), c("a<b")], "free navplus");
        assert_eq!(svg.matches("<polygon").count(), 2);
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert!(svg.contains("a&lt;b (median of 5 seeds"));
        // The median at the end of the budget: 70% on the y axis, at the right edge.
        let y = H - BOTTOM - 0.7 * (H - TOP - BOTTOM);
        assert!(svg.contains(&format!("{:.1},{y:.1}", W - RIGHT)), "{svg}");
    }
}
