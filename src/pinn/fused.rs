//! The network's forward pass with tangents and its backward written out by hand over `gemm`
//! matrix products: what a training step and a batched evaluation run on.
//!
//! burn's generic ops (the reference path, [`super::PinnModel::forward`]) spend most of a step
//! outside the arithmetic: a scalar `tanh` computed twice per layer (once more in its backward),
//! a fresh allocation and a memory pass per elementwise op, and three separate products per layer
//! for the value and its two tangents. Here the value rows and the two tangent rows of a chunk
//! of points are stacked into one matrix, so each layer is one product forward and two backward;
//! the elementwise work of a layer is one pass; `tanh` is a rational approximation within 8 ulp
//! of `f32::tanh`; natively, chunks of points run on all cores (rayon), in wasm32 one after
//! another. The losses stay burn's: they are built on the outputs (u, V, ∂V/∂x, ∂V/∂y) as leaf
//! tensors, and their gradients with respect to those outputs come back here for the backward.
//! `tests/neurohjr/pinn.rs` checks outputs and weight gradients against burn's autodiff.

use super::kernel::Strided;
use super::weights::Layer;

/// The most points one chunk carries (so a chunk's activations stay in a few MB).
const MAX_CHUNK: usize = 256;

/// tanh within 8 ulp (4e-7; Eigen's rational approximation, clamped where f32 tanh is ±1); a
/// plain function of `f32` operations that compilers vectorise, unlike libm's.
#[inline(always)]
pub fn tanh_fast(x: f32) -> f32 {
    const CLAMP: f32 = 7.905_311;
    const A1: f32 = 4.893_524_6e-3;
    const A3: f32 = 6.372_619_3e-4;
    const A5: f32 = 1.485_722_4e-5;
    const A7: f32 = 5.122_297e-8;
    const A9: f32 = -8.604_672e-11;
    const A11: f32 = 2.000_188e-13;
    const A13: f32 = -2.760_768_5e-16;
    const B0: f32 = 4.893_525e-3;
    const B2: f32 = 2.268_434_6e-3;
    const B4: f32 = 1.185_347_1e-4;
    const B6: f32 = 1.198_258_4e-6;
    let x = x.clamp(-CLAMP, CLAMP);
    let x2 = x * x;
    let p = x2 * (x2 * (x2 * (x2 * (x2 * (x2 * A13 + A11) + A9) + A7) + A5) + A3) + A1;
    let q = x2 * (x2 * (x2 * B6 + B4) + B2) + B0;
    x * p / q
}

/// A matrix operand: row-major `rows × cols` values, read as is or transposed.
#[derive(Clone, Copy)]
struct Mat<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    transposed: bool,
}

impl<'a> Mat<'a> {
    fn n(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self {
            data,
            rows,
            cols,
            transposed: false,
        }
    }
    fn t(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self {
            data,
            rows,
            cols,
            transposed: true,
        }
    }
    /// The operand as `kernel`'s strided view: the one stride rule for gemm's products and the
    /// wasm32 block's.
    fn strided(&self) -> Strided<'a> {
        Strided::matrix(self.data, self.rows, self.cols, self.transposed)
    }
    /// (rows, cols) of the operand as used, and its (column, row) strides.
    fn shape(&self) -> (usize, usize, isize, isize) {
        let s = self.strided();
        let (rows, cols) = if self.transposed {
            (self.cols, self.rows)
        } else {
            (self.rows, self.cols)
        };
        (rows, cols, s.cs as isize, s.rs as isize)
    }
}

