//! The fused pass's large matrix products in wasm32: a packed right operand and a 4 × 8
//! register block of 128-bit lanes.
//!
//! gemm's simd128 kernel for these shapes keeps 12 rows × 4 columns of accumulators; LLVM's
//! wasm backend hoists every broadcast of a step before the multiply-adds (wasm has unbounded
//! locals), so that is 12 + 3 + 4 live vectors, more than V8's 16 registers on x86-64. This
//! block is 4 rows × 8 columns: 8 accumulators, two panel vectors and four broadcasts, 14 live
//! (a 6 × 8 block, 20 live, made the training step 1.7 × slower than gemm). The right operand is
//! packed into 8-column panels so the inner loop reads it in order; the left one is read in
//! place (one broadcast per row and step, whatever its strides). The block logic is written
//! once over [`Lanes`]; natively it runs on a scalar four-lane stand-in, which is how `cargo
//! test` checks it against a plain triple loop (`tests` below), and `bench/wasm/run.sh` checks
//! the wasm32 lanes against that stand-in on the training step's shapes and times the step with
//! this block and with gemm's.

use std::sync::atomic::{AtomicBool, Ordering};

/// Rows of the register block.
pub const MR: usize = 4;
/// Columns of the register block (two vectors of four lanes).
pub const NR: usize = 8;

/// Four `f32` lanes: what the block is written over.
pub trait Lanes: Copy {
    /// All lanes zero.
    fn zero() -> Self;
    /// All lanes `x`.
    fn splat(x: f32) -> Self;
    /// Four values from `s[0..4]`.
    fn load(s: &[f32]) -> Self;
    /// The four lanes into `s[0..4]`.
    fn store(self, s: &mut [f32]);
    /// `a · b + c` lane by lane (fused or not, as the target allows).
    fn mul_add(a: Self, b: Self, c: Self) -> Self;
}

/// A scalar stand-in for four lanes (the tests' and any non-wasm build's).
impl Lanes for [f32; 4] {
    #[inline(always)]
    fn zero() -> Self {
        [0.0; 4]
    }
    #[inline(always)]
    fn splat(x: f32) -> Self {
        [x; 4]
    }
    #[inline(always)]
    fn load(s: &[f32]) -> Self {
        [s[0], s[1], s[2], s[3]]
    }
    #[inline(always)]
    fn store(self, s: &mut [f32]) {
        s[..4].copy_from_slice(&self);
    }
    #[inline(always)]
    fn mul_add(a: Self, b: Self, c: Self) -> Self {
        [
            a[0] * b[0] + c[0],
            a[1] * b[1] + c[1],
            a[2] * b[2] + c[2],
            a[3] * b[3] + c[3],
        ]
    }
}

/// wasm32's `v128` as four `f32` lanes.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
#[derive(Clone, Copy)]
pub struct V128(core::arch::wasm32::v128);

#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
impl Lanes for V128 {
    #[inline(always)]
    fn zero() -> Self {
        Self(core::arch::wasm32::f32x4_splat(0.0))
    }
    #[inline(always)]
    fn splat(x: f32) -> Self {
        Self(core::arch::wasm32::f32x4_splat(x))
    }
    #[inline(always)]
    fn load(s: &[f32]) -> Self {
        assert!(s.len() >= 4);
        // SAFETY: four f32 in bounds (asserted); v128_load has no alignment requirement.
        Self(unsafe { core::arch::wasm32::v128_load(s.as_ptr().cast()) })
    }
    #[inline(always)]
    fn store(self, s: &mut [f32]) {
        assert!(s.len() >= 4);
        // SAFETY: four f32 in bounds (asserted); v128_store has no alignment requirement.
        unsafe { core::arch::wasm32::v128_store(s.as_mut_ptr().cast(), self.0) }
    }
    #[inline(always)]
    fn mul_add(a: Self, b: Self, c: Self) -> Self {
        use core::arch::wasm32::{f32x4_add, f32x4_mul};
        Self(f32x4_add(f32x4_mul(a.0, b.0), c.0))
    }
}

/// The lanes the fused pass's wasm32 products run on.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
pub type WasmLanes = V128;

/// Whether the fused pass's wasm32 products use this block (the default) or gemm's kernels: a
/// switch for `bench/wasm`, which times both in one run.
static BLOCKED: AtomicBool = AtomicBool::new(true);

/// Sets whether the fused pass's wasm32 products use this block (true, the default) or gemm's.
pub fn set_blocked(on: bool) {
    BLOCKED.store(on, Ordering::Relaxed);
}

/// Whether the fused pass's wasm32 products use this block.
pub fn blocked() -> bool {
    BLOCKED.load(Ordering::Relaxed)
}

/// A strided operand: element (i, j) is `data[i * rs + j * cs]`.
#[derive(Clone, Copy)]
pub struct Strided<'a> {
    /// The values.
    pub data: &'a [f32],
    /// Row stride.
    pub rs: usize,
    /// Column stride.
    pub cs: usize,
}

impl<'a> Strided<'a> {
    /// The row-major `rows × cols` matrix stored in `data`, as is or transposed (element (i, j)
    /// is then the stored (j, i)).
    pub fn matrix(data: &'a [f32], rows: usize, cols: usize, transposed: bool) -> Self {
        debug_assert!(data.len() >= rows * cols, "Strided::matrix: data length");
        if transposed {
            Self {
                data,
                rs: 1,
                cs: cols,
            }
        } else {
            Self {
                data,
                rs: cols,
                cs: 1,
            }
        }
    }

    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> f32 {
        self.data[i * self.rs + j * self.cs]
    }
}

