//! The hand-written Voigt helpers of `hvi_materials::tensor` against their nalgebra
//! counterparts (`Matrix3<f64>`, `SymmetricEigen`), on a fixed batch of 4096 seeded
//! random tensors: stresses with components in ±1 GPa and velocity gradients in
//! ±1e6 1/s. Each counterpart takes and returns the same Voigt arrays as the function it
//! stands for, so it measures what a switch would cost, conversions included.
//!
//! Before timing, every pair is checked to agree on the whole batch to a stated
//! tolerance (relative to the tensor's largest principal value), and the share of the
//! batch on which the two agree to the bit is printed. Results: docs/bench/tensor.md.
//!
//! - `cargo bench -p hvi-materials --features nalgebra-bench --bench tensor`: criterion, ns per batch of 4096
//!   calls; `TENSOR_BENCH_ORDER=nalgebra` times each nalgebra counterpart before its
//!   hand-written function, to interleave runs of both orders on a loaded machine.
//! - `TENSOR_CALLGRIND=NAME/SIDE` (SIDE `hand`, `nalgebra` or `none`) makes the binary
//!   run one side of one pair over the batch `PASSES` times and exit, without criterion,
//!   for `valgrind --tool=callgrind`: instructions per call are
//!   `(Ir(NAME/SIDE) − Ir(NAME/none)) / (4096 · PASSES)`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group};
use hvi_materials::tensor::{self, Sym3, VelocityGradient};
use nalgebra::{Matrix3, SymmetricEigen};

/// Tensors in the batch.
const BATCH: usize = 4096;
/// Passes over the batch in the callgrind mode.
const PASSES: usize = 16;
/// Largest stress component in the batch (Pa).
const STRESS_SCALE: f64 = 1e9;
/// Largest velocity-gradient component in the batch (1/s).
const GRADIENT_SCALE: f64 = 1e6;

/// The inputs of every pair: stresses, second stresses and velocity gradients.
struct Batch {
    stress: Vec<Sym3>,
    other: Vec<Sym3>,
    gradient: Vec<VelocityGradient>,
}

/// SplitMix64 (Steele, Lea & Flood 2014): a seeded, reproducible stream in [−1, 1).
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn batch() -> Batch {
    let mut random = SplitMix(29);
    let mut sym = |scale: f64| -> Sym3 { std::array::from_fn(|_| scale * random.next()) };
    let stress = (0..BATCH).map(|_| sym(STRESS_SCALE)).collect();
    let other = (0..BATCH).map(|_| sym(STRESS_SCALE)).collect();
    let gradient = (0..BATCH)
        .map(|_| std::array::from_fn(|_| std::array::from_fn(|_| GRADIENT_SCALE * random.next())))
        .collect();
    Batch {
        stress,
        other,
        gradient,
    }
}

/// The nalgebra counterparts, with the signatures of the hand-written functions.
mod na {
    use super::*;

    pub fn matrix(s: &Sym3) -> Matrix3<f64> {
        Matrix3::new(s[0], s[3], s[5], s[3], s[1], s[4], s[5], s[4], s[2])
    }

    pub fn voigt(m: &Matrix3<f64>) -> Sym3 {
        [
            m[(0, 0)],
            m[(1, 1)],
            m[(2, 2)],
            m[(0, 1)],
            m[(1, 2)],
            m[(2, 0)],
        ]
    }

