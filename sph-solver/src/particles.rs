//! Particle storage (structure of arrays) and its initial filling from part shapes.

use std::f64::consts::PI;

use hvi_case::{Case, Part, Shape, Side, SymmetryPlane, VelocityPulse};
use hvi_materials::{Material, StressPoint, Sym3};

use crate::SphError;

/// All particles of an SPH model, one array per field. Index `i` is the same particle in
/// every array; the arrays are permuted together when particles are reordered by cell.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Particles {
    /// Stable id (creation index).
    pub id: Vec<u32>,
    /// Part index into the case's `parts`.
    pub part: Vec<u16>,
    /// Material index into [`crate::Solver::materials`].
    pub material: Vec<u16>,
    /// Position at step n (m).
    pub position: Vec<[f64; 3]>,
    /// Velocity at the half step n − 1/2 (m/s).
    pub velocity: Vec<[f64; 3]>,
    /// Acceleration of the previous step (m/s²).
    pub acceleration: Vec<[f64; 3]>,
    /// Mass (kg).
    pub mass: Vec<f64>,
    /// Density (kg/m³).
    pub density: Vec<f64>,
    /// Smoothing length h (m).
    pub smoothing_length: Vec<f64>,
    /// Initial smoothing length h0 (m); h stays within the case's bounds around it.
    pub initial_smoothing_length: Vec<f64>,
    /// Specific internal energy (J/kg).
    pub internal_energy: Vec<f64>,
    /// Deviatoric stress, plastic strain, temperature, failure.
    pub stress: Vec<StressPoint>,
    /// Pressure (Pa) from the last EOS evaluation.
    pub pressure: Vec<f64>,
    /// Longitudinal wave speed (m/s) from the last EOS evaluation.
    pub sound_speed: Vec<f64>,
    /// Monaghan artificial stress R/ρ² from the last stress update (zero without tension).
    pub artificial_stress: Vec<Sym3>,
    /// False once a particle has left the deactivation box.
    pub active: Vec<bool>,
}

impl Particles {
    /// Number of particles, active or not.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// No particles.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Keeps the particles listed in `order`, in that order (reordering and compaction).
    pub fn permute(&mut self, order: &[u32]) {
        fn apply<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
            *v = order.iter().map(|&k| v[k as usize]).collect();
        }
        apply(&mut self.id, order);
        apply(&mut self.part, order);
        apply(&mut self.material, order);
        apply(&mut self.position, order);
        apply(&mut self.velocity, order);
        apply(&mut self.acceleration, order);
        apply(&mut self.mass, order);
        apply(&mut self.density, order);
        apply(&mut self.smoothing_length, order);
        apply(&mut self.initial_smoothing_length, order);
        apply(&mut self.internal_energy, order);
        apply(&mut self.stress, order);
        apply(&mut self.pressure, order);
        apply(&mut self.sound_speed, order);
        apply(&mut self.artificial_stress, order);
        apply(&mut self.active, order);
    }

    /// Appends one particle at rest state of `material`.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        part: u16,
        material_index: u16,
        material: &Material,
        position: [f64; 3],
        velocity: [f64; 3],
        mass: f64,
        smoothing_length: f64,
    ) {
        self.id.push(self.id.len() as u32);
        self.part.push(part);
        self.material.push(material_index);
        self.position.push(position);
        self.velocity.push(velocity);
        self.acceleration.push([0.0; 3]);
        self.mass.push(mass);
        self.density.push(material.density);
        self.smoothing_length.push(smoothing_length);
        self.initial_smoothing_length.push(smoothing_length);
        self.internal_energy.push(0.0);
        self.stress.push(material.initial_point());
        self.pressure.push(0.0);
        self.sound_speed.push(0.0);
        self.artificial_stress.push([0.0; 6]);
        self.active.push(true);
    }
}

/// Lattice points and the volume each one represents, for one part.
#[derive(Clone, Debug)]
pub struct Lattice {
    /// Lattice points (particle positions, m).
    pub points: Vec<[f64; 3]>,
    /// Volume per particle (m³): the exact (clipped) shape volume over the count where it
    /// is known, the lattice cell volume otherwise.
    pub volume_per_point: f64,
}

fn on_material_side(p: &[f64; 3], planes: &[SymmetryPlane]) -> bool {
    planes.iter().all(|s| {
        let x = p[s.axis.index()];
        match s.keep {
            Side::Above => x >= s.position,
            Side::Below => x <= s.position,
        }
    })
}

/// Fraction of a body symmetric about `center` (on the axes `axes`) that the symmetry
/// planes keep: ½ per plane through the centre, 1 for planes that miss it. `None` when
/// a plane cuts the body elsewhere (the exact clipped volume is then not computed).
fn symmetric_fraction(
    center: &[f64; 3],
    extent: [f64; 3],
    planes: &[SymmetryPlane],
) -> Option<f64> {
    let mut fraction = 1.0;
    for s in planes {
        let k = s.axis.index();
        let offset = center[k] - s.position;
        if offset.abs() <= 1e-12 * extent[k].max(1e-30) {
            fraction *= 0.5;
        } else if offset.abs() < extent[k] {
            return None;
        }
    }
    Some(fraction)
}