/// dst (row-major m × n) = lhs · rhs, with the shapes checked against the slices.
fn matmul(dst: &mut [f32], lhs: Mat<'_>, rhs: Mat<'_>) {
    let (m, k, lcs, lrs) = lhs.shape();
    let (k2, n, rcs, rrs) = rhs.shape();
    assert_eq!(k, k2, "matmul: inner dimensions");
    assert!(lhs.data.len() >= lhs.rows * lhs.cols, "matmul: lhs length");
    assert!(rhs.data.len() >= rhs.rows * rhs.cols, "matmul: rhs length");
    assert!(dst.len() >= m * n, "matmul: dst length");
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        dst[..m * n].fill(0.0);
        return;
    }
    // wasm32: the hidden layers' products (n and k the layer width) on `kernel`'s 4 × 8 block;
    // the head's thin ones (n or k = 3) stay gemm's.
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    if n >= super::kernel::NR && k >= super::kernel::NR && super::kernel::blocked() {
        use super::kernel::{Packs, WasmLanes};
        use std::cell::RefCell;
        thread_local! { static PACKS: RefCell<Packs> = RefCell::new(Packs::default()); }
        let (a, b) = (lhs.strided(), rhs.strided());
        PACKS.with_borrow_mut(|p| super::kernel::matmul::<WasmLanes>(p, dst, (m, n, k), a, b));
        return;
    }
    // SAFETY: the asserts above keep every index the strides reach inside the three slices
    // (row-major operands of the stated shapes); dst does not alias the inputs (&mut).
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            n as isize,
            false,
            lhs.data.as_ptr(),
            lcs,
            lrs,
            rhs.data.as_ptr(),
            rcs,
            rrs,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

/// t_k = s ⊙ a_k in place, s = 1 − h² of the same point: `hs` the chunk's c rows of h, `ts` the
/// 2c rows [a_x; a_y] (each d wide).
#[inline(always)]
fn through_slope(hs: &[f32], ts: &mut [f32], c: usize, d: usize) {
    let (tx, ty) = ts.split_at_mut(c * d);
    for ((h, rx), ry) in hs
        .chunks_exact(d)
        .zip(tx.chunks_exact_mut(d))
        .zip(ty.chunks_exact_mut(d))
    {
        for j in 0..d {
            let s = 1.0 - h[j] * h[j];
            rx[j] *= s;
            ry[j] *= s;
        }
    }
}

/// The network as plain arrays: hidden layers, then the two heads side by side
/// (`[W_control | W_value]`, d × 3).
#[derive(Debug, Clone)]
pub struct FusedNet {
    hidden: Vec<Layer>,
    head: Layer,
    scale: [f32; 2],
    u_max: f32,
}

/// Outputs of a forward pass over N points, flat: `u` \[2N\] (x, y per point), `v` \[N\], and with
/// tangents `v_x`, `v_y` \[N\] (empty without).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outputs {
    /// Controls, 2 per point.
    pub u: Vec<f32>,
    /// Raw value-head outputs.
    pub v: Vec<f32>,
    /// ∂V/∂P_x.
    pub v_x: Vec<f32>,
    /// ∂V/∂P_y.
    pub v_y: Vec<f32>,
}

/// Gradients of a loss with respect to [`Outputs`], laid out the same way (`v_x`, `v_y` may be
/// empty for a loss that does not use them).
#[derive(Debug, Clone, Default)]
pub struct OutputGrads {
    /// ∂L/∂u.
    pub u: Vec<f32>,
    /// ∂L/∂V.
    pub v: Vec<f32>,
    /// ∂L/∂(∂V/∂P_x).
    pub v_x: Vec<f32>,
    /// ∂L/∂(∂V/∂P_y).
    pub v_y: Vec<f32>,
}

/// What the backward needs of one chunk's forward, and the chunk's scratch buffers (kept
/// between steps, so that a step allocates nothing of the chunk's size).
#[derive(Debug, Default)]
struct ChunkTape {
    start: usize,
    len: usize,
    /// Normalised inputs [len, 2].
    x: Vec<f32>,
    /// Per hidden layer: [h; ∂h/∂x; ∂h/∂y] stacked by rows ([3·len, d]; [len, d] without
    /// tangents).
    ys: Vec<Vec<f32>>,
    /// The heads' pre-activations [rows, 3], then the gradient with respect to them.
    head: Vec<f32>,
    /// The chunk's outputs.
    out: Outputs,
    /// ∂L/∂Y of the layer being differentiated, and of the one below.
    gy: Vec<f32>,
    g_prev: Vec<f32>,
    /// ∂L/∂W_head.
    dwh: Vec<f32>,
    /// The chunk's share of the weight gradients.
    grads: Option<NetGrads>,
}

/// A forward pass kept for its backward; reused by the next forward, it keeps its buffers.
#[derive(Debug, Default)]
pub struct Tape {
    chunks: Vec<ChunkTape>,
    tangents: bool,
    n: usize,
}

