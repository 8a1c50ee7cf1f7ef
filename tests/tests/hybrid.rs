//! The hybrid zone (docs/design.md, Coupling) end to end: `cases/hybrid-plate.toml`, a
//! sphere on a free plate whose eroding elements become SPH particles, run by the
//! `coupler` binary over threads and over shared memory, and `cases/hybrid-joint.toml`,
//! the same sphere on the joint where an SPH plate is bonded (or tied) to a hybrid FE
//! plate, and the Whipple bumper's hybrid ring where the hole opens into it.
use std::path::Path;

use hvi_e2e::{coupler, metric, metrics, scratch, tied_joint};

/// `history.csv` of a coupled run (one row per step: the case's history interval is 0)
/// as named columns.
fn history(out: &Path) -> Vec<std::collections::BTreeMap<String, f64>> {
    let text = std::fs::read_to_string(out.join("history.csv"))
        .unwrap_or_else(|e| panic!("{}: {e}", out.display()));
    let mut lines = text.lines();
    let names: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    lines
        .map(|l| {
            names
                .iter()
                .zip(l.split(','))
                .map(|(n, v)| ((*n).to_owned(), v.parse().unwrap_or(f64::NAN)))
                .collect()
        })
        .collect()
}

/// Runs `cases/hybrid-plate.toml` over `transport` into a scratch folder of its own for
/// each `test` (the tests run side by side).
fn run(test: &str, transport: &str) -> std::path::PathBuf {
    run_case("hybrid-plate", test, transport, &[])
}

