//! Data parallelism for the numeric kernels: all cores natively (rayon), in order in wasm32.

/// Whether this CPU has AVX, for the kernels' AVX builds (always false off x86-64).
pub(crate) fn avx_detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Threads that [`for_each_mut`] and [`map`] spread over: rayon's pool natively, 1 in wasm32.
pub(crate) fn threads() -> usize {
    #[cfg(not(target_arch = "wasm32"))]
    {
        rayon::current_num_threads()
    }
    #[cfg(target_arch = "wasm32")]
    {
        1
    }
}

/// Runs `f` on every item: natively on all cores (rayon), in wasm32 (no threads) one after
/// another. Natively each call goes through `pulp`'s dispatch, which enables the CPU's widest
/// vector unit only for what LLVM inlines into the dispatched function; the closures' own loops
/// stay at the SSE2 baseline (`perf annotate`: no `ymm` in them), so the hot kernels carry their
/// own AVX builds (`hjr::levelset`, `pinn::fused`).
pub(crate) fn for_each_mut<T: Send>(items: &mut [T], f: impl Fn(&mut T) + Sync + Send) {
    #[cfg(not(target_arch = "wasm32"))]
    {
        use rayon::prelude::*;
        let arch = pulp::Arch::new();
        items
            .par_iter_mut()
            .for_each(|item| arch.dispatch(|| f(item)));
    }
    #[cfg(target_arch = "wasm32")]
    {
        items.iter_mut().for_each(f);
    }
}

/// Maps `f` over `items` into a vector in their order: natively on all cores (rayon), in
/// wasm32 one after another. For whole jobs (a training, a Monte Carlo run), not kernels.
pub(crate) fn map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
    #[cfg(not(target_arch = "wasm32"))]
    {
        use rayon::prelude::*;
        items.par_iter().map(f).collect()
    }
    #[cfg(target_arch = "wasm32")]
    {
        items.iter().map(f).collect()
    }
}