/// `v` resized to `n` values (new ones 0; the old ones are kept: callers overwrite them).
fn sized(v: &mut Vec<f32>, n: usize) -> &mut [f32] {
    v.resize(n, 0.0);
    &mut v[..n]
}

/// Weight gradients in the layout of the network: per hidden layer then the heads
/// (`control` d × 2, `value` d × 1), each `(dW row-major, db)`.
#[derive(Debug, Clone, PartialEq)]
pub struct NetGrads {
    /// Hidden layers.
    pub hidden: Vec<(Vec<f32>, Vec<f32>)>,
    /// Control head.
    pub control: (Vec<f32>, Vec<f32>),
    /// Value head.
    pub value: (Vec<f32>, Vec<f32>),
}

/// Chunk ranges over `n` points: at most [`MAX_CHUNK`] and at least 64 points each, their
/// number a multiple of 4 (so 2 or 4 cores get equal shares). The split depends on `n` alone, not
/// on the machine's threads, so a step sums in the same order everywhere.
fn chunk_ranges(n: usize) -> Vec<(usize, usize)> {
    let k = n
        .div_ceil(MAX_CHUNK)
        .next_multiple_of(4)
        .min(n.div_ceil(64))
        .max(1);
    let size = n.div_ceil(k).max(1);
    (0..n).step_by(size).map(|s| (s, size.min(n - s))).collect()
}

impl FusedNet {
    /// The network of these layers (hidden, then the control head d × 2 and the value head d × 1),
    /// input scale and control bound; the shapes must chain (as [`super::PinnWeights::validate`]
    /// checks).
    pub fn new(
        hidden: &[Layer],
        control: &Layer,
        value: &Layer,
        scale: [f32; 2],
        u_max: f32,
    ) -> Self {
        let d = control.d_in;
        let mut w = Vec::with_capacity(d * 3);
        for j in 0..d {
            w.extend_from_slice(&control.w[2 * j..2 * j + 2]);
            w.push(value.w[j]);
        }
        let mut b = control.b.clone();
        b.push(value.b[0]);
        Self {
            hidden: hidden.to_vec(),
            head: Layer {
                d_in: d,
                d_out: 3,
                w,
                b,
            },
            scale,
            u_max,
        }
    }

    /// The network of a burn model (its current values).
    pub fn from_model(m: &super::PinnModel) -> Result<Self, super::PinnError> {
        let hidden = m
            .hidden
            .iter()
            .map(Layer::from_dense)
            .collect::<Result<Vec<_>, _>>()?;
        let control = Layer::from_dense(&m.control)?;
        let value = Layer::from_dense(&m.value)?;
        Ok(Self::new(&hidden, &control, &value, m.scale, m.u_max))
    }

    /// The network of portable weights.
    pub fn from_weights(w: &super::PinnWeights) -> Self {
        Self::new(
            &w.hidden,
            &w.control,
            &w.value,
            w.config.input_scale(),
            w.config.u_max as f32,
        )
    }

    /// V (the raw value-head output) and u at `points` (metres), without tangents, in chunks
    /// of 16 384 points so that many points need no more memory than a few: flat `v` \[N\] and
    /// `u` \[2N\].
    pub fn values_at(&self, points: &[[f32; 2]]) -> (Vec<f32>, Vec<f32>) {
        const CHUNK: usize = 16_384;
        let mut v = Vec::with_capacity(points.len());
        let mut u = Vec::with_capacity(2 * points.len());
        let mut tape = Tape::default();
        for chunk in points.chunks(CHUNK) {
            let out = self.forward_into(chunk, false, &mut tape);
            v.extend_from_slice(&out.v);
            u.extend_from_slice(&out.u);
        }
        (v, u)
    }

    /// Forward pass at `points` (metres): the outputs and, for a backward, the tape.
    pub fn forward(&self, points: &[[f32; 2]], tangents: bool) -> (Outputs, Tape) {
        let mut tape = Tape::default();
        let out = self.forward_into(points, tangents, &mut tape);
        (out, tape)
    }

