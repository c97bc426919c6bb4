//! A small log-scale line plot for the loss curves (egui_plot has no release for egui 0.38).

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, Ui, Vec2, pos2};

/// One named curve: y values against the index (epoch).
pub struct Series<'a> {
    /// Legend name.
    pub name: &'a str,
    /// Colour.
    pub color: Color32,
    /// Values; non-positive and non-finite values are left out (log scale).
    pub values: Vec<f64>,
}

/// Draws `series` on a log10 y axis against epochs 1..=n, with decade ticks, a legend and a
/// hover read-out; at most ~2 points per pixel column are drawn (min/max decimation).
pub fn log_plot(ui: &mut Ui, height: f32, series: &[Series<'_>]) {
    let width = ui.available_width();
    let (rect, resp) = ui.allocate_exact_size(Vec2::new(width, height), Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, ui.visuals().extreme_bg_color);
    let plot = Rect::from_min_max(
        rect.min + Vec2::new(34.0, 6.0),
        rect.max - Vec2::new(6.0, 16.0),
    );
    let n = series.iter().map(|s| s.values.len()).max().unwrap_or(0);
    let font = FontId::proportional(10.0);
    let text = ui.visuals().text_color();
    if n < 2 {
        painter.text(
            rect.center(),
            Align2::CENTER_CENTER,
            "loss curves appear when training starts",
            font,
            text,
        );
        return;
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for v in s.values.iter().filter(|v| v.is_finite() && **v > 0.0) {
            lo = lo.min(v.log10());
            hi = hi.max(v.log10());
        }
    }
    if !lo.is_finite() {
        return;
    }
    let (lo, hi) = (lo.floor(), hi.ceil().max(lo.floor() + 1.0));
    let to_screen = |k: usize, ly: f64| -> Pos2 {
        let x = plot.left() + plot.width() * k as f32 / (n - 1) as f32;
        let y = plot.bottom() - plot.height() * ((ly - lo) / (hi - lo)) as f32;
        pos2(x, y)
    };
    let grid = Stroke::new(0.5, ui.visuals().weak_text_color().gamma_multiply(0.4));
    let mut d = lo;
    while d <= hi + 1e-9 {
        let y = to_screen(0, d).y;
        painter.line_segment([pos2(plot.left(), y), pos2(plot.right(), y)], grid);
        painter.text(
            pos2(plot.left() - 3.0, y),
            Align2::RIGHT_CENTER,
            format!("1e{d:.0}"),
            font.clone(),
            text,
        );
        d += 1.0;
    }
    painter.text(
        pos2(plot.right(), rect.bottom() - 2.0),
        Align2::RIGHT_BOTTOM,
        format!("epoch {n}"),
        font.clone(),
        text,
    );
    let cols = plot.width().max(1.0) as usize;
    for s in series {
        let mut pts = Vec::with_capacity(cols * 2);
        let per = (s.values.len() as f64 / cols as f64).max(1.0);
        let mut k = 0.0;
        while (k as usize) < s.values.len() {
            let a = k as usize;
            let b = ((k + per) as usize).min(s.values.len());
            let chunk = &s.values[a..b.max(a + 1)];
            let (mut mn, mut mx) = (f64::INFINITY, f64::NEG_INFINITY);
            for v in chunk.iter().filter(|v| v.is_finite() && **v > 0.0) {
                mn = mn.min(*v);
                mx = mx.max(*v);
            }
            if mn.is_finite() {
                pts.push(to_screen(a, mn.log10()));
                if mx > mn {
                    pts.push(to_screen(a, mx.log10()));
                }
            }
            k += per;
        }
        if pts.len() > 1 {
            painter.line(pts, Stroke::new(1.2, s.color));
        }
    }
    // Legend, top right.
    let mut y = plot.top() + 2.0;
    for s in series {
        let last = s.values.last().copied().unwrap_or(f64::NAN);
        painter.text(
            pos2(plot.right() - 2.0, y),
            Align2::RIGHT_TOP,
            format!("{} {:.3e}", s.name, last),
            font.clone(),
            s.color,
        );
        y += 11.0;
    }
    if let Some(p) = resp.hover_pos().filter(|p| plot.contains(*p)) {
        let k = (((p.x - plot.left()) / plot.width()) * (n - 1) as f32).round() as usize;
        let mut tip = format!("epoch {}", k + 1);
        for s in series {
            if let Some(v) = s.values.get(k) {
                tip.push_str(&format!("\n{}: {v:.4e}", s.name));
            }
        }
        painter.line_segment(
            [pos2(p.x, plot.top()), pos2(p.x, plot.bottom())],
            Stroke::new(0.5, text),
        );
        resp.on_hover_text_at_pointer(tip);
    }
}
