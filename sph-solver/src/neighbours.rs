//! Cell-linked neighbour search: entries (real particles and symmetry ghosts) are binned
//! into cubic cells by a stable counting sort every step, and their position and
//! neighbour-side data are packed in cell order, so that the cells around a particle
//! are read as contiguous runs of memory (one per z-column). The scan produces a
//! neighbour list (compressed rows of sorted slots) that the two pair passes of a step
//! share.

use std::ops::Range;

use hvi_case::{Side, SymmetryPlane};
use hvi_materials::Sym3;
use rayon::prelude::*;

/// What a particle shows its neighbours in the pair loop.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NeighbourData {
    /// Velocity used for the rates (m/s).
    pub velocity: [f64; 3],
    /// Mass (kg).
    pub mass: f64,
    /// Density (kg/m³).
    pub density: f64,
    /// Longitudinal wave speed (m/s).
    pub sound_speed: f64,
    /// Cauchy stress over density squared, σ/ρ² (Pa m⁶/kg²).
    pub stress_term: Sym3,
    /// Monaghan artificial stress R/ρ² (same units), zero without tension.
    pub artificial_stress: Sym3,
    /// Part index.
    pub part: u16,
    /// Whether `artificial_stress` is non-zero.
    pub tension: bool,
}

impl NeighbourData {
    /// Whether this entry moves faster than `velocity` (m/s) or carries a Cauchy stress
    /// component beyond `stress` (Pa). An entry at rest and unstressed adds exact zeros
    /// to every pair sum it enters (relative velocity, σ/ρ², R/ρ² and the approach-only
    /// viscosity all vanish), which is what lets quiet regions be skipped.
    pub fn disturbed(&self, velocity: f64, stress: f64) -> bool {
        let v = &self.velocity;
        let rho2 = self.density * self.density;
        v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > velocity * velocity
            || self.stress_term.iter().any(|&s| (s * rho2).abs() > stress)
            || (stress == 0.0 && self.tension)
    }
}

/// Entries handed to the grid: the first `n_real` are the solver's particles (by index),
/// ghosts follow. `included[i]` is false for deactivated particles.
#[derive(Clone, Debug, Default)]
pub struct Entries {
    /// x, y, z, h.
    pub position: Vec<[f64; 4]>,
    /// Packed per-entry data the pair passes read (velocity, density, stress terms…).
    pub data: Vec<NeighbourData>,
    /// Whether the entry takes part in the search (false for deactivated particles).
    pub included: Vec<bool>,
    /// Number of real entries (the solver's particles); ghosts follow them.
    pub n_real: usize,
    /// For ghost `n_real + g`: the entry it mirrors and the axis of the mirror.
    pub ghost_source: Vec<(u32, u8)>,
}

impl Entries {
    /// Empties every array, keeping their capacity for the next step.
    pub fn clear(&mut self) {
        self.position.clear();
        self.data.clear();
        self.included.clear();
        self.ghost_source.clear();
        self.n_real = 0;
    }

    /// Recomputes the ghosts' data from their sources (after the real entries changed).
    pub fn refresh_ghosts(&mut self) {
        for g in 0..self.ghost_source.len() {
            let (source, axis) = self.ghost_source[g];
            self.data[self.n_real + g] = mirrored(&self.data[source as usize], axis as usize);
        }
    }
}

fn mirrored(data: &NeighbourData, axis: usize) -> NeighbourData {
    let mut d = *data;
    d.velocity[axis] = -d.velocity[axis];
    for c in reflected_components(axis) {
        d.stress_term[c] = -d.stress_term[c];
        d.artificial_stress[c] = -d.artificial_stress[c];
    }
    d
}

/// Components of a symmetric tensor that change sign under reflection of `axis`.
const fn reflected_components(axis: usize) -> [usize; 2] {
    match axis {
        0 => [3, 5],
        1 => [3, 4],
        _ => [4, 5],
    }
}

