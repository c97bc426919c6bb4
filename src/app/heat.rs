//! Heatmap layers: which field, its colour map and range, and the image drawn under the world.

use egui::{Color32, ColorImage};

/// The field shown as a heatmap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Layer {
    /// No heatmap.
    None,
    /// The network's value V_nn.
    VNet,
    /// The composite target V_true = max(V_F, −V_B) (clipped as in training).
    VTrue,
    /// |V_nn − V_true|.
    Error,
    /// Grid minimum time to the goal T (the `hjr` sweep solver).
    GridT,
    /// NeuroHJR-T's learned time T_nn (a `reach` network).
    TNet,
    /// |T_nn − T_grid| (a `reach` network against the sweep solver).
    TError,
}

impl Layer {
    /// All layers, in the order of the UI.
    pub const ALL: [Layer; 7] = [
        Layer::None,
        Layer::VNet,
        Layer::VTrue,
        Layer::Error,
        Layer::GridT,
        Layer::TNet,
        Layer::TError,
    ];

    /// Label in the UI and the colour bar.
    pub fn label(self) -> &'static str {
        match self {
            Layer::None => "none",
            Layer::VNet => "V_nn (network)",
            Layer::VTrue => "V_true (target)",
            Layer::Error => "|V_nn − V_true|",
            Layer::GridT => "grid min-time T (s)",
            Layer::TNet => "T_nn (NeuroHJR-T, s)",
            Layer::TError => "|T_nn − T_grid| (s)",
        }
    }

    /// Whether the layer shows the network of this kind (the grid and None layers show either).
    pub fn fits(self, kind: crate::pinn::ValueKind) -> bool {
        use crate::pinn::ValueKind;
        match self {
            Layer::VNet | Layer::VTrue | Layer::Error => kind == ValueKind::Safety,
            Layer::TNet | Layer::TError => kind == ValueKind::Reach,
            Layer::None | Layer::GridT => true,
        }
    }

    /// The network layer of this kind.
    pub fn network(kind: crate::pinn::ValueKind) -> Layer {
        match kind {
            crate::pinn::ValueKind::Safety => Layer::VNet,
            crate::pinn::ValueKind::Reach => Layer::TNet,
        }
    }

    /// Whether the colour map is diverging around zero (a signed value).
    pub fn diverging(self) -> bool {
        matches!(self, Layer::VNet | Layer::VTrue)
    }
}

fn lerp(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

fn ramp(stops: &[[f32; 3]], t: f32) -> Color32 {
    let t = t.clamp(0.0, 1.0) * (stops.len() - 1) as f32;
    let k = (t.floor() as usize).min(stops.len() - 2);
    let c = lerp(stops[k], stops[k + 1], t - k as f32);
    Color32::from_rgb(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
    )
}

/// Sequential colour map (viridis-like), t in [0, 1].
pub fn sequential(t: f32) -> Color32 {
    const V: [[f32; 3]; 5] = [
        [0.267, 0.005, 0.329],
        [0.230, 0.322, 0.546],
        [0.128, 0.567, 0.551],
        [0.369, 0.789, 0.383],
        [0.993, 0.906, 0.144],
    ];
    ramp(&V, t)
}

/// Diverging colour map: t = 0 red (unsafe, negative), 0.5 near white (zero), 1 blue (safe).
pub fn diverging(t: f32) -> Color32 {
    const D: [[f32; 3]; 5] = [
        [0.70, 0.09, 0.17],
        [0.94, 0.54, 0.38],
        [0.97, 0.97, 0.97],
        [0.40, 0.66, 0.81],
        [0.13, 0.40, 0.67],
    ];
    ramp(&D, t)
}

/// Colour of value `v` for a layer with range `(lo, hi)` (diverging maps are symmetric, lo = −hi).
pub fn color_of(layer: Layer, v: f64, range: (f64, f64)) -> Color32 {
    if !v.is_finite() {
        return Color32::from_gray(90);
    }
    let (lo, hi) = range;
    let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
    if layer.diverging() {
        diverging(t as f32)
    } else {
        sequential(t as f32)
    }
}

/// The image of `values` on an nx × ny grid (flat, x fastest, y up): image rows run top-down.
pub fn image(layer: Layer, values: &[f64], nx: usize, ny: usize, range: (f64, f64)) -> ColorImage {
    let mut px = Vec::with_capacity(nx * ny);
    for row in 0..ny {
        let j = ny - 1 - row;
        for i in 0..nx {
            let v = values.get(j * nx + i).copied().unwrap_or(f64::NAN);
            px.push(color_of(layer, v, range).gamma_multiply(0.85));
        }
    }
    ColorImage::new([nx, ny], px)
}

/// The colour range of a field: symmetric around zero for signed layers, [0, max] otherwise,
/// over the finite values.
pub fn range_of(layer: Layer, values: &[f64]) -> (f64, f64) {
    let finite = values.iter().copied().filter(|v| v.is_finite());
    if layer.diverging() {
        let m = finite.fold(0.0_f64, |a, v| a.max(v.abs())).max(1e-6);
        (-m, m)
    } else {
        let m = finite.fold(0.0_f64, f64::max).max(1e-6);
        (0.0, m)
    }
}