    fn gradient(l: &VelocityGradient) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| l[i][j])
    }

    pub fn trace(s: &Sym3) -> f64 {
        matrix(s).trace()
    }

    fn deviator_matrix(s: &Sym3) -> Matrix3<f64> {
        let m = matrix(s);
        m - Matrix3::identity() * (m.trace() / 3.0)
    }

    pub fn deviator(s: &Sym3) -> Sym3 {
        voigt(&deviator_matrix(s))
    }

    pub fn double_dot(a: &Sym3, b: &Sym3) -> f64 {
        matrix(a).dot(&matrix(b))
    }

    pub fn von_mises(s: &Sym3) -> f64 {
        (1.5 * deviator_matrix(s).norm_squared()).sqrt()
    }

    pub fn cauchy(deviatoric: &Sym3, pressure: f64) -> Sym3 {
        voigt(&(matrix(deviatoric) - Matrix3::identity() * pressure))
    }

    pub fn symmetric_part(l: &VelocityGradient) -> Sym3 {
        let l = gradient(l);
        voigt(&((l + l.transpose()) * 0.5))
    }

    pub fn spin_commutator(l: &VelocityGradient, s: &Sym3) -> Sym3 {
        let l = gradient(l);
        let w = (l - l.transpose()) * 0.5;
        let s = matrix(s);
        voigt(&(w * s - s * w))
    }

    pub fn largest_eigenvalue(s: &Sym3) -> f64 {
        matrix(s).symmetric_eigenvalues().max()
    }

    pub fn principal_axes(s: &Sym3) -> ([f64; 3], [[f64; 3]; 3]) {
        let eigen = SymmetricEigen::new(matrix(s));
        let mut order = [0, 1, 2];
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let values = order.map(|k| eigen.eigenvalues[k]);
        let axes = order.map(|k| std::array::from_fn(|i| eigen.eigenvectors[(i, k)]));
        (values, axes)
    }

    pub fn tension_part(s: &Sym3) -> Sym3 {
        let eigen = SymmetricEigen::new(matrix(s));
        let mut t = Matrix3::zeros();
        for (k, &l) in eigen.eigenvalues.iter().enumerate() {
            if l > 0.0 {
                let e = eigen.eigenvectors.column(k);
                t += e * e.transpose() * l;
            }
        }
        voigt(&t)
    }
}

/// How a pair's results differ over the batch: the share identical to the bit and the
/// largest difference relative to the input's scale.
struct Agreement {
    identical: usize,
    worst: f64,
}

impl Agreement {
    fn of(pairs: impl Iterator<Item = (Vec<f64>, Vec<f64>, f64)>) -> Self {
        let mut agreement = Agreement {
            identical: 0,
            worst: 0.0,
        };
        for (hand, other, scale) in pairs {
            if hand
                .iter()
                .zip(&other)
                .all(|(x, y)| x.to_bits() == y.to_bits())
            {
                agreement.identical += 1;
            }
            for (x, y) in hand.iter().zip(&other) {
                agreement.worst = agreement.worst.max((x - y).abs() / scale);
            }
        }
        agreement
    }
}

/// Largest absolute principal value of `s`, the scale its results are compared on.
fn scale(s: &Sym3) -> f64 {
    let values = tensor::principal_axes(s).0;
    values[0].abs().max(values[2].abs()).max(f64::MIN_POSITIVE)
}

/// Relative tolerance of every pair but the eigenvectors: a few roundings of the scale.
const TOLERANCE: f64 = 1e-13;