/// Appends mirrored ghosts of every included entry within `support` of each symmetry
/// plane. Planes are processed in order and each sees the ghosts of the earlier ones,
/// so corners between two planes are filled too. A ghost reflects position, the normal
/// velocity component and the stress components with one index along the normal.
pub fn add_symmetry_ghosts(entries: &mut Entries, planes: &[SymmetryPlane], support: f64) {
    for plane in planes {
        let k = plane.axis.index();
        let count = entries.position.len();
        for e in 0..count {
            if !entries.included[e] {
                continue;
            }
            let distance = match plane.keep {
                Side::Above => entries.position[e][k] - plane.position,
                Side::Below => plane.position - entries.position[e][k],
            };
            if distance < 0.0 || distance >= support {
                continue;
            }
            let mut p = entries.position[e];
            p[k] = 2.0 * plane.position - p[k];
            let d = mirrored(&entries.data[e], k);
            entries.position.push(p);
            entries.data.push(d);
            entries.included.push(true);
            entries.ghost_source.push((e as u32, k as u8));
        }
    }
}

/// The binned, cell-ordered entries.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct NeighbourGrid {
    origin: [f64; 3],
    cell_size: f64,
    dims: [usize; 3],
    /// `cell_start[c]..cell_start[c + 1]` are the sorted entries of cell `c`.
    cell_start: Vec<u32>,
    /// Cell of each entry (unsorted index); `u32::MAX` when not included.
    pub entry_cell: Vec<u32>,
    /// Entry index of each sorted slot.
    pub sorted_entry: Vec<u32>,
    /// Position and smoothing length (x, y, z, h; m) of each sorted slot.
    pub sorted_position: Vec<[f64; 4]>,
    /// Packed neighbour data of each sorted slot.
    pub sorted_data: Vec<NeighbourData>,
    /// Next free slot per cell during the counting sort (kept to avoid a per-step allocation).
    fill: Vec<u32>,
}

/// Upper bound on the number of cells per included entry; the cell edge grows beyond the
/// kernel support when stray particles would make the bounding box sparse.
const MAX_CELLS_PER_ENTRY: usize = 8;

/// Entries per task of the grid's parallel loops.
const GRID_CHUNK: usize = 4096;

/// The cell of position `p` in the lattice (origin, cell edge, cells per axis).
fn cell_index((origin, cell_size, dims): ([f64; 3], f64, [usize; 3]), p: &[f64; 4]) -> usize {
    let idx = |k: usize| (((p[k] - origin[k]) / cell_size) as usize).min(dims[k] - 1);
    (idx(0) * dims[1] + idx(1)) * dims[2] + idx(2)
}

/// The bounding box and the number of the included entries. Min, max and a count are
/// exact, so any grouping of the entries gives the same box: the same for any thread
/// count.
struct IncludedBox {
    lo: [f64; 3],
    hi: [f64; 3],
    count: usize,
}

impl IncludedBox {
    fn empty() -> Self {
        Self {
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
            count: 0,
        }
    }

    fn point(p: &[f64; 4]) -> Self {
        let xyz = [p[0], p[1], p[2]];
        Self {
            lo: xyz,
            hi: xyz,
            count: 1,
        }
    }

    fn merge(self, other: Self) -> Self {
        Self {
            lo: std::array::from_fn(|k| self.lo[k].min(other.lo[k])),
            hi: std::array::from_fn(|k| self.hi[k].max(other.hi[k])),
            count: self.count + other.count,
        }
    }
}

