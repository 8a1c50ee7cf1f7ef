//! `coupler run` for coupled cases: launch the partners, run the master, and write the
//! run's metrics.json and report from what the master measured and what the partners
//! wrote into their folders.
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use hvi_analysis::metrics::SensitivityTable;
use hvi_analysis::metrics::verdict::{Verdict, verdict_md};
use hvi_analysis::report::sensitivity_md;
use hvi_case::{LoadedCase, MetricsSettings};
use serde::Deserialize;
use serde_json::{Value, json};

use crate::checkpoint::Restart;
use crate::launch::{LaunchSpec, Transport, launch};
use crate::master::{CoupledRun, MasterOptions, run};
use crate::output::Output;
use crate::partner::CouplerError;

/// What a finished coupled run gives back.
#[derive(Clone, Debug)]
pub struct CoupledSummary {
    /// What the master measured.
    pub run: CoupledRun,
    /// Wall time of the run, the partners' launch and set-up included (s).
    pub wall_s: f64,
    /// The run's `metrics.json`, as written.
    pub json: Value,
}

/// Runs the coupled case `loaded` with its partners on `transport`; with
/// `options.checkpoint.restart`, continues that coupled checkpoint (see
/// [`crate::checkpoint`]), whose file is checked before the partners start.
pub fn run_coupled(
    loaded: &LoadedCase,
    spec: &LaunchSpec,
    transport: Transport,
    options: &MasterOptions,
) -> Result<CoupledSummary, CouplerError> {
    let start = Instant::now();
    let restart = options
        .checkpoint
        .restart
        .as_deref()
        .map(|file| Restart::read(loaded, file))
        .transpose()?;
    let mut output = match &restart {
        Some(r) => r.resume_output(&spec.out)?,
        None => Output::new(&spec.out)?,
    };
    let failed = spec.out.join("FAILED");
    let _ = std::fs::remove_file(&failed);
    let result = (|| {
        let mut launched = launch(loaded, spec, transport)?;
        let measured = run(
            loaded,
            &mut launched.particles,
            &mut launched.structure,
            Some(&mut output),
            options,
            restart.as_ref(),
        )?;
        launched.finish();
        Ok(measured)
    })();
    output.flush()?;
    let measured = match result {
        Ok(m) => m,
        Err(e) => {
            let _ = std::fs::write(&failed, format!("{e}\n"));
            return Err(e);
        }
    };
    let wall_s = start.elapsed().as_secs_f64();
    let Measured {
        metrics,
        mut reference,
        sensitivity,
        verdict,
    } = measure(loaded, &measured, &spec.out)?;
    carry_fragments(&spec.out)?;
    for (k, v) in &loaded.case.reference {
        reference.insert(k.clone(), *v);
    }
    let signed_errors = |against: &BTreeMap<String, f64>| -> BTreeMap<String, f64> {
        metrics
            .iter()
            .filter_map(|(k, v)| {
                let r = against.get(k)?;
                (*r != 0.0).then(|| (k.clone(), 100.0 * (v - r) / r))
            })
            .collect()
    };
    let error_pct = signed_errors(&reference);
    let paper = &loaded.case.paper;
    let error_vs_paper_pct = signed_errors(paper);
    let initial = measured.initial.unwrap_or_default();
    let last = measured.last;
    let e0 = initial.energy();
    let json = json!({
        "case": loaded.case.name,
        "resolution": loaded.resolution,
        "transport": match transport { Transport::Threads => "threads", Transport::Shm => "shm" },
        "threads": spec.threads,
        "partners": { "particles": crate::launch::players(loaded)?.0.name(), "structure": crate::launch::players(loaded)?.1.name() },
        "t_end_s": measured.time,
        "steps": measured.steps,
        "wall_s": wall_s,
        "particles": last.particles.active,
        "elements": last.structure.active,
        "interface": {
            "candidate_particles": measured.particles,
            "tied_slaves": measured.slaves,
            "structure_nodes": measured.structure_nodes,
            "work_j": measured.interface_work,
            "impulse_n_s": measured.impulse,
            "max_penetration_m": measured.max_penetration,
            "max_bond_stretch_m": measured.max_bond_stretch,
            "converted_particles": measured.converted,
            "released_bonds": measured.released_bonds,
            "released_slaves": measured.released_slaves,
        },
        "energy": {
            "initial_j": e0,
            "final_total_j": last.energy(),
            "relative_error": hvi_case::guards::energy_balance(measured.max_energy_error, measured.energy_scale, 0.0),
            "sph_kinetic_j": last.particles.kinetic,
            "sph_internal_j": last.particles.internal,
            "sph_removed_j": last.particles.removed,
            "fe_kinetic_j": last.structure.kinetic,
            "fe_internal_j": last.structure.internal,
            "fe_hourglass_j": last.structure.hourglass,
            "fe_eroded_j": last.structure.removed,
            "penalty_j": last.interface,
        },
        "momentum": {
            "initial": initial.momentum(),
            "final": last.momentum(),
        },
        "timing": timing(&measured, &spec.out, spec.threads)?,
        "metrics": metrics,
        "reference": reference,
        "error_pct": error_pct,
        "paper": paper,
        "error_vs_paper_pct": error_vs_paper_pct,
        "sensitivity": sensitivity,
    });
    let mut json = json;
    if let Some(v) = &verdict {
        json["verdict"] = serde_json::to_value(v).unwrap_or(Value::Null);
    }
    output.metrics(&json)?;
    write_report(&spec.out, &json, &sensitivity, verdict.as_ref())?;
    Ok(CoupledSummary {
        run: measured,
        wall_s,
        json,
    })
}

