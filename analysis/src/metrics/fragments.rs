//! Fragments of a debris cloud: connected sets of particles, counted in the full body
//! when the model is a half or a quarter of it (docs/reference.md, "Fragments").
//!
//! - **Link.** Two particles `i`, `j` belong to the same fragment when they are closer
//!   than [`LINK_FACTOR`] `· (h_i + h_j)`, 1.5 spacings at the cases' h = 1.2 spacings:
//!   a particle's first neighbours on the lattice (1 and √2 spacings) link, its second
//!   ones (2 spacings) do not, so that one layer of failed material between two pieces
//!   separates them. The whole kernel support (`h_i + h_j`, the plates' connected
//!   pieces in `pieces.rs`) would reach across it. A failed particle (spalled, or failed
//!   by damage: no tension, no deviatoric stress) links to nothing: material cannot
//!   hold together across it, so each failed particle is a fragment of its own (the
//!   smallest fragment the resolution can show).
//! - **Symmetry.** Each symmetry plane of the model stands for the mirror image beyond
//!   it. A particle also links to the mirror images of the particles near a plane
//!   (within the link length of the image), exactly as in the full body. The images are
//!   the elements of the group G of the planes' reflections (|G| = 2^planes); a model
//!   fragment F that links with its own image g(F) is one body with it. With H ⊆ G the
//!   group of the images F links with (a union-find whose labels are reflections,
//!   combined by XOR), the full body holds |G|/|H| copies of the fragment, each of mass
//!   |H| · m_F, and its centre-of-mass velocity has zero component along the normal of
//!   any plane that an element of H reflects. The count and masses therefore do not
//!   depend on where the planes cut the cloud (tested).
//! - **Per fragment**: full-body mass, centre-of-mass velocity, equivalent diameter
//!   `(6 V / π)^(1/3)` of the volume `V = Σ m_i/ρ_i` at the particles' current
//!   densities, mass share of each part, particle count (in the model).
//!
//! The pair search is a cell grid of side `2 max h` (each particle against the 27 cells
//! around it), so the cost is O(N) for a bounded number of particles per cell.
use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::ParticleView;

/// The link length over `h_i + h_j`.
pub const LINK_FACTOR: f64 = 0.625;

/// A symmetry plane of the model: its normal axis (0, 1, 2) and position (m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MirrorPlane {
    /// Axis index of the plane's normal.
    pub axis: usize,
    /// Coordinate of the plane along its normal (m).
    pub position: f64,
}

/// One fragment, as the full body holds it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Fragment {
    /// Mass of one copy in the full body (kg).
    pub mass_kg: f64,
    /// Copies of it in the full body (|G|/|H|; 1 in a full model).
    pub copies: usize,
    /// Centre-of-mass velocity of one copy (m/s).
    pub velocity_m_s: [f64; 3],
    /// Centre-of-mass position of the model's part of it (m).
    pub centre_m: [f64; 3],
    /// Diameter of the sphere of its volume (m).
    pub equivalent_diameter_m: f64,
    /// Mass share of each part (indexed by part; sums to 1).
    pub part_share: Vec<f64>,
    /// Particles of the model in it.
    pub particles: usize,
    /// A lone failed particle (material broken at the resolution's scale).
    pub failed: bool,
}

impl Fragment {
    /// Speed of its centre of mass (m/s).
    pub fn speed_m_s(&self) -> f64 {
        self.velocity_m_s.iter().map(|v| v * v).sum::<f64>().sqrt()
    }
}

/// The fragments of a cloud and what a run reports of them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FragmentSummary {
    /// Time of the frame they were taken at (s).
    pub time_s: f64,
    /// Part names, in the order of [`Fragment::part_share`].
    pub part_names: Vec<String>,
    /// The fragments, heaviest first (ties by particle count, then by position).
    pub fragments: Vec<Fragment>,
}

impl FragmentSummary {
    /// Fragments in the full body (Σ copies).
    pub fn count(&self) -> usize {
        self.fragments.iter().map(|f| f.copies).sum()
    }

    /// Mass of the cloud in the full body (kg).
    pub fn total_mass_kg(&self) -> f64 {
        self.fragments
            .iter()
            .map(|f| f.mass_kg * f.copies as f64)
            .sum()
    }

    /// The heaviest fragment.
    pub fn largest(&self) -> Option<&Fragment> {
        self.fragments.first()
    }

