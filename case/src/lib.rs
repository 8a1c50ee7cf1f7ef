//! The hvi-cosim case schema and its loader: TOML case files, the material library they
//! refer to, named resolution presets, `--set key.path=value` overrides and validation.
//! Every error names the file, the key and, where known, the line.
//!
//! Loading ([`load`], [`load_with`], [`load_text`] for text in memory) goes:
//! 1. read and parse the case file, deserialise it into [`Case`] (unknown keys and wrong
//!    types are errors with the key path and line);
//! 2. apply the resolution preset (`--resolution NAME`, else `default_resolution`), then
//!    the `--set` overrides in order, to the TOML value tree, and deserialise again;
//! 3. check the case (times, spacings, shapes, SPH parameters, `fem.cfl`, the
//!    `[guards]` limits, names, metrics, symmetry planes, deactivation box, reference
//!    values);
//! 4. resolve every material the parts use from `[materials]` in the case, else from the
//!    material library, and check each with [`Material::validate`].
//!
//! Key paths in overrides and presets are dotted; array elements are addressed by index
//! (`parts.1.spacing` or `parts[1].spacing`) or by their `name` field
//! (`parts.plate.spacing`); a key containing dots is quoted (`materials."a.b".density`).
//! A table value is merged key by key (`--set 'sph={cfl=0.2}'` changes only `sph.cfl`);
//! any other value replaces what was there. Keys absent from the file may be set as long
//! as the schema has them.

pub mod coupling;
pub mod fem;
pub mod guards;
mod keypath;
pub mod lattice;
mod overrides;
pub mod schema;
pub mod sizes;
mod validate;

pub use schema::*;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hvi_materials::Material;
use serde::de::DeserializeOwned;
use toml::Value;

use keypath::{KeyPath, Seg, SourceMap, line_at};
use overrides::{Origin, Origins};

/// A case file that parsed and validated, with presets and overrides applied.
#[derive(Clone, Debug)]
pub struct LoadedCase {
    /// The case as run: parsed, with the resolution preset and the `--set` overrides applied,
    /// and validated.
    pub case: Case,
    /// Path of the case file as given.
    pub path: PathBuf,
    /// The resolution preset that was applied, if any.
    pub resolution: Option<String>,
    /// Every material the parts use (SPH `parts` and `fem.parts`), resolved from the case
    /// and the library.
    pub materials: BTreeMap<String, Material>,
    /// The case file's text as read (before presets and overrides).
    pub source_text: String,
    /// The `--set` overrides that were applied, in order, as given.
    pub overrides: Vec<String>,
    /// Every value the preset and the overrides set, in the order applied.
    pub set_by: Vec<SetBy>,
}

/// A value of the case that a resolution preset or a `--set` override set.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SetBy {
    /// Key path with array elements by index (`parts[1].spacing`).
    pub key: String,
    /// What set it: `--set parts.plate.spacing=1e-4` or `resolution `fine` (`sph.spacing`)`.
    pub origin: String,
    /// Line of the case file the value was written on (a preset entry); `None` for `--set`.
    pub line: Option<usize>,
}

/// Options of [`load_with`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Accept settings outside the range where the explicit scheme is known to be
    /// stable: `sph.cfl > 1` and `fem.cfl > 1`. The other checks still apply, and the
    /// stability guards (`[guards]`) still stop a run that goes unstable.
    pub allow_unsafe: bool,
}

/// A case that cannot be run. Displays as one line: `FILE:LINE: key `KEY`: MESSAGE`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}", self.one_line())]
pub struct CaseError {
    /// File the error is in: the case file as given, or the material library it names.
    pub file: PathBuf,
    /// Dotted key path (`sph.cfl`, `parts[1].spacing`), where known.
    pub key: Option<String>,
    /// 1-based line in `file`, where known.
    pub line: Option<usize>,
    /// What is wrong, for the user.
    pub message: String,
}

