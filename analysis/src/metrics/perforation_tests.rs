//! The rear-wall verdict on synthetic walls: intact, dished, cracked through, spalled,
//! holed.
use super::*;
use crate::metrics::test_support::Particles;
use hvi_case::Axis;

/// Spacing (m), thickness (m), front face (m), half-size of the quarter wall (m).
const DX: f64 = 2e-4;
const T: f64 = 8e-4;
const FRONT: f64 = 60e-3;
const SIZE: f64 = 10e-3;

fn wall() -> PlateGeometry {
    PlateGeometry {
        axis: Axis::Z,
        front_face: FRONT,
        rear_face: FRONT + T,
        areal_density: 2700.0 * T,
        impact_speed: 7000.0,
        center: [0.0, 0.0],
        spacing: DX,
    }
}

const FOOTPRINT: [[f64; 2]; 2] = [[0.0, 0.0], [SIZE, SIZE]];

/// A quarter wall (part 2) of four layers on the lattice of spacing DX, each particle
/// placed by `place(x, y, layer)`: `None` leaves it out, else (position, velocity,
/// failed).
fn quarter_wall(
    place: impl Fn(f64, f64, usize) -> Option<([f64; 3], [f64; 3], bool)>,
) -> Particles {
    let mut p = Particles::default();
    let m = 2700.0 * DX * DX * DX;
    let n = (SIZE / DX).round() as usize;
    for ix in 0..n {
        for iy in 0..n {
            for k in 0..4 {
                let (x, y) = ((ix as f64 + 0.5) * DX, (iy as f64 + 0.5) * DX);
                if let Some((pos, vel, failed)) = place(x, y, k) {
                    p.push(2, pos, vel, m, 1.2 * DX);
                    *p.failed.last_mut().unwrap() = failed;
                }
            }
        }
    }
    p
}

fn flat(x: f64, y: f64, k: usize) -> [f64; 3] {
    [x, y, FRONT + (k as f64 + 0.5) * DX]
}

const PLANES: [MirrorPlane; 2] = [
    MirrorPlane {
        axis: 0,
        position: 0.0,
    },
    MirrorPlane {
        axis: 1,
        position: 0.0,
    },
];

fn judge(p: &Particles) -> Perforation {
    perforation(&p.view(), &wall(), 2, FOOTPRINT, &PLANES, 0.25)
}

#[test]
fn an_intact_wall_is_not_perforated_and_keeps_its_thickness() {
    let p = quarter_wall(|x, y, k| Some((flat(x, y, k), [0.0; 3], false)));
    let s = judge(&p);
    assert!(!s.perforated(), "{s:?}");
    // 50 points a side (0.1 to 9.9 mm), less those within 2 h_max = 0.48 mm of the
    // two free edges (9.7 and 9.9 mm).
    assert_eq!(s.columns, 48 * 48);
    let t = s.min_remaining_thickness_mm.unwrap();
    assert!((t - 0.8).abs() < 0.01 * 0.8, "{t} mm");
    assert_eq!(s.detached_spall_mass_g, 0.0);
}

/// Bulged 2 mm downrange inside r = 8 mm and stretched radially by up to 10 %, moving
/// at 300 m/s: the columns gain or lose a particle column, none opens.
#[test]
fn a_dished_and_stretched_wall_is_not_perforated() {
    let r_dish = 8e-3;
    let p = quarter_wall(|x, y, k| {
        let r = x.hypot(y);
        let u = (1.0 - r / r_dish).max(0.0);
        let scale = 1.0 + 0.1 * u;
        let [_, _, z] = flat(x, y, k);
        let bulge = 2e-3 * (1.0 - (r / r_dish).powi(2)).max(0.0);
        Some((
            [x * scale, y * scale, z + bulge],
            [0.0, 0.0, 300.0 * u],
            false,
        ))
    });
    let s = judge(&p);
    assert!(!s.perforated(), "{s:?}");
    let t = s.min_remaining_thickness_mm.unwrap();
    assert!(t > 0.4 && t < 0.8, "{t} mm");
}