    /// [`Self::forward`] into an existing tape, reusing its buffers.
    pub fn forward_into(&self, points: &[[f32; 2]], tangents: bool, tape: &mut Tape) -> Outputs {
        let n = points.len();
        let ranges = chunk_ranges(n);
        tape.chunks.resize_with(ranges.len(), ChunkTape::default);
        for (ch, &(start, len)) in tape.chunks.iter_mut().zip(&ranges) {
            ch.start = start;
            ch.len = len;
        }
        tape.tangents = tangents;
        tape.n = n;
        crate::par::for_each_mut(&mut tape.chunks, |ch| {
            self.forward_chunk(ch, &points[ch.start..ch.start + ch.len], tangents);
        });
        let mut out = Outputs {
            u: Vec::with_capacity(2 * n),
            v: Vec::with_capacity(n),
            v_x: Vec::with_capacity(if tangents { n } else { 0 }),
            v_y: Vec::with_capacity(if tangents { n } else { 0 }),
        };
        for ch in &tape.chunks {
            out.u.extend_from_slice(&ch.out.u);
            out.v.extend_from_slice(&ch.out.v);
            out.v_x.extend_from_slice(&ch.out.v_x);
            out.v_y.extend_from_slice(&ch.out.v_y);
        }
        out
    }

    /// One chunk's forward, through its AVX build where the CPU has AVX (eight f32 lanes in the
    /// elementwise loops instead of SSE2's four; the products are `gemm`'s, which picks its own
    /// kernels). The same operations in the same order either way (no fused multiply-add is
    /// enabled), so the outputs are bit-for-bit the same.
    fn forward_chunk(&self, ch: &mut ChunkTape, pts: &[[f32; 2]], tangents: bool) {
        #[cfg(target_arch = "x86_64")]
        if crate::par::avx_detected() {
            // SAFETY: the CPU has AVX (just detected).
            unsafe { self.forward_chunk_avx(ch, pts, tangents) };
            return;
        }
        self.forward_chunk_plain(ch, pts, tangents);
    }