/// A reusable buffer for the packed right operand.
#[derive(Default)]
pub struct Packs {
    b: Vec<f32>,
}

/// dst (row-major m × n, overwritten) = lhs (m × k) · rhs (k × n), blocked over `L`.
///
/// Panics if an operand's strides reach outside its slice or `dst` is shorter than m · n.
pub fn matmul<L: Lanes>(
    packs: &mut Packs,
    dst: &mut [f32],
    (m, n, k): (usize, usize, usize),
    lhs: Strided<'_>,
    rhs: Strided<'_>,
) {
    assert!(dst.len() >= m * n, "kernel::matmul: dst length");
    if m == 0 || n == 0 {
        return;
    }
    let (blocks, panels) = (m.div_ceil(MR), n.div_ceil(NR));
    if k > 0 {
        // Every element the loops below read: (m − 1, k − 1) is the farthest.
        let last = (m - 1) * lhs.rs + (k - 1) * lhs.cs;
        assert!(last < lhs.data.len(), "kernel::matmul: lhs strides");
    }
    // rhs as column panels, each k × NR (row-major within the panel), zero-padded; lhs is read
    // in place (a broadcast per row and step, whatever its strides).
    packs.b.clear();
    packs.b.resize(panels * k * NR, 0.0);
    for (p, panel) in packs.b.chunks_exact_mut((k * NR).max(1)).enumerate() {
        let cols = NR.min(n - p * NR);
        for (kk, row) in panel.chunks_exact_mut(NR).enumerate() {
            for (jj, v) in row[..cols].iter_mut().enumerate() {
                *v = rhs.at(kk, p * NR + jj);
            }
        }
    }
    let mut tile = [0.0f32; MR * NR];
    for b in 0..blocks {
        let rows = MR.min(m - b * MR);
        // A short last block repeats its last row (computed, not stored).
        let starts: [usize; MR] = std::array::from_fn(|ii| (b * MR + ii.min(rows - 1)) * lhs.rs);
        for p in 0..panels {
            let pb = &packs.b[p * k * NR..(p + 1) * k * NR];
            block::<L>(lhs.data, starts, lhs.cs, pb, &mut tile);
            let cols = NR.min(n - p * NR);
            for ii in 0..rows {
                let at = (b * MR + ii) * n + p * NR;
                dst[at..at + cols].copy_from_slice(&tile[ii * NR..ii * NR + cols]);
            }
        }
    }
}

/// One MR × NR tile: rows `starts` of `a` (stepping `cs` along k) times a packed column panel.
/// The caller checked that every `starts[i] + (k − 1)·cs` is inside `a` (k = `pb.len() / NR`).
#[inline(always)]
fn block<L: Lanes>(
    a: &[f32],
    starts: [usize; MR],
    cs: usize,
    pb: &[f32],
    tile: &mut [f32; MR * NR],
) {
    let mut acc = [[L::zero(); 2]; MR];
    for (kk, b) in pb.chunks_exact(NR).enumerate() {
        let (b0, b1) = (L::load(&b[..4]), L::load(&b[4..8]));
        for (ii, row) in acc.iter_mut().enumerate() {
            // SAFETY: in bounds by the caller's check (kk < k).
            let s = L::splat(unsafe { *a.get_unchecked(starts[ii] + kk * cs) });
            row[0] = L::mul_add(s, b0, row[0]);
            row[1] = L::mul_add(s, b1, row[1]);
        }
    }
    for (ii, row) in acc.iter().enumerate() {
        row[0].store(&mut tile[ii * NR..ii * NR + 4]);
        row[1].store(&mut tile[ii * NR + 4..ii * NR + 8]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(m: usize, n: usize, k: usize, a: Strided<'_>, b: Strided<'_>) -> Vec<f32> {
        let mut out = vec![0.0f32; m * n];
        for i in 0..m {
            for j in 0..n {
                out[i * n + j] = (0..k).map(|kk| a.at(i, kk) * b.at(kk, j)).sum();
            }
        }
        out
    }

    #[test]
    fn the_blocked_product_is_the_triple_loop_for_every_edge_and_transpose() {
        use rand::{Rng, SeedableRng};
        let mut packs = Packs::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut next = || rng.random_range(-0.5f32..0.5);
        for (m, n, k) in [
            (1, 1, 1),
            (5, 7, 3),
            (6, 8, 1),
            (13, 17, 9),
            (24, 128, 128),
            (128, 16, 50),
        ] {
            for (ta, tb) in [(false, false), (true, false), (false, true), (true, true)] {
                let a: Vec<f32> = (0..m * k).map(|_| next()).collect();
                let b: Vec<f32> = (0..k * n).map(|_| next()).collect();
                let sa = if ta {
                    Strided::matrix(&a, k, m, true)
                } else {
                    Strided::matrix(&a, m, k, false)
                };
                let sb = if tb {
                    Strided::matrix(&b, n, k, true)
                } else {
                    Strided::matrix(&b, k, n, false)
                };
                let want = naive(m, n, k, sa, sb);
                let mut got = vec![f32::NAN; m * n + 3];
                matmul::<[f32; 4]>(&mut packs, &mut got, (m, n, k), sa, sb);
                for (g, w) in got.iter().zip(&want) {
                    assert!(
                        (g - w).abs() <= 1e-5 * (1.0 + w.abs()),
                        "{m}x{n}x{k} {ta} {tb}: {g} vs {w}"
                    );
                }
                assert!(got[m * n..].iter().all(|v| v.is_nan()), "wrote past m·n");
            }
        }
    }
}