/// Fills a shape with a cubic lattice of spacing `dx` (points at cell centres).
/// Boxes are filled exactly (spacing adjusted per axis to fit a whole number of cells);
/// spheres and cylinders are filled from a lattice anchored at their centre, so that
/// symmetry planes through the centre see mirror-symmetric points.
pub fn fill_shape(shape: &Shape, dx: f64, planes: &[SymmetryPlane]) -> Lattice {
    match shape {
        Shape::Box { min, max } => {
            let mut lo = *min;
            let mut hi = *max;
            for s in planes {
                let k = s.axis.index();
                match s.keep {
                    Side::Above => lo[k] = lo[k].max(s.position),
                    Side::Below => hi[k] = hi[k].min(s.position),
                }
            }
            let mut n = [0usize; 3];
            let mut d = [0.0; 3];
            for k in 0..3 {
                let len = (hi[k] - lo[k]).max(0.0);
                n[k] = if len > 0.0 {
                    ((len / dx).round() as usize).max(1)
                } else {
                    0
                };
                d[k] = if n[k] > 0 { len / n[k] as f64 } else { dx };
            }
            let mut points = Vec::with_capacity(n[0] * n[1] * n[2]);
            for i in 0..n[0] {
                for j in 0..n[1] {
                    for k in 0..n[2] {
                        points.push([
                            lo[0] + (i as f64 + 0.5) * d[0],
                            lo[1] + (j as f64 + 0.5) * d[1],
                            lo[2] + (k as f64 + 0.5) * d[2],
                        ]);
                    }
                }
            }
            Lattice {
                points,
                volume_per_point: d[0] * d[1] * d[2],
            }
        }
        Shape::Sphere { center, radius } => {
            let m = (radius / dx).ceil() as i64 + 1;
            let mut points = Vec::new();
            for i in -m..m {
                for j in -m..m {
                    for k in -m..m {
                        let off = [
                            (i as f64 + 0.5) * dx,
                            (j as f64 + 0.5) * dx,
                            (k as f64 + 0.5) * dx,
                        ];
                        if off[0] * off[0] + off[1] * off[1] + off[2] * off[2] <= radius * radius {
                            let p = [center[0] + off[0], center[1] + off[1], center[2] + off[2]];
                            if on_material_side(&p, planes) {
                                points.push(p);
                            }
                        }
                    }
                }
            }
            let exact = symmetric_fraction(center, [*radius; 3], planes)
                .map(|f| f * 4.0 / 3.0 * PI * radius.powi(3));
            let volume_per_point = match exact {
                Some(v) if !points.is_empty() => v / points.len() as f64,
                _ => dx * dx * dx,
            };
            Lattice {
                points,
                volume_per_point,
            }
        }
        Shape::Cylinder {
            base,
            axis,
            radius,
            length,
        } => {
            let a = axis.index();
            let (b, c) = ((a + 1) % 3, (a + 2) % 3);
            let n_axial = ((length / dx).round() as usize).max(1);
            let d_axial = length / n_axial as f64;
            let m = (radius / dx).ceil() as i64 + 1;
            let mut points = Vec::new();
            for s in 0..n_axial {
                for i in -m..m {
                    for j in -m..m {
                        let (u, w) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
                        if u * u + w * w <= radius * radius {
                            let mut p = *base;
                            p[a] += (s as f64 + 0.5) * d_axial;
                            p[b] += u;
                            p[c] += w;
                            if on_material_side(&p, planes) {
                                points.push(p);
                            }
                        }
                    }
                }
            }
            let mut center = *base;
            center[a] += 0.5 * length;
            let mut extent = [*radius; 3];
            extent[a] = 0.5 * length;
            let exact = symmetric_fraction(&center, extent, planes)
                .map(|f| f * PI * radius * radius * length);
            let volume_per_point = match exact {
                Some(v) if !points.is_empty() => v / points.len() as f64,
                _ => dx * dx * d_axial,
            };
            Lattice {
                points,
                volume_per_point,
            }
        }
    }
}

fn pulse_velocity(pulse: &VelocityPulse, p: &[f64; 3]) -> f64 {
    let s = p[pulse.axis.index()] - pulse.center;
    if s.abs() < 0.5 * pulse.width {
        let c = (PI * s / pulse.width).cos();
        pulse.amplitude * c * c
    } else {
        0.0
    }
}

/// Index in `material_names` of the material of `part`.
pub(crate) fn material_of(material_names: &[String], part: &Part) -> Result<usize, SphError> {
    material_names
        .iter()
        .position(|n| *n == part.material)
        .ok_or_else(|| {
            SphError::Setup(format!(
                "part `{}`: material `{}` not loaded",
                part.name, part.material
            ))
        })
}