type Values = BTreeMap<String, f64>;

/// What [`measure`] gives: the metrics, their references, and their sensitivity to the
/// metric settings (docs/reference.md, Metric definitions).
struct Measured {
    metrics: Values,
    reference: Values,
    sensitivity: SensitivityTable,
    /// The particles' partner's verdict of a Whipple run (its rear wall's SPH zone).
    verdict: Option<Verdict>,
}

/// The particles' partner's `fragments.csv` (the debris cloud's fragments), copied to
/// the run folder beside `metrics.json` where it wrote one.
fn carry_fragments(out: &Path) -> Result<(), CouplerError> {
    let from = out.join("sph").join("fragments.csv");
    if from.is_file() {
        let to = out.join("fragments.csv");
        std::fs::copy(&from, &to).map_err(|e| CouplerError::io(&to, e))?;
    }
    Ok(())
}

/// The case's metrics: from the master's own measurements, the partners' gauge files,
/// and the partners' metrics.json (the sensitivity table from the particles').
fn measure(
    loaded: &LoadedCase,
    measured: &CoupledRun,
    out: &Path,
) -> Result<Measured, CouplerError> {
    let mut metrics = Values::new();
    let mut reference = Values::new();
    let mut sensitivity = SensitivityTable::default();
    let mut verdict = None;
    let mut contact = 0.0;
    for sub in ["sph", "fem"] {
        if let Some(v) = partner_json(out, sub, "metrics.json")? {
            if let Ok(found) = Verdict::deserialize(&v["verdict"]) {
                verdict = Some(found);
            }
            if let Some(t) = v["contact_time_s"].as_f64() {
                contact = t;
            }
            if let Ok(table) = SensitivityTable::deserialize(&v["sensitivity"]) {
                sensitivity.replace_metrics(table);
            }
            for (key, into) in [("metrics", &mut metrics), ("reference", &mut reference)] {
                if let Some(m) = v[key].as_object() {
                    for (k, x) in m {
                        if let Some(x) = x.as_f64() {
                            into.insert(k.clone(), x);
                        }
                    }
                }
            }
        }
    }
    match &loaded.case.metrics {
        MetricsSettings::InterfacePulse(m) => {
            let pulse = crate::pulse::InterfacePulse::new(loaded, m)?;
            let sph = crate::pulse::read_gauge(
                &out.join("sph").join("gauges.csv"),
                &format!(
                    "{}_s{}{}",
                    m.sph_gauge,
                    axis_letter(m.axis),
                    axis_letter(m.axis)
                ),
            )?;
            let fe = crate::pulse::read_gauge(
                &out.join("fem").join("gauges.csv"),
                &format!(
                    "{}.s{}{}_pa",
                    m.fe_gauge,
                    axis_letter(m.axis),
                    axis_letter(m.axis)
                ),
            )?;
            pulse.measure(&sph, &fe, &mut metrics, &mut reference);
        }
        MetricsSettings::WallImpact(m) => {
            let k = m.axis.index();
            let initial = measured.initial.unwrap_or_default().particles.momentum[k];
            let last = measured.last.particles.momentum[k];
            if initial != 0.0 {
                metrics.insert("momentum_ratio".into(), last / initial);
            }
            metrics.insert("max_penetration_mm".into(), measured.max_penetration * 1e3);
            if let Some(i) = loaded.part_index(&m.projectile) {
                metrics.insert(
                    "penetration_to_half_spacing".into(),
                    measured.max_penetration / (0.5 * loaded.part_spacing(i)),
                );
                let total = measured.initial.unwrap_or_default().momentum()[k];
                let now = measured.last.momentum()[k];
                if total != 0.0 {
                    metrics.insert("momentum_balance_error".into(), (now - total) / total);
                }
            }
        }
        MetricsSettings::DebrisCloud(m) => {
            crate::arrival::measure(loaded, m, out, contact, &mut metrics, &mut reference)?
        }
        MetricsSettings::Whipple(_) => {
            if crate::plate_holes::reaches_past_sph_zones(loaded, &metrics)
                && let Some((holes, table)) = crate::plate_holes::measure(loaded, out)?
            {
                count_standing_material(&mut metrics, holes);
                sensitivity.replace_metrics(table);
            }
        }
        _ => {}
    }
    Ok(Measured {
        metrics,
        reference,
        sensitivity,
        verdict,
    })
}

