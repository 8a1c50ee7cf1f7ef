//! `--set key.path=value` overrides and resolution presets, applied to the TOML value
//! tree of a case before it is deserialised.
use toml::{Table, Value};

use crate::keypath::{KeyPath, Seg};

/// Where an overridden value came from.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Origin {
    /// `--set TEXT` on the command line.
    Set { text: String },
    /// An entry of `[resolutions.NAME]`; `file_path` is where the entry is written.
    Preset {
        name: String,
        entry: String,
        file_path: KeyPath,
    },
}

impl Origin {
    /// `--set sph.cfl=0.5` or `resolution `fine` (`sph.spacing`)`.
    pub(crate) fn describe(&self) -> String {
        match self {
            Origin::Set { text } => format!("--set {text}"),
            Origin::Preset { name, entry, .. } => {
                format!("resolution `{name}` (`{entry}`)")
            }
        }
    }
}

/// The values each override set, by normalised path (array elements by index), in the
/// order they were applied. A later override of a path or of a table above it replaces
/// earlier records below it.
#[derive(Clone, Debug, Default)]
pub(crate) struct Origins(Vec<(KeyPath, Origin)>);

impl Origins {
    pub(crate) fn record(&mut self, path: KeyPath, origin: Origin) {
        self.0.retain(|(p, _)| !p.starts_with(&path));
        self.0.push((path, origin));
    }

    /// The override that set `path` or a table above it (the deepest such).
    pub(crate) fn setting(&self, path: &KeyPath) -> Option<&Origin> {
        self.0
            .iter()
            .filter(|(p, _)| path.starts_with(p))
            .max_by_key(|(p, _)| p.0.len())
            .map(|(_, o)| o)
    }

    /// The most recent override that set something at or below `path`.
    pub(crate) fn below(&self, path: &KeyPath) -> Option<&Origin> {
        self.0
            .iter()
            .rev()
            .find(|(p, _)| p.starts_with(path))
            .map(|(_, o)| o)
    }

    /// The most recent override of all.
    pub(crate) fn last(&self) -> Option<&Origin> {
        self.0.last().map(|(_, o)| o)
    }

