//! SPH gauges (`[[sph.gauges]]`): velocity, pressure and the normal Cauchy stresses at
//! named points, as Shepard (kernel-normalised) averages over the particles whose
//! support holds the point:
//!
//! q(x) = Σⱼ Vⱼ qⱼ W(|x − xⱼ|, hⱼ) / Σⱼ Vⱼ W(|x − xⱼ|, hⱼ), Vⱼ = mⱼ/ρⱼ.
//!
//! The normalisation makes a uniform field exact, also next to a free surface, where a
//! plain SPH sum would lose the missing neighbours' share. Symmetry planes add mirror
//! images as in the force loop: a mirrored particle carries its velocity with the
//! normal component negated and the same normal stresses (a reflection leaves the
//! diagonal of the stress tensor unchanged). A point that no particle reaches gives NaN.
//!
//! Gauges are sampled after [`Solver::prepare`], where positions, pressure and stress
//! are those of tⁿ and the velocity the half-step v^{n−½} that the step starts from.

use hvi_case::coupling::SphGauge;
use hvi_case::{KernelKind, Side, SymmetryPlane};
use hvi_materials::tensor;

use crate::Solver;
use crate::kernel::{CubicSpline, Kernel};
use crate::output::{FileMark, GaugeWriter, OutputError};
use crate::particles::Particles;

/// The averages at one gauge.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GaugeValue {
    /// Velocity (m/s).
    pub velocity: [f64; 3],
    /// Pressure (Pa, compression positive).
    pub pressure: f64,
    /// Normal Cauchy stresses σxx, σyy, σzz (Pa, tension positive).
    pub stress: [f64; 3],
}

impl GaugeValue {
    /// The values in the column order of `gauges.csv`.
    pub fn columns(&self) -> [f64; 7] {
        let (v, s) = (self.velocity, self.stress);
        [v[0], v[1], v[2], self.pressure, s[0], s[1], s[2]]
    }
}

/// A gauge point or one of its mirror images, with the axes it is mirrored across.
#[derive(Clone, Copy, Debug)]
struct Image {
    point: [f64; 3],
    flipped: [bool; 3],
}

/// Mirror images of `point` across every plane closer than `support` (planes in order,
/// each also mirroring the images of the earlier ones, so corners are covered).
fn images(point: [f64; 3], planes: &[SymmetryPlane], support: f64) -> Vec<Image> {
    let mut out = vec![Image {
        point,
        flipped: [false; 3],
    }];
    for plane in planes {
        let k = plane.axis.index();
        for i in 0..out.len() {
            let x = out[i].point[k];
            let distance = match plane.keep {
                Side::Above => x - plane.position,
                Side::Below => plane.position - x,
            };
            if distance.abs() < support {
                let mut image = out[i];
                image.point[k] = 2.0 * plane.position - x;
                image.flipped[k] = !image.flipped[k];
                out.push(image);
            }
        }
    }
    out
}

/// Shepard average at `point` over the active particles of `p` and their mirror images
/// across `planes`, with kernel `K`.
pub fn sample<K: Kernel>(p: &Particles, planes: &[SymmetryPlane], point: [f64; 3]) -> GaugeValue {
    let h_max = (0..p.len())
        .filter(|&i| p.active[i])
        .map(|i| p.smoothing_length[i])
        .fold(0.0, f64::max);
    let support = K::SUPPORT * h_max;
    let (mut weight, mut sum) = (0.0, [0.0; 7]);
    for image in images(point, planes, support) {
        for i in 0..p.len() {
            if !p.active[i] {
                continue;
            }
            let x = p.position[i];
            let d = [
                image.point[0] - x[0],
                image.point[1] - x[1],
                image.point[2] - x[2],
            ];
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let h = p.smoothing_length[i];
            if r2 >= (K::SUPPORT * h).powi(2) {
                continue;
            }
            let w = p.mass[i] / p.density[i] * K::value(r2.sqrt(), h);
            let v = p.velocity[i];
            let sigma = tensor::cauchy(&p.stress[i].deviatoric, p.pressure[i]);
            let q = [
                if image.flipped[0] { -v[0] } else { v[0] },
                if image.flipped[1] { -v[1] } else { v[1] },
                if image.flipped[2] { -v[2] } else { v[2] },
                p.pressure[i],
                sigma[0],
                sigma[1],
                sigma[2],
            ];
            weight += w;
            for c in 0..7 {
                sum[c] += w * q[c];
            }
        }
    }
    let q = if weight > 0.0 {
        sum.map(|s| s / weight)
    } else {
        [f64::NAN; 7]
    };
    GaugeValue {
        velocity: [q[0], q[1], q[2]],
        pressure: q[3],
        stress: [q[4], q[5], q[6]],
    }
}

/// Samples every gauge of a case after each `prepare` and writes `gauges.csv`.
#[derive(Debug)]
pub struct GaugeRecorder {
    points: Vec<[f64; 3]>,
    writer: GaugeWriter,
}

