//! The fields behind the heatmap layers: V_nn and u_nn from the worker's snapshots, V_true
//! computed here (cheap), the grid minimum time T from the worker; and the heatmap texture.

use super::NeuroHjrApp;
use super::heat::{self, Layer};
use crate::hjr::{Grid, ValueGrid};
use crate::scenario::{Point, Scenario};
use crate::worker::{FIELD_IDLE, NetField};

/// The cached fields.
#[derive(Default)]
pub struct Fields {
    /// Nodes `[nx, ny]` of `v_net` and `v_true` (square cells: [`Grid::with_budget`]).
    pub n: [usize; 2],
    /// V_nn (empty without a network).
    pub v_net: Vec<f64>,
    /// u_nn.
    pub u_net: Vec<Point>,
    /// V_true at the same nodes.
    pub v_true: Vec<f64>,
    /// The V_nn = 0 contour.
    pub contour: Vec<[Point; 2]>,
    /// Min-time T (the scenario version it belongs to).
    pub grid_t: Option<(u64, ValueGrid)>,
    /// What `v_net` holds: V (safety) or T (reach).
    pub kind: crate::pinn::ValueKind,
    /// Bumped when V_nn changes.
    net_version: u64,
    /// (scenario version, nodes) V_true was computed for.
    true_key: (u64, [usize; 2]),
    /// (V_nn version, scenario version) the contour was traced for (an empty contour is a
    /// result too: a network that is positive everywhere).
    contour_key: Option<(u64, u64)>,
    texture: Option<egui::TextureHandle>,
    texture_key: Option<(Layer, u64, u64, [usize; 2])>,
    /// Colour range of the current texture.
    pub range: (f64, f64),
}

impl Fields {
    /// A snapshot's field.
    pub fn set_net(&mut self, f: NetField, version: u64, kind: crate::pinn::ValueKind) {
        let len = f.nx.saturating_mul(f.ny);
        if f.nx < 2 || f.ny < 2 || f.v.len() != len || f.u.len() != len {
            return;
        }
        self.kind = kind;
        self.n = [f.nx, f.ny];
        self.v_net = f.v.iter().map(|v| f64::from(*v)).collect();
        self.u_net =
            f.u.iter()
                .map(|u| [f64::from(u[0]), f64::from(u[1])])
                .collect();
        self.net_version = version;
    }

    /// Forgets V_nn and u_nn (the network was reset).
    pub fn clear_net(&mut self) {
        self.v_net.clear();
        self.u_net.clear();
        self.contour.clear();
        self.net_version += 1;
    }

    /// The worker's T layer for world `version`, on the solver's grid of `[nx, ny]` nodes
    /// ([`Grid::uniform`]; a layer whose length is not nx · ny is dropped).
    pub fn set_grid_t(
        &mut self,
        version: u64,
        s: &Scenario,
        n: [usize; 2],
        values: &[Option<f32>],
    ) {
        if n[0] < 2 || n[1] < 2 || values.len() != n[0].saturating_mul(n[1]) {
            return;
        }
        let grid = Grid::sized(s.world, n);
        let values = values
            .iter()
            .map(|v| v.map_or(f64::INFINITY, f64::from))
            .collect();
        self.grid_t = Some((
            version,
            ValueGrid {
                grid,
                values,
                work: 0,
            },
        ));
    }

    /// Recomputes V_true and the contour when their inputs changed.
    pub fn update(&mut self, s: &Scenario, version: u64, clip: f64) {
        if self.v_net.is_empty() {
            let g = Grid::with_budget(s.world, FIELD_IDLE);
            self.n = [g.nx, g.ny];
        }
        let n = self.n;
        if self.true_key != (version, n) {
            let grid = Grid::sized(s.world, n);
            let mut vt = Vec::with_capacity(grid.len());
            for j in 0..grid.ny {
                for i in 0..grid.nx {
                    vt.push(crate::pinn::v_true(grid.node(i, j), s, clip));
                }
            }
            self.v_true = vt;
            self.true_key = (version, n);
        }
        if self.v_net.is_empty() || self.kind == crate::pinn::ValueKind::Reach {
            // A learned time has no zero level set to show.
            self.contour.clear();
        } else if self.contour_key != Some((self.net_version, version)) {
            self.contour_key = Some((self.net_version, version));
            let vg = ValueGrid {
                grid: Grid::sized(s.world, n),
                values: std::mem::take(&mut self.v_net),
                work: 0,
            };
            self.contour = vg.contour(0.0);
            self.v_net = vg.values;
        }
    }
}