impl NeighbourGrid {
    /// Bins the included entries into cells of edge ≥ `cell`. The bounding box, the
    /// entries' cells and the copies into cell order run on the calling thread pool;
    /// the counting sort between them is serial, so the order is the same for any
    /// thread count.
    pub fn build(&mut self, entries: &Entries, cell: f64) {
        let n = entries.position.len();
        let IncludedBox {
            mut lo,
            mut hi,
            count: included,
        } = entries
            .position
            .par_iter()
            .zip(entries.included.par_iter())
            .with_min_len(GRID_CHUNK)
            .filter(|&(_, &inc)| inc)
            .fold(IncludedBox::empty, |b, (p, _)| {
                b.merge(IncludedBox::point(p))
            })
            .reduce(IncludedBox::empty, IncludedBox::merge);
        if included == 0 {
            lo = [0.0; 3];
            hi = [0.0; 3];
        }
        let extent = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        let max_cells = MAX_CELLS_PER_ENTRY * included + 64;
        let mut cell_size = cell.max(f64::MIN_POSITIVE);
        let dims_for = |c: f64| extent.map(|e| ((e / c).floor() as usize + 1).max(1));
        let mut dims = dims_for(cell_size);
        while dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]) > max_cells {
            cell_size *= 1.25;
            dims = dims_for(cell_size);
        }
        self.origin = lo;
        self.cell_size = cell_size;
        self.dims = dims;
        let n_cells = dims[0] * dims[1] * dims[2];

        let lattice = (self.origin, self.cell_size, self.dims);
        self.entry_cell.clear();
        self.entry_cell.par_extend(
            entries
                .position
                .par_iter()
                .zip(entries.included.par_iter())
                .with_min_len(GRID_CHUNK)
                .map(|(p, &inc)| {
                    if inc {
                        cell_index(lattice, p) as u32
                    } else {
                        u32::MAX
                    }
                }),
        );
        self.cell_start.clear();
        self.cell_start.resize(n_cells + 1, 0);
        for &c in &self.entry_cell {
            if c != u32::MAX {
                self.cell_start[c as usize + 1] += 1;
            }
        }
        for c in 0..n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        let total = self.cell_start[n_cells] as usize;
        self.sorted_entry.clear();
        self.sorted_entry.resize(total, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.cell_start[..n_cells]);
        for e in 0..n {
            let c = self.entry_cell[e];
            if c != u32::MAX {
                let slot = &mut self.fill[c as usize];
                self.sorted_entry[*slot as usize] = e as u32;
                *slot += 1;
            }
        }
        self.sorted_position.clear();
        self.sorted_position.par_extend(
            self.sorted_entry
                .par_iter()
                .with_min_len(GRID_CHUNK)
                .map(|&e| entries.position[e as usize]),
        );
        self.gather_data(entries);
    }

    /// Copies the entries' data into cell order again (after the data changed).
    pub fn gather_data(&mut self, entries: &Entries) {
        self.sorted_data.clear();
        self.sorted_data.par_extend(
            self.sorted_entry
                .par_iter()
                .with_min_len(GRID_CHUNK)
                .map(|&e| entries.data[e as usize]),
        );
    }

    /// Contiguous sorted ranges (one per z-column of cells) covering every cell that
    /// intersects the ball of `radius` around `p`: columns whose xy-distance exceeds the
    /// radius are skipped and each column is cut to the z-range of the ball.
    pub fn ball(&self, p: &[f64; 4], radius: f64) -> impl Iterator<Item = Range<usize>> + '_ {
        let [nx, ny, nz] = self.dims;
        let c = self.cell_size;
        let local = [
            (p[0] - self.origin[0]) / c,
            (p[1] - self.origin[1]) / c,
            (p[2] - self.origin[2]) / c,
        ];
        let r = radius / c;
        let span = |k: usize, n: usize| {
            let lo = (local[k] - r).floor().max(0.0) as usize;
            let hi = ((local[k] + r).floor().max(0.0) as usize).min(n - 1);
            lo.min(n - 1)..=hi
        };
        let (xs, ys) = (span(0, nx), span(1, ny));
        let z_lo = ((local[2] - r).floor().max(0.0) as usize).min(nz - 1);
        let z_hi = ((local[2] + r).floor().max(0.0) as usize).min(nz - 1);
        let gap = |x: f64, cell: usize| (cell as f64 - x).max(x - (cell as f64 + 1.0)).max(0.0);
        xs.flat_map(move |x| ys.clone().map(move |y| (x, y)))
            .filter(move |&(x, y)| {
                let (gx, gy) = (gap(local[0], x), gap(local[1], y));
                gx * gx + gy * gy <= r * r
            })
            .map(move |(x, y)| {
                let base = (x * ny + y) * nz;
                self.cell_start[base + z_lo] as usize..self.cell_start[base + z_hi + 1] as usize
            })
    }

    /// Marks in `awake` (one flag per cell) every cell within `reach` (m) of a cell that
    /// holds a [disturbed](NeighbourData::disturbed) entry (beyond the `velocity` and
    /// `stress` thresholds), ghosts included. A cell
    /// index differs by at most ⌈reach / cell⌉ + 1 along each axis from any cell within
    /// `reach`, so the box dilation by that many cells is a safe (over-)cover.
    pub fn awake_cells(&self, reach: f64, velocity: f64, stress: f64, awake: &mut Vec<bool>) {
        let [nx, ny, nz] = self.dims;
        let n_cells = nx * ny * nz;
        awake.clear();
        awake.par_extend(
            (0..n_cells)
                .into_par_iter()
                .with_min_len(GRID_CHUNK)
                .map(|c| {
                    let range = self.cell_start[c] as usize..self.cell_start[c + 1] as usize;
                    self.sorted_data[range]
                        .iter()
                        .any(|d| d.disturbed(velocity, stress))
                }),
        );
        let r = (reach / self.cell_size).ceil() as usize + 1;
        // The box of cells that hold disturbed entries: no cell beyond it dilated by r
        // can be awake, and no line outside it has anything to spread.
        let (mut lo, mut hi) = ([usize::MAX; 3], [0usize; 3]);
        for c in (0..n_cells).filter(|&c| awake[c]) {
            let cell = [c / (ny * nz), (c / nz) % ny, c % nz];
            for k in 0..3 {
                lo[k] = lo[k].min(cell[k]);
                hi[k] = hi[k].max(cell[k]);
            }
        }
        if lo[0] == usize::MAX {
            return;
        }
        let grown = |k: usize| lo[k].saturating_sub(r)..(hi[k] + r + 1).min(self.dims[k]);
        let mut distance = Vec::new();
        // The dilation is separable: along x, then y, then z, each line of cells on its
        // own. Lines along x start at the cells with x = 0 (stride ny·nz), and so on;
        // after each pass the box has grown along that axis.
        for y in lo[1]..=hi[1] {
            for z in lo[2]..=hi[2] {
                dilate_line(awake, y * nz + z, ny * nz, nx, r, &mut distance);
            }
        }
        for x in grown(0) {
            for z in lo[2]..=hi[2] {
                dilate_line(awake, x * ny * nz + z, nz, ny, r, &mut distance);
            }
        }
        for x in grown(0) {
            for y in grown(1) {
                dilate_line(awake, (x * ny + y) * nz, 1, nz, r, &mut distance);
            }
        }
    }

    /// Entry indices of included entries in cell order (for reordering particles).
    pub fn cell_order(&self) -> &[u32] {
        &self.sorted_entry
    }

    /// Edge of the grid's cubic cells (m): at least the `cell` asked for, grown where the
    /// bounding box would otherwise hold too many cells per entry.
    pub fn cell_size(&self) -> f64 {
        self.cell_size
    }
}