impl GaugeRecorder {
    /// A recorder writing `path` for `gauges`; `None` when there are none (then no
    /// `gauges.csv` is written).
    pub fn create(
        path: impl Into<std::path::PathBuf>,
        gauges: &[SphGauge],
    ) -> Result<Option<Self>, OutputError> {
        if gauges.is_empty() {
            return Ok(None);
        }
        let names: Vec<&str> = gauges.iter().map(|g| g.name.as_str()).collect();
        Ok(Some(Self {
            points: gauges.iter().map(|g| g.point).collect(),
            writer: GaugeWriter::create(path, &names, 64)?,
        }))
    }

    /// The gauges' values in the solver's current (prepared) state.
    pub fn sample(&self, solver: &Solver) -> Vec<GaugeValue> {
        self.points
            .iter()
            .map(|&x| match solver.settings().kernel {
                KernelKind::CubicSpline => {
                    sample::<CubicSpline>(&solver.particles, solver.symmetry(), x)
                }
            })
            .collect()
    }

    /// Writes the row of the solver's current time.
    pub fn record(&mut self, solver: &Solver) -> Result<(), OutputError> {
        let values = self.sample(solver);
        self.writer.write(solver.time(), &values)
    }

    /// Continues `path` for `gauges` from a checkpoint that marked the file `from` at
    /// `mark`.
    pub fn resume(
        path: impl Into<std::path::PathBuf>,
        from: &std::path::Path,
        gauges: &[SphGauge],
        mark: &FileMark,
    ) -> Result<Self, OutputError> {
        Ok(Self {
            points: gauges.iter().map(|g| g.point).collect(),
            writer: GaugeWriter::resume(path, from, mark, gauges.len(), 64)?,
        })
    }

    /// Flushes `gauges.csv` and marks where it stands, for a checkpoint.
    pub fn mark(&mut self) -> Result<FileMark, OutputError> {
        self.writer.mark()
    }

    /// Flushes and closes `gauges.csv`.
    pub fn finish(self) -> Result<(), OutputError> {
        self.writer.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use hvi_case::Axis;
    use hvi_materials::Material;
    use std::collections::BTreeMap;

    fn lattice(n: usize, dx: f64) -> Particles {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/materials.toml");
        let lib: BTreeMap<String, Material> =
            toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let m = &lib["Al6061-T6"];
        let mut p = Particles::default();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let x = [i, j, k].map(|c| (c as f64 + 0.5) * dx);
                    p.push(0, 0, m, x, [0.0; 3], m.density * dx * dx * dx, 1.2 * dx);
                }
            }
        }
        p
    }

    /// A uniform stress (and velocity) field gives exactly that stress at a gauge,
    /// inside the body, at a corner of it, and next to a symmetry plane.
    #[test]
    fn uniform_field_is_reproduced() {
        let dx = 1e-3;
        let mut p = lattice(6, dx);
        let deviatoric = [2.0e8, -0.5e8, -1.5e8, 3.0e7, -1.0e7, 4.0e7];
        let pressure = 7.0e8;
        for i in 0..p.len() {
            p.stress[i].deviatoric = deviatoric;
            p.pressure[i] = pressure;
            p.velocity[i] = [10.0, -20.0, 30.0];
            // Density varies (as in a compressed body); Shepard weights still sum to one.
            p.density[i] *= 1.0 + 0.01 * (i % 7) as f64;
        }
        let expected = [
            deviatoric[0] - pressure,
            deviatoric[1] - pressure,
            deviatoric[2] - pressure,
        ];
        for point in [[3.1e-3, 2.7e-3, 3.3e-3], [0.2e-3, 0.1e-3, 5.9e-3]] {
            let g = sample::<CubicSpline>(&p, &[], point);
            assert_relative_eq!(g.pressure, pressure, max_relative = 1e-12);
            for c in 0..3 {
                assert_relative_eq!(g.stress[c], expected[c], max_relative = 1e-12);
            }
            for (c, v) in [10.0, -20.0, 30.0].into_iter().enumerate() {
                assert_relative_eq!(g.velocity[c], v, max_relative = 1e-12);
            }
        }
        let plane = SymmetryPlane {
            axis: Axis::X,
            position: 0.0,
            keep: Side::Above,
        };
        let g = sample::<CubicSpline>(&p, &[plane], [0.3e-3, 3.0e-3, 3.0e-3]);
        for c in 0..3 {
            assert_relative_eq!(g.stress[c], expected[c], max_relative = 1e-12);
        }
        let far = sample::<CubicSpline>(&p, &[], [1.0, 1.0, 1.0]);
        assert!(far.pressure.is_nan());
    }

    /// Mirror images cancel the normal velocity on a symmetry plane.
    #[test]
    fn symmetry_plane_mirrors_normal_velocity() {
        let dx = 1e-3;
        let mut p = lattice(4, dx);
        for v in &mut p.velocity {
            *v = [5.0, 1.0, 0.0];
        }
        let plane = SymmetryPlane {
            axis: Axis::X,
            position: 0.0,
            keep: Side::Above,
        };
        let g = sample::<CubicSpline>(&p, &[plane], [0.0, 2.0e-3, 2.0e-3]);
        assert!(g.velocity[0].abs() < 1e-12, "{:?}", g.velocity);
        assert_relative_eq!(g.velocity[1], 1.0, max_relative = 1e-12);
    }
}
