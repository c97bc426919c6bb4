//! The burn module and its forward pass with forward-mode tangents for ∂V/∂P.

use super::ModelConfig;
use burn::module::{Module, Param};
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One dense layer y = x W + b (W is [d_in, d_out]).
#[derive(Module, Debug)]
pub struct Dense {
    /// Weights [d_in, d_out].
    pub w: Param<Tensor<2>>,
    /// Bias [1, d_out].
    pub b: Param<Tensor<2>>,
}

impl Dense {
    /// A layer from row-major weights and bias.
    pub fn from_values(w: &[f32], b: &[f32], d_in: usize, d_out: usize, device: &Device) -> Self {
        let w = Tensor::<2>::from_data(TensorData::new(w.to_vec(), [d_in, d_out]), device);
        let b = Tensor::<2>::from_data(TensorData::new(b.to_vec(), [1, d_out]), device);
        Self {
            w: Param::from_tensor(w),
            b: Param::from_tensor(b),
        }
    }

    fn apply(&self, x: Tensor<2>) -> Tensor<2> {
        x.matmul(self.w.val()).add(self.b.val())
    }
}

/// NeuroHJR: shared tanh trunk, a control head (tanh, × u_max) and a linear value head.
#[derive(Module, Debug)]
pub struct PinnModel {
    /// Hidden layers.
    pub hidden: Vec<Dense>,
    /// Control head (2 outputs).
    pub control: Dense,
    /// Value head (1 output).
    pub value: Dense,
    /// Input scale 2/W, 2/H.
    pub scale: [f32; 2],
    /// Control bound.
    pub u_max: f32,
}

/// Outputs of one forward pass over N points.
#[derive(Debug, Clone)]
pub struct Forward {
    /// Control u [N, 2] (box, |u_k| ≤ u_max).
    pub u: Tensor<2>,
    /// Value V [N, 1].
    pub v: Tensor<2>,
    /// ∂V/∂P_x [N, 1] (present when asked for).
    pub v_x: Option<Tensor<2>>,
    /// ∂V/∂P_y [N, 1].
    pub v_y: Option<Tensor<2>>,
}

impl PinnModel {
    /// A model with Glorot-uniform weights drawn from a seeded ChaCha8 (the same on every
    /// platform) and zero biases.
    pub fn init(cfg: &ModelConfig, seed: u64, device: &Device) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut dense = |d_in: usize, d_out: usize, gain: f64| {
            let a = gain * (6.0 / (d_in + d_out) as f64).sqrt();
            let w: Vec<f32> = (0..d_in * d_out)
                .map(|_| ((rng.random::<f64>() * 2.0 - 1.0) * a) as f32)
                .collect();
            Dense::from_values(&w, &vec![0.0; d_out], d_in, d_out, device)
        };
        let mut hidden = Vec::new();
        let mut d_in = 2;
        for l in 0..cfg.depth {
            let gain = if l == 0 { cfg.first_gain } else { 1.0 };
            hidden.push(dense(d_in, cfg.hidden, gain));
            d_in = cfg.hidden;
        }
        let control = dense(cfg.hidden, 2, 1.0);
        let value = dense(cfg.hidden, 1, 1.0);
        Self {
            hidden,
            control,
            value,
            scale: cfg.input_scale(),
            u_max: cfg.u_max as f32,
        }
    }

    /// Normalised input x̂ = x·(2/W) − 1 of points `p` [N, 2] in metres.
    fn normalise(&self, p: Tensor<2>) -> Tensor<2> {
        let device = p.device();
        let s = Tensor::<2>::from_data(TensorData::new(self.scale.to_vec(), [1, 2]), &device);
        p.mul(s).sub_scalar(1.0)
    }

    /// V (the raw value-head output) and u at `points` (metres) by the fused forward pass
    /// ([`super::FusedNet::values_at`], in chunks): flat `v` \[N\] and `u` \[2N\]. A read-back
    /// failure of the weights (not expected on the CPU backend) gives NaN rather than short
    /// vectors.
    pub fn values_at(&self, points: &[[f32; 2]]) -> (Vec<f32>, Vec<f32>) {
        match super::FusedNet::from_model(self) {
            Ok(net) => net.values_at(points),
            Err(_) => (
                vec![f32::NAN; points.len()],
                vec![f32::NAN; 2 * points.len()],
            ),
        }
    }

    /// Forward pass at points `p` [N, 2] (metres). With `tangents`, also ∂V/∂P_x and ∂V/∂P_y,
    /// carried through the layers as ordinary tensor ops (z = hW + b, h' = tanh z,
    /// ∂h'/∂x_k = (1 − h'²) ⊙ (∂h/∂x_k · W)), so that one backward gives exact weight gradients of
    /// any loss built on them.
    pub fn forward(&self, p: Tensor<2>, tangents: bool) -> Forward {
        let mut h = self.normalise(p);
        let mut tx: Option<Tensor<2>> = None;
        let mut ty: Option<Tensor<2>> = None;
        for (l, layer) in self.hidden.iter().enumerate() {
            let out = layer.apply(h).tanh();
            if tangents {
                let slope = out.clone().square().neg().add_scalar(1.0);
                let w = layer.w.val();
                let (gx, gy) = if l == 0 {
                    // ∂x̂/∂x = (scale_x, 0): the first layer's tangent is a scaled row of W.
                    let d = w.dims()[1];
                    let rx = w.clone().narrow(0, 0, 1).mul_scalar(self.scale[0]);
                    let ry = w.narrow(0, 1, 1).mul_scalar(self.scale[1]);
                    debug_assert_eq!(rx.dims(), [1, d]);
                    (slope.clone().mul(rx), slope.mul(ry))
                } else {
                    let (px, py) = (tx.take(), ty.take());
                    (
                        slope
                            .clone()
                            .mul(px.map(|t| t.matmul(w.clone())).unwrap_or(w.clone())),
                        slope.mul(py.map(|t| t.matmul(w.clone())).unwrap_or(w)),
                    )
                };
                tx = Some(gx);
                ty = Some(gy);
            }
            h = out;
        }
        let u = self.control.apply(h.clone()).tanh().mul_scalar(self.u_max);
        let v = self.value.apply(h);
        let wv = self.value.w.val();
        Forward {
            u,
            v,
            v_x: tx.map(|t| t.matmul(wv.clone())),
            v_y: ty.map(|t| t.matmul(wv)),
        }
    }
}
