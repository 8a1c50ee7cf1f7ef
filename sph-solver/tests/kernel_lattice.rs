//! Kernel normalisation on a particle lattice, through the neighbour grid.
use hvi_sph_solver::kernel::{CubicSpline, Kernel};
use hvi_sph_solver::neighbours::{Entries, NeighbourData, NeighbourGrid};

#[test]
fn lattice_sums_are_partition_of_unity_and_zero_gradient() {
    let dx = 1.0e-3;
    let h = 1.2 * dx;
    let n = 11;
    let mut e = Entries::default();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                e.position
                    .push([i as f64 * dx, j as f64 * dx, k as f64 * dx, h]);
                e.data.push(NeighbourData::default());
                e.included.push(true);
            }
        }
    }
    e.n_real = e.position.len();
    let mut grid = NeighbourGrid::default();
    grid.build(&e, h);
    let centre = (5 * n + 5) * n + 5;
    let pc = e.position[centre];
    let volume = dx * dx * dx;
    let (mut sum_w, mut sum_grad) = (0.0, [0.0f64; 3]);
    for s in grid.ball(&pc, CubicSpline::SUPPORT * h).flatten() {
        let pj = grid.sorted_position[s];
        let d = [pc[0] - pj[0], pc[1] - pj[1], pc[2] - pj[2]];
        let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        sum_w += CubicSpline::value(r, h) * volume;
        let f = CubicSpline::gradient_factor(r, h);
        for k in 0..3 {
            sum_grad[k] += volume * d[k] * f;
        }
    }
    assert!((sum_w - 1.0).abs() < 0.01, "Σ W V = {sum_w}");
    for g in sum_grad {
        assert!(g.abs() < 1e-9 / dx, "Σ V ∇W = {g}");
    }
}