/// Sets every cell of the line `start + k·stride` (k < n) that lies within `r` cells of
/// a set one; `distance` is scratch.
fn dilate_line(
    awake: &mut [bool],
    start: usize,
    stride: usize,
    n: usize,
    r: usize,
    distance: &mut Vec<usize>,
) {
    // Distance (in cells) to the nearest set cell, from either side.
    distance.clear();
    let mut last = None;
    for k in 0..n {
        if awake[start + k * stride] {
            last = Some(k);
        }
        distance.push(last.map_or(usize::MAX, |j| k - j));
    }
    let mut next = None;
    for k in (0..n).rev() {
        let cell = start + k * stride;
        if awake[cell] {
            next = Some(k);
        }
        if let Some(j) = next {
            distance[k] = distance[k].min(j - k);
        }
        awake[cell] = distance[k] <= r;
    }
}

/// Neighbours of every real entry within the kernel support `support_factor · (hᵢ + hⱼ)/2`,
/// as slots into the grid's sorted arrays, in compressed rows (`offsets[i]..offsets[i + 1]`),
/// each pair of real particles of one [block](Self::block) listed once.
///
/// The pair passes take the particles in fixed blocks of consecutive indices, one task per
/// block, each task the only writer of its block's sums. A pair of two particles of the
/// same block that both have rows is *mutual*: it sits only in the row of the smaller
/// index, and the pass adds what it gives to both particles, so it is evaluated once.
/// Every other pair is *one-sided* and sits in the row of each particle it is listed for:
/// a real partner in another block (whose task owns that partner's sums), a symmetry
/// ghost (which has no sums), or a partner in a quiet cell (whose sums stay zero). Each
/// row holds its mutual pairs first, then its one-sided ones.
///
/// The blocks do not depend on the thread count, and within a block the pass runs in row
/// order, so every particle's sums are added in the same order on any number of threads.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    /// Row starts: the neighbours of real entry i are `slots[offsets[i]..offsets[i + 1]]`.
    pub offsets: Vec<u32>,
    /// `offsets[i]..mutual_end[i]` are the mutual pairs of row i.
    pub mutual_end: Vec<u32>,
    /// Neighbour slots into the grid's sorted arrays, row after row.
    pub slots: Vec<u32>,
    /// Particles per block; 0 for [`PAIR_BLOCK`].
    block: usize,
}

