//! t-SNE on well-separated clusters: neighbours and clusters kept, seeded, bad input refused.

use pdnav_report::{Embedding, EmbeddingMethod, Tsne, TsneConfig};

/// Deterministic standard normals (Box–Muller on a 64-bit LCG), independent of the crate's RNG.
fn normals(seed: u64, n: usize) -> Vec<f64> {
    let mut state = seed;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (a, b) = (uniform(), uniform());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        })
        .collect()
}

/// Three clusters of 30 points in 10 dimensions, centres 20 apart, unit spread.
fn clusters() -> (Vec<Vec<f64>>, Vec<String>) {
    let z = normals(11, 90 * 10);
    let mut data = Vec::new();
    let mut labels = Vec::new();
    for (i, row) in z.chunks(10).enumerate() {
        let k = i % 3;
        data.push(
            row.iter()
                .enumerate()
                .map(|(j, v)| v + if j == k { 20.0 } else { 0.0 })
                .collect(),
        );
        labels.push(["handheld", "pocket", "bag"][k].to_string());
    }
    (data, labels)
}

#[test]
fn tsne_keeps_well_separated_clusters_together() {
    let (data, labels) = clusters();
    let config = TsneConfig {
        perplexity: 15.0,
        iterations: 500,
        seed: 1,
    };
    let e = Embedding::tsne("clusters", &data, labels.clone(), &config).unwrap();
    // Nearest neighbour in the layout has the same label.
    let agree = (0..e.points.len())
        .filter(|&i| {
            let nn = (0..e.points.len())
                .filter(|&j| j != i)
                .min_by(|&a, &b| {
                    let d = |j: usize| {
                        (e.points[i][0] - e.points[j][0]).powi(2)
                            + (e.points[i][1] - e.points[j][1]).powi(2)
                    };
                    d(a).total_cmp(&d(b))
                })
                .unwrap();
            labels[nn] == labels[i]
        })
        .count();
    assert!(
        agree as f64 / 90.0 > 0.95,
        "nearest-neighbour agreement {agree}/90"
    );
    // Clusters are compact: every point is closer to its own centroid than to any other.
    let centroid = |k: &str| {
        let pts: Vec<&[f64; 2]> = e
            .points
            .iter()
            .zip(&labels)
            .filter(|(_, l)| *l == k)
            .map(|(p, _)| p)
            .collect();
        let n = pts.len() as f64;
        [
            pts.iter().map(|p| p[0]).sum::<f64>() / n,
            pts.iter().map(|p| p[1]).sum::<f64>() / n,
        ]
    };
    let cs: Vec<(&str, [f64; 2])> = e.classes().into_iter().map(|k| (k, centroid(k))).collect();
    for (p, l) in e.points.iter().zip(&labels) {
        let nearest = cs
            .iter()
            .min_by(|a, b| {
                let d = |c: &[f64; 2]| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2);
                d(&a.1).total_cmp(&d(&b.1))
            })
            .unwrap();
        assert_eq!(nearest.0, l);
    }
    let EmbeddingMethod::Tsne {
        perplexity,
        iterations,
        seed,
        kl_divergence,
    } = e.method;
    assert_eq!((perplexity, iterations, seed), (15.0, 500, 1));
    assert!(
        kl_divergence.is_finite() && kl_divergence > 0.0 && kl_divergence < 2.0,
        "KL {kl_divergence}"
    );
}

#[test]
fn tsne_is_deterministic_for_a_seed() {
    let (data, _) = clusters();
    let config = TsneConfig {
        perplexity: 10.0,
        iterations: 100,
        seed: 5,
    };
    let a = Tsne::fit(&data[..40], &config).unwrap();
    let b = Tsne::fit(&data[..40], &config).unwrap();
    assert_eq!(a, b);
    let c = Tsne::fit(&data[..40], &TsneConfig { seed: 6, ..config }).unwrap();
    assert_ne!(a.points, c.points);
}

#[test]
fn tsne_rejects_an_impossible_perplexity() {
    let (data, _) = clusters();
    let err = Tsne::fit(
        &data[..10],
        &TsneConfig {
            perplexity: 30.0,
            ..TsneConfig::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("perplexity 30") && err.contains("10 points"),
        "{err}"
    );
    assert!(Tsne::fit(
        &data[..10],
        &TsneConfig {
            perplexity: 3.0,
            iterations: 0,
            seed: 0
        }
    )
    .is_err());
}
