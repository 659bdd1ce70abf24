//! Exact squared Euclidean distance transform of sampled functions, one axis at a time
//! (Felzenszwalb & Huttenlocher 2012, "Distance Transforms of Sampled Functions", Theory of
//! Computing 8, 415: the lower envelope of parabolas). Applied axis after axis it gives the
//! exact squared distance to the nearest source voxel centre; the exterior dilation of
//! physics.md §9 (b) thresholds it at r_probe².

/// Reusable buffers of the 1D transform (so the inner loops never allocate).
#[derive(Default)]
pub struct Scratch {
    ext: Vec<f64>,
    out: Vec<f64>,
    v: Vec<usize>,
    z: Vec<f64>,
}

/// In-place 1D transform `f[p] ← min_q f[q] + (h (p − q))²` over a periodic line of `f.len()`
/// samples spaced `h`, exact for every result ≤ `(pad h)²`. Sources farther than `pad` samples
/// (through the periodic wrap) are ignored, which can only raise results that exceed `(pad h)²`
/// anyway, so a threshold below that is exact. `f64::INFINITY` marks "no source".
pub fn transform_periodic(f: &mut [f64], h: f64, pad: usize, s: &mut Scratch) {
    let n = f.len();
    if n == 0 {
        return;
    }
    s.ext.clear();
    s.ext.extend((0..n + 2 * pad).map(|i| f[(i + n * (pad / n + 1) - pad) % n]));
    lower_envelope(&s.ext, h * h, &mut s.out, &mut s.v, &mut s.z);
    f.copy_from_slice(&s.out[pad..pad + n]);
}

/// In-place 1D transform over a non-periodic line.
pub fn transform_open(f: &mut [f64], h: f64, s: &mut Scratch) {
    s.ext.clear();
    s.ext.extend_from_slice(f);
    lower_envelope(&s.ext, h * h, &mut s.out, &mut s.v, &mut s.z);
    f.copy_from_slice(&s.out);
}

/// `out[p] = min_q f[q] + h2 (p − q)²`; infinite samples are not sources.
fn lower_envelope(f: &[f64], h2: f64, out: &mut Vec<f64>, v: &mut Vec<usize>, z: &mut Vec<f64>) {
    let n = f.len();
    out.clear();
    out.resize(n, f64::INFINITY);
    v.clear();
    z.clear();
    // Parabola q, in units of h: y = f[q]/h2 + (p − q)²; intersections of neighbouring parabolas
    // in the envelope are z[k] (z[0] = −∞).
    for q in 0..n {
        let fq = f[q];
        if !fq.is_finite() {
            continue;
        }
        let gq = fq / h2 + (q * q) as f64;
        loop {
            let Some(&vk) = v.last() else {
                v.push(q);
                z.push(f64::NEG_INFINITY);
                break;
            };
            let gv = f[vk] / h2 + (vk * vk) as f64;
            let s = (gq - gv) / (2.0 * (q - vk) as f64);
            if s <= *z.last().unwrap_or(&f64::NEG_INFINITY) {
                v.pop();
                z.pop();
            } else {
                v.push(q);
                z.push(s);
                break;
            }
        }
    }
    if v.is_empty() {
        return;
    }
    let mut k = 0;
    for (p, o) in out.iter_mut().enumerate() {
        while k + 1 < v.len() && z[k + 1] < p as f64 {
            k += 1;
        }
        let d = p as f64 - v[k] as f64;
        *o = f[v[k]] + h2 * d * d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Brute force over all sources and their periodic images.
    fn brute(f: &[f64], h: f64, periodic: bool) -> Vec<f64> {
        let n = f.len() as i64;
        (0..n)
            .map(|p| {
                let mut best = f64::INFINITY;
                for q in 0..n {
                    if !f[q as usize].is_finite() {
                        continue;
                    }
                    let images: &[i64] = if periodic { &[-1, 0, 1] } else { &[0] };
                    for &k in images {
                        let d = (p - q - k * n) as f64 * h;
                        best = best.min(f[q as usize] + d * d);
                    }
                }
                best
            })
            .collect()
    }

    #[test]
    fn matches_brute_force_on_random_lines() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut s = Scratch::default();
        for trial in 0..300 {
            let n = rng.random_range(1..40);
            let h = 0.25 + rng.random::<f64>();
            let f: Vec<f64> = (0..n)
                .map(|_| if rng.random::<f64>() < 0.3 { rng.random::<f64>() * 4.0 } else { f64::INFINITY })
                .collect();
            let mut open = f.clone();
            transform_open(&mut open, h, &mut s);
            let want = brute(&f, h, false);
            for p in 0..n {
                assert!((open[p] - want[p]).abs() <= 1e-12 * want[p].max(1.0) || open[p] == want[p], "trial {trial} open p={p}");
            }
            // Periodic with a pad as long as the line: exact everywhere.
            let mut per = f.clone();
            transform_periodic(&mut per, h, n, &mut s);
            let want = brute(&f, h, true);
            for p in 0..n {
                assert!((per[p] - want[p]).abs() <= 1e-12 * want[p].max(1.0) || per[p] == want[p], "trial {trial} periodic p={p}");
            }
            // A short pad is exact below its threshold (pad h)² and never below the truth above it.
            let pad = 3;
            let mut short = f.clone();
            transform_periodic(&mut short, h, pad, &mut s);
            let limit = (pad as f64 * h).powi(2);
            for p in 0..n {
                if want[p] <= limit {
                    assert!((short[p] - want[p]).abs() <= 1e-12 * want[p].max(1.0), "trial {trial} short pad p={p}");
                } else {
                    assert!(short[p] >= want[p] * (1.0 - 1e-12), "trial {trial} short pad p={p} below truth");
                }
            }
        }
    }
}
