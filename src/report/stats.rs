//! Small statistics: mean and standard deviation, and the Clopper-Pearson upper bound.

/// Mean and sample standard deviation (0 for fewer than two values); `None` when empty.
pub fn mean_std(xs: &[f64]) -> Option<(f64, f64)> {
    if xs.is_empty() {
        return None;
    }
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    Some((m, var.sqrt()))
}

/// ln C(n, k).
fn ln_choose(n: usize, k: usize) -> f64 {
    let lg = |m: usize| (1..=m).map(|i| (i as f64).ln()).sum::<f64>();
    lg(n) - lg(k) - lg(n - k)
}

/// P(X ≤ k) for X ~ Binomial(n, p).
pub fn binomial_cdf(k: usize, n: usize, p: f64) -> f64 {
    if p <= 0.0 {
        return 1.0;
    }
    if p >= 1.0 {
        return if k >= n { 1.0 } else { 0.0 };
    }
    (0..=k.min(n))
        .map(|i| (ln_choose(n, i) + i as f64 * p.ln() + (n - i) as f64 * (1.0 - p).ln()).exp())
        .sum::<f64>()
        .min(1.0)
}

/// Clopper-Pearson (exact binomial) upper confidence bound on a rate from `k` events in `n`
/// trials at confidence 1 − β: the p with P(X ≤ k; n, p) = β. For k = 0 it is 1 − β^(1/n), the
/// scenario-approach bound.
pub fn clopper_pearson_upper(k: usize, n: usize, beta: f64) -> f64 {
    if n == 0 {
        return 1.0;
    }
    if k >= n {
        return 1.0;
    }
    if k == 0 {
        return 1.0 - beta.powf(1.0 / n as f64);
    }
    let (mut lo, mut hi) = (k as f64 / n as f64, 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if binomial_cdf(k, n, mid) > beta {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}
