//! How well predictions agree with measurements: relative errors, Spearman's rank correlation
//! (the Pearson correlation of the ranks, ties averaged).

use serde::Serialize;

/// How predictions compare with measurements.
#[derive(Clone, Debug, Serialize)]
pub struct Agreement {
    /// Points compared.
    pub n: usize,
    /// Median of |predicted − measured| / measured.
    pub median_relative_error: f64,
    /// Largest max(p/m, m/p).
    pub worst_factor: f64,
    /// Spearman's rank correlation of predicted and measured.
    pub spearman: f64,
}

/// Agreement of (predicted, measured) pairs.
pub fn agreement(pairs: &[(f64, f64)]) -> Agreement {
    let n = pairs.len();
    let mut rel: Vec<f64> = pairs.iter().map(|(p, m)| (p - m).abs() / m).collect();
    rel.sort_by(f64::total_cmp);
    let median = match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => rel[n / 2],
        _ => 0.5 * (rel[n / 2 - 1] + rel[n / 2]),
    };
    let worst = pairs
        .iter()
        .map(|(p, m)| (p / m).max(m / p))
        .fold(0.0f64, f64::max);
    let rp = ranks(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
    let rm = ranks(&pairs.iter().map(|p| p.1).collect::<Vec<_>>());
    Agreement {
        n,
        median_relative_error: median,
        worst_factor: worst,
        spearman: pearson(&rp, &rm),
    }
}

/// Ranks (1-based, ties averaged).
pub fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}