impl CaseError {
    fn one_line(&self) -> String {
        let mut s = self.file.display().to_string();
        if let Some(line) = self.line {
            s.push_str(&format!(":{line}"));
        }
        if let Some(key) = &self.key {
            s.push_str(&format!(": key `{key}`"));
        }
        s.push_str(": ");
        s.push_str(&self.message);
        s
    }

    /// An error whose message is flattened to one line.
    fn new(file: &Path, key: Option<String>, line: Option<usize>, message: &str) -> Self {
        Self {
            file: file.to_owned(),
            key,
            line,
            message: one_line(message),
        }
    }
}

/// `message` on one line: toml's source snippets and blank lines dropped, lines joined
/// with `; `.
fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('|') && !l.starts_with("-->"))
        .collect::<Vec<_>>()
        .join("; ")
}

/// Reads, overrides and validates a case with the default [`LoadOptions`].
///
/// `resolution`: a preset name from `[resolutions]` (falls back to `default_resolution`);
/// `overrides`: `key.path=value` strings applied after the preset, values parsed as TOML
/// (a bare word that is not valid TOML is taken as a string).
pub fn load(
    path: &Path,
    resolution: Option<&str>,
    overrides: &[String],
) -> Result<LoadedCase, CaseError> {
    load_with(path, resolution, overrides, &LoadOptions::default())
}

/// [`load`] with options (e.g. [`LoadOptions::allow_unsafe`]).
pub fn load_with(
    path: &Path,
    resolution: Option<&str>,
    overrides: &[String],
    options: &LoadOptions,
) -> Result<LoadedCase, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        CaseError::new(path, None, None, &format!("cannot read the case file: {e}"))
    })?;
    load_text(path, &text, resolution, overrides, options)
}

/// [`load_with`] on a case file's text already in memory; `path` names it in errors and
/// locates the material library (relative to its folder).
pub fn load_text(
    path: &Path,
    text: &str,
    resolution: Option<&str>,
    overrides: &[String],
    options: &LoadOptions,
) -> Result<LoadedCase, CaseError> {
    let source = Source {
        file: path,
        text,
        map: SourceMap::new(text),
    };

    // 1. Syntax, then the schema, on the file as written.
    let mut tree = Value::Table(
        text.parse::<toml::Table>()
            .map_err(|e| source.toml_error(&e))?,
    );
    let de = toml::Deserializer::parse(text).map_err(|e| source.toml_error(&e))?;
    let file_case: Case =
        serde_path_to_error::deserialize(de).map_err(|e| source.schema_error(e, &tree, None))?;

    // 2. Preset, then overrides, on the value tree.
    let mut origins = Origins::default();
    let preset = select_preset(&file_case, resolution, &source)?;
    if let Some(name) = &preset {
        apply_preset(&mut tree, name, &source, &mut origins)?;
    }
    for text in overrides {
        apply_override(&mut tree, text, &source, &mut origins)?;
    }
    let case = if origins.is_empty() {
        file_case
    } else {
        serde_path_to_error::deserialize(tree.clone())
            .map_err(|e| source.schema_error(e, &tree, Some(&origins)))?
    };

    // 3. Semantic checks, 4. materials.
    let ctx = Ctx {
        source: &source,
        origins: &origins,
    };
    validate::check_case(&case, options, &ctx)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let materials = resolve_materials(&case, &tree, dir, &ctx)?;

    Ok(LoadedCase {
        case,
        path: path.to_owned(),
        resolution: preset,
        materials,
        source_text: text.to_owned(),
        overrides: overrides.to_vec(),
        set_by: origins
            .iter()
            .map(|(path, origin)| SetBy {
                key: path.to_string(),
                origin: origin.describe(),
                line: source.origin_line(origin),
            })
            .collect(),
    })
}