    /// `(m, N(≥ m))` for each fragment mass m, heaviest first: the number of fragments
    /// in the full body at least as heavy (kg, count).
    pub fn cumulative(&self) -> Vec<(f64, usize)> {
        let mut n = 0;
        self.fragments
            .iter()
            .map(|f| {
                n += f.copies;
                (f.mass_kg, n)
            })
            .collect()
    }

    /// The per-run metrics: `fragment_count`, `largest_fragment_mass_fraction`,
    /// `largest_fragment_mass_g`, `largest_fragment_speed_m_s`,
    /// `largest_fragment_equivalent_diameter_mm`, `fragment_cloud_mass_g`, and
    /// `fragment_failed_mass_fraction`, the cloud's share in lone failed particles.
    pub fn insert_into(&self, map: &mut std::collections::BTreeMap<String, f64>) {
        let total = self.total_mass_kg();
        map.insert("fragment_count".into(), self.count() as f64);
        let Some(largest) = self.largest().filter(|_| total > 0.0) else {
            return;
        };
        map.insert("fragment_cloud_mass_g".into(), total * 1e3);
        let failed: f64 = self
            .fragments
            .iter()
            .filter(|f| f.failed)
            .map(|f| f.mass_kg * f.copies as f64)
            .sum();
        map.insert("fragment_failed_mass_fraction".into(), failed / total);
        map.insert(
            "largest_fragment_mass_fraction".into(),
            largest.mass_kg / total,
        );
        map.insert("largest_fragment_mass_g".into(), largest.mass_kg * 1e3);
        map.insert("largest_fragment_speed_m_s".into(), largest.speed_m_s());
        map.insert(
            "largest_fragment_equivalent_diameter_mm".into(),
            largest.equivalent_diameter_m * 1e3,
        );
    }

    /// `fragments.csv`: one row per fragment, heaviest first, with the cumulative count
    /// `n_heavier_or_equal` of the full body's fragments at least as heavy.
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "mass_g,copies,n_heavier_or_equal,speed_m_s,vx_m_s,vy_m_s,vz_m_s,\
             equivalent_diameter_mm,particles,failed",
        );
        for name in &self.part_names {
            s.push_str(&format!(",share_{name}"));
        }
        s.push('\n');
        for (f, (_, n)) in self.fragments.iter().zip(self.cumulative()) {
            let [vx, vy, vz] = f.velocity_m_s;
            s.push_str(&format!(
                "{:e},{},{n},{:e},{vx:e},{vy:e},{vz:e},{:e},{},{}",
                f.mass_kg * 1e3,
                f.copies,
                f.speed_m_s(),
                f.equivalent_diameter_m * 1e3,
                f.particles,
                u8::from(f.failed)
            ));
            for share in &f.part_share {
                s.push_str(&format!(",{share:e}"));
            }
            s.push('\n');
        }
        s
    }
}

/// Union-find whose labels are reflections: `label[k]` is the image (a bit per plane)
/// of `k`'s root that `k` is linked with; each root holds a basis of its group H.
struct MirrorUnion {
    parent: Vec<usize>,
    label: Vec<u8>,
    basis: Vec<Vec<u8>>,
}

impl MirrorUnion {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n).collect(),
            label: vec![0; n],
            basis: vec![Vec::new(); n],
        }
    }

    /// Root of `k` and the reflection from the root to `k`.
    fn find(&mut self, k: usize) -> (usize, u8) {
        let mut path = Vec::new();
        let mut r = k;
        while self.parent[r] != r {
            path.push(r);
            r = self.parent[r];
        }
        // Compress: labels relative to the root, from the root down.
        let mut acc = 0u8;
        for &node in path.iter().rev() {
            acc ^= self.label[node];
            self.label[node] = acc;
            self.parent[node] = r;
        }
        (r, if path.is_empty() { 0 } else { self.label[k] })
    }

    /// Adds `g` to a GF(2) basis unless it is in its span already.
    fn add_to_basis(basis: &mut Vec<u8>, mut g: u8) {
        for &b in basis.iter() {
            g = g.min(g ^ b);
        }
        if g != 0 {
            basis.push(g);
            basis.sort_unstable_by(|a, b| b.cmp(a));
        }
    }

    /// Links `i` with the image `g` of `j`.
    fn join(&mut self, i: usize, j: usize, g: u8) {
        let (ri, li) = self.find(i);
        let (rj, lj) = self.find(j);
        let offset = li ^ g ^ lj;
        if ri == rj {
            Self::add_to_basis(&mut self.basis[ri], offset);
            return;
        }
        let (keep, gone) = (ri.min(rj), ri.max(rj));
        self.parent[gone] = keep;
        self.label[gone] = offset;
        let moved = std::mem::take(&mut self.basis[gone]);
        for b in moved {
            Self::add_to_basis(&mut self.basis[keep], b);
        }
    }
}

