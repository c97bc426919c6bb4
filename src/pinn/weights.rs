//! Portable weights (JSON, with the config and scenario hash) and a plain-Rust forward pass for
//! single-point queries, where a tensor framework's per-call overhead dominates.

use super::model::{Dense, PinnModel};
use super::{ModelConfig, PinnError};
use crate::scenario::Point;
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

/// One dense layer's values, row-major W \[d_in, d_out\] and b \[d_out\].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Layer {
    /// Inputs.
    pub d_in: usize,
    /// Outputs.
    pub d_out: usize,
    /// Weights, `d_in · d_out` values, row-major.
    pub w: Vec<f32>,
    /// Bias, `d_out` values.
    pub b: Vec<f32>,
}

impl Layer {
    pub(crate) fn from_dense(d: &Dense) -> Result<Self, PinnError> {
        let [d_in, d_out] = d.w.val().dims();
        let read = |t: burn::tensor::Tensor<2>| {
            t.into_data()
                .try_into_vec::<f32>()
                .map_err(|e| PinnError::Model(format!("{e:?}")))
        };
        Ok(Self {
            d_in,
            d_out,
            w: read(d.w.val())?,
            b: read(d.b.val())?,
        })
    }

    fn to_dense(&self, device: &Device) -> Dense {
        Dense::from_values(&self.w, &self.b, self.d_in, self.d_out, device)
    }

    /// y = x W + b for one input row.
    fn apply(&self, x: &[f32], y: &mut Vec<f32>) {
        y.clear();
        y.extend_from_slice(&self.b);
        for (i, xi) in x.iter().enumerate() {
            let row = &self.w[i * self.d_out..(i + 1) * self.d_out];
            for (yo, wo) in y.iter_mut().zip(row) {
                *yo += xi * wo;
            }
        }
    }

    fn check(&self, d_in: usize, d_out: Option<usize>, name: &str) -> Result<(), PinnError> {
        let bad = |why: String| Err(PinnError::Model(format!("{name}: {why}")));
        if self.d_in != d_in || d_out.is_some_and(|d| d != self.d_out) {
            return bad(format!("shape {}×{} does not fit", self.d_in, self.d_out));
        }
        if self.w.len() != self.d_in * self.d_out || self.b.len() != self.d_out {
            return bad("value count does not match the shape".into());
        }
        if !self.w.iter().chain(&self.b).all(|v| v.is_finite()) {
            return bad("non-finite weight".into());
        }
        Ok(())
    }
}

/// A trained (or initial) network, independent of any tensor backend.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PinnWeights {
    /// Shape of the network.
    pub config: ModelConfig,
    /// Hash of the scenario it was trained on ([`crate::Scenario::content_hash`]).
    pub scenario_hash: String,
    /// Training steps taken.
    pub epochs: usize,
    /// Hidden layers.
    pub hidden: Vec<Layer>,
    /// Control head.
    pub control: Layer,
    /// Value head.
    pub value: Layer,
    /// NeuroHJR-T's geometric barrier inside the slow region of the world it was trained on
    /// (absent for the safety kind and in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub barrier: Option<super::bellman::Barrier>,
}

impl PinnWeights {
    /// Reads the values of a burn model.
    pub fn from_model(
        m: &PinnModel,
        config: ModelConfig,
        scenario_hash: String,
        epochs: usize,
    ) -> Result<Self, PinnError> {
        Ok(Self {
            config,
            scenario_hash,
            epochs,
            hidden: m
                .hidden
                .iter()
                .map(Layer::from_dense)
                .collect::<Result<_, _>>()?,
            control: Layer::from_dense(&m.control)?,
            value: Layer::from_dense(&m.value)?,
            barrier: None,
        })
    }

    /// Builds the burn model on `device`.
    pub fn to_model(&self, device: &Device) -> PinnModel {
        PinnModel {
            hidden: self.hidden.iter().map(|l| l.to_dense(device)).collect(),
            control: self.control.to_dense(device),
            value: self.value.to_dense(device),
            scale: self.config.input_scale(),
            u_max: self.config.u_max as f32,
        }
    }

    /// What the value head's raw output `raw` at `p` means: V itself for the safety kind, the
    /// time T = T₀·(1 + softplus(raw)) for the reach kind.
    pub fn value_from_raw(&self, p: Point, raw: f64) -> f64 {
        match self.config.kind {
            super::ValueKind::Safety => raw,
            super::ValueKind::Reach => {
                let c = &self.config;
                let t0 = crate::dynamics::chebyshev_time_to_disc(p, c.goal, c.goal_radius, c.u_max);
                super::time_from_raw(t0, raw) + self.barrier.as_ref().map_or(0.0, |b| b.value(p))
            }
        }
    }

    /// The learned time T and ∇T at `p` (a reach model; for a safety model, V and ∇V).
    pub fn time_with_grad(&self, p: Point) -> (f64, Point) {
        let (_, v, gv) = self.eval_inner(p, true);
        match self.config.kind {
            super::ValueKind::Safety => (v, gv),
            super::ValueKind::Reach => {
                let c = &self.config;
                let (t0, g0) = super::t0_with_grad(p, c.goal, c.goal_radius, c.u_max);
                let (t, g) = super::time_grad_from_raw(t0, g0, v, gv);
                let (b, gb) = self
                    .barrier
                    .as_ref()
                    .map_or((0.0, [0.0, 0.0]), |b| b.value_grad(p));
                (t + b, [g[0] + gb[0], g[1] + gb[1]])
            }
        }
    }