/// Scratch of one row of the list build.
#[derive(Debug, Default)]
struct RowScratch {
    /// Slots within the support of the row's particle, in scan order.
    within: Vec<u32>,
    mutual: Vec<u32>,
    one_sided: Vec<u32>,
}

impl RowScratch {
    /// Fills `within` with the slots of `runs` within the support of the entry at `p`:
    /// r² < `half_sq` (hᵢ + hⱼ)². Every candidate is written and the count advances by
    /// the test's outcome, without a branch: about half the candidates of a ball fail the
    /// test, in no predictable pattern.
    #[inline(always)]
    fn within_support(
        &mut self,
        grid: &NeighbourGrid,
        p: &[f64; 4],
        half_sq: f64,
        runs: impl Iterator<Item = Range<usize>>,
    ) {
        self.within.clear();
        for run in runs {
            let start = self.within.len();
            self.within.resize(start + run.len(), 0);
            let mut k = start;
            for (s, pj) in run.clone().zip(&grid.sorted_position[run]) {
                let d = [p[0] - pj[0], p[1] - pj[1], p[2] - pj[2]];
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let hsum = p[3] + pj[3];
                self.within[k] = s as u32;
                k += (r2 < half_sq * hsum * hsum) as usize;
            }
            self.within.truncate(k);
        }
    }
}

/// Particles per chunk of the parallel list build; fixed so the list is the same for
/// any thread count.
const LIST_CHUNK: usize = 1024;

/// Particles per block of the pair passes (see [`NeighbourList`]). A pair whose particles
/// lie in two blocks is evaluated twice, so the block should span many more particles
/// than the index distance between neighbours (about two x-slabs of cells, ~2000 in the
/// impact benchmark) while leaving enough blocks for the threads.
pub const PAIR_BLOCK: usize = 8192;

impl NeighbourList {
    /// A list whose pair passes take blocks of `block` particles (tests; the solver takes
    /// [`PAIR_BLOCK`]).
    pub fn with_block(block: usize) -> Self {
        Self {
            block: block.max(1),
            ..Self::default()
        }
    }

    /// Particles per block of the pair passes.
    #[inline(always)]
    pub fn block(&self) -> usize {
        if self.block == 0 {
            PAIR_BLOCK
        } else {
            self.block
        }
    }