impl LoadedCase {
    /// Everything that defines the run up to its end, as text: the resolved case (after
    /// presets and overrides) without `time.end` and `time.measure`, the preset's name
    /// and the resolved materials, in their `Debug` form (every f64 in its shortest
    /// round-trip form). Equal texts mean the same run; a checkpoint keeps a hash of it
    /// to refuse a restart under other settings. The end and measurement times are left
    /// out so that a restart can run a case further, to a later end, or measure it later
    /// (a rear-wall hole still growing at the end): the state at a checkpoint is a state
    /// of the same model whatever the end. The continued run is not byte for byte a run
    /// to the later end from the start, since each run sizes its steps to land on its
    /// own end time; they differ in their last digits.
    pub fn resolved_text(&self) -> String {
        let mut case = self.case.clone();
        case.time.end = 0.0;
        case.time.measure = 0.0;
        format!("{case:?}\n{:?}\n{:?}", self.resolution, self.materials)
    }

    /// Particle spacing (m) of part `part_index`: its own `spacing`, else `sph.spacing`.
    /// `load` guarantees one of them is set and > 0.
    ///
    /// # Panics
    /// If `part_index` is out of range, or (only for a case not produced by `load`) if
    /// neither spacing is set.
    pub fn part_spacing(&self, part_index: usize) -> f64 {
        match self.case.parts[part_index]
            .spacing
            .or(self.case.sph.spacing)
        {
            Some(s) => s,
            None => panic!("part {part_index} has no spacing; load() rejects such cases"),
        }
    }

    /// Index of the part called `name`.
    pub fn part_index(&self, name: &str) -> Option<usize> {
        self.case.parts.iter().position(|p| p.name == name)
    }

    /// The resolved material of part `part_index`.
    ///
    /// # Panics
    /// If `part_index` is out of range, or (only for a case not produced by `load`) if the
    /// part's material is not in [`LoadedCase::materials`].
    pub fn material_of(&self, part_index: usize) -> &Material {
        let name = &self.case.parts[part_index].material;
        match self.materials.get(name) {
            Some(m) => m,
            None => panic!("material `{name}` not resolved; load() rejects such cases"),
        }
    }

    /// Names of the resolution presets of the case, sorted.
    pub fn known_resolutions(&self) -> Vec<&str> {
        self.case.resolutions.keys().map(String::as_str).collect()
    }

    /// 1-based line of the case file where `key` (a dotted path such as
    /// `parts[1].spacing` or `parts.plate.spacing`) is written, or of the deepest table
    /// above it that is; `None` if not in the file or `key` is not a valid path. Looks at
    /// the file as written: values set by `--set` or a preset are not traced here.
    pub fn line_of(&self, key: &str) -> Option<usize> {
        let path = KeyPath::parse(key).ok()?;
        SourceMap::new(&self.source_text).line_of(&path)
    }

    /// An error about `key` of this case (for checks made after loading, e.g. a mesh file
    /// that cannot be read): with the line where the key is written, or, when a preset or
    /// `--set` set it (give array elements by index, `fem.parts[0].mesh.path`, for this to
    /// be recognised), saying so.
    pub fn error(&self, key: &str, message: &str) -> CaseError {
        let set_by = KeyPath::parse(key).ok().and_then(|path| {
            self.set_by
                .iter()
                .filter_map(|s| KeyPath::parse(&s.key).ok().map(|k| (k, s)))
                .filter(|(k, _)| path.starts_with(k))
                .max_by_key(|(k, _)| k.0.len())
                .map(|(_, s)| s)
        });
        match set_by {
            Some(s) => CaseError::new(
                &self.path,
                Some(key.to_owned()),
                s.line,
                &format!("{message} (from {})", s.origin),
            ),
            None => CaseError::new(&self.path, Some(key.to_owned()), self.line_of(key), message),
        }
    }
}

/// The case file being loaded.
#[derive(Debug)]
struct Source<'a> {
    file: &'a Path,
    text: &'a str,
    map: SourceMap<'a>,
}