/// A radial crack of failed particles three spacings wide through the thickness,
/// from the axis out to y = 5 mm (the wall stays one piece round its end).
#[test]
fn a_wall_cracked_through_is_perforated() {
    let p = quarter_wall(|x, y, k| {
        let crack = (3e-3..3.6e-3).contains(&x) && y < 5e-3;
        Some((flat(x, y, k), [0.0; 3], crack))
    });
    let s = judge(&p);
    assert!(s.perforated() && s.open_columns > 0, "{s:?}");
    assert_eq!(s.detached_spall_particles, 0, "the crack has not moved");
    // One spacing wide: its neighbours still link across it, and no bin is empty of
    // intact material; a crack narrower than a bin is below the resolution.
    let hairline = quarter_wall(|x, y, k| {
        let crack = (3.2e-3..3.4e-3).contains(&x) && y < 5e-3;
        Some((flat(x, y, k), [0.0; 3], crack))
    });
    assert!(!judge(&hairline).perforated());
}

/// The back layer inside r = 2 mm broken off, 1 mm behind the wall at 300 m/s: detached
/// spall, its mass counted for the full wall; the thinned columns are not open.
#[test]
fn detached_spall_perforates_and_is_weighed() {
    let p = quarter_wall(|x, y, k| {
        let spalled = k == 3 && x.hypot(y) < 2e-3;
        let [_, _, z] = flat(x, y, k);
        Some(if spalled {
            ([x, y, z + 1e-3], [0.0, 0.0, 300.0], true)
        } else {
            (flat(x, y, k), [0.0; 3], false)
        })
    });
    let s = judge(&p);
    assert!(s.perforated() && s.open_columns == 0, "{s:?}");
    let spalled = (0..p.mass.len()).filter(|&i| p.failed[i]).count();
    assert_eq!(s.detached_spall_particles, spalled);
    let expected = spalled as f64 * p.mass[0] / 0.25 * 1e3;
    assert!((s.detached_spall_mass_g - expected).abs() < 1e-12 * expected);
    let t = s.min_remaining_thickness_mm.unwrap();
    assert!((t - 0.6).abs() < 0.01 * 0.6, "{t} mm");
    // The same layer still on the back face (failed, at rest) is not detached.
    let attached =
        quarter_wall(|x, y, k| Some((flat(x, y, k), [0.0; 3], k == 3 && x.hypot(y) < 2e-3)));
    assert!(!judge(&attached).perforated());
}

#[test]
fn a_through_hole_is_perforated_and_its_area_counted() {
    let hole = 1e-3;
    let p = quarter_wall(|x, y, k| (x.hypot(y) >= hole).then(|| (flat(x, y, k), [0.0; 3], false)));
    let s = judge(&p);
    assert!(s.perforated(), "{s:?}");
    assert_eq!(s.min_remaining_thickness_mm, Some(0.0));
    // Radius 1 mm = 5 spacings: the kernel reaches 2h = 2.4 spacings into it.
    let area = std::f64::consts::PI * 1.0; // mm², full wall
    assert!(
        (s.open_area_mm2 - area).abs() < 0.5 * area,
        "{} mm²",
        s.open_area_mm2
    );
}

/// Beyond the SPH footprint (the FE ring of a coupled run) nothing is judged.
#[test]
fn columns_past_the_footprint_are_not_judged() {
    let p = quarter_wall(|x, y, k| Some((flat(x, y, k), [0.0; 3], false)));
    // Without the symmetry planes the kernel sum is short of neighbours at x = 0 and
    // y = 0, which are then free edges, kept out of the judgement.
    let free = perforation(&p.view(), &wall(), 2, FOOTPRINT, &[], 0.25);
    assert!(!free.perforated(), "{free:?}");
    assert_eq!(free.columns, 46 * 46);
    // A footprint of half the size (the SPH zone of a coupled run): its far edges are
    // not symmetry planes, the judged points stop 2 h_max short of them.
    let narrow = perforation(
        &p.view(),
        &wall(),
        2,
        [[0.0, 0.0], [5e-3, 5e-3]],
        &PLANES,
        0.25,
    );
    assert_eq!(narrow.columns, 23 * 23, "{narrow:?}");
}
