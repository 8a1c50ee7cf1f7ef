//! Semantic checks of a deserialised case; the first violation is reported with its key.
use std::collections::BTreeMap;

use crate::keypath::KeyPath;
use crate::sizes::{MAX_FRAMES, MAX_HISTORY_ROWS};
use crate::{Axis, Case, CaseError, Ctx, LoadOptions, MetricsSettings, Part, Shape, Side};

type Check = Result<(), CaseError>;

/// A time (s) with a readable unit: `16 µs`, `2.5 ms`, `1 s`.
pub(crate) fn fmt_time(t: f64) -> String {
    let (scale, unit) = match t.abs() {
        a if a == 0.0 || a >= 1.0 || !a.is_finite() => (1.0, "s"),
        a if a >= 1e-3 => (1e3, "ms"),
        a if a >= 1e-6 => (1e6, "µs"),
        _ => (1e9, "ns"),
    };
    format!("{} {unit}", fmt_num(t * scale))
}

/// Up to 6 decimals, trailing zeros dropped.
fn fmt_num(v: f64) -> String {
    let s = format!("{v:.6}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

fn fmt_vec(v: &[f64; 3]) -> String {
    format!("[{}, {}, {}]", v[0], v[1], v[2])
}

struct Checker<'a, 'b> {
    ctx: &'a Ctx<'b>,
}

impl Checker<'_, '_> {
    fn fail(&self, path: &KeyPath, message: &str) -> Check {
        Err(self.ctx.err(path, message))
    }

    /// [`Checker::ensure`] on a value that holds others ([`Ctx::err_within`]).
    fn ensure_within(&self, ok: bool, path: &KeyPath, message: impl FnOnce() -> String) -> Check {
        if ok {
            Ok(())
        } else {
            Err(self.ctx.err_within(path, &message()))
        }
    }

    fn ensure(&self, ok: bool, path: &KeyPath, message: impl FnOnce() -> String) -> Check {
        if ok {
            Ok(())
        } else {
            self.fail(path, &message())
        }
    }

    /// Finite and > 0.
    fn positive(&self, v: f64, path: &KeyPath, unit: &str) -> Check {
        self.ensure(v.is_finite() && v > 0.0, path, || {
            format!("must be a finite number > 0{unit}, got {v}")
        })
    }

    /// Finite and ≥ 0.
    fn non_negative(&self, v: f64, path: &KeyPath, unit: &str) -> Check {
        self.ensure(v.is_finite() && v >= 0.0, path, || {
            format!("must be a finite number ≥ 0{unit}, got {v}")
        })
    }

    fn finite(&self, v: f64, path: &KeyPath) -> Check {
        self.ensure(v.is_finite(), path, || {
            format!("must be a finite number, got {v}")
        })
    }

    fn finite3(&self, v: &[f64; 3], path: &KeyPath) -> Check {
        self.ensure(v.iter().all(|x| x.is_finite()), path, || {
            format!("must be finite, got {}", fmt_vec(v))
        })
    }

    /// `min < max` in every component, both finite; the error is on `max`.
    fn box_bounds(&self, min: &[f64; 3], max: &[f64; 3], base: &KeyPath) -> Check {
        self.finite3(min, &base.k("min"))?;
        self.finite3(max, &base.k("max"))?;
        self.ensure((0..3).all(|d| min[d] < max[d]), &base.k("max"), || {
            format!(
                "must exceed `min` in every component: min {}, max {}",
                fmt_vec(min),
                fmt_vec(max)
            )
        })
    }
}

/// Every check of the case itself (materials are checked when resolved).
pub(crate) fn check_case(case: &Case, options: &LoadOptions, ctx: &Ctx<'_>) -> Check {
    let c = Checker { ctx };
    check_time(case, &c)?;
    check_sph(case, options, &c)?;
    check_fem_cfl(case, options, &c)?;
    check_guards(case, &c)?;
    check_name(case, &c)?;
    check_parts(case, &c)?;
    check_metrics(case, &c)?;
    check_symmetry(case, &c)?;
    if let Some(b) = &case.deactivation_box {
        c.box_bounds(&b.min, &b.max, &KeyPath::keys(&["deactivation_box"]))?;
    }
    check_lattices(case, &c)?;
    for (name, v) in &case.reference {
        c.finite(*v, &KeyPath::keys(&["reference", name]))?;
    }
    if let Some(name) = &case.default_resolution {
        c.ensure(
            case.resolutions.contains_key(name),
            &KeyPath::keys(&["default_resolution"]),
            || format!("`{name}` is not a preset in `resolutions`"),
        )?;
    }
    Ok(())
}

/// Longest case name (characters).
const NAME_MAX: usize = 100;

/// The case `name` names the default output folder (`runs/<name>-<resolution>`), so it
/// must be a plain file name: 1 to [`NAME_MAX`] characters out of `A–Z a–z 0–9 . _ -`,
/// not starting with `.` or `-` (no path separator, no `..`, no hidden file, no option).
fn check_name(case: &Case, c: &Checker<'_, '_>) -> Check {
    let name = &case.name;
    let safe = |ch: char| ch.is_ascii_alphanumeric() || matches!(ch, '.' | '_' | '-');
    c.ensure(
        !name.is_empty()
            && name.chars().count() <= NAME_MAX
            && name.chars().all(safe)
            && !name.starts_with(['.', '-']),
        &KeyPath::keys(&["name"]),
        || {
            format!(
                "{name:?} is not a safe file name: use 1 to {NAME_MAX} of the characters \
                 A-Z a-z 0-9 . _ - (not starting with . or -); it names the output folder"
            )
        },
    )
}

/// Each SPH part's lattice ([`crate::lattice`]): at least one particle, inside the
/// deactivation box, and no two parts sharing volume. Two parts overlap when their
/// shapes interpenetrate by more than half the smaller of their spacings
/// ([`crate::lattice::overlap_depth`]): parts that touch (a flyer on its target, whose
/// outer lattice layers lie half a spacing off the common face) pass, a part placed
/// inside or across another (its particles on top of the other's, double the density)
/// is refused.
fn check_lattices(case: &Case, c: &Checker<'_, '_>) -> Check {
    use crate::lattice;
    let spacing = |p: &Part| p.spacing.or(case.sph.spacing).unwrap_or(f64::NAN);
    for (i, part) in case.parts.iter().enumerate() {
        let base = KeyPath::default().k("parts").i(i);
        let dx = spacing(part);
        let count = lattice::count(&part.shape, dx, &case.symmetry);
        c.ensure_within(count.points > 0.0, &base.k("shape"), || {
            let why = if lattice::count(&part.shape, dx, &[]).points > 0.0 {
                "the symmetry planes cut all of it away"
            } else {
                "the shape holds no lattice point at that spacing (too small)"
            };
            format!(
                "part `{}` yields no particles at spacing {dx} m: {why}",
                part.name
            )
        })?;
        if let Some(b) = &case.deactivation_box {
            c.ensure_within(
                lattice::meets_box(&part.shape, &case.symmetry, &b.min, &b.max),
                &base.k("shape"),
                || {
                    format!(
                        "part `{}` lies wholly outside the deactivation box {} .. {}: \
                         every particle would be removed at the start",
                        part.name,
                        fmt_vec(&b.min),
                        fmt_vec(&b.max)
                    )
                },
            )?;
        }
        for (j, other) in case.parts.iter().enumerate().take(i) {
            let tolerance = 0.5 * dx.min(spacing(other));
            let depth = lattice::overlap_depth(&other.shape, &part.shape, &case.symmetry);
            c.ensure_within(depth <= tolerance, &base.k("shape"), || {
                format!(
                    "part `{}` overlaps part `{}` (`parts[{j}]`) by {depth:.3e} m, more than \
                     half a spacing ({tolerance:.3e} m): their particles would double the \
                     density there",
                    part.name, other.name
                )
            })?;
        }
    }
    Ok(())
}

/// The contact time the metrics give, with its key.
fn contact_time(case: &Case) -> Option<(f64, KeyPath)> {
    let t = match &case.metrics {
        MetricsSettings::DebrisCloud(m) => m.contact_time,
        MetricsSettings::Whipple(_) => None,
        MetricsSettings::Shock(m) => m.contact_time,
        MetricsSettings::InterfaceShock(m) => m.contact_time,
        MetricsSettings::WaveSpeed(_)
        | MetricsSettings::InterfacePulse(_)
        | MetricsSettings::WallImpact(_)
        | MetricsSettings::GaugeWave(_)
        | MetricsSettings::TaylorBar(_) => None,
    }?;
    Some((t, KeyPath::keys(&["metrics", "contact_time"])))
}

fn check_time(case: &Case, c: &Checker<'_, '_>) -> Check {
    let t = &case.time;
    let key = |k: &str| KeyPath::keys(&["time", k]);
    c.positive(t.end, &key("end"), " (s)")?;
    c.positive(t.output_interval, &key("output_interval"), " (s)")?;
    c.non_negative(t.history_interval, &key("history_interval"), " (s)")?;
    c.positive(t.measure, &key("measure"), " (s, after first contact)")?;
    let frames = (t.end / t.output_interval).floor() + 1.0;
    c.ensure(frames <= MAX_FRAMES, &key("output_interval"), || {
        format!(
            "gives {frames:.3e} frames to time.end ({}), above the limit of {MAX_FRAMES}: \
             raise time.output_interval",
            fmt_time(t.end)
        )
    })?;
    if t.history_interval > 0.0 {
        let rows = t.end / t.history_interval;
        c.ensure(rows <= MAX_HISTORY_ROWS, &key("history_interval"), || {
            format!(
                "gives {rows:.3e} history rows to time.end ({}), above the limit of \
                 {MAX_HISTORY_ROWS:e}: raise time.history_interval",
                fmt_time(t.end)
            )
        })?;
    }
    let contact = contact_time(case);
    if let Some((tc, path)) = &contact {
        c.non_negative(*tc, path, " (s)")?;
    }
    let at = t.measure + contact.as_ref().map_or(0.0, |(tc, _)| *tc);
    let measure = fmt_time(t.measure);
    let end = fmt_time(t.end);
    c.ensure(at <= t.end, &key("measure"), || match &contact {
        Some((tc, _)) => format!(
            "time.measure ({measure} after contact at {}, i.e. at {}) is after time.end ({end})",
            fmt_time(*tc),
            fmt_time(at)
        ),
        None => format!("time.measure ({measure} after contact) is after time.end ({end})"),
    })
}

fn check_sph(case: &Case, options: &LoadOptions, c: &Checker<'_, '_>) -> Check {
    let s = &case.sph;
    let key = |k: &str| KeyPath::keys(&["sph", k]);
    if let Some(dx) = s.spacing {
        c.positive(dx, &key("spacing"), " (m)")?;
    }
    c.positive(s.h_factor, &key("h_factor"), "")?;
    c.ensure(
        s.h_min_factor.is_finite() && s.h_min_factor > 0.0 && s.h_min_factor <= 1.0,
        &key("h_min_factor"),
        || format!("must lie in (0, 1], got {}", s.h_min_factor),
    )?;
    c.ensure(
        s.h_max_factor.is_finite() && s.h_max_factor >= 1.0,
        &key("h_max_factor"),
        || format!("must be finite and ≥ 1, got {}", s.h_max_factor),
    )?;
    c.positive(s.cfl, &key("cfl"), "")?;
    c.ensure(options.allow_unsafe || s.cfl <= 1.0, &key("cfl"), || {
        format!(
            "must lie in (0, 1], got {} (above 1 the explicit step is unstable; \
             the allow-unsafe option lifts this limit)",
            s.cfl
        )
    })?;
    c.non_negative(s.viscosity_alpha, &key("viscosity_alpha"), "")?;
    c.non_negative(s.viscosity_beta, &key("viscosity_beta"), "")?;
    c.non_negative(
        s.artificial_stress_epsilon,
        &key("artificial_stress_epsilon"),
        "",
    )?;
    c.positive(
        s.artificial_stress_exponent,
        &key("artificial_stress_exponent"),
        "",
    )?;
    c.non_negative(s.quiet_velocity, &key("quiet_velocity"), " (m/s)")?;
    c.non_negative(s.quiet_stress, &key("quiet_stress"), " (Pa)")
}

/// `fem.quiet`'s thresholds not negative, and `fem.cfl` within the central-difference
/// limit (the step formula of [`crate::fem::FemModel::cfl`] is the stable step at 1),
/// like `sph.cfl`.
fn check_fem_cfl(case: &Case, options: &LoadOptions, c: &Checker<'_, '_>) -> Check {
    let Some(fem) = &case.fem else {
        return Ok(());
    };
    if let Some(q) = &fem.quiet {
        c.non_negative(
            q.velocity,
            &KeyPath::keys(&["fem", "quiet", "velocity"]),
            " (m/s)",
        )?;
        c.non_negative(
            q.stress,
            &KeyPath::keys(&["fem", "quiet", "stress"]),
            " (Pa)",
        )?;
    }
    let key = KeyPath::keys(&["fem", "cfl"]);
    c.positive(fem.cfl, &key, "")?;
    c.ensure(options.allow_unsafe || fem.cfl <= 1.0, &key, || {
        format!(
            "must lie in (0, 1], got {} (above 1 the explicit step is unstable; \
             the allow-unsafe option lifts this limit)",
            fem.cfl
        )
    })
}

/// The `[guards]` limits (see [`crate::guards::GuardSettings`]).
fn check_guards(case: &Case, c: &Checker<'_, '_>) -> Check {
    let g = &case.guards;
    let key = |k: &str| KeyPath::keys(&["guards", k]);
    c.positive(g.energy_growth, &key("energy_growth"), "")?;
    c.ensure(
        g.dt_floor.is_finite() && g.dt_floor > 0.0 && g.dt_floor < 1.0,
        &key("dt_floor"),
        || format!("must lie in (0, 1), got {}", g.dt_floor),
    )?;
    c.ensure(g.max_neighbours > 0, &key("max_neighbours"), || {
        "must be > 0".to_owned()
    })?;
    c.ensure(
        g.density_min.is_finite() && g.density_min >= 0.0 && g.density_min < 1.0,
        &key("density_min"),
        || format!("must lie in [0, 1), got {}", g.density_min),
    )?;
    c.ensure(
        g.density_max.is_finite() && g.density_max > 1.0,
        &key("density_max"),
        || format!("must be a finite number > 1, got {}", g.density_max),
    )?;
    c.ensure(
        g.speed_factor.is_finite() && g.speed_factor > 1.0,
        &key("speed_factor"),
        || format!("must be a finite number > 1, got {}", g.speed_factor),
    )?;
    c.positive(g.energy_error, &key("energy_error"), "")?;
    c.positive(g.penetration, &key("penetration"), " (particle spacings)")
}

/// Names and materials of every part, SPH (`parts[i]`) and FE (`fem.parts[i]`), with the
/// key path of the part.
pub(crate) fn all_parts(case: &Case) -> Vec<(KeyPath, &str, &str)> {
    let sph = case.parts.iter().enumerate().map(|(i, p)| {
        (
            KeyPath::default().k("parts").i(i),
            p.name.as_str(),
            p.material.as_str(),
        )
    });
    let fem = case.fem.iter().flat_map(|f| {
        f.parts.iter().enumerate().map(|(i, p)| {
            (
                KeyPath::default().k("fem").k("parts").i(i),
                p.name.as_str(),
                p.material.as_str(),
            )
        })
    });
    sph.chain(fem).collect()
}

fn check_parts(case: &Case, c: &Checker<'_, '_>) -> Check {
    // Names: non-empty and unique over SPH and FE parts (metrics refer to either).
    let mut seen: BTreeMap<&str, KeyPath> = BTreeMap::new();
    for (base, name, material) in all_parts(case) {
        c.ensure(!name.trim().is_empty(), &base.k("name"), || {
            "a part needs a non-empty name".to_owned()
        })?;
        if let Some(first) = seen.get(name) {
            let first_path = first.k("name");
            let at = c
                .ctx
                .line(&first_path)
                .map_or_else(String::new, |l| format!(", line {l}"));
            return c.fail(
                &base.k("name"),
                &format!("duplicate part name `{name}` (also `{first_path}`{at})"),
            );
        }
        c.ensure(!material.trim().is_empty(), &base.k("material"), || {
            "a part needs a material".to_owned()
        })?;
        seen.insert(name, base);
    }
    for (i, part) in case.parts.iter().enumerate() {
        check_part(case, part, &KeyPath::default().k("parts").i(i), c)?;
    }
    Ok(())
}

fn check_part(case: &Case, part: &Part, base: &KeyPath, c: &Checker<'_, '_>) -> Check {
    match (part.spacing, case.sph.spacing) {
        (Some(dx), _) => c.positive(dx, &base.k("spacing"), " (m)")?,
        // sph.spacing is checked with the SPH settings.
        (None, Some(_)) => {}
        (None, None) => {
            return c.fail(
                &base.k("spacing"),
                &format!(
                    "part `{}` has no particle spacing: set it or `sph.spacing`",
                    part.name
                ),
            );
        }
    }
    let shape = base.k("shape");
    match &part.shape {
        Shape::Sphere { center, radius } => {
            let s = shape.k("sphere");
            c.finite3(center, &s.k("center"))?;
            c.positive(*radius, &s.k("radius"), " (m)")?;
        }
        Shape::Box { min, max } => c.box_bounds(min, max, &shape.k("box"))?,
        Shape::Cylinder {
            base: b,
            axis: _,
            radius,
            length,
        } => {
            let s = shape.k("cylinder");
            c.finite3(b, &s.k("base"))?;
            c.positive(*radius, &s.k("radius"), " (m)")?;
            c.positive(*length, &s.k("length"), " (m)")?;
        }
    }
    c.finite3(&part.velocity, &base.k("velocity"))?;
    if let Some(p) = &part.velocity_pulse {
        let s = base.k("velocity_pulse");
        c.finite(p.center, &s.k("center"))?;
        c.positive(p.width, &s.k("width"), " (m)")?;
        c.finite(p.amplitude, &s.k("amplitude"))?;
    }
    Ok(())
}

fn check_metrics(case: &Case, c: &Checker<'_, '_>) -> Check {
    let names: Vec<&str> = case
        .parts
        .iter()
        .map(|p| p.name.as_str())
        .chain(
            case.fem
                .iter()
                .flat_map(|f| f.parts.iter().map(|p| p.name.as_str())),
        )
        .collect();
    let gauges: Vec<&str> = case
        .fem
        .iter()
        .flat_map(|f| f.gauges.iter().map(|g| g.name.as_str()))
        .collect();
    let sph_gauges: Vec<&str> = case.sph.gauges.iter().map(|g| g.name.as_str()).collect();
    let sph_parts: Vec<&str> = case.parts.iter().map(|p| p.name.as_str()).collect();
    let key = |k: &str| KeyPath::keys(&["metrics", k]);
    let named = |what: &str, list: &[&str], k: &str, name: &str| -> Check {
        c.ensure(list.contains(&name), &key(k), || {
            if list.is_empty() {
                format!("no {what} named `{name}`: the case has no {what}s")
            } else {
                format!("no {what} named `{name}`; {what}s: {}", list.join(", "))
            }
        })
    };
    let part = |k: &str, name: &str| named("part", &names, k, name);
    let gauge = |k: &str, name: &str| named("gauge", &gauges, k, name);
    let distinct = |k: &str, a: &str, other: &str, b: &str| -> Check {
        c.ensure(a != b, &key(k), || {
            format!("`{a}` is also `metrics.{other}`; the two must differ")
        })
    };
    match &case.metrics {
        MetricsSettings::DebrisCloud(m) => {
            part("projectile", &m.projectile)?;
            part("target", &m.target)?;
            distinct("target", &m.target, "projectile", &m.projectile)?;
            c.ensure(
                m.tail_fraction.is_finite() && (0.0..1.0).contains(&m.tail_fraction),
                &key("tail_fraction"),
                || format!("must lie in [0, 1), got {}", m.tail_fraction),
            )?;
            c.ensure(
                m.hole_density_threshold.is_finite()
                    && m.hole_density_threshold > 0.0
                    && m.hole_density_threshold <= 1.0,
                &key("hole_density_threshold"),
                || format!("must lie in (0, 1], got {}", m.hole_density_threshold),
            )?;
            c.positive(m.slab_half_width, &key("slab_half_width"), "")?;
            for g in &m.fe_gauges {
                gauge("fe_gauges", g)?;
            }
            c.ensure(
                m.arrival_threshold.is_finite()
                    && m.arrival_threshold > 0.0
                    && m.arrival_threshold < 1.0,
                &key("arrival_threshold"),
                || format!("must lie in (0, 1), got {}", m.arrival_threshold),
            )?;
        }
        MetricsSettings::Whipple(m) => {
            part("projectile", &m.projectile)?;
            part("bumper", &m.bumper)?;
            part("rear_wall", &m.rear_wall)?;
            distinct("bumper", &m.bumper, "projectile", &m.projectile)?;
            distinct("rear_wall", &m.rear_wall, "bumper", &m.bumper)?;
            for (k, v, closed) in [
                ("tail_fraction", m.tail_fraction, false),
                ("hole_density_threshold", m.hole_density_threshold, true),
                ("hole_growth_tolerance", m.hole_growth_tolerance, false),
            ] {
                c.ensure(
                    v.is_finite() && v >= 0.0 && (v < 1.0 || (closed && v == 1.0)),
                    &key(k),
                    || format!("must lie in [0, 1), got {v}"),
                )?;
            }
            c.positive(m.slab_half_width, &key("slab_half_width"), "")?;
        }
        MetricsSettings::Shock(m) => {
            part("flyer", &m.flyer)?;
            part("target", &m.target)?;
            distinct("target", &m.target, "flyer", &m.flyer)?;
        }
        MetricsSettings::WaveSpeed(m) => part("part", &m.part)?,
        MetricsSettings::GaugeWave(m) => {
            part("part", &m.part)?;
            gauge("near", &m.near)?;
            gauge("far", &m.far)?;
            distinct("far", &m.far, "near", &m.near)?;
        }
        MetricsSettings::TaylorBar(m) => part("part", &m.part)?,
        MetricsSettings::InterfacePulse(m) => {
            named("SPH part", &sph_parts, "sph_part", &m.sph_part)?;
            named("SPH gauge", &sph_gauges, "sph_gauge", &m.sph_gauge)?;
            gauge("fe_gauge", &m.fe_gauge)?;
        }
        MetricsSettings::InterfaceShock(m) => part("target", &m.target)?,
        MetricsSettings::WallImpact(m) => {
            named("SPH part", &sph_parts, "projectile", &m.projectile)?
        }
    }
    check_interfaces(case, c, &sph_parts)?;
    check_hybrid(case, c, &sph_parts)
}

/// Hybrid FE parts ([`crate::fem::FemPart::hybrid`]): erosion configured and an SPH
/// part to join. Tied and bonded slaves on their faces are released when the element
/// under them turns into particles.
fn check_hybrid(case: &Case, c: &Checker<'_, '_>, sph_parts: &[&str]) -> Check {
    let Some(fem) = &case.fem else {
        return Ok(());
    };
    for (k, p) in fem.parts.iter().enumerate() {
        let base = KeyPath::default().k("fem").k("parts").i(k);
        if !p.hybrid {
            c.ensure(p.hybrid_part.is_none(), &base.k("hybrid_part"), || {
                "only a `hybrid = true` part takes a `hybrid_part`".to_owned()
            })?;
            continue;
        }
        let erodes = fem
            .erosion
            .as_ref()
            .is_some_and(|e| e.plastic_strain.is_some() || e.on_spall);
        c.ensure(erodes, &base.k("hybrid"), || {
            "a hybrid part needs element erosion: set `fem.erosion.plastic_strain` or \
             `fem.erosion.on_spall`"
                .to_owned()
        })?;
        c.ensure(!sph_parts.is_empty(), &base.k("hybrid"), || {
            "a hybrid part needs an SPH side: the case has no `[[parts]]`".to_owned()
        })?;
        match &p.hybrid_part {
            Some(name) => c.ensure(
                sph_parts.contains(&name.as_str()),
                &base.k("hybrid_part"),
                || {
                    format!(
                        "no SPH part named `{name}`; SPH parts: {}",
                        sph_parts.join(", ")
                    )
                },
            )?,
            None => c.ensure(
                case.parts.iter().any(|s| s.material == p.material),
                &base.k("hybrid"),
                || {
                    format!(
                        "no SPH part of material `{}` to take the particles; name one \
                         with `hybrid_part`",
                        p.material
                    )
                },
            )?,
        }
    }
    Ok(())
}

fn check_interfaces(case: &Case, c: &Checker<'_, '_>, sph_parts: &[&str]) -> Check {
    use crate::coupling::Interface;
    for (i, interface) in case.interfaces.iter().enumerate() {
        let base = KeyPath::default().k("interfaces").i(i);
        let sph_part = |k: &str, name: &str| -> Check {
            c.ensure(sph_parts.contains(&name), &base.k(k), || {
                format!(
                    "no SPH part named `{name}`; SPH parts: {}",
                    if sph_parts.is_empty() {
                        "none".to_owned()
                    } else {
                        sph_parts.join(", ")
                    }
                )
            })
        };
        match interface {
            Interface::Tied(t) => {
                sph_part("sph_part", &t.sph_part)?;
                c.box_bounds(&t.slaves.min, &t.slaves.max, &base.k("slaves"))?;
                if let Some(tol) = t.tolerance {
                    c.positive(tol, &base.k("tolerance"), " (m)")?;
                }
            }
            Interface::Penalty(p) => {
                for (j, name) in p.sph_parts.iter().enumerate() {
                    sph_part(&format!("sph_parts[{j}]"), name)?;
                }
                if let Some(tol) = p.tolerance {
                    c.positive(tol, &base.k("tolerance"), " (m)")?;
                }
                c.ensure(
                    p.stiffness_scale > 0.0 && p.stiffness_scale <= 0.5,
                    &base.k("stiffness_scale"),
                    || {
                        format!(
                            "must lie in (0, 0.5] (ω dt = √scale stays well inside the \
                             explicit limit 2), got {}",
                            p.stiffness_scale
                        )
                    },
                )?;
                c.ensure((0.0..=1.0).contains(&p.damping), &base.k("damping"), || {
                    format!(
                        "must lie in [0, 1] (fraction of critical), got {}",
                        p.damping
                    )
                })?;
                match (&p.slaves, p.bonded) {
                    (Some(b), true) => c.box_bounds(&b.min, &b.max, &base.k("slaves"))?,
                    (None, true) => {
                        return c.fail(
                            &base.k("bonded"),
                            "a bonded penalty interface needs `slaves`, the box of bonded particles",
                        );
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(())
}

fn check_symmetry(case: &Case, c: &Checker<'_, '_>) -> Check {
    let mut by_axis: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (i, plane) in case.symmetry.iter().enumerate() {
        let base = KeyPath::default().k("symmetry").i(i);
        c.finite(plane.position, &base.k("position"))?;
        let on_axis = by_axis.entry(plane.axis.index()).or_default();
        on_axis.push(i);
        let axis = axis_name(plane.axis);
        if on_axis.len() > 2 {
            return c.fail(
                &base.k("axis"),
                &format!("a third symmetry plane normal to {axis}: at most two per axis"),
            );
        }
        if let [first, _] = on_axis[..] {
            let other = &case.symmetry[first];
            if other.keep == plane.keep {
                return c.fail(
                    &base.k("keep"),
                    &format!(
                        "both symmetry planes normal to {axis} keep the same side \
                         (`symmetry[{first}]` too); one must keep `above`, the other `below`"
                    ),
                );
            }
            let (above, below) = if plane.keep == Side::Above {
                (plane, other)
            } else {
                (other, plane)
            };
            if above.position >= below.position {
                return c.fail(
                    &base.k("position"),
                    &format!(
                        "the symmetry planes normal to {axis} leave no material between \
                         them: the `above` plane is at {}, the `below` plane at {}",
                        above.position, below.position
                    ),
                );
            }
        }
    }
    Ok(())
}

fn axis_name(axis: Axis) -> &'static str {
    match axis {
        Axis::X => "x",
        Axis::Y => "y",
        Axis::Z => "z",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times() {
        assert_eq!(fmt_time(16e-6), "16 µs");
        assert_eq!(fmt_time(1e-5), "10 µs");
        assert_eq!(fmt_time(2.5e-3), "2.5 ms");
        assert_eq!(fmt_time(3.0), "3 s");
        assert_eq!(fmt_time(5e-9), "5 ns");
    }
}