impl Source<'_> {
    /// A TOML syntax error, with the line of its span.
    fn toml_error(&self, e: &toml::de::Error) -> CaseError {
        syntax_error(self.file, self.text, e)
    }

    /// A schema error (unknown key, wrong type, missing key). `origins`: the overrides
    /// applied since the file alone deserialised, which must then have caused the error.
    fn schema_error(
        &self,
        e: serde_path_to_error::Error<toml::de::Error>,
        tree: &Value,
        origins: Option<&Origins>,
    ) -> CaseError {
        let (path, inner) = refine_schema_error(e, tree, &KeyPath::default(), refine_case);
        let message = schema_message(inner.message());
        match origins {
            None => {
                let line = self
                    .map
                    .exact_line_of(&path)
                    .or_else(|| inner.span().map(|s| line_at(self.text, s.start)))
                    .or_else(|| self.map.line_of(&path));
                CaseError::new(self.file, key_text(&path), line, &message)
            }
            Some(origins) => {
                let origin = origins
                    .setting(&path)
                    .or_else(|| origins.below(&path))
                    .or_else(|| origins.last());
                match origin {
                    Some(origin) => CaseError::new(
                        self.file,
                        key_text(&path),
                        self.origin_line(origin),
                        &format!("{}: {message}", origin.describe()),
                    ),
                    None => CaseError::new(self.file, key_text(&path), None, &message),
                }
            }
        }
    }

    /// The line an override was written on: a preset entry's line; none for `--set`.
    fn origin_line(&self, origin: &Origin) -> Option<usize> {
        match origin {
            Origin::Set { .. } => None,
            Origin::Preset { file_path, .. } => self.map.line_of(file_path),
        }
    }
}

/// A TOML syntax error in `file`: the line of its span, and the text there when short.
fn syntax_error(file: &Path, text: &str, e: &toml::de::Error) -> CaseError {
    let line = e
        .span()
        .map(|s| line_at(text, s.start))
        .or_else(|| line_failing_alone(text, e.message()));
    let at = e
        .span()
        .and_then(|s| text.get(s))
        .map(str::trim)
        .filter(|t| !t.is_empty() && t.len() <= 60 && !t.contains('\n'));
    let message = match at {
        Some(at) if e.message() == "duplicate key" => format!("duplicate key `{at}`"),
        Some(at) => format!("{} (at `{at}`)", e.message()),
        None => e.message().to_owned(),
    };
    CaseError::new(file, None, line, &message)
}

/// The first line of `text` that fails to parse on its own with `message`: where an
/// error that toml reports without a span (a dotted key deeper than its recursion limit)
/// was written.
fn line_failing_alone(text: &str, message: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            l.parse::<toml::Table>()
                .is_err_and(|e| e.span().is_none() && e.message() == message)
        })
        .map(|i| i + 1)
}

/// The key path as error text; `None` for the root.
fn key_text(path: &KeyPath) -> Option<String> {
    (!path.is_empty()).then(|| path.to_string())
}

/// serde's wording, in TOML's: `unknown field` → `unknown key`, `missing field` →
/// `missing key`.
fn schema_message(message: &str) -> String {
    let message = one_line(message);
    if let Some(rest) = message.strip_prefix("unknown field") {
        format!("unknown key{rest}")
    } else if let Some(rest) = message.strip_prefix("missing field") {
        format!("missing key{rest}")
    } else {
        message
    }
}

/// The key named by serde's `unknown field `NAME`` message.
fn unknown_field(message: &str) -> Option<&str> {
    let rest = message.strip_prefix("unknown field `")?;
    rest.split_once('`').map(|(name, _)| name)
}

/// Deserialises a value tree, tracking the key path.
fn from_tree<T: DeserializeOwned>(
    value: Value,
) -> Result<T, serde_path_to_error::Error<toml::de::Error>> {
    serde_path_to_error::deserialize(value)
}

