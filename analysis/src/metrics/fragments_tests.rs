//! Fragments of synthetic clouds: known counts and masses, and the same count whether
//! the model is the full cloud or its quarter behind two symmetry planes.
use super::*;
use crate::metrics::test_support::Particles;

const DX: f64 = 1e-4;

/// A cube of `n`³ particles of spacing DX with its lowest corner particle at `corner`,
/// part `part`, moving at `v`.
fn cube(p: &mut Particles, part: u16, corner: [f64; 3], n: usize, v: [f64; 3]) {
    let m = 2700.0 * DX.powi(3);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let x = [
                    corner[0] + i as f64 * DX,
                    corner[1] + j as f64 * DX,
                    corner[2] + k as f64 * DX,
                ];
                p.push(part, x, v, m, 1.2 * DX);
            }
        }
    }
}

fn all(p: &Particles) -> Vec<usize> {
    (0..p.mass.len()).collect()
}

fn names() -> Vec<String> {
    vec!["projectile".into(), "bumper".into()]
}

#[test]
fn separate_clusters_are_counted_and_weighed() {
    let mut p = Particles::default();
    // Three cubes of 27, 8 and 1 particles, 1 mm apart (far beyond 2.4 spacings).
    cube(&mut p, 0, [0.0, 0.0, 0.0], 3, [0.0, 0.0, 5000.0]);
    cube(&mut p, 1, [1e-3, 0.0, 0.0], 2, [0.0, 0.0, 3000.0]);
    cube(&mut p, 1, [2e-3, 0.0, 0.0], 1, [0.0, 0.0, 1000.0]);
    let s = fragments(&p.view(), &all(&p), &[], &names());
    assert_eq!(s.count(), 3);
    let m = p.mass[0];
    let masses: Vec<f64> = s.fragments.iter().map(|f| f.mass_kg / m).collect();
    for (got, want) in masses.iter().zip([27.0, 8.0, 1.0]) {
        assert!((got - want).abs() < 1e-9, "{masses:?}");
    }
    let largest = s.largest().unwrap();
    assert!((largest.speed_m_s() - 5000.0).abs() < 1e-9);
    assert_eq!(largest.part_share, vec![1.0, 0.0]);
    // The sphere of 27 particle volumes m/ρ: (6 · 27 m / (π ρ))^(1/3).
    let d = (6.0 * 27.0 * m / p.density[0] / std::f64::consts::PI).cbrt();
    assert!((largest.equivalent_diameter_m - d).abs() < 1e-12);
    let mut map = std::collections::BTreeMap::new();
    s.insert_into(&mut map);
    assert!((map["largest_fragment_mass_fraction"] - 27.0 / 36.0).abs() < 1e-12);
    assert_eq!(
        s.cumulative().iter().map(|c| c.1).collect::<Vec<_>>(),
        [1, 2, 3]
    );
}

#[test]
fn failed_particles_hold_nothing_together() {
    let mut p = Particles::default();
    cube(&mut p, 0, [0.0, 0.0, 0.0], 3, [0.0; 3]);
    // Fail the middle layer (x = DX): the cube falls into two slabs of 9 and nine single
    // failed particles.
    for i in 0..p.mass.len() {
        if (p.position[i][0] - DX).abs() < 1e-12 {
            p.failed[i] = true;
        }
    }
    let s = fragments(&p.view(), &all(&p), &[], &names());
    assert_eq!(s.count(), 2 + 9);
    assert_eq!(s.fragments[0].particles, 9);
    assert_eq!(s.fragments[1].particles, 9);
    assert!(
        s.fragments[2..]
            .iter()
            .all(|f| f.failed && f.particles == 1)
    );
    let mut map = std::collections::BTreeMap::new();
    s.insert_into(&mut map);
    assert!((map["fragment_failed_mass_fraction"] - 9.0 / 27.0).abs() < 1e-12);
}

/// A cloud symmetric about x = 0 and y = 0: clusters straddling either plane, both, or
/// neither. Its quarter x > 0, y > 0 with the two planes gives the full cloud's count,
/// masses and speeds.
#[test]
fn the_count_does_not_depend_on_the_symmetry_planes() {
    let mut full = Particles::default();
    let h = 0.5 * DX; // lattice offset: no particle on a plane
    // Straddles both planes (one cube round the axis), 6³.
    cube(
        &mut full,
        0,
        [-2.5 * DX, -2.5 * DX, 1e-3],
        6,
        [0.0, 0.0, 6000.0],
    );
    // Straddles x = 0 only: a pair of 4³ cubes mirrored in y.
    for sy in [1.0, -1.0] {
        let y0 = sy * 2e-3 - 1.5 * DX;
        cube(
            &mut full,
            1,
            [-1.5 * DX, y0, 1e-3],
            4,
            [0.0, sy * 200.0, 4000.0],
        );
    }
    // Straddles neither: four 3³ cubes, one per quadrant, moving outwards.
    for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
        let c = [sx * 3e-3 - DX, sy * 3e-3 - DX, 2e-3];
        cube(&mut full, 1, c, 3, [sx * 100.0, sy * 100.0, 3000.0]);
    }
    // Two single particles 0.6 spacings off the plane x = 0 on either side, that link
    // across it (1.2 spacings apart, the link 1.5) into one fragment of two.
    for sx in [1.0, -1.0] {
        full.push(
            0,
            [sx * 0.6 * DX, 5e-3 + h, 1e-3 + h],
            [0.0, 0.0, 100.0],
            full.mass[0],
            1.2 * DX,
        );
        full.push(
            0,
            [sx * 0.6 * DX, -5e-3 - h, 1e-3 + h],
            [0.0, 0.0, 100.0],
            full.mass[0],
            1.2 * DX,
        );
    }
    let whole = fragments(&full.view(), &all(&full), &[], &names());
    let quarter_idx: Vec<usize> = (0..full.mass.len())
        .filter(|&i| full.position[i][0] > 0.0 && full.position[i][1] > 0.0)
        .collect();
    let planes = [
        MirrorPlane {
            axis: 0,
            position: 0.0,
        },
        MirrorPlane {
            axis: 1,
            position: 0.0,
        },
    ];
    let quarter = fragments(&full.view(), &quarter_idx, &planes, &names());
    assert_eq!(whole.count(), 1 + 2 + 4 + 2);
    assert_eq!(quarter.count(), whole.count());
    let expand = |s: &FragmentSummary| {
        let mut v: Vec<(f64, f64)> = s
            .fragments
            .iter()
            .flat_map(|f| std::iter::repeat_n((f.mass_kg, f.speed_m_s()), f.copies))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        v
    };
    let (a, b) = (expand(&whole), expand(&quarter));
    for (x, y) in a.iter().zip(&b) {
        assert!((x.0 - y.0).abs() < 1e-9 * x.0, "{a:?} vs {b:?}");
        assert!((x.1 - y.1).abs() < 1e-6 * x.1.max(1.0), "{a:?} vs {b:?}");
    }
    assert!((whole.total_mass_kg() - quarter.total_mass_kg()).abs() < 1e-9 * whole.total_mass_kg());
}
