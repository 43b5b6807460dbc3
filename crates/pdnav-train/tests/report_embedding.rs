//! PCA against numpy and closed forms; t-SNE on well-separated clusters.

use approx::assert_relative_eq;
use pdnav_train::report::{Embedding, EmbeddingMethod, Pca, Tsne, TsneConfig};

fn fixture() -> serde_json::Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/pca_numpy.json"
    ))
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

fn matrix(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

fn vector(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn pca_matches_numpy_svd() {
    let f = fixture();
    let data = matrix(&f["data"]);
    let pca = Pca::fit(&data, 2).unwrap();
    for (a, b) in pca.mean.iter().zip(vector(&f["mean"])) {
        assert_relative_eq!(*a, b, epsilon = 1e-12);
    }
    for (c, e) in pca.components.iter().zip(matrix(&f["components"])) {
        for (a, b) in c.iter().zip(e) {
            assert_relative_eq!(*a, b, epsilon = 1e-9);
        }
    }
    for (a, b) in pca
        .explained_variance
        .iter()
        .zip(vector(&f["explained_variance"]))
    {
        assert_relative_eq!(*a, b, max_relative = 1e-10);
    }
    for (a, b) in pca
        .explained_variance_ratio
        .iter()
        .zip(vector(&f["explained_variance_ratio"]))
    {
        assert_relative_eq!(*a, b, max_relative = 1e-10);
    }
    let scores = pca.transform(&data).unwrap();
    for (s, e) in scores.iter().zip(matrix(&f["scores"])) {
        for (a, b) in s.iter().zip(e) {
            assert_relative_eq!(*a, b, epsilon = 1e-8);
        }
    }
}

#[test]
fn points_on_a_line_put_all_variance_in_the_first_component() {
    let data: Vec<Vec<f64>> = (0..20)
        .map(|i| {
            let t = i as f64 * 0.7 - 3.0;
            vec![1.0 + 0.6 * t, -2.0 + 0.8 * t]
        })
        .collect();
    let pca = Pca::fit(&data, 2).unwrap();
    assert_relative_eq!(pca.explained_variance_ratio[0], 1.0, epsilon = 1e-12);
    assert!(pca.explained_variance_ratio[1].abs() < 1e-12);
    assert_relative_eq!(pca.components[0][0], 0.6, epsilon = 1e-12);
    assert_relative_eq!(pca.components[0][1], 0.8, epsilon = 1e-12);
    // The second direction is the (unit) normal of the line, even though it carries no variance.
    let c1 = &pca.components[1];
    assert_relative_eq!(c1[0] * c1[0] + c1[1] * c1[1], 1.0, epsilon = 1e-12);
    assert!((c1[0] * 0.6 + c1[1] * 0.8).abs() < 1e-12);
    // Scores along the line are the centred parameter t − t̄ (t̄ = 3.65).
    let scores = pca.transform(&data).unwrap();
    assert_relative_eq!(scores[0][0], -3.0 - 3.65, epsilon = 1e-12);
}

#[test]
fn a_cross_along_known_axes_recovers_them_in_closed_form() {
    // ±3u and ±v with u = (cos 30°, sin 30°), v ⟂ u: covariance 6 uuᵀ + (2/3) vvᵀ.
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let (u, v) = ([c, s], [-s, c]);
    let data = vec![
        vec![3.0 * u[0], 3.0 * u[1]],
        vec![-3.0 * u[0], -3.0 * u[1]],
        vec![v[0], v[1]],
        vec![-v[0], -v[1]],
    ];
    let pca = Pca::fit(&data, 2).unwrap();
    assert_relative_eq!(pca.explained_variance[0], 6.0, epsilon = 1e-12);
    assert_relative_eq!(pca.explained_variance[1], 2.0 / 3.0, epsilon = 1e-12);
    assert_relative_eq!(pca.explained_variance_ratio[0], 0.9, epsilon = 1e-12);
    // Sign convention: largest-magnitude entry positive.
    assert_relative_eq!(pca.components[0][0], u[0], epsilon = 1e-12);
    assert_relative_eq!(pca.components[0][1], u[1], epsilon = 1e-12);
    assert_relative_eq!(pca.components[1][0], v[0], epsilon = 1e-12);
    assert_relative_eq!(pca.components[1][1], v[1], epsilon = 1e-12);
}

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

#[test]
fn a_sampled_gaussian_gives_its_axes_and_variances() {
    // σ = 2 along 60°, σ = 0.5 across: variances 4 and 0.25.
    let (c, s) = (60f64.to_radians().cos(), 60f64.to_radians().sin());
    let z = normals(7, 2 * 20000);
    let data: Vec<Vec<f64>> = z
        .chunks(2)
        .map(|p| {
            let (a, b) = (2.0 * p[0], 0.5 * p[1]);
            vec![5.0 + a * c - b * s, -1.0 + a * s + b * c]
        })
        .collect();
    let pca = Pca::fit(&data, 2).unwrap();
    assert_relative_eq!(pca.explained_variance[0], 4.0, max_relative = 0.03);
    assert_relative_eq!(pca.explained_variance[1], 0.25, max_relative = 0.03);
    let angle = pca.components[0][1]
        .atan2(pca.components[0][0])
        .to_degrees();
    assert!((angle - 60.0).abs() < 1.0, "first axis at {angle}°");
}

#[test]
fn pca_of_high_dimensional_rank_deficient_data_is_orthonormal() {
    // 30 points in 50 dimensions spanned by 3 directions: 5 components requested.
    let z = normals(3, 30 * 3);
    let dirs: Vec<Vec<f64>> = (0..3)
        .map(|k| (0..50).map(|j| ((j * (k + 2)) as f64).sin()).collect())
        .collect();
    let data: Vec<Vec<f64>> = z
        .chunks(3)
        .map(|w| {
            (0..50)
                .map(|j| w[0] * 3.0 * dirs[0][j] + w[1] * dirs[1][j] + w[2] * 0.3 * dirs[2][j])
                .collect()
        })
        .collect();
    let pca = Pca::fit(&data, 5).unwrap();
    for (i, a) in pca.components.iter().enumerate() {
        for (j, b) in pca.components.iter().enumerate() {
            let d: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
            assert!(
                (d - f64::from(u8::from(i == j))).abs() < 1e-9,
                "<c{i}, c{j}> = {d}"
            );
        }
    }
    let r = &pca.explained_variance_ratio;
    assert_relative_eq!(r[0] + r[1] + r[2], 1.0, epsilon = 1e-10);
    assert!(r[3] < 1e-12 && r[4] < 1e-12 && r[0] > r[1] && r[1] > r[2]);
}

#[test]
fn pca_rejects_bad_input() {
    assert!(Pca::fit(&[], 2).is_err());
    assert!(Pca::fit(&[vec![1.0, 2.0]], 1).is_err());
    assert!(Pca::fit(&[vec![1.0, 2.0], vec![1.0, 2.0]], 1)
        .unwrap_err()
        .to_string()
        .contains("identical"));
    let ragged = Pca::fit(&[vec![1.0, 2.0], vec![1.0]], 1)
        .unwrap_err()
        .to_string();
    assert!(ragged.contains("vector 1"), "{ragged}");
    assert!(Pca::fit(&[vec![1.0, f64::NAN], vec![1.0, 2.0]], 1).is_err());
    assert!(Pca::fit(&[vec![1.0, 2.0], vec![0.0, 1.0]], 3).is_err());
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
    match e.method {
        EmbeddingMethod::Tsne {
            perplexity,
            iterations,
            seed,
            kl_divergence,
        } => {
            assert_eq!((perplexity, iterations, seed), (15.0, 500, 1));
            assert!(
                kl_divergence.is_finite() && kl_divergence > 0.0 && kl_divergence < 2.0,
                "KL {kl_divergence}"
            );
        }
        ref m => panic!("{m:?}"),
    }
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

#[test]
fn pca_embedding_reports_its_explained_variance() {
    let (data, labels) = clusters();
    let e = Embedding::pca("spectra", &data, labels).unwrap();
    assert_eq!(e.points.len(), 90);
    assert_eq!(e.classes(), ["bag", "handheld", "pocket"]);
    let EmbeddingMethod::Pca {
        explained_variance_ratio: [a, b],
    } = e.method
    else {
        panic!()
    };
    // Three equal, well-separated clusters: two axes carry most of the variance.
    assert!(a + b > 0.85 && a >= b, "{a} {b}");
    assert!(e.method.describe().contains("PCA"));
    assert!(Embedding::pca("x", &data, vec!["a".into()]).is_err());
}
