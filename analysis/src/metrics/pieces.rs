//! Connected pieces of material: which particles still hold together.
use std::collections::HashMap;

use crate::ParticleView;

/// The particles of `candidates` (indices into `view`, ascending) that form the most
/// massive connected piece, ascending. Two particles are linked when they are closer
/// than `h_i + h_j`, the sum of their half kernel supports (the cubic spline's support
/// is 2h, so linked particles interact): a fragment that no longer touches the plate is
/// not part of it, however dense it is. Mass ties go to the piece holding the lowest
/// index, so the choice does not depend on hashing order.
pub(crate) fn largest_connected_piece(view: &ParticleView, candidates: &[usize]) -> Vec<usize> {
    let n = candidates.len();
    let h = |k: usize| {
        let h = view.smoothing_length[candidates[k]];
        if h.is_finite() && h > 0.0 { h } else { 0.0 }
    };
    let cell = (0..n).map(h).fold(0.0, f64::max) * 2.0;
    if n < 2 || cell <= 0.0 {
        return candidates.to_vec();
    }
    let key = |k: usize| view.position[candidates[k]].map(|c| (c / cell).floor() as i64);
    let mut cells: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for k in 0..n {
        cells.entry(key(k)).or_default().push(k);
    }
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut k: usize) -> usize {
        while parent[k] != k {
            parent[k] = parent[parent[k]];
            k = parent[k];
        }
        k
    }
    for k in 0..n {
        let [cx, cy, cz] = key(k);
        let xk = view.position[candidates[k]];
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(others) = cells.get(&[cx + dx, cy + dy, cz + dz]) else {
                        continue;
                    };
                    for &j in others.iter().filter(|&&j| j > k) {
                        let xj = view.position[candidates[j]];
                        let r2: f64 = (0..3).map(|d| (xk[d] - xj[d]).powi(2)).sum();
                        if r2 < (h(k) + h(j)).powi(2) {
                            let (rk, rj) = (root(&mut parent, k), root(&mut parent, j));
                            parent[rk.max(rj)] = rk.min(rj);
                        }
                    }
                }
            }
        }
    }
    let roots: Vec<usize> = (0..n).map(|k| root(&mut parent, k)).collect();
    let mut mass = vec![0.0; n];
    for k in 0..n {
        mass[roots[k]] += view.mass[candidates[k]];
    }
    // Roots are the lowest index of their piece, so the first maximum is the tie rule.
    let heaviest = (0..n).fold(0, |best, k| if mass[k] > mass[best] { k } else { best });
    (0..n)
        .filter(|&k| roots[k] == heaviest)
        .map(|k| candidates[k])
        .collect()
}