/// Checks that each pair agrees on the whole batch within [`TOLERANCE`] of the scale
/// (eigenvectors: within `TOLERANCE · scale / gap` in angle, the conditioning of an
/// eigenvector with the eigenvalue gap `gap` to its neighbours) and prints the share of
/// the batch identical to the bit.
fn check_agreement(batch: &Batch) {
    let stress = &batch.stress;
    let sym = |f: &dyn Fn(&Sym3) -> Vec<f64>, g: &dyn Fn(&Sym3) -> Vec<f64>| {
        Agreement::of(stress.iter().map(|s| (f(s), g(s), scale(s))))
    };
    let gradient_scale = |l: &VelocityGradient| {
        l.iter()
            .flatten()
            .fold(f64::MIN_POSITIVE, |m, x| m.max(x.abs()))
    };
    let pairs = [
        (
            "trace",
            sym(&|s| vec![tensor::trace(s)], &|s| vec![na::trace(s)]),
        ),
        (
            "deviator",
            sym(&|s| tensor::deviator(s).to_vec(), &|s| {
                na::deviator(s).to_vec()
            }),
        ),
        (
            "double_dot",
            Agreement::of(stress.iter().zip(&batch.other).map(|(a, b)| {
                let scale = scale(a) * scale(b);
                (
                    vec![tensor::double_dot(a, b)],
                    vec![na::double_dot(a, b)],
                    scale,
                )
            })),
        ),
        (
            "von_mises",
            sym(&|s| vec![tensor::von_mises(s)], &|s| vec![na::von_mises(s)]),
        ),
        (
            "cauchy",
            sym(&|s| tensor::cauchy(s, s[0]).to_vec(), &|s| {
                na::cauchy(s, s[0]).to_vec()
            }),
        ),
        (
            "symmetric_part",
            Agreement::of(batch.gradient.iter().map(|l| {
                let (hand, other) = (tensor::symmetric_part(l), na::symmetric_part(l));
                (hand.to_vec(), other.to_vec(), gradient_scale(l))
            })),
        ),
        (
            "spin_commutator",
            Agreement::of(batch.gradient.iter().zip(stress).map(|(l, s)| {
                let hand = tensor::spin_commutator(l, s);
                let other = na::spin_commutator(l, s);
                (hand.to_vec(), other.to_vec(), gradient_scale(l) * scale(s))
            })),
        ),
        (
            "largest_eigenvalue",
            sym(&|s| vec![tensor::largest_eigenvalue(s)], &|s| {
                vec![na::largest_eigenvalue(s)]
            }),
        ),
        (
            "principal_axes (values)",
            sym(&|s| tensor::principal_axes(s).0.to_vec(), &|s| {
                na::principal_axes(s).0.to_vec()
            }),
        ),
        (
            "tension_part",
            sym(&|s| tensor::tension_part(s).to_vec(), &|s| {
                na::tension_part(s).to_vec()
            }),
        ),
    ];
    for (name, agreement) in &pairs {
        println!(
            "{name}: {} of {BATCH} identical to the bit, largest difference {:.2e} of the scale",
            agreement.identical, agreement.worst
        );
        assert!(
            agreement.worst <= TOLERANCE,
            "{name}: {:.3e}",
            agreement.worst
        );
    }
    check_axes(stress);
}

/// The eigenvectors of the two `principal_axes` agree up to sign, within
/// `TOLERANCE · scale / gap` in angle.
fn check_axes(stress: &[Sym3]) {
    let mut worst: f64 = 0.0;
    for s in stress {
        let (values, hand) = tensor::principal_axes(s);
        let other = na::principal_axes(s).1;
        for k in 0..3 {
            let gap = (0..3)
                .filter(|&j| j != k)
                .map(|j| (values[k] - values[j]).abs())
                .fold(f64::INFINITY, f64::min);
            let (a, b) = (hand[k], other[k]);
            let sine = [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ];
            let angle = sine.iter().map(|x| x * x).sum::<f64>().sqrt();
            worst = worst.max(angle * gap / scale(s));
        }
    }
    println!("principal_axes (vectors): largest angle × gap / scale {worst:.2e}");
    assert!(worst <= TOLERANCE, "principal_axes vectors: {worst:.3e}");
}

/// One pair's two sides, each run over the whole batch.
struct Pair {
    name: &'static str,
    hand: fn(&Batch) -> f64,
    nalgebra: fn(&Batch) -> f64,
}

/// Sums over the batch of `f` of the stress, folded into one number so that nothing is
/// optimised away.
macro_rules! over_stress {
    ($f:path) => {
        |b: &Batch| b.stress.iter().map(|s| fold($f(black_box(s)))).sum()
    };
}

/// Folds a result into a number for [`over_stress`].
trait Fold {
    fn fold(self) -> f64;
}

impl Fold for f64 {
    fn fold(self) -> f64 {
        self
    }
}

impl Fold for Sym3 {
    fn fold(self) -> f64 {
        self.iter().sum()
    }
}

impl Fold for ([f64; 3], [[f64; 3]; 3]) {
    fn fold(self) -> f64 {
        self.0.iter().sum::<f64>() + self.1.iter().flatten().sum::<f64>()
    }
}

fn fold(x: impl Fold) -> f64 {
    black_box(x).fold()
}

