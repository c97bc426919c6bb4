//! How the side panels share the window: both beside the world view when it is wide, one at a time over a narrow one.

/// Below this window width (points) the window is *narrow*: the side panels start hidden and at
/// most one shows at a time, so that a small laptop window, a tablet or a phone gives the world
/// view the screen. At 900 points both panels at their widest would leave the world ≈ 250 points.
pub const NARROW_WIDTH: f32 = 900.0;

/// The share of a wide window's width one side panel may take at most, so that the world view
/// keeps at least `1 − 2 × 0.28` of it beside both.
pub const WIDE_PANEL_SHARE: f32 = 0.28;

/// The widest a side panel may be in a narrow window (points), and at most this share of it.
const NARROW_PANEL_MAX: f32 = 360.0;
const NARROW_PANEL_SHARE: f32 = 0.9;

/// One of the two side panels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// World, layers and training.
    Left,
    /// Runs, Monte Carlo and the scenario JSON.
    Right,
}

/// Which side panels show, fitted to the window's width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Panels {
    /// Whether each side shows, by [`Side`].
    shown: [bool; 2],
    /// Where each side was drawn at the last frame (`None`: hidden).
    rects: [Option<egui::Rect>; 2],
    /// The layout the flags were last set for (`None`: no frame yet).
    narrow: Option<bool>,
}

impl Default for Panels {
    fn default() -> Self {
        Self {
            shown: [true; 2],
            rects: [None; 2],
            narrow: None,
        }
    }
}

/// Whether a window `width` points wide is narrow (NaN: yes).
fn is_narrow_width(width: f32) -> bool {
    width.is_nan() || width < NARROW_WIDTH
}

impl Panels {
    /// Fits the panels to a window `width` points wide. The first frame, and every time the
    /// width crosses [`NARROW_WIDTH`] (a resized window, a turned tablet), sets that layout's
    /// defaults: both panels when wide, none when narrow. The user's choices in between stay.
    /// Returns whether the layout changed to narrow at this call.
    pub fn fit(&mut self, width: f32) -> bool {
        let narrow = is_narrow_width(width);
        if self.narrow == Some(narrow) {
            return false;
        }
        self.narrow = Some(narrow);
        self.shown = [!narrow; 2];
        narrow
    }

    /// Whether the window was narrow at the last [`Self::fit`].
    pub fn is_narrow(&self) -> bool {
        self.narrow.unwrap_or(false)
    }

    /// Whether `side` shows.
    pub fn shown(&self, side: Side) -> bool {
        self.shown[side as usize]
    }

    /// Shows or hides `side`; in a narrow window showing one hides the other.
    pub fn set(&mut self, side: Side, shown: bool) {
        if shown && self.is_narrow() {
            self.shown = [false; 2];
        }
        self.shown[side as usize] = shown;
    }

    /// Where `side` was drawn at the last frame, the part of it egui reserved (`None`: hidden).
    pub fn rect(&self, side: Side) -> Option<egui::Rect> {
        self.rects[side as usize]
    }

    /// Records a frame of `side`: whether it shows now (its edge can drag it shut or open, so
    /// the panel's answer, not only [`Self::set`]) and where it was drawn.
    pub(crate) fn record(&mut self, side: Side, shown: bool, rect: Option<egui::Rect>) {
        self.shown[side as usize] = shown;
        self.rects[side as usize] = rect;
    }

    /// The widest one side panel may be in a window `width` points wide: `WIDE_PANEL_SHARE`
    /// of a wide window (at least 220 points), most of a narrow one (at most 360 points).
    pub fn max_size(width: f32) -> f32 {
        let width = if width.is_finite() {
            width.max(0.0)
        } else {
            0.0
        };
        if !is_narrow_width(width) {
            (width * WIDE_PANEL_SHARE).max(220.0)
        } else {
            (width * NARROW_PANEL_SHARE).clamp(120.0, NARROW_PANEL_MAX)
        }
    }
}