/// The JSON file `name` a partner wrote into `out/sub`, if it wrote one.
fn partner_json(out: &Path, sub: &str, name: &str) -> Result<Option<Value>, CouplerError> {
    let path = out.join(sub).join(name);
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| CouplerError::Setup(format!("{}: not JSON: {e}", path.display())))
}

/// The SPH stages and the FE phases of the step, each with its partner's folder and the
/// key of its seconds in the partner's `timing.json`.
const STAGES: [(&str, &str, &str); 6] = [
    ("sph_neighbour_search", "sph", "neighbour_search"),
    ("sph_forces", "sph", "forces"),
    ("sph_stress_update", "sph", "stress_update"),
    ("sph_integration", "sph", "integration"),
    ("fem_node_update", "fem", "node_update"),
    ("fem_element_update", "fem", "element_update"),
];

/// Where the steps' wall time went: the master's coupling time, each partner's computing
/// time by its own clock, the stages of each from the partners' `timing.json`, each as
/// seconds and as a share of the steps' wall time, and the throughput per thread
/// (particle-steps, quiet ones included, over the particles' computing time; element-steps,
/// resting ones included, over the structure's). The partners prepare at the same time,
/// so the shares can add up to more than one.
fn timing(run: &CoupledRun, out: &Path, threads: usize) -> Result<Value, CouplerError> {
    let wall = run.step_wall_s.max(f64::MIN_POSITIVE);
    let sph = partner_json(out, "sph", "timing.json")?;
    let fem = partner_json(out, "fem", "timing.json")?;
    let number = |sub: &str, key: &str| match sub {
        "sph" => sph.as_ref().and_then(|v| v[key].as_f64()),
        _ => fem.as_ref().and_then(|v| v[key].as_f64()),
    };
    let mut stages = serde_json::Map::new();
    let mut shares = serde_json::Map::new();
    for (name, sub, key) in STAGES {
        if let Some(s) = number(sub, key) {
            stages.insert(name.into(), json!(s));
            shares.insert(name.into(), json!(s / wall));
        }
    }
    let per_thread = |steps: Option<f64>, compute: f64| {
        steps
            .filter(|_| compute > 0.0)
            .map(|n| n / compute / threads.max(1) as f64)
    };
    let particle_steps = number("sph", "particle_steps");
    let element_steps = number("fem", "element_steps");
    Ok(json!({
        "step_wall_s": run.step_wall_s,
        "coupling_s": run.coupling_s,
        "coupling_share": run.coupling_s / wall,
        "particles_compute_s": run.particles_compute_s,
        "particles_compute_share": run.particles_compute_s / wall,
        "structure_compute_s": run.structure_compute_s,
        "structure_compute_share": run.structure_compute_s / wall,
        "stages_s": stages,
        "stage_shares": shares,
        "particle_steps": particle_steps,
        "quiet_particle_step_share": number("sph", "quiet_particle_step_share"),
        "particle_steps_per_s_per_thread": per_thread(particle_steps, run.particles_compute_s),
        "element_steps": element_steps,
        "resting_element_steps": number("fem", "resting_element_steps"),
        "element_steps_per_s_per_thread": per_thread(element_steps, run.structure_compute_s),
    }))
}

