//! The fitness plot of a run (best and mean per generation, like the thesis's Figs. 7, 8,
//! 13, 14), as SVG and PNG.

use super::font::{draw_text, text_width};
use crate::fitness::FitnessFn;
use crate::gp::stats::GenStats;
use std::fmt::Write as _;
use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Stroke, StrokeDash, Transform};

/// The frame of gpc's plots (this one and `quality_plot`'s): size and margins in pixels.
pub(super) const W: f64 = 720.0;
pub(super) const H: f64 = 420.0;
pub(super) const LEFT: f64 = 70.0;
pub(super) const RIGHT: f64 = 20.0;
pub(super) const TOP: f64 = 40.0;
pub(super) const BOTTOM: f64 = 50.0;

/// One plotted curve: what it reads from a generation, its colour, and whether it is dashed.
struct Series {
    name: &'static str,
    pick: fn(&GenStats) -> f64,
    rgb: (u8, u8, u8),
    dashed: bool,
}

/// The curves, drawn in this order (the legend lists them in reverse, topmost first).
const SERIES: [Series; 3] = [
    Series {
        name: "mean",
        pick: |s| s.mean,
        rgb: (122, 156, 198),
        dashed: true,
    },
    Series {
        name: "best of generation",
        pick: |s| s.best,
        rgb: (217, 84, 30),
        dashed: false,
    },
    Series {
        name: "best so far",
        pick: |s| s.best_so_far,
        rgb: (42, 125, 42),
        dashed: false,
    },
];

fn hex(rgb: (u8, u8, u8)) -> String {
    format!("#{:02x}{:02x}{:02x}", rgb.0, rgb.1, rgb.2)
}

struct Frame {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Frame {
    fn of(stats: &[GenStats]) -> Frame {
        let vals = stats
            .iter()
            .flat_map(|s| [s.best, s.mean, s.best_so_far])
            .filter(|v| v.is_finite());
        let (mut y0, mut y1) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        if !y0.is_finite() {
            (y0, y1) = (0.0, 1.0);
        }
        if y1 - y0 < 1e-9 {
            y0 -= 0.5;
            y1 += 0.5;
        }
        let pad = 0.05 * (y1 - y0);
        let x1 = stats.last().map_or(1.0, |s| s.generation as f64).max(1.0);
        Frame {
            x0: 0.0,
            x1,
            y0: y0 - pad,
            y1: y1 + pad,
        }
    }
    fn px(&self, x: f64) -> f64 {
        LEFT + (x - self.x0) / (self.x1 - self.x0) * (W - LEFT - RIGHT)
    }
    fn py(&self, y: f64) -> f64 {
        H - BOTTOM - (y - self.y0) / (self.y1 - self.y0) * (H - TOP - BOTTOM)
    }
}

/// Round tick positions covering `[a, b]`.
fn ticks(a: f64, b: f64, n: usize) -> Vec<f64> {
    let raw = (b - a) / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (a / step).ceil() * step;
    let mut out = Vec::new();
    while t <= b + 1e-9 * step {
        out.push(t);
        t += step;
    }
    out
}

fn series(stats: &[GenStats], f: &Frame, pick: fn(&GenStats) -> f64) -> Vec<(f64, f64)> {
    stats
        .iter()
        .filter(|s| pick(s).is_finite())
        .map(|s| (f.px(s.generation as f64), f.py(pick(s))))
        .collect()
}

/// The plot as SVG.
pub fn fitness_svg(stats: &[GenStats], title: &str, fitness: FitnessFn) -> String {
    let f = Frame::of(stats);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="Helvetica, Arial, sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    let dir = if fitness.maximise() {
        "maximised"
    } else {
        "minimised"
    };
    let _ = writeln!(
        s,
        r#"<text x="{LEFT}" y="22" font-size="15">{} — fitness {} ({dir})</text>"#,
        esc(title),
        fitness.name()
    );
    for t in ticks(f.y0, f.y1, 6) {
        let y = f.py(t);
        let _ = writeln!(
            s,
            r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e4e4e4"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            W - RIGHT,
            LEFT - 6.0,
            y + 4.0,
            fmt_tick(t)
        );
    }
    for t in ticks(f.x0, f.x1, 8) {
        let x = f.px(t);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#f0f0f0"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            H - BOTTOM,
            H - BOTTOM + 16.0,
            fmt_tick(t)
        );
    }
    let _ = writeln!(
        s,
        r##"<rect x="{LEFT}" y="{TOP}" width="{:.1}" height="{:.1}" fill="none" stroke="#444"/>"##,
        W - LEFT - RIGHT,
        H - TOP - BOTTOM
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">generation</text>"#,
        (LEFT + W - RIGHT) / 2.0,
        H - 12.0
    );
    for c in &SERIES {
        let (colour, name) = (hex(c.rgb), c.name);
        let dash = if c.dashed { "4 3" } else { "" };
        let pts = series(stats, &f, c.pick);
        let d: Vec<String> = pts.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.8" stroke-dasharray="{dash}"><title>{name}</title></polyline>"#,
            d.join(" ")
        );
    }
    let _ = writeln!(
        s,
        r#"<rect x="{:.1}" y="{:.1}" width="160" height="52" fill="white" fill-opacity="0.9"/>"#,
        W - RIGHT - 158.0,
        TOP + 4.0
    );
    let mut ly = TOP + 16.0;
    for c in SERIES.iter().rev() {
        let (colour, name) = (hex(c.rgb), c.name);
        let lx = W - RIGHT - 150.0;
        let _ = writeln!(
            s,
            r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{colour}" stroke-width="2"/><text x="{}" y="{}">{name}</text>"#,
            lx + 22.0,
            lx + 28.0,
            ly + 4.0
        );
        ly += 16.0;
    }
    s.push_str("</svg>\n");
    s
}