fn pairs() -> Vec<Pair> {
    vec![
        Pair {
            name: "trace",
            hand: over_stress!(tensor::trace),
            nalgebra: over_stress!(na::trace),
        },
        Pair {
            name: "deviator",
            hand: over_stress!(tensor::deviator),
            nalgebra: over_stress!(na::deviator),
        },
        Pair {
            name: "double_dot",
            hand: |b| {
                let pairs = b.stress.iter().zip(&b.other);
                pairs
                    .map(|(x, y)| tensor::double_dot(black_box(x), black_box(y)))
                    .sum()
            },
            nalgebra: |b| {
                let pairs = b.stress.iter().zip(&b.other);
                pairs
                    .map(|(x, y)| na::double_dot(black_box(x), black_box(y)))
                    .sum()
            },
        },
        Pair {
            name: "von_mises",
            hand: over_stress!(tensor::von_mises),
            nalgebra: over_stress!(na::von_mises),
        },
        Pair {
            name: "cauchy",
            hand: |b| {
                b.stress
                    .iter()
                    .map(|s| fold(tensor::cauchy(black_box(s), 1e8)))
                    .sum()
            },
            nalgebra: |b| {
                b.stress
                    .iter()
                    .map(|s| fold(na::cauchy(black_box(s), 1e8)))
                    .sum()
            },
        },
        Pair {
            name: "symmetric_part",
            hand: |b| {
                b.gradient
                    .iter()
                    .map(|l| fold(tensor::symmetric_part(black_box(l))))
                    .sum()
            },
            nalgebra: |b| {
                b.gradient
                    .iter()
                    .map(|l| fold(na::symmetric_part(black_box(l))))
                    .sum()
            },
        },
        Pair {
            name: "spin_commutator",
            hand: |b| {
                let pairs = b.gradient.iter().zip(&b.stress);
                pairs
                    .map(|(l, s)| fold(tensor::spin_commutator(black_box(l), black_box(s))))
                    .sum()
            },
            nalgebra: |b| {
                let pairs = b.gradient.iter().zip(&b.stress);
                pairs
                    .map(|(l, s)| fold(na::spin_commutator(black_box(l), black_box(s))))
                    .sum()
            },
        },
        Pair {
            name: "largest_eigenvalue",
            hand: over_stress!(tensor::largest_eigenvalue),
            nalgebra: over_stress!(na::largest_eigenvalue),
        },
        Pair {
            name: "principal_axes",
            hand: over_stress!(tensor::principal_axes),
            nalgebra: over_stress!(na::principal_axes),
        },
        Pair {
            name: "tension_part",
            hand: over_stress!(tensor::tension_part),
            nalgebra: over_stress!(na::tension_part),
        },
    ]
}

fn bench_pairs(c: &mut Criterion) {
    let batch = batch();
    check_agreement(&batch);
    let nalgebra_first = std::env::var("TENSOR_BENCH_ORDER").is_ok_and(|o| o == "nalgebra");
    for pair in pairs() {
        let mut group = c.benchmark_group(pair.name);
        let sides = [("hand", pair.hand), ("nalgebra", pair.nalgebra)];
        let order = if nalgebra_first { [1, 0] } else { [0, 1] };
        for (side, run) in order.map(|k| sides[k]) {
            group.bench_function(side, |bencher| bencher.iter(|| run(&batch)));
        }
        group.finish();
    }
}

/// The callgrind mode: runs one side (`hand`, `nalgebra`, or `none` for the setup alone)
/// of the pair `name` over the batch [`PASSES`] times.
fn count_instructions(which: &str) {
    let (name, side) = which.split_once('/').expect("TENSOR_CALLGRIND=NAME/SIDE");
    let batch = batch();
    let pair = pairs()
        .into_iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("no pair {name}"));
    let run = match side {
        "hand" => pair.hand,
        "nalgebra" => pair.nalgebra,
        "none" => |_: &Batch| 0.0,
        _ => panic!("side {side}: hand, nalgebra or none"),
    };
    let total: f64 = (0..PASSES).map(|_| run(black_box(&batch))).sum();
    black_box(total);
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = bench_pairs
}

fn main() {
    if let Ok(which) = std::env::var("TENSOR_CALLGRIND") {
        count_instructions(&which);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
