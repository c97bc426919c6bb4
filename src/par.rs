//! Data parallelism for the numeric kernels: all cores natively (rayon), in order in wasm32.

/// Runs `f` on every item: natively on all cores, each call with the CPU's widest vector
/// instructions enabled (AVX2 / AVX-512 when present, through `pulp`), so that the elementwise
/// loops inside vectorise beyond the SSE2 baseline; in wasm32 (no threads) one after another.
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