/// Builds the particles of every part of `case`. `materials` is indexed like the
/// returned particles' `material` field; `material_names[i]` names `materials[i]`.
pub fn build_particles(
    case: &Case,
    material_names: &[String],
    materials: &[Material],
) -> Result<Particles, SphError> {
    let mut particles = Particles::default();
    for (part_index, part) in case.parts.iter().enumerate() {
        let dx = part
            .spacing
            .or(case.sph.spacing)
            .ok_or_else(|| SphError::Setup(format!("part `{}` has no spacing", part.name)))?;
        let material_index = material_of(material_names, part)?;
        let material = &materials[material_index];
        let lattice = fill_shape(&part.shape, dx, &case.symmetry);
        if lattice.points.is_empty() {
            return Err(SphError::Setup(format!(
                "part `{}` yields no particles at spacing {dx} m",
                part.name
            )));
        }
        let mass = material.density * lattice.volume_per_point;
        let h0 = case.sph.h_factor * dx;
        for p in &lattice.points {
            let mut v = part.velocity;
            if let Some(pulse) = &part.velocity_pulse {
                v[pulse.axis.index()] += pulse_velocity(pulse, p);
            }
            particles.push(
                part_index as u16,
                material_index as u16,
                material,
                *p,
                v,
                mass,
                h0,
            );
        }
    }
    if particles.len() > u32::MAX as usize {
        return Err(SphError::Setup("more than 2^32 particles".into()));
    }
    Ok(particles)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use hvi_case::Axis;

    fn plane(axis: Axis) -> SymmetryPlane {
        SymmetryPlane {
            axis,
            position: 0.0,
            keep: Side::Above,
        }
    }

    #[test]
    fn box_fill_is_exact() {
        let l = fill_shape(
            &Shape::Box {
                min: [0.0, 0.0, 0.0],
                max: [1.0, 2.0, 0.3],
            },
            0.1,
            &[],
        );
        assert_eq!(l.points.len(), 10 * 20 * 3);
        assert_relative_eq!(
            l.volume_per_point * l.points.len() as f64,
            0.6,
            max_relative = 1e-12
        );
    }

    #[test]
    fn quarter_sphere_keeps_quarter_mass_and_mirror_symmetry() {
        let shape = Shape::Sphere {
            center: [0.0, 0.0, -5.0],
            radius: 5.0,
        };
        let full = fill_shape(&shape, 0.5, &[]);
        let quarter = fill_shape(&shape, 0.5, &[plane(Axis::X), plane(Axis::Y)]);
        assert_eq!(full.points.len(), 4 * quarter.points.len());
        let v = quarter.volume_per_point * quarter.points.len() as f64;
        assert_relative_eq!(v, PI * 125.0 / 3.0, max_relative = 1e-12);
        assert!(quarter.points.iter().all(|p| p[0] > 0.0 && p[1] > 0.0));
    }

    #[test]
    fn box_clipped_by_symmetry_plane() {
        let shape = Shape::Box {
            min: [-1.0, -1.0, 0.0],
            max: [1.0, 1.0, 0.2],
        };
        let l = fill_shape(&shape, 0.1, &[plane(Axis::X)]);
        assert_eq!(l.points.len(), 10 * 20 * 2);
        assert!(l.points.iter().all(|p| p[0] > 0.0));
    }

    /// `hvi_case::lattice::count`, which `load` and `check` use to refuse empty parts
    /// and to size a run before building it, gives exactly the number of points this
    /// lattice holds, for spheres, boxes and cylinders of any size against the spacing,
    /// anywhere against up to two symmetry planes.
    #[test]
    fn the_analytic_count_matches_the_lattice() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let axes = [Axis::X, Axis::Y, Axis::Z];
        for case in 0..400 {
            let dx = 0.05 + 0.2 * uniform();
            let size = if case % 7 == 0 { 0.3 } else { 2.0 } * dx * (0.1 + 4.0 * uniform());
            let at = |u: f64| [u - 0.5, 0.3 * u, -0.2 * u];
            let shape = match case % 3 {
                0 => Shape::Sphere {
                    center: at(uniform()),
                    radius: size,
                },
                1 => {
                    let min = at(uniform());
                    Shape::Box {
                        min,
                        max: [min[0] + size, min[1] + 0.7 * size, min[2] + 1.3 * size],
                    }
                }
                _ => Shape::Cylinder {
                    base: at(uniform()),
                    axis: axes[case % 3],
                    radius: size,
                    length: 1.5 * size,
                },
            };
            let planes: Vec<SymmetryPlane> = (0..case % 3)
                .map(|k| SymmetryPlane {
                    axis: axes[(case / 3 + k) % 3],
                    position: if case % 5 == 0 { 0.0 } else { uniform() - 0.5 },
                    keep: if uniform() < 0.5 {
                        Side::Above
                    } else {
                        Side::Below
                    },
                })
                .collect();
            let counted = hvi_case::lattice::count(&shape, dx, &planes);
            let built = fill_shape(&shape, dx, &planes).points.len();
            assert!(counted.exact, "{shape:?}");
            assert_eq!(
                counted.points, built as f64,
                "{shape:?} at {dx} with {planes:?}"
            );
        }
    }
}