    /// Scans, for every included real entry i, the cells within (hᵢ + h_max)·support/2,
    /// `h_max` the largest smoothing length of any entry.
    ///
    /// With `awake` (a flag per grid cell, see [`NeighbourGrid::awake_cells`]), entries in
    /// cells not awake get no neighbours: their pair sums are skipped.
    pub fn build(
        &mut self,
        grid: &NeighbourGrid,
        entries: &Entries,
        support_factor: f64,
        h_max: f64,
        awake: Option<&[bool]>,
    ) {
        let n = entries.n_real;
        let block = self.block();
        let half_sq = 0.25 * support_factor * support_factor;
        // Whether entry e is a real particle with a row, without branches (e indexes
        // `included` and `entry_cell`, which cover the ghosts too).
        let has_row_flag = |e: usize| {
            (e < n)
                & entries.included[e]
                & awake.is_none_or(|a| {
                    let cell = grid.entry_cell[e];
                    (cell != u32::MAX) && a[cell as usize]
                })
        };
        let has_row = |e: usize| e < n && has_row_flag(e);
        type Chunk = (Vec<(u32, u32)>, Vec<u32>);
        let chunks: Vec<Chunk> = (0..n.div_ceil(LIST_CHUNK))
            .into_par_iter()
            .map(|c| {
                let range = c * LIST_CHUNK..((c + 1) * LIST_CHUNK).min(n);
                let mut counts = Vec::with_capacity(range.len());
                let mut slots = Vec::with_capacity(range.len() * 40);
                let mut scratch = RowScratch::default();
                for i in range {
                    let before = slots.len();
                    if has_row(i) {
                        let pi = entries.position[i];
                        let first = i / block * block;
                        let runs = grid.ball(&pi, 0.5 * support_factor * (pi[3] + h_max));
                        scratch.within_support(grid, &pi, half_sq, runs);
                        // Branch-free sorting of the neighbours into mutual pairs of the
                        // block (kept in the smaller index's row only) and one-sided
                        // ones: which way each goes is close to a coin toss.
                        let RowScratch {
                            within,
                            mutual,
                            one_sided,
                        } = &mut scratch;
                        let (mut m, mut o) = (0, 0);
                        mutual.resize(within.len(), 0);
                        one_sided.resize(within.len(), 0);
                        for &s in within.iter() {
                            let j = grid.sorted_entry[s as usize] as usize;
                            let same_block = j.wrapping_sub(first) < block;
                            let is_mutual = same_block & has_row_flag(j);
                            mutual[m] = s;
                            m += (is_mutual & (j > i)) as usize;
                            one_sided[o] = s;
                            o += !is_mutual as usize;
                        }
                        slots.extend_from_slice(&mutual[..m]);
                        slots.extend_from_slice(&one_sided[..o]);
                        counts.push((m as u32, (slots.len() - before) as u32));
                    } else {
                        counts.push((0, 0));
                    }
                }
                (counts, slots)
            })
            .collect();
        self.offsets.clear();
        self.offsets.reserve(n + 1);
        self.offsets.push(0);
        self.mutual_end.clear();
        self.mutual_end.reserve(n);
        self.slots.clear();
        let mut total = 0u32;
        for (counts, slots) in &chunks {
            for &(mutual, all) in counts {
                self.mutual_end.push(total + mutual);
                total += all;
                self.offsets.push(total);
            }
            self.slots.extend_from_slice(slots);
        }
    }

    /// Sorted-array slots of row `i`: its mutual pairs, then its one-sided ones.
    #[inline(always)]
    pub fn row(&self, i: usize) -> (&[u32], &[u32]) {
        let (start, mid, end) = (
            self.offsets[i] as usize,
            self.mutual_end[i] as usize,
            self.offsets[i + 1] as usize,
        );
        (&self.slots[start..mid], &self.slots[mid..end])
    }