/// Makes a schema error's path as precise as possible: internally tagged enums (serde
/// buffers them, losing the path inside) are deserialised again as their variant's type
/// by `refine`, and an unknown key is appended to the path of its table.
fn refine_schema_error(
    e: serde_path_to_error::Error<toml::de::Error>,
    tree: &Value,
    base: &KeyPath,
    refine: fn(&Value, &KeyPath) -> Option<serde_path_to_error::Error<toml::de::Error>>,
) -> (KeyPath, toml::de::Error) {
    let mut path = KeyPath::from_serde(e.path());
    let mut inner = e.into_inner();
    if let Some(sub) = refine(tree, &path) {
        path = KeyPath(
            path.0
                .iter()
                .chain(KeyPath::from_serde(sub.path()).0.iter())
                .cloned()
                .collect(),
        );
        inner = sub.into_inner();
    }
    if let Some(field) = unknown_field(inner.message())
        && path.0.last() != Some(&Seg::Key(field.to_owned()))
    {
        path = path.k(field);
    }
    let full = KeyPath(base.0.iter().chain(path.0.iter()).cloned().collect());
    (full, inner)
}

/// `metrics` is internally tagged by `kind`: re-read it as the settings of its kind so
/// the error names the key inside.
fn refine_case(
    tree: &Value,
    path: &KeyPath,
) -> Option<serde_path_to_error::Error<toml::de::Error>> {
    if *path != KeyPath::keys(&["metrics"]) {
        return None;
    }
    let mut table = tree.get("metrics")?.as_table()?.clone();
    let kind = table.remove("kind")?;
    let table = Value::Table(table);
    match kind.as_str()? {
        "debris_cloud" => from_tree::<DebrisCloudSettings>(table).err(),
        "whipple" => from_tree::<WhippleSettings>(table).err(),
        "shock" => from_tree::<ShockSettings>(table).err(),
        "wave_speed" => from_tree::<WaveSpeedSettings>(table).err(),
        "gauge_wave" => from_tree::<GaugeWaveSettings>(table).err(),
        "taylor_bar" => from_tree::<TaylorBarSettings>(table).err(),
        "interface_pulse" => from_tree::<InterfacePulseSettings>(table).err(),
        "interface_shock" => from_tree::<InterfaceShockSettings>(table).err(),
        "wall_impact" => from_tree::<WallImpactSettings>(table).err(),
        _ => None,
    }
}

fn no_refinement(
    _tree: &Value,
    _path: &KeyPath,
) -> Option<serde_path_to_error::Error<toml::de::Error>> {
    None
}

/// The preset to apply: `--resolution`, else `default_resolution`; checked to exist.
fn select_preset(
    case: &Case,
    resolution: Option<&str>,
    source: &Source<'_>,
) -> Result<Option<String>, CaseError> {
    let available = || {
        if case.resolutions.is_empty() {
            "the case defines no `[resolutions]`".to_owned()
        } else {
            let names: Vec<&str> = case.resolutions.keys().map(String::as_str).collect();
            format!("available: {}", names.join(", "))
        }
    };
    match resolution {
        Some(name) => {
            if case.resolutions.contains_key(name) {
                Ok(Some(name.to_owned()))
            } else {
                Err(CaseError::new(
                    source.file,
                    Some("resolutions".to_owned()),
                    source.map.line_of(&KeyPath::keys(&["resolutions"])),
                    &format!("--resolution {name}: no such preset; {}", available()),
                ))
            }
        }
        None => match &case.default_resolution {
            None => Ok(None),
            Some(name) if case.resolutions.contains_key(name) => Ok(Some(name.clone())),
            Some(name) => Err(CaseError::new(
                source.file,
                Some("default_resolution".to_owned()),
                source.map.line_of(&KeyPath::keys(&["default_resolution"])),
                &format!("`{name}` is not a preset in `resolutions`; {}", available()),
            )),
        },
    }
}