/// Reflection of `x` by the planes whose bits are set in `g`.
fn reflect(x: [f64; 3], g: u8, planes: &[MirrorPlane]) -> [f64; 3] {
    let mut y = x;
    for (p, plane) in planes.iter().enumerate() {
        if g & (1 << p) != 0 {
            y[plane.axis] = 2.0 * plane.position - y[plane.axis];
        }
    }
    y
}

/// The fragments of the particles `candidates` (indices into `view`) in the full body
/// the model and its `planes` (at most 8) stand for. `part_names` names the parts of
/// [`Fragment::part_share`] (as many as the view's part indices reach).
pub fn fragments(
    view: &ParticleView,
    candidates: &[usize],
    planes: &[MirrorPlane],
    part_names: &[String],
) -> FragmentSummary {
    let planes = &planes[..planes.len().min(8)];
    let n = candidates.len();
    let h = |k: usize| {
        let h = view.smoothing_length[candidates[k]];
        if h.is_finite() && h > 0.0 { h } else { 0.0 }
    };
    let linkable = |k: usize| !view.failed[candidates[k]] && h(k) > 0.0;
    let h_max = (0..n).filter(|&k| linkable(k)).map(h).fold(0.0, f64::max);
    let mut union = MirrorUnion::new(n);
    if h_max > 0.0 {
        link_pairs(view, candidates, planes, h_max, &h, &linkable, &mut union);
    }
    summarise(view, candidates, planes, part_names, &mut union)
}

/// Links every pair of linkable candidates (and each with the images of the others and
/// of itself) closer than the sum of their smoothing lengths.
fn link_pairs(
    view: &ParticleView,
    candidates: &[usize],
    planes: &[MirrorPlane],
    h_max: f64,
    h: &impl Fn(usize) -> f64,
    linkable: &impl Fn(usize) -> bool,
    union: &mut MirrorUnion,
) {
    let cell = 2.0 * h_max;
    let key = |x: [f64; 3]| x.map(|c| (c / cell).floor() as i64);
    // Entries: (candidate, image); images of the particles near enough to a plane.
    let mut cells: HashMap<[i64; 3], Vec<(usize, u8)>> = HashMap::new();
    for k in (0..candidates.len()).filter(|&k| linkable(k)) {
        let x = view.position[candidates[k]];
        if !x.iter().all(|c| c.is_finite()) {
            continue;
        }
        let near: u8 = planes
            .iter()
            .enumerate()
            .filter(|(_, p)| (x[p.axis] - p.position).abs() < h(k) + h_max)
            .fold(0, |m, (b, _)| m | (1 << b));
        // Every image whose planes are all near (the subsets of `near`).
        let mut g = near;
        loop {
            cells
                .entry(key(reflect(x, g, planes)))
                .or_default()
                .push((k, g));
            if g == 0 {
                break;
            }
            g = (g - 1) & near;
        }
    }
    for k in (0..candidates.len()).filter(|&k| linkable(k)) {
        let xk = view.position[candidates[k]];
        if !xk.iter().all(|c| c.is_finite()) {
            continue;
        }
        let [cx, cy, cz] = key(xk);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(entries) = cells.get(&[cx + dx, cy + dy, cz + dz]) else {
                        continue;
                    };
                    for &(j, g) in entries {
                        if g == 0 && j <= k {
                            continue;
                        }
                        let xj = reflect(view.position[candidates[j]], g, planes);
                        let r2: f64 = (0..3).map(|d| (xk[d] - xj[d]).powi(2)).sum();
                        if r2 < (LINK_FACTOR * (h(k) + h(j))).powi(2) {
                            union.join(k, j, g);
                        }
                    }
                }
            }
        }
    }
}

#[derive(Default)]
struct Acc {
    mass: f64,
    volume: f64,
    momentum: [f64; 3],
    moment: [f64; 3],
    part_mass: Vec<f64>,
    particles: usize,
    failed: bool,
}