    /// Value (V, or T for a reach model) and control u at every node of `grid` (flat, x fastest, as
    /// [`crate::hjr::Grid::idx`]), by one batched forward pass on the CPU: what a heatmap frame
    /// and `neurohjr value` cost.
    pub fn field(&self, grid: &crate::hjr::Grid) -> (Vec<f64>, Vec<Point>) {
        let nodes: Vec<[f32; 2]> = (0..grid.ny)
            .flat_map(|j| (0..grid.nx).map(move |i| (i, j)))
            .map(|(i, j)| {
                let p = grid.node(i, j);
                [p[0] as f32, p[1] as f32]
            })
            .collect();
        let (vs, us) = super::FusedNet::from_weights(self).values_at(&nodes);
        let v = nodes
            .iter()
            .zip(&vs)
            .map(|(q, raw)| {
                self.value_from_raw([f64::from(q[0]), f64::from(q[1])], f64::from(*raw))
            })
            .collect();
        let u = us
            .chunks(2)
            .map(|c| [f64::from(c[0]), f64::from(c[1])])
            .collect();
        (v, u)
    }

    /// JSON text of the weights.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Parses and checks weights from JSON: shapes consistent with the config, all finite.
    pub fn from_json(text: &str) -> Result<Self, PinnError> {
        let w: PinnWeights =
            crate::json::from_json_named(text, "a model file is a JSON object `{…}`")
                .map_err(PinnError::Model)?;
        w.validate()?;
        Ok(w)
    }

    /// Checks shapes and values.
    pub fn validate(&self) -> Result<(), PinnError> {
        self.config.validate()?;
        if self.hidden.len() != self.config.depth {
            return Err(PinnError::Model(format!(
                "{} hidden layers, config says {}",
                self.hidden.len(),
                self.config.depth
            )));
        }
        let mut d = 2;
        for (i, l) in self.hidden.iter().enumerate() {
            l.check(d, Some(self.config.hidden), &format!("hidden[{i}]"))?;
            d = l.d_out;
        }
        self.control.check(d, Some(2), "control")?;
        self.value.check(d, Some(1), "value")?;
        if self.barrier.as_ref().is_some_and(|b| !b.is_valid()) {
            return Err(PinnError::Model(
                "barrier: non-finite or negative value".into(),
            ));
        }
        Ok(())
    }

    /// Control and value at one point (plain Rust, f32 like the network).
    pub fn eval(&self, p: Point) -> (Point, f64) {
        let (u, v, _) = self.eval_inner(p, false);
        (u, v)
    }

    /// Control, value and ∇V at one point, by the same tangent recursion as the training graph.
    pub fn eval_with_grad(&self, p: Point) -> (Point, f64, Point) {
        self.eval_inner(p, true)
    }

    fn eval_inner(&self, p: Point, grad: bool) -> (Point, f64, Point) {
        let [sx, sy] = self.config.input_scale();
        let mut h = vec![p[0] as f32 * sx - 1.0, p[1] as f32 * sy - 1.0];
        let mut tx = vec![sx, 0.0];
        let mut ty = vec![0.0, sy];
        let mut z = Vec::new();
        let (mut zx, mut zy) = (Vec::new(), Vec::new());
        for l in &self.hidden {
            l.apply(&h, &mut z);
            for v in z.iter_mut() {
                *v = v.tanh();
            }
            if grad {
                matvec_nobias(l, &tx, &mut zx);
                matvec_nobias(l, &ty, &mut zy);
                for k in 0..z.len() {
                    let s = 1.0 - z[k] * z[k];
                    zx[k] *= s;
                    zy[k] *= s;
                }
                std::mem::swap(&mut tx, &mut zx);
                std::mem::swap(&mut ty, &mut zy);
            }
            std::mem::swap(&mut h, &mut z);
        }
        let mut out = Vec::new();
        self.control.apply(&h, &mut out);
        let um = self.config.u_max;
        let u = [f64::from(out[0].tanh()) * um, f64::from(out[1].tanh()) * um];
        self.value.apply(&h, &mut out);
        let v = f64::from(out[0]);
        let mut g = [0.0; 2];
        if grad {
            matvec_nobias(&self.value, &tx, &mut out);
            g[0] = f64::from(out[0]);
            matvec_nobias(&self.value, &ty, &mut out);
            g[1] = f64::from(out[0]);
        }
        (u, v, g)
    }
}

/// y = x W (no bias) for one row.
fn matvec_nobias(l: &Layer, x: &[f32], y: &mut Vec<f32>) {
    y.clear();
    y.resize(l.d_out, 0.0);
    for (i, xi) in x.iter().enumerate() {
        let row = &l.w[i * l.d_out..(i + 1) * l.d_out];
        for (yo, wo) in y.iter_mut().zip(row) {
            *yo += xi * wo;
        }
    }
}

/// A reach model as the time field the box policy follows: T_nn inside the world (its domain),
/// ∞ outside.
impl crate::hjr::TimeField for PinnWeights {
    fn time(&self, p: Point) -> f64 {
        let [w, h] = self.config.world;
        if !(p[0] >= 0.0 && p[1] >= 0.0 && p[0] <= w && p[1] <= h) {
            return f64::INFINITY;
        }
        let (_, raw) = self.eval(p);
        self.value_from_raw(p, raw)
    }
    fn time_gradient(&self, p: Point) -> Option<Point> {
        let (_, g) = self.time_with_grad(p);
        g.iter().all(|c| c.is_finite()).then_some(g)
    }
}