fn fmt_tick(t: f64) -> String {
    if t.abs() >= 1000.0 || (t.fract().abs() < 1e-9) {
        format!("{t:.0}")
    } else if (t * 10.0).fract().abs() < 1e-6 {
        format!("{t:.1}")
    } else {
        format!("{t:.2}")
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The plot as PNG, with the same content as the SVG.
pub fn fitness_png(stats: &[GenStats], title: &str, fitness: FitnessFn) -> Vec<u8> {
    let f = Frame::of(stats);
    let mut pm = Pixmap::new(W as u32, H as u32).expect("non-zero size");
    pm.fill(Color::WHITE);
    png_grid(&mut pm, &f);
    for c in &SERIES {
        png_line(&mut pm, &series(stats, &f, c.pick), c.rgb, 1.8, c.dashed);
    }
    let mut ink = Paint::default();
    ink.set_color_rgba8(40, 40, 40, 255);
    png_labels(&mut pm, &f, title, fitness, &ink);
    png_legend(&mut pm, &ink);
    pm.encode_png().unwrap_or_default()
}

/// A polyline through `pts`, solid or dashed.
fn png_line(pm: &mut Pixmap, pts: &[(f64, f64)], rgb: (u8, u8, u8), width: f32, dashed: bool) {
    if pts.len() < 2 {
        return;
    }
    let mut pb = PathBuilder::new();
    pb.move_to(pts[0].0 as f32, pts[0].1 as f32);
    for p in &pts[1..] {
        pb.line_to(p.0 as f32, p.1 as f32);
    }
    let Some(path) = pb.finish() else { return };
    let mut paint = Paint::default();
    paint.set_color_rgba8(rgb.0, rgb.1, rgb.2, 255);
    paint.anti_alias = true;
    let stroke = Stroke {
        width,
        dash: if dashed {
            StrokeDash::new(vec![4.0, 3.0], 0.0)
        } else {
            None
        },
        ..Stroke::default()
    };
    pm.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
}

/// The grid lines at the ticks and the frame around the plot.
fn png_grid(pm: &mut Pixmap, f: &Frame) {
    for t in ticks(f.y0, f.y1, 6) {
        let y = f.py(t);
        png_line(
            pm,
            &[(LEFT, y), (W - RIGHT, y)],
            (228, 228, 228),
            1.0,
            false,
        );
    }
    for t in ticks(f.x0, f.x1, 8) {
        let x = f.px(t);
        png_line(
            pm,
            &[(x, TOP), (x, H - BOTTOM)],
            (240, 240, 240),
            1.0,
            false,
        );
    }
    let frame = [
        (LEFT, TOP),
        (W - RIGHT, TOP),
        (W - RIGHT, H - BOTTOM),
        (LEFT, H - BOTTOM),
        (LEFT, TOP),
    ];
    png_line(pm, &frame, (68, 68, 68), 1.0, false);
}

/// The title, the tick labels and the x axis's name.
fn png_labels(pm: &mut Pixmap, f: &Frame, title: &str, fitness: FitnessFn, ink: &Paint) {
    let dir = if fitness.maximise() {
        "maximised"
    } else {
        "minimised"
    };
    let head = format!("{title}: fitness {} ({dir})", fitness.name());
    draw_text(pm, [LEFT, 24.0], 12.0, &head, ink);
    for t in ticks(f.y0, f.y1, 6) {
        let label = fmt_tick(t);
        let at = [LEFT - 6.0 - text_width(10.0, &label), f.py(t) + 4.0];
        draw_text(pm, at, 10.0, &label, ink);
    }
    for t in ticks(f.x0, f.x1, 8) {
        let label = fmt_tick(t);
        let at = [f.px(t) - text_width(10.0, &label) / 2.0, H - BOTTOM + 16.0];
        draw_text(pm, at, 10.0, &label, ink);
    }
    let at = [(LEFT + W - RIGHT) / 2.0 - 30.0, H - 12.0];
    draw_text(pm, at, 10.0, "generation", ink);
}

/// The series' names on a white box in the top right corner.
fn png_legend(pm: &mut Pixmap, ink: &Paint) {
    let mut bg = Paint::default();
    bg.set_color_rgba8(255, 255, 255, 230);
    if let Some(r) =
        tiny_skia::Rect::from_xywh((W - RIGHT - 168.0) as f32, (TOP + 4.0) as f32, 160.0, 52.0)
    {
        pm.fill_rect(r, &bg, Transform::identity(), None);
    }
    let mut ly = TOP + 16.0;
    for c in SERIES.iter().rev() {
        let (rgb, name) = (c.rgb, c.name);
        let lx = W - RIGHT - 160.0;
        png_line(pm, &[(lx, ly), (lx + 22.0, ly)], rgb, 2.0, false);
        draw_text(pm, [lx + 28.0, ly + 4.0], 10.0, name, ink);
        ly += 16.0;
    }
}