/// Runs `cases/<case>.toml` as [`run`] does, with the further `coupler run` arguments
/// `extra` (presets, `--set` overrides).
fn run_case(case: &str, test: &str, transport: &str, extra: &[&str]) -> std::path::PathBuf {
    let out = scratch(&format!("{case}-{test}-{transport}"));
    let file = format!("cases/{case}.toml");
    let out_s = out.to_string_lossy().into_owned();
    let mut args = vec![
        "run",
        &file,
        "--threads",
        "1",
        "--quiet",
        "--transport",
        transport,
        "--out",
        &out_s,
    ];
    args.extend_from_slice(extra);
    let o = coupler(&args);
    assert!(
        o.status.success(),
        "{transport}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

/// (b) The model's mass (SPH + FE nodes + removed) at every step, and (c) its momentum
/// at the steps where elements turned into particles: no constraint, no symmetry
/// plane, so neither may change beyond round-off.
fn mass_and_momentum_hold_across_conversions(out: &Path) {
    let rows = history(out);
    let first = &rows[0];
    let m0 = first["mass_kg"];
    let p_scale = first["momentum_z"].abs();
    let mut conversions = 0;
    for w in rows.windows(2) {
        let (before, after) = (&w[0], &w[1]);
        let dm = (after["mass_kg"] - m0).abs() / m0;
        assert!(dm <= 1e-12, "t = {:e} s: mass off by {dm:e}", after["t_s"]);
        if after["active_elements"] < before["active_elements"] {
            conversions += 1;
            for k in ["momentum_x", "momentum_y", "momentum_z"] {
                let dp = (after[k] - before[k]).abs() / p_scale;
                assert!(dp <= 1e-12, "t = {:e} s: {k} jumps by {dp:e}", after["t_s"]);
            }
        }
    }
    assert!(conversions > 0);
}

#[test]
fn eroding_hybrid_elements_become_particles_with_mass_and_momentum_conserved() {
    let out = run("conversion", "threads");
    let m = metrics(&out);
    let converted = m["interface"]["converted_particles"].as_u64().unwrap_or(0);
    assert!(converted >= 10, "only {converted} elements converted: {m}");
    mass_and_momentum_hold_across_conversions(&out);
    // The particles joined the SPH side: 280 projectile particles plus the converted.
    assert_eq!(m["particles"].as_u64(), Some(280 + converted), "{m}");
    assert_eq!(m["elements"].as_u64(), Some(288 - converted), "{m}");
    let shm = run("conversion", "shm");
    for file in ["history.csv", "sph/history.csv", "fem/history.csv"] {
        assert!(
            std::fs::read(out.join(file)).ok() == std::fs::read(shm.join(file)).ok(),
            "{file} differs between threads and shared memory"
        );
    }
    let _ = std::fs::remove_dir_all(out);
    let _ = std::fs::remove_dir_all(shm);
}

/// (d) of the hybrid-zone brief. Measured: 1.23 %, with the crater's wall the
/// conversions uncover in the contact surface (the same case with plain erosion,
/// `hybrid = false`: 0.90 %; 0.49 % before eroded elements uncovered faces, 0.85 %
/// before springs started unloaded). It was 27 %
/// while contact caught particles beside a crater's rim, 16.8 % while it caught particles behind a face that had not come in
/// from the outside, 4.2 % while a pair's stiffness followed the shrinking step and
/// the springs on a face that went away vanished from the account, and 5.8 % with the
/// crater's wall while a spring found inside its layer started loaded by its whole gap
/// (see `Contact` in `coupler/src/interface.rs`).
#[test]
fn the_hybrid_plate_keeps_its_energy_accounted_within_two_percent() {
    let out = run("energy", "threads");
    let m = metrics(&out);
    let energy = m["energy"]["relative_error"].as_f64().unwrap_or(f64::NAN);
    assert!(energy.abs() <= 0.02, "energy balance {energy}");
    let _ = std::fs::remove_dir_all(out);
}

/// The bonded tie follows the FE half's new edge: the slaves on the faces of converted
/// elements are released (and the energy their springs held booked), the faces the
/// conversions uncover take contact, and the model keeps its mass, momentum and energy.
/// Measured: 66 conversions, 0.45 % energy balance.
#[test]
fn a_bonded_tie_releases_the_slaves_of_converted_elements_and_keeps_the_balances() {
    let out = run_case("hybrid-joint", "bonded", "threads", &[]);
    let m = metrics(&out);
    let converted = m["interface"]["converted_particles"].as_u64().unwrap_or(0);
    let released = m["interface"]["released_bonds"].as_u64().unwrap_or(0);
    assert!(converted >= 10, "only {converted} elements converted: {m}");
    assert!(released > 0, "no bonded slave released: {m}");
    mass_and_momentum_hold_across_conversions(&out);
    let energy = m["energy"]["relative_error"].as_f64().unwrap_or(f64::NAN);
    assert!(energy.abs() <= 0.02, "energy balance {energy}");
    let _ = std::fs::remove_dir_all(out);
}

/// The same joint held by a tied interface: the slaves on the faces of converted
/// elements are released, their mass taken off the FE nodes, and they go on as free
/// particles; mass and momentum hold at every step, and the kinetic energy the releases
/// take is booked. Measured: 68 conversions, 80 of the 96 slaves released, energy
/// balance 0.53 %.
#[test]
fn a_tied_interface_releases_the_slaves_of_converted_elements_and_keeps_the_balances() {
    let out = scratch("hybrid-joint-tied");
    let case = tied_joint(&out);
    let case = case.to_string_lossy().into_owned();
    let run = out.join("run");
    let run_s = run.to_string_lossy().into_owned();
    let o = coupler(&["run", &case, "--threads", "1", "--quiet", "--out", &run_s]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = metrics(&run);
    let converted = m["interface"]["converted_particles"].as_u64().unwrap_or(0);
    let tied = m["interface"]["tied_slaves"].as_u64().unwrap_or(0);
    let released = m["interface"]["released_slaves"].as_u64().unwrap_or(0);
    assert!(converted >= 10, "only {converted} elements converted: {m}");
    assert!(
        released > 0 && released < tied,
        "{released} of {tied} tied slaves released: {m}"
    );
    let rows = history(&run);
    let (m0, p0) = (rows[0]["mass_kg"], rows[0]["momentum_z"].abs());
    for r in &rows {
        let dm = (r["mass_kg"] - m0).abs() / m0;
        assert!(dm <= 1e-12, "t = {:e} s: mass off by {dm:e}", r["t_s"]);
        for k in ["momentum_x", "momentum_y", "momentum_z"] {
            let dp = (r[k] - rows[0][k]).abs() / p0;
            assert!(dp <= 1e-12, "t = {:e} s: {k} off by {dp:e}", r["t_s"]);
        }
    }
    let energy = m["energy"]["relative_error"].as_f64().unwrap_or(f64::NAN);
    assert!(energy.abs() <= 0.02, "energy balance {energy}");
    let _ = std::fs::remove_dir_all(out);
}

/// The shipped Whipple case with its bumper's SPH zone cut to 4 × 4 mm of the quarter,
/// so that the hole (about 5 mm in radius at 7.1 km/s) opens into the hybrid ring: ring
/// elements turn into bumper particles, the tied interface lets go of the slaves on
/// their faces, and the model keeps its mass. Measured at 1.5 µs: 90 conversions, 37
/// slaves released, energy balance 0.40 % (0.42 % with the bonded tie the case had
/// before; docs/bench/whipple-hybrid-ring.md).
#[test]
fn the_whipple_bumper_ring_turns_into_particles_where_the_hole_reaches_it() {
    let out = run_case(
        "whipple-7.1",
        "ring",
        "threads",
        &[
            "--resolution",
            "coarse",
            "--set",
            "time.end=1.5e-6",
            "--set",
            "time.measure=1.5e-6",
            "--set",
            "parts[1].shape.box.max=[4.0e-3,4.0e-3,0.8e-3]",
            "--set",
            "fem.parts[0].mesh.opening.max=[4.0e-3,4.0e-3]",
            "--set",
            "interfaces[0].slaves.min=[3.76e-3,-1.0,-1.0e-3]",
            "--set",
            "interfaces[0].slaves.max=[4.0e-3,4.0e-3,2.0e-3]",
            "--set",
            "interfaces[1].slaves.min=[-1.0,3.76e-3,-1.0e-3]",
            "--set",
            "interfaces[1].slaves.max=[3.76e-3,4.0e-3,2.0e-3]",
        ],
    );
    let m = metrics(&out);
    let converted = m["interface"]["converted_particles"].as_u64().unwrap_or(0);
    let released = m["interface"]["released_slaves"].as_u64().unwrap_or(0);
    assert!(
        converted >= 10,
        "only {converted} ring elements converted: {m}"
    );
    assert!(released > 0, "no tied slave released: {m}");
    // The hole reaches past the 4 mm zone, so it is measured with the ring's standing
    // elements counted (coupler/src/plate_holes.rs); material added to the slab can
    // only close an annulus sooner.
    let (hole, _) = metric(&m, "bumper_hole_diameter_mm");
    let (particles, _) = metric(&m, "sph_only_bumper_hole_diameter_mm");
    assert!(
        hole > 0.0 && hole <= particles * (1.0 + 1e-9),
        "{hole} mm with the FE material, {particles} mm without"
    );
    // The report's sensitivity rows for the holes are measured on the same material
    // (docs/reference.md, Metric definitions: each metric's sensitivity to halving and
    // doubling its settings).
    for setting in ["hole_density_threshold", "slab_half_width"] {
        let row = &m["sensitivity"][setting]["metrics"]["bumper_hole_diameter_mm"];
        assert_eq!(row["baseline"].as_f64(), Some(hole), "{setting}: {row}");
        assert!(row["halved"].as_f64().is_some() && row["doubled"].as_f64().is_some());
    }
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    let section = report
        .split_once("## Sensitivity to the metric settings")
        .map(|(_, s)| s);
    assert!(
        section.is_some_and(
            |s| s.contains("| `hole_density_threshold` (0.5000) | `bumper_hole_diameter_mm` |")
        ),
        "{report}"
    );
    let rows = history(&out);
    let m0 = rows[0]["mass_kg"];
    for r in &rows {
        let dm = (r["mass_kg"] - m0).abs() / m0;
        assert!(dm <= 1e-12, "t = {:e} s: mass off by {dm:e}", r["t_s"]);
    }
    let last = rows.last().map_or(f64::NAN, |r| r["active_elements"]);
    assert_eq!(last, rows[0]["active_elements"] - converted as f64);
    let energy = m["energy"]["relative_error"].as_f64().unwrap_or(f64::NAN);
    assert!(energy.abs() <= 0.01, "energy balance {energy}");
    let _ = std::fs::remove_dir_all(out);
}

/// Plain erosion (the hybrid plate with `hybrid = false`) gets the same crater wall:
/// the faces that eroded elements uncover join the contact (LS-DYNA's eroding contact),
/// so the sphere has to erode its way through the plate. It has gone through by 1 µs
/// (3 mm of travel through 1 mm), so at least every element under its footprint has
/// gone: 12 columns of 0.5 mm elements whose centres lie within its 1 mm radius, 2
/// layers each. Measured: 84 elements eroded, energy balance 0.90 %. Before eroded
/// elements uncovered faces, 16 went and the particles passed into the elements behind
/// them.
#[test]
fn plain_erosion_uncovers_the_faces_the_debris_meets_and_keeps_the_balances() {
    let out = run_case(
        "hybrid-plate",
        "plain-erosion",
        "threads",
        &["--set", "fem.parts[0].hybrid=false"],
    );
    let m = metrics(&out);
    assert_eq!(
        m["interface"]["converted_particles"].as_u64(),
        Some(0),
        "{m}"
    );
    let eroded = 288 - m["elements"].as_u64().unwrap_or(288);
    assert!(eroded >= 24, "only {eroded} elements eroded: {m}");
    mass_and_momentum_hold_across_conversions(&out);
    let energy = m["energy"]["relative_error"].as_f64().unwrap_or(f64::NAN);
    assert!(energy.abs() <= 0.02, "energy balance {energy}");
    let _ = std::fs::remove_dir_all(out);
}