    /// Sorted-array slots of the whole row of real entry `i` (mutual and one-sided).
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.slots[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hvi_case::Axis;

    fn lattice(n: usize, dx: f64) -> Entries {
        let mut e = Entries::default();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    e.position.push([
                        (i as f64 + 0.5) * dx,
                        (j as f64 + 0.5) * dx,
                        (k as f64 + 0.5) * dx,
                        1.2 * dx,
                    ]);
                    e.data.push(NeighbourData {
                        velocity: [1.0, 2.0, 3.0],
                        stress_term: [1., 2., 3., 4., 5., 6.],
                        ..Default::default()
                    });
                    e.included.push(true);
                }
            }
        }
        e.n_real = e.position.len();
        e
    }

    /// Every cell within the reach's cell count (per axis) of a cell with a disturbed
    /// entry is awake, and no other, against a brute-force scan of all cell pairs.
    #[test]
    fn awake_cells_are_the_box_dilation_of_the_disturbed_ones() {
        let mut entries = lattice(12, 0.1);
        for d in &mut entries.data {
            *d = NeighbourData::default();
        }
        // Three disturbed cells well inside the 12³ grid, so that the awake region is
        // smaller than the grid at the shorter reaches and reaches its sides at 0.45.
        for &e in &[
            3 * 144 + 4 * 12 + 5,
            6 * 144 + 5 * 12 + 4,
            5 * 144 + 5 * 12 + 7,
        ] {
            entries.data[e].velocity = [0.0, 0.0, 10.0];
        }
        let mut grid = NeighbourGrid::default();
        grid.build(&entries, 0.1);
        let [nx, ny, nz] = grid.dims;
        for reach in [0.0, 0.05, 0.15, 0.45] {
            let mut awake = Vec::new();
            grid.awake_cells(reach, 1.0, 1e3, &mut awake);
            let r = (reach / grid.cell_size).ceil() as usize + 1;
            let coords = |c: usize| [c / (ny * nz), (c / nz) % ny, c % nz];
            let disturbed: Vec<usize> = (0..nx * ny * nz)
                .filter(|&c| {
                    let range = grid.cell_start[c] as usize..grid.cell_start[c + 1] as usize;
                    grid.sorted_data[range]
                        .iter()
                        .any(|d| d.disturbed(1.0, 1e3))
                })
                .collect();
            assert_eq!(disturbed.len(), 3);
            for (c, &got) in awake.iter().enumerate() {
                let a = coords(c);
                let want = disturbed
                    .iter()
                    .any(|&d| (0..3).all(|k| a[k].abs_diff(coords(d)[k]) <= r));
                assert_eq!(got, want, "cell {a:?}, reach {reach}");
            }
        }
        let mut quiet = entries.clone();
        for d in &mut quiet.data {
            *d = NeighbourData::default();
        }
        grid.build(&quiet, 0.1);
        let mut awake = Vec::new();
        grid.awake_cells(0.45, 1.0, 1e3, &mut awake);
        assert!(awake.iter().all(|&a| !a));
    }

    /// The neighbour list holds exactly the brute-force pairs within (hᵢ + hⱼ), with
    /// smoothing lengths varying between particles: each mutual pair (same block, both
    /// with rows) once, in the row of the smaller index, every other pair in its row.
    #[test]
    fn neighbour_list_matches_brute_force() {
        let mut entries = lattice(7, 0.1);
        for (k, p) in entries.position.iter_mut().enumerate() {
            p[3] = 0.12 * (1.0 + 0.5 * ((k * 7919) % 11) as f64 / 10.0);
        }
        entries.included[5] = false;
        let h_max = entries.position.iter().map(|p| p[3]).fold(0.0, f64::max);
        let mut grid = NeighbourGrid::default();
        grid.build(&entries, h_max);
        for block in [1, 50, 128, PAIR_BLOCK] {
            let mut list = NeighbourList::with_block(block);
            list.build(&grid, &entries, 2.0, h_max, None);
            check_against_brute_force(&entries, &grid, &list);
        }
    }

    /// With quiet cells: the rows of quiet particles are empty, and their pairs with
    /// awake ones are one-sided.
    #[test]
    fn quiet_partners_are_one_sided() {
        let entries = lattice(7, 0.1);
        let h_max = 0.12;
        let mut grid = NeighbourGrid::default();
        grid.build(&entries, h_max);
        let awake: Vec<bool> = (0..grid.cell_start.len() - 1).map(|c| c % 3 != 0).collect();
        let mut list = NeighbourList::with_block(100);
        list.build(&grid, &entries, 2.0, h_max, Some(&awake));
        for i in 0..entries.n_real {
            let (mutual, one_sided) = list.row(i);
            if !awake[grid.entry_cell[i] as usize] {
                assert!(list.of(i).is_empty());
                continue;
            }
            for &s in mutual {
                let j = grid.sorted_entry[s as usize] as usize;
                assert!(j > i && j / 100 == i / 100 && awake[grid.entry_cell[j] as usize]);
            }
            for &s in one_sided {
                let j = grid.sorted_entry[s as usize] as usize;
                assert!(j / 100 != i / 100 || !awake[grid.entry_cell[j] as usize]);
            }
        }
    }

    fn check_against_brute_force(entries: &Entries, grid: &NeighbourGrid, list: &NeighbourList) {
        let n = entries.n_real;
        let mut rows: Vec<Vec<u32>> = vec![Vec::new(); n];
        for i in 0..n {
            let (mutual, one_sided) = list.row(i);
            for &s in mutual {
                let j = grid.sorted_entry[s as usize];
                assert!(j as usize > i && j as usize / list.block() == i / list.block());
                rows[i].push(j);
                rows[j as usize].push(i as u32);
            }
            for &s in one_sided {
                rows[i].push(grid.sorted_entry[s as usize]);
            }
        }
        for i in 0..entries.position.len() {
            let pi = entries.position[i];
            let near = |q: &[f64; 4]| {
                (0..3).map(|k| (pi[k] - q[k]).powi(2)).sum::<f64>() < (pi[3] + q[3]).powi(2)
            };
            let mut found = rows[i].clone();
            found.sort_unstable();
            let brute: Vec<u32> = if entries.included[i] {
                (0..entries.position.len())
                    .filter(|&j| j != i && entries.included[j] && near(&entries.position[j]))
                    .map(|j| j as u32)
                    .collect()
            } else {
                Vec::new()
            };
            assert_eq!(found, brute, "entry {i}");
        }
    }

    /// The grid, its cell order and the awake cells are the same on any number of
    /// threads, with more entries than one task of the parallel loops takes.
    #[test]
    fn grid_is_the_same_on_any_thread_count() {
        let mut entries = lattice(22, 0.1);
        assert!(entries.position.len() > 2 * GRID_CHUNK);
        for (k, d) in entries.data.iter_mut().enumerate() {
            if k % 997 != 0 {
                *d = NeighbourData::default();
            }
        }
        for k in (0..entries.included.len()).step_by(13) {
            entries.included[k] = false;
        }
        let build = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| {
                let mut grid = NeighbourGrid::default();
                grid.build(&entries, 0.15);
                let mut awake = Vec::new();
                grid.awake_cells(0.2, 1.0, 1e3, &mut awake);
                (grid, awake)
            })
        };
        let (one, awake_one) = build(1);
        assert!(awake_one.iter().any(|&a| a) && !awake_one.iter().all(|&a| a));
        for threads in [2, 3] {
            let (other, awake_other) = build(threads);
            assert_eq!(one.origin, other.origin);
            assert_eq!(one.dims, other.dims);
            assert_eq!(one.cell_start, other.cell_start);
            assert_eq!(one.entry_cell, other.entry_cell);
            assert_eq!(one.sorted_entry, other.sorted_entry);
            assert_eq!(one.sorted_position, other.sorted_position);
            assert_eq!(one.sorted_data, other.sorted_data);
            assert_eq!(awake_one, awake_other);
        }
    }

    #[test]
    fn ghosts_mirror_position_velocity_and_shear() {
        let mut entries = lattice(4, 0.1);
        let planes = [
            SymmetryPlane {
                axis: Axis::X,
                position: 0.0,
                keep: Side::Above,
            },
            SymmetryPlane {
                axis: Axis::Y,
                position: 0.0,
                keep: Side::Above,
            },
        ];
        add_symmetry_ghosts(&mut entries, &planes, 0.25);
        // Layers within 0.25 of a plane: x ∈ {0.05, 0.15}: 2 of 4; corners 2·2.
        let per_plane = 2 * 4 * 4;
        assert_eq!(
            entries.position.len(),
            64 + per_plane + per_plane + 2 * 2 * 4
        );
        let ghost = &entries.data[64];
        assert_eq!(ghost.velocity, [-1.0, 2.0, 3.0]);
        assert_eq!(ghost.stress_term, [1., 2., 3., -4., 5., -6.]);
        assert!(entries.position[64][0] < 0.0);
        let corner = entries.data.last().copied().unwrap_or_default();
        assert_eq!(corner.velocity, [-1.0, -2.0, 3.0]);
        assert_eq!(corner.stress_term, [1., 2., 3., 4., -5., -6.]);
    }
}