impl NeuroHjrApp {
    /// The heatmap texture for the chosen layer (built only when its inputs changed).
    pub(super) fn heat_texture(&mut self, ctx: &egui::Context) -> Option<egui::TextureId> {
        let f = &self.fields;
        let available = match self.layer {
            Layer::None => false,
            Layer::VNet | Layer::Error => !f.v_net.is_empty() && f.v_true.len() == f.v_net.len(),
            Layer::VTrue => !f.v_true.is_empty(),
            Layer::GridT => f
                .grid_t
                .as_ref()
                .is_some_and(|(v, _)| *v == self.scenario_version),
            Layer::TNet => !f.v_net.is_empty() && f.kind == crate::pinn::ValueKind::Reach,
            Layer::TError => {
                !f.v_net.is_empty()
                    && f.kind == crate::pinn::ValueKind::Reach
                    && f.grid_t
                        .as_ref()
                        .is_some_and(|(v, _)| *v == self.scenario_version)
            }
        };
        if !available {
            return None;
        }
        let key = (self.layer, self.scenario_version, f.net_version, f.n);
        if f.texture_key != Some(key) || f.texture.is_none() {
            let (values, nx, ny): (Vec<f64>, usize, usize) = match self.layer {
                Layer::Error => (
                    f.v_net
                        .iter()
                        .zip(&f.v_true)
                        .map(|(a, b)| (a - b).abs())
                        .collect(),
                    f.n[0],
                    f.n[1],
                ),
                Layer::GridT => match &f.grid_t {
                    Some((_, g)) => (g.values.clone(), g.grid.nx, g.grid.ny),
                    None => return None,
                },
                Layer::VTrue => (f.v_true.clone(), f.n[0], f.n[1]),
                Layer::TError => match &f.grid_t {
                    Some((_, g)) => {
                        // The nodes of V_nn's field (as in `Fields::update`).
                        let grid = Grid::sized(self.state.scenario.world, f.n);
                        let mut e = Vec::with_capacity(f.v_net.len());
                        for j in 0..grid.ny {
                            for i in 0..grid.nx {
                                let t = g.interpolate(grid.node(i, j));
                                let v = f.v_net.get(grid.idx(i, j)).copied().unwrap_or(f64::NAN);
                                e.push(if t.is_finite() {
                                    (v - t).abs()
                                } else {
                                    f64::INFINITY
                                });
                            }
                        }
                        (e, f.n[0], f.n[1])
                    }
                    None => return None,
                },
                _ => (f.v_net.clone(), f.n[0], f.n[1]),
            };
            // Signed layers share V_true's symmetric range, so colours stay put while training.
            let range = if self.layer.diverging() {
                heat::range_of(Layer::VTrue, &f.v_true)
            } else {
                heat::range_of(self.layer, &values)
            };
            let img = heat::image(self.layer, &values, nx, ny, range);
            let opts = egui::TextureOptions::LINEAR;
            let f = &mut self.fields;
            f.range = range;
            match f.texture.as_mut() {
                Some(t) => t.set(img, opts),
                None => f.texture = Some(ctx.load_texture("heatmap", img, opts)),
            }
            f.texture_key = Some(key);
        }
        self.fields.texture.as_ref().map(egui::TextureHandle::id)
    }

    /// The layer the colour bar describes (that of the current texture), if any.
    pub(super) fn texture_layer(&self) -> Option<Layer> {
        self.fields.texture_key.map(|k| k.0)
    }
}