/// Applies every entry of `[resolutions.NAME]` (in key order).
fn apply_preset(
    tree: &mut Value,
    name: &str,
    source: &Source<'_>,
    origins: &mut Origins,
) -> Result<(), CaseError> {
    let entries = tree
        .get("resolutions")
        .and_then(|r| r.get(name))
        .and_then(Value::as_table)
        .cloned()
        .unwrap_or_default();
    for (entry, value) in entries {
        let file_path = KeyPath::keys(&["resolutions", name, &entry]);
        let fail = |message: String| {
            CaseError::new(
                source.file,
                Some(file_path.to_string()),
                source.map.line_of(&file_path),
                &format!("resolution `{name}`: {message}"),
            )
        };
        let path = KeyPath::parse(&entry).map_err(fail)?;
        let mut set = Vec::new();
        overrides::apply(tree, &path, value, &KeyPath::default(), &mut set).map_err(fail)?;
        for (norm, below) in set {
            let file_path = KeyPath(file_path.0.iter().chain(&below.0).cloned().collect());
            let entry = KeyPath(path.0.iter().chain(&below.0).cloned().collect()).to_string();
            origins.record(
                norm,
                Origin::Preset {
                    name: name.to_owned(),
                    entry,
                    file_path,
                },
            );
        }
    }
    Ok(())
}

/// Applies one `--set key.path=value`.
fn apply_override(
    tree: &mut Value,
    text: &str,
    source: &Source<'_>,
    origins: &mut Origins,
) -> Result<(), CaseError> {
    let key = text.split_once('=').map_or(text, |(k, _)| k).trim();
    let fail = |message: String| {
        CaseError::new(
            source.file,
            (!key.is_empty()).then(|| key.to_owned()),
            None,
            &format!("--set {text}: {message}"),
        )
    };
    let (path, value) = overrides::split_override(text).map_err(fail)?;
    let mut set = Vec::new();
    overrides::apply(tree, &path, value, &KeyPath::default(), &mut set).map_err(fail)?;
    for (norm, _) in set {
        origins.record(
            norm,
            Origin::Set {
                text: text.to_owned(),
            },
        );
    }
    Ok(())
}

/// Semantic-check context: where keys are written, and which overrides set what.
#[derive(Debug)]
pub(crate) struct Ctx<'a> {
    source: &'a Source<'a>,
    origins: &'a Origins,
}

impl Ctx<'_> {
    /// An error about the value at `path` of the case: with the file line of the key, or
    /// saying which override set it.
    pub(crate) fn err(&self, path: &KeyPath, message: &str) -> CaseError {
        let file = self.source.file;
        match self.origins.setting(path) {
            Some(origin) => CaseError::new(
                file,
                key_text(path),
                self.source.origin_line(origin),
                &format!("{message} (from {})", origin.describe()),
            ),
            None => CaseError::new(file, key_text(path), self.source.map.line_of(path), message),
        }
    }

    /// [`Ctx::err`] about a value that holds others (a part's `shape`): when no override
    /// set the value itself but one set something inside it, names that override.
    pub(crate) fn err_within(&self, path: &KeyPath, message: &str) -> CaseError {
        match (self.origins.setting(path), self.origins.below(path)) {
            (None, Some(origin)) => CaseError::new(
                self.source.file,
                key_text(path),
                self.source.origin_line(origin),
                &format!("{message} (from {})", origin.describe()),
            ),
            _ => self.err(path, message),
        }
    }

    /// 1-based line of `path` in the case file, unless an override set it.
    pub(crate) fn line(&self, path: &KeyPath) -> Option<usize> {
        match self.origins.setting(path) {
            Some(origin) => self.source.origin_line(origin),
            None => self.source.map.line_of(path),
        }
    }
}