/// Replaces the particles' hole metrics with `holes`, measured on all the plates'
/// standing material ([`crate::plate_holes`]), and keeps the particles' diameters as
/// `sph_only_<name>`.
fn count_standing_material(metrics: &mut Values, holes: Values) {
    let is_hole = |k: &str| k.starts_with("bumper_hole") || k.starts_with("rear_wall_hole");
    let particles: Vec<(String, f64)> = metrics
        .iter()
        .filter(|(k, _)| is_hole(k))
        .map(|(k, v)| (k.clone(), *v))
        .collect();
    for (k, v) in particles {
        metrics.remove(&k);
        if k.ends_with("diameter_mm") {
            metrics.insert(format!("sph_only_{k}"), v);
        }
    }
    metrics.extend(holes);
}

fn axis_letter(a: hvi_case::Axis) -> char {
    match a {
        hvi_case::Axis::X => 'x',
        hvi_case::Axis::Y => 'y',
        hvi_case::Axis::Z => 'z',
    }
}

/// `report.md`: the metrics against the reference, the energy balance, the metrics'
/// sensitivity to their settings, where the partners' outputs are.
fn write_report(
    out: &Path,
    json: &Value,
    sensitivity: &SensitivityTable,
    verdict: Option<&Verdict>,
) -> Result<(), CouplerError> {
    let mut s = format!(
        "# {} ({})\n\ntransport {}, {} steps to {:.3e} s, wall {:.1} s\n\n| metric | value | experiment | error % | paper's simulation | error vs paper % |\n|---|---|---|---|---|---|\n",
        json["case"].as_str().unwrap_or(""),
        json["resolution"].as_str().unwrap_or("as written"),
        json["transport"].as_str().unwrap_or(""),
        json["steps"],
        json["t_end_s"].as_f64().unwrap_or(0.0),
        json["wall_s"].as_f64().unwrap_or(0.0),
    );
    if let Some(m) = json["metrics"].as_object() {
        for (k, v) in m {
            let cell = |table: &str, signed: bool| {
                json[table][k]
                    .as_f64()
                    .map(|x| {
                        if signed {
                            format!("{x:+.2}")
                        } else {
                            format!("{x:.5}")
                        }
                    })
                    .unwrap_or_default()
            };
            s.push_str(&format!(
                "| {k} | {:.5} | {} | {} | {} | {} |\n",
                v.as_f64().unwrap_or(f64::NAN),
                cell("reference", false),
                cell("error_pct", true),
                cell("paper", false),
                cell("error_vs_paper_pct", true),
            ));
        }
    }
    s.push_str(&format!(
        "\nEnergy balance: largest |E − E0| / E0 = {:.3e}; interface work {:.4e} J.\n\n\
         Files: `history.csv` (both partners' energies), `interface.csv` (work and impulse \
         through the interface per step), `sph/` and `fem/` (the partners' own series, \
         history and gauges).\n",
        json["energy"]["relative_error"]
            .as_f64()
            .unwrap_or(f64::NAN),
        json["interface"]["work_j"].as_f64().unwrap_or(0.0),
    ));
    if let Some(v) = verdict {
        s.push('\n');
        s.push_str(&verdict_md(v));
        s.push_str(
            "The verdict is the particles' partner's, on the rear wall's SPH zone: an \
             element of the wall's hybrid ring that fails becomes a particle of it, and the \
             holes stay within the zone and its ring by the cases' design; the plain FE \
             beyond is not judged (docs/reference.md, Rear-wall perforation).\n",
        );
    }
    if out.join("fragments.csv").is_file() {
        s.push_str(
            "\nFragments of the debris cloud: `fragments.csv` (docs/reference.md, Fragments).\n",
        );
    }
    s.push_str(&timing_md(&json["timing"]));
    if !sensitivity.parameters.is_empty() {
        s.push('\n');
        s.push_str(&sensitivity_md(sensitivity));
    }
    let path = out.join("report.md");
    std::fs::write(&path, s).map_err(|e| CouplerError::io(&path, e))
}