    /// [`Self::forward_chunk_plain`] compiled for AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn forward_chunk_avx(&self, ch: &mut ChunkTape, pts: &[[f32; 2]], tangents: bool) {
        self.forward_chunk_plain(ch, pts, tangents);
    }

    #[inline(always)]
    fn forward_chunk_plain(&self, ch: &mut ChunkTape, pts: &[[f32; 2]], tangents: bool) {
        let c = pts.len();
        let r = if tangents { 3 * c } else { c };
        let [sx, sy] = self.scale;
        ch.x.clear();
        ch.x.extend(pts.iter().flat_map(|p| [p[0] * sx - 1.0, p[1] * sy - 1.0]));
        ch.ys.resize_with(self.hidden.len(), Vec::new);
        for (l, layer) in self.hidden.iter().enumerate() {
            let d = layer.d_out;
            let (below, rest) = ch.ys.split_at_mut(l);
            let y = sized(&mut rest[0], r * d);
            if l == 0 {
                // Two inputs: the product is two multiply-adds per output, no gemm needed.
                let (w0, w1) = layer.w.split_at(d);
                // All d long, so the loop below has no bounds checks and vectorises.
                let (w0, w1, bias) = (&w0[..d], &w1[..d], &layer.b[..d]);
                let (hs, ts) = y.split_at_mut(c * d);
                for (h, xi) in hs.chunks_exact_mut(d).zip(ch.x.chunks_exact(2)) {
                    let (x0, x1) = (xi[0], xi[1]);
                    for (j, hj) in h.iter_mut().enumerate() {
                        *hj = tanh_fast(bias[j] + x0 * w0[j] + x1 * w1[j]);
                    }
                }
                if tangents {
                    // a_k = scale_k · W[k, :] for every point, then t_k = s ⊙ a_k below.
                    let (tx, ty) = ts.split_at_mut(c * d);
                    for (rx, ry) in tx.chunks_exact_mut(d).zip(ty.chunks_exact_mut(d)) {
                        for j in 0..d {
                            rx[j] = sx * w0[j];
                            ry[j] = sy * w1[j];
                        }
                    }
                    through_slope(hs, ts, c, d);
                }
            } else {
                let d_in = layer.d_in;
                matmul(y, Mat::n(&below[l - 1], r, d_in), Mat::n(&layer.w, d_in, d));
                let (hs, ts) = y.split_at_mut(c * d);
                for h in hs.chunks_exact_mut(d) {
                    for (hj, bj) in h.iter_mut().zip(&layer.b) {
                        *hj = tanh_fast(*hj + bj);
                    }
                }
                if tangents {
                    through_slope(hs, ts, c, d);
                }
            }
        }
        let last = ch.ys.last().map(Vec::as_slice).unwrap_or(&ch.x);
        let d = self.head.d_in;
        let z = sized(&mut ch.head, r * 3);
        matmul(z, Mat::n(last, r, d), Mat::n(&self.head.w, d, 3));
        let o = &mut ch.out;
        o.u.clear();
        o.v.clear();
        o.v_x.clear();
        o.v_y.clear();
        let b = &self.head.b;
        for zi in z[..3 * c].chunks_exact(3) {
            o.u.push(self.u_max * tanh_fast(zi[0] + b[0]));
            o.u.push(self.u_max * tanh_fast(zi[1] + b[1]));
            o.v.push(zi[2] + b[2]);
        }
        if tangents {
            o.v_x
                .extend(z[3 * c..6 * c].chunks_exact(3).map(|zi| zi[2]));
            o.v_y.extend(z[6 * c..].chunks_exact(3).map(|zi| zi[2]));
        }
    }

    /// Weight gradients of a loss whose gradients with respect to the outputs of `tape`'s
    /// forward are `g`.
    pub fn backward(&self, tape: &mut Tape, g: &OutputGrads) -> NetGrads {
        let tangents = tape.tangents;
        crate::par::for_each_mut(&mut tape.chunks, |ch| self.backward_chunk(ch, tangents, g));
        let mut total = self.zero_grads();
        let add = |a: &mut Vec<f32>, b: &[f32]| a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
        for p in tape.chunks.iter().filter_map(|c| c.grads.as_ref()) {
            for (t, q) in total.hidden.iter_mut().zip(&p.hidden) {
                add(&mut t.0, &q.0);
                add(&mut t.1, &q.1);
            }
            add(&mut total.control.0, &p.control.0);
            add(&mut total.control.1, &p.control.1);
            add(&mut total.value.0, &p.value.0);
            add(&mut total.value.1, &p.value.1);
        }
        debug_assert_eq!(tape.chunks.iter().map(|c| c.len).sum::<usize>(), tape.n);
        total
    }

    fn zero_grads(&self) -> NetGrads {
        let d = self.head.d_in;
        NetGrads {
            hidden: self
                .hidden
                .iter()
                .map(|l| (vec![0.0; l.w.len()], vec![0.0; l.b.len()]))
                .collect(),
            control: (vec![0.0; 2 * d], vec![0.0; 2]),
            value: (vec![0.0; d], vec![0.0; 1]),
        }
    }

    /// One chunk's backward, through its AVX build where the CPU has AVX (as
    /// [`Self::forward_chunk`]: bit-for-bit the same gradients either way).
    fn backward_chunk(&self, ch: &mut ChunkTape, tangents: bool, g: &OutputGrads) {
        #[cfg(target_arch = "x86_64")]
        if crate::par::avx_detected() {
            // SAFETY: the CPU has AVX (just detected).
            unsafe { self.backward_chunk_avx(ch, tangents, g) };
            return;
        }
        self.backward_chunk_plain(ch, tangents, g);
    }

    /// [`Self::backward_chunk_plain`] compiled for AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn backward_chunk_avx(&self, ch: &mut ChunkTape, tangents: bool, g: &OutputGrads) {
        self.backward_chunk_plain(ch, tangents, g);
    }

    #[inline(always)]
    fn backward_chunk_plain(&self, ch: &mut ChunkTape, tangents: bool, g: &OutputGrads) {
        let c = ch.len;
        let r = if tangents { 3 * c } else { c };
        let d = self.head.d_in;
        let start = ch.start;
        let mut out = match ch.grads.take() {
            Some(mut o) if o.hidden.len() == self.hidden.len() => {
                for (w, b) in o.hidden.iter_mut() {
                    w.fill(0.0);
                    b.fill(0.0);
                }
                o.control.1.fill(0.0);
                o.value.1.fill(0.0);
                o
            }
            _ => self.zero_grads(),
        };
        let at = |v: &[f32], i: usize| v.get(start + i).copied().unwrap_or(0.0);
        // The heads: G_head [r, 3] = [(∂L/∂c_x, ∂L/∂c_y, ∂L/∂V); (0, 0, ∂L/∂V_x); (0, 0, ∂L/∂V_y)],
        // with u = u_max·tanh(c), so ∂u/∂c = u_max − u²/u_max.
        let gh = sized(&mut ch.head, r * 3);
        gh.fill(0.0);
        for i in 0..c {
            for k in 0..2 {
                let u = ch.out.u[2 * i + k];
                let gu = g.u.get(2 * (start + i) + k).copied().unwrap_or(0.0);
                gh[3 * i + k] = gu * (self.u_max - u * u / self.u_max);
            }
            gh[3 * i + 2] = at(&g.v, i);
            if tangents {
                gh[3 * (c + i) + 2] = at(&g.v_x, i);
                gh[3 * (2 * c + i) + 2] = at(&g.v_y, i);
            }
        }
        let last = ch.ys.last().map(Vec::as_slice).unwrap_or(&ch.x);
        let dwh = sized(&mut ch.dwh, d * 3);
        matmul(dwh, Mat::t(last, r, d), Mat::n(gh, r, 3));
        for j in 0..d {
            out.control.0[2 * j] = dwh[3 * j];
            out.control.0[2 * j + 1] = dwh[3 * j + 1];
            out.value.0[j] = dwh[3 * j + 2];
        }
        for gi in gh[..3 * c].chunks_exact(3) {
            out.control.1[0] += gi[0];
            out.control.1[1] += gi[1];
            out.value.1[0] += gi[2];
        }
        // ∂L/∂Y of the last hidden layer: G_head · W_headᵀ.
        let mut gy = std::mem::take(&mut ch.gy);
        let mut g_prev = std::mem::take(&mut ch.g_prev);
        matmul(
            sized(&mut gy, r * d),
            Mat::n(gh, r, 3),
            Mat::t(&self.head.w, d, 3),
        );
        for l in (0..self.hidden.len()).rev() {
            let layer = &self.hidden[l];
            let d = layer.d_out;
            let y = &ch.ys[l];
            // Through h = tanh z, t_k = s ⊙ a_k with s = 1 − h²:
            // ∂L/∂z = s ⊙ ∂L/∂h − 2h ⊙ Σ_k ∂L/∂t_k ⊙ t_k, ∂L/∂a_k = s ⊙ ∂L/∂t_k (in place).
            {
                let (gh_rows, gt_rows) = gy[..r * d].split_at_mut(c * d);
                let (hs, ts) = y.split_at(c * d);
                if tangents {
                    let (gtx, gty) = gt_rows.split_at_mut(c * d);
                    let (tx, ty) = ts.split_at(c * d);
                    for ((((gz, ga), gb), (h, a)), b) in gh_rows
                        .chunks_exact_mut(d)
                        .zip(gtx.chunks_exact_mut(d))
                        .zip(gty.chunks_exact_mut(d))
                        .zip(hs.chunks_exact(d).zip(tx.chunks_exact(d)))
                        .zip(ty.chunks_exact(d))
                    {
                        for j in 0..d {
                            let s = 1.0 - h[j] * h[j];
                            gz[j] = s * gz[j] - 2.0 * h[j] * (ga[j] * a[j] + gb[j] * b[j]);
                            ga[j] *= s;
                            gb[j] *= s;
                        }
                    }
                } else {
                    for (gz, h) in gh_rows.iter_mut().zip(hs) {
                        *gz *= 1.0 - h * h;
                    }
                }
            }
            let (dw, db) = &mut out.hidden[l];
            for row in gy[..c * d].chunks_exact(d) {
                db.iter_mut().zip(row).for_each(|(s, v)| *s += v);
            }
            if l == 0 {
                // z = x̂ W + b, a_k = scale_k · W[k, :] (a row, the same for every point).
                let (dw0, dw1) = dw.split_at_mut(d);
                for (gz, xi) in gy[..c * d].chunks_exact(d).zip(ch.x.chunks_exact(2)) {
                    let (x0, x1) = (xi[0], xi[1]);
                    for j in 0..d {
                        dw0[j] += x0 * gz[j];
                        dw1[j] += x1 * gz[j];
                    }
                }
                if tangents {
                    let [sx, sy] = self.scale;
                    let (ga_rows, gb_rows) = gy[c * d..3 * c * d].split_at(c * d);
                    for (ga, gb) in ga_rows.chunks_exact(d).zip(gb_rows.chunks_exact(d)) {
                        for j in 0..d {
                            dw0[j] += sx * ga[j];
                            dw1[j] += sy * gb[j];
                        }
                    }
                }
            } else {
                let d_in = layer.d_in;
                let prev = &ch.ys[l - 1];
                matmul(dw, Mat::t(prev, r, d_in), Mat::n(&gy, r, d));
                matmul(
                    sized(&mut g_prev, r * d_in),
                    Mat::n(&gy, r, d),
                    Mat::t(&layer.w, d_in, d),
                );
                std::mem::swap(&mut gy, &mut g_prev);
            }
        }
        ch.gy = gy;
        ch.g_prev = g_prev;
        ch.grads = Some(out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_avx_build_of_a_chunk_is_the_baseline_bit_for_bit() {
        // A random 2 → 16 → 16 → heads network on 37 points (not a multiple of any vector
        // width): outputs and weight gradients of both builds, compared bit for bit.
        #[cfg(target_arch = "x86_64")]
        {
            if !crate::par::avx_detected() {
                return;
            }
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
            let mut layer = |d_in: usize, d_out: usize| Layer {
                d_in,
                d_out,
                w: (0..d_in * d_out)
                    .map(|_| rng.random_range(-1.0..1.0))
                    .collect(),
                b: (0..d_out).map(|_| rng.random_range(-0.5..0.5)).collect(),
            };
            let hidden = [layer(2, 16), layer(16, 16)];
            let (control, value) = (layer(16, 2), layer(16, 1));
            let net = FusedNet::new(&hidden, &control, &value, [2.0 / 45.0, 2.0 / 45.0], 1.0);
            let pts: Vec<[f32; 2]> = (0..37)
                .map(|_| [rng.random_range(0.0..45.0), rng.random_range(0.0..45.0)])
                .collect();
            let n = pts.len();
            let mut grad = |k: usize| (0..k * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let g = OutputGrads {
                u: grad(2),
                v: grad(1),
                v_x: grad(1),
                v_y: grad(1),
            };
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for tangents in [true, false] {
                let (mut plain, mut wide) = (ChunkTape::default(), ChunkTape::default());
                for ch in [&mut plain, &mut wide] {
                    ch.len = n;
                }
                net.forward_chunk_plain(&mut plain, &pts, tangents);
                // SAFETY: the CPU has AVX (checked above).
                unsafe { net.forward_chunk_avx(&mut wide, &pts, tangents) };
                for (a, b) in [
                    (&plain.out.u, &wide.out.u),
                    (&plain.out.v, &wide.out.v),
                    (&plain.out.v_x, &wide.out.v_x),
                    (&plain.out.v_y, &wide.out.v_y),
                ] {
                    assert_eq!(bits(a), bits(b), "outputs, tangents {tangents}");
                }
                assert!(plain.out.v.iter().all(|v| v.is_finite()));
                net.backward_chunk_plain(&mut plain, tangents, &g);
                // SAFETY: as above.
                unsafe { net.backward_chunk_avx(&mut wide, tangents, &g) };
                let (a, b) = (plain.grads.expect("grads"), wide.grads.expect("grads"));
                for ((wa, ba), (wb, bb)) in a.hidden.iter().zip(&b.hidden) {
                    assert_eq!(bits(wa), bits(wb), "hidden dW, tangents {tangents}");
                    assert_eq!(bits(ba), bits(bb), "hidden db, tangents {tangents}");
                }
                assert_eq!(bits(&a.control.0), bits(&b.control.0));
                assert_eq!(bits(&a.value.0), bits(&b.value.0));
                assert!(a.hidden[0].0.iter().any(|v| *v != 0.0));
            }
        }
    }
}