/// The materials the parts use, from `[materials]` in the case or from the library, each
/// validated. Case-defined materials are validated even when unused; library entries
/// only when used (an unrelated broken entry does not stop a case).
fn resolve_materials(
    case: &Case,
    tree: &Value,
    dir: &Path,
    ctx: &Ctx<'_>,
) -> Result<BTreeMap<String, Material>, CaseError> {
    for (name, material) in &case.materials {
        material.validate().map_err(|e| {
            let key = KeyPath::parse(&e.key).unwrap_or_default();
            let path = KeyPath(
                KeyPath::keys(&["materials", name])
                    .0
                    .into_iter()
                    .chain(key.0)
                    .collect(),
            );
            ctx.err(&path, &e.message)
        })?;
    }

    let parts = validate::all_parts(case);
    let needs_library = parts
        .iter()
        .any(|(_, _, material)| !case.materials.contains_key(*material));
    let library_named = tree.get("material_library").is_some();
    let library = if needs_library || library_named {
        Some(Library::read(case, dir, ctx)?)
    } else {
        None
    };

    let mut resolved = BTreeMap::new();
    for (base, _, name) in parts {
        if resolved.contains_key(name) {
            continue;
        }
        if let Some(m) = case.materials.get(name) {
            resolved.insert(name.to_owned(), m.clone());
            continue;
        }
        let found = match &library {
            Some(lib) => lib.material(name)?,
            None => None,
        };
        match found {
            Some(m) => {
                resolved.insert(name.to_owned(), m);
            }
            None => {
                let mut known: Vec<&str> = case.materials.keys().map(String::as_str).collect();
                if let Some(lib) = &library {
                    known.extend(lib.names());
                }
                known.sort_unstable();
                known.dedup();
                let known = if known.is_empty() {
                    "no materials are defined".to_owned()
                } else {
                    format!("known: {}", known.join(", "))
                };
                let where_ = match &library {
                    Some(lib) => format!("in `[materials]` or {}", lib.file.display()),
                    None => "in `[materials]`".to_owned(),
                };
                return Err(ctx.err(
                    &base.k("material"),
                    &format!("unknown material `{name}` (not {where_}); {known}"),
                ));
            }
        }
    }
    Ok(resolved)
}

/// The material library file: a table per material name.
struct Library {
    file: PathBuf,
    text: String,
    table: toml::Table,
}

impl Library {
    fn read(case: &Case, dir: &Path, ctx: &Ctx<'_>) -> Result<Self, CaseError> {
        let file = dir.join(&case.material_library);
        let text = std::fs::read_to_string(&file).map_err(|e| {
            let path = KeyPath::keys(&["material_library"]);
            let default = if ctx.line(&path).is_none() && case.material_library == "materials.toml"
            {
                " (the default; set `material_library` to use another file)"
            } else {
                ""
            };
            ctx.err(
                &path,
                &format!(
                    "cannot read the material library {}{default}: {e}",
                    file.display()
                ),
            )
        })?;
        let table = text
            .parse::<toml::Table>()
            .map_err(|e| syntax_error(&file, &text, &e))?;
        Ok(Self { file, text, table })
    }

    /// Names of the library's materials (its top-level tables).
    fn names(&self) -> impl Iterator<Item = &str> {
        self.table
            .iter()
            .filter(|(_, v)| v.is_table())
            .map(|(k, _)| k.as_str())
    }

    /// Material `name`, deserialised and validated; `None` if the library has no entry.
    fn material(&self, name: &str) -> Result<Option<Material>, CaseError> {
        let Some(value) = self.table.get(name) else {
            return Ok(None);
        };
        let map = SourceMap::new(&self.text);
        let base = KeyPath::keys(&[name]);
        let material: Material = from_tree(value.clone()).map_err(|e| {
            let (path, inner) = refine_schema_error(e, value, &base, no_refinement);
            CaseError::new(
                &self.file,
                key_text(&path),
                map.exact_line_of(&path).or_else(|| map.line_of(&path)),
                &schema_message(inner.message()),
            )
        })?;
        material.validate().map_err(|e| {
            let key = KeyPath::parse(&e.key).unwrap_or_default();
            let path = KeyPath(base.0.iter().cloned().chain(key.0).collect());
            CaseError::new(&self.file, key_text(&path), map.line_of(&path), &e.message)
        })?;
        Ok(Some(material))
    }
}