/// The report's table of where the steps' wall time went (see [`timing`]).
fn timing_md(t: &Value) -> String {
    let row = |what: &str, seconds: &Value, share: &Value| match (seconds.as_f64(), share.as_f64())
    {
        (Some(x), Some(f)) => format!("| {what} | {x:.1} | {:.1} % |\n", 100.0 * f),
        _ => String::new(),
    };
    let stage = |name: &str, what: &str| row(what, &t["stages_s"][name], &t["stage_shares"][name]);
    let mut s = format!(
        "\n## Where the time went\n\n{:.1} s of steps. The two partners prepare each step at \
         the same time, so the shares can add up to more than 100 %.\n\n\
         | | s | share of the steps' wall time |\n|---|---|---|\n",
        t["step_wall_s"].as_f64().unwrap_or(0.0)
    );
    s.push_str(&row(
        "particles' partner, computing",
        &t["particles_compute_s"],
        &t["particles_compute_share"],
    ));
    s.push_str(&stage("sph_neighbour_search", "— SPH neighbour search"));
    s.push_str(&stage(
        "sph_forces",
        "— SPH pair passes (deformation rates, forces)",
    ));
    s.push_str(&stage(
        "sph_stress_update",
        "— SPH stress update (density, energy, strength, EOS)",
    ));
    s.push_str(&stage("sph_integration", "— SPH integration"));
    s.push_str(&row(
        "structure's partner, computing",
        &t["structure_compute_s"],
        &t["structure_compute_share"],
    ));
    s.push_str(&stage("fem_node_update", "— FE nodal update"));
    s.push_str(&stage(
        "fem_element_update",
        "— FE element update (forces, hourglass, stress)",
    ));
    s.push_str(&row(
        "coupling (mapping, penalty search, transport, bookkeeping)",
        &t["coupling_s"],
        &t["coupling_share"],
    ));
    let mut throughput = Vec::new();
    if let Some(r) = t["particle_steps_per_s_per_thread"].as_f64() {
        let quiet = t["quiet_particle_step_share"].as_f64().unwrap_or(0.0);
        throughput.push(format!(
            "{r:.3e} particle-steps/s per thread ({:.1} % of them quiet, skipped)",
            100.0 * quiet
        ));
    }
    if let (Some(r), Some(n), Some(resting)) = (
        t["element_steps_per_s_per_thread"].as_f64(),
        t["element_steps"].as_f64(),
        t["resting_element_steps"].as_f64(),
    ) {
        throughput.push(format!(
            "{r:.3e} element-steps/s per thread ({:.1} % of them at rest, skipped)",
            100.0 * resting / n.max(1.0)
        ));
    }
    if !throughput.is_empty() {
        s.push_str(&format!("\nThroughput: {}.\n", throughput.join("; ")));
    }
    s
}