/// The fragments of the union's roots, as the full body holds them.
fn summarise(
    view: &ParticleView,
    candidates: &[usize],
    planes: &[MirrorPlane],
    part_names: &[String],
    union: &mut MirrorUnion,
) -> FragmentSummary {
    let parts = part_names.len();
    let mut acc: HashMap<usize, Acc> = HashMap::new();
    for (k, &i) in candidates.iter().enumerate() {
        let (root, _) = union.find(k);
        let (m, rho) = (view.mass[i], view.density[i]);
        if !(m.is_finite() && m > 0.0) {
            continue;
        }
        let a = acc.entry(root).or_default();
        a.mass += m;
        if rho.is_finite() && rho > 0.0 {
            a.volume += m / rho;
        }
        for d in 0..3 {
            a.momentum[d] += m * view.velocity[i][d];
            a.moment[d] += m * view.position[i][d];
        }
        let p = view.part[i] as usize;
        if a.part_mass.len() < parts.max(p + 1) {
            a.part_mass.resize(parts.max(p + 1), 0.0);
        }
        a.part_mass[p] += m;
        a.particles += 1;
        a.failed = view.failed[i];
    }
    let group = 1usize << planes.len();
    let mut fragments: Vec<Fragment> = acc
        .into_iter()
        .map(|(root, a)| {
            let basis = &union.basis[root];
            let stabiliser = 1usize << basis.len();
            // Components along the normals that H reflects average out over the copy.
            let reflected: u8 = basis.iter().fold(0, |m, b| m | b);
            let mut velocity = a.momentum.map(|p| p / a.mass);
            for (b, plane) in planes.iter().enumerate() {
                if reflected & (1 << b) != 0 {
                    velocity[plane.axis] = 0.0;
                }
            }
            let volume = a.volume * stabiliser as f64;
            Fragment {
                mass_kg: a.mass * stabiliser as f64,
                copies: group / stabiliser,
                velocity_m_s: velocity,
                centre_m: a.moment.map(|x| x / a.mass),
                equivalent_diameter_m: (6.0 * volume / std::f64::consts::PI).cbrt(),
                part_share: a.part_mass.iter().map(|pm| pm / a.mass).collect(),
                particles: a.particles,
                failed: a.failed && a.particles == 1,
            }
        })
        .collect();
    fragments.sort_by(|a, b| {
        b.mass_kg
            .total_cmp(&a.mass_kg)
            .then(b.particles.cmp(&a.particles))
            .then(a.centre_m[0].total_cmp(&b.centre_m[0]))
            .then(a.centre_m[1].total_cmp(&b.centre_m[1]))
            .then(a.centre_m[2].total_cmp(&b.centre_m[2]))
    });
    FragmentSummary {
        time_s: view.time,
        part_names: part_names.to_vec(),
        fragments,
    }
}

/// The `## Fragments` section of a report: the count, the largest fragment, the ten
/// heaviest, and where the full list is.
pub fn fragments_md(f: &FragmentSummary) -> String {
    use std::fmt::Write as _;
    let num = crate::report::num;
    let mut s = String::new();
    let _ = writeln!(s, "## Fragments\n");
    let total = f.total_mass_kg();
    let failed: f64 = f
        .fragments
        .iter()
        .filter(|frag| frag.failed)
        .map(|frag| frag.mass_kg * frag.copies as f64)
        .sum();
    let _ = writeln!(
        s,
        "{} fragments (full body) at {} µs, {} g in all, {} of it in lone failed \
         particles; the link is 0.625 (h_i + h_j), none through failed particles \
         (docs/reference.md, Fragments). All of them in `fragments.csv`.\n",
        f.count(),
        num(f.time_s * 1e6),
        num(total * 1e3),
        if total > 0.0 {
            format!("{:.1} %", 100.0 * failed / total)
        } else {
            "none".to_owned()
        }
    );
    if f.fragments.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "| mass (g) | share of the cloud | copies | speed (m/s) | equivalent diameter (mm) | particles |"
    );
    let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|");
    for frag in f.fragments.iter().take(10) {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            num(frag.mass_kg * 1e3),
            num(frag.mass_kg / total),
            frag.copies,
            num(frag.speed_m_s()),
            num(frag.equivalent_diameter_m * 1e3),
            frag.particles
        );
    }
    let _ = writeln!(s);
    s
}

#[cfg(test)]
#[path = "fragments_tests.rs"]
mod tests;