    /// Every recorded path and its origin, in the order applied.
    pub(crate) fn iter(&self) -> impl Iterator<Item = &(KeyPath, Origin)> {
        self.0.iter()
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// Splits `key.path=value` at the first `=` outside quotes.
pub(crate) fn split_override(text: &str) -> Result<(KeyPath, Value), String> {
    let mut in_quote = false;
    let mut split = None;
    for (i, c) in text.char_indices() {
        match c {
            '"' => in_quote = !in_quote,
            '=' if !in_quote => {
                split = Some(i);
                break;
            }
            _ => {}
        }
    }
    let Some(i) = split else {
        return Err("expected `key.path=value`".to_owned());
    };
    let path = KeyPath::parse(&text[..i])?;
    Ok((path, parse_value(&text[i + 1..])))
}

/// A TOML value (`0.3`, `[0, 0, 1]`, `"x"`, `true`, `{ a = 1 }`); anything that is not
/// one valid TOML value is taken as a string.
pub(crate) fn parse_value(raw: &str) -> Value {
    let raw = raw.trim();
    match format!("v = {raw}\n").parse::<Table>() {
        Ok(mut t) if t.len() == 1 => t
            .remove("v")
            .unwrap_or_else(|| Value::String(raw.to_owned())),
        _ => Value::String(raw.to_owned()),
    }
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// Index of the element of `array` that `seg` addresses: `[i]`, a `name` field, or a
/// number.
fn element(array: &[Value], seg: &Seg, at: &KeyPath) -> Result<usize, String> {
    let len = array.len();
    match seg {
        Seg::Index(i) if *i < len => Ok(*i),
        Seg::Index(i) => Err(format!("`{at}` has {len} elements, there is no `[{i}]`")),
        Seg::Key(k) => {
            let by_name = array
                .iter()
                .position(|v| v.get("name").and_then(Value::as_str) == Some(k.as_str()));
            if let Some(i) = by_name {
                return Ok(i);
            }
            match k.parse::<usize>() {
                Ok(i) if i < len => Ok(i),
                Ok(i) => Err(format!("`{at}` has {len} elements, there is no `[{i}]`")),
                Err(_) => {
                    let names: Vec<&str> = array
                        .iter()
                        .filter_map(|v| v.get("name").and_then(Value::as_str))
                        .collect();
                    if names.is_empty() {
                        Err(format!(
                            "`{at}` is an array with unnamed elements: address them by index"
                        ))
                    } else {
                        Err(format!(
                            "`{at}` has no element named `{k}` (names: {})",
                            names.join(", ")
                        ))
                    }
                }
            }
        }
    }
}

/// Sets `path` to `value` in `root`, creating missing tables on the way. Returns the
/// normalised path (array elements by index).
fn set(root: &mut Value, path: &KeyPath, value: Value) -> Result<KeyPath, String> {
    let Some((last, parents)) = path.0.split_last() else {
        return Err("empty key path".to_owned());
    };
    let mut norm = KeyPath::default();
    let mut cur = root;
    for (n, seg) in parents.iter().enumerate() {
        let next_indexes = match path.0.get(n + 1) {
            Some(Seg::Index(_)) => true,
            Some(Seg::Key(k)) => k.parse::<usize>().is_ok(),
            None => false,
        };
        cur = match cur {
            Value::Table(t) => {
                let Seg::Key(k) = seg else {
                    return Err(format!("`{norm}` is a table, not an array"));
                };
                norm = norm.k(k);
                if !t.contains_key(k.as_str()) {
                    if next_indexes {
                        return Err(format!(
                            "`{norm}` is not in the case, so it has no elements to address"
                        ));
                    }
                    t.insert(k.clone(), Value::Table(Table::new()));
                }
                match t.get_mut(k.as_str()) {
                    Some(v) => v,
                    None => return Err(format!("`{norm}` cannot be set")),
                }
            }
            Value::Array(a) => {
                let i = element(a, seg, &norm)?;
                norm = norm.i(i);
                match a.get_mut(i) {
                    Some(v) => v,
                    None => return Err(format!("`{norm}` cannot be set")),
                }
            }
            other => {
                return Err(format!(
                    "`{norm}` is {}, it has no key `{}`",
                    type_name(other),
                    KeyPath(vec![seg.clone()])
                ));
            }
        };
    }
    match cur {
        Value::Table(t) => {
            let Seg::Key(k) = last else {
                return Err(format!("`{norm}` is a table, not an array"));
            };
            t.insert(k.clone(), value);
            Ok(norm.k(k))
        }
        Value::Array(a) => {
            let i = element(a, last, &norm)?;
            match a.get_mut(i) {
                Some(slot) => *slot = value,
                None => return Err(format!("`{norm}` cannot be set")),
            }
            Ok(norm.i(i))
        }
        other => Err(format!(
            "`{norm}` is {}, it has no key `{}`",
            type_name(other),
            KeyPath(vec![last.clone()])
        )),
    }
}

/// Applies `value` at `path`: a non-empty table is merged key by key (so
/// `sph = { cfl = 0.2 }` changes only `sph.cfl`), anything else replaces what was there.
/// Pushes, for every value set, its normalised path and its path below `path` (empty
/// unless a table was merged).
pub(crate) fn apply(
    root: &mut Value,
    path: &KeyPath,
    value: Value,
    below: &KeyPath,
    set_paths: &mut Vec<(KeyPath, KeyPath)>,
) -> Result<(), String> {
    match value {
        Value::Table(t) if !t.is_empty() => {
            for (k, v) in t {
                apply(root, &path.k(&k), v, &below.k(&k), set_paths)?;
            }
            Ok(())
        }
        value => {
            let norm = set(root, path, value)?;
            set_paths.push((norm, below.clone()));
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree(text: &str) -> Value {
        Value::Table(text.parse::<Table>().unwrap())
    }

    fn set_text(root: &mut Value, text: &str) -> Result<(), String> {
        let (path, value) = split_override(text)?;
        apply(root, &path, value, &KeyPath::default(), &mut Vec::new())
    }

    #[test]
    fn values() {
        assert_eq!(parse_value("0.3"), Value::Float(0.3));
        assert_eq!(parse_value("2e-4"), Value::Float(2e-4));
        assert_eq!(parse_value("3"), Value::Integer(3));
        assert_eq!(parse_value("true"), Value::Boolean(true));
        assert_eq!(parse_value("\"x\""), Value::String("x".into()));
        assert_eq!(parse_value("fine"), Value::String("fine".into()));
        assert_eq!(parse_value("0.3.4"), Value::String("0.3.4".into()));
        assert_eq!(
            parse_value("[0,0,1]"),
            Value::Array(vec![
                Value::Integer(0),
                Value::Integer(0),
                Value::Integer(1)
            ])
        );
    }

    #[test]
    fn addressing() {
        let mut root = tree("[[parts]]\nname = 'a'\n[[parts]]\nname = 'plate'\n");
        set_text(&mut root, "parts.plate.spacing=1e-4").unwrap();
        set_text(&mut root, "parts.0.spacing=2e-4").unwrap();
        set_text(&mut root, "parts[0].velocity=[0,0,1]").unwrap();
        set_text(&mut root, "sph.cfl=0.2").unwrap();
        set_text(&mut root, "time={end=1, measure=0.5}").unwrap();
        assert_eq!(root["parts"][1]["spacing"], Value::Float(1e-4));
        assert_eq!(root["parts"][0]["spacing"], Value::Float(2e-4));
        assert_eq!(root["sph"]["cfl"], Value::Float(0.2));
        assert_eq!(root["time"]["measure"], Value::Float(0.5));
        assert!(set_text(&mut root, "parts.nope.spacing=1").is_err());
        assert!(set_text(&mut root, "parts.5.spacing=1").is_err());
        assert!(set_text(&mut root, "parts.0.name.x=1").is_err());
        assert!(set_text(&mut root, "symmetry.0.axis=x").is_err());
        assert!(set_text(&mut root, "noequals").is_err());
    }
}
