//! Dotted key paths (`sph.cfl`, `parts[1].spacing`, `parts.plate.spacing`): parsing,
//! display, and finding the line a key is written on with toml_edit's span-preserving
//! document.
use std::fmt;
use std::ops::Range;

use toml_edit::{ArrayOfTables, Document, Item, TableLike, Value};

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Seg {
    /// A table key; in an array, a key is matched against the elements' `name` field
    /// first, then read as an index if it is a number.
    Key(String),
    /// An array index.
    Index(usize),
}

/// A path from the root of a TOML document to a key or array element.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct KeyPath(pub(crate) Vec<Seg>);

impl KeyPath {
    /// `self` extended by key `key`.
    pub(crate) fn k(&self, key: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Key(key.to_owned()));
        p
    }

    /// `self` extended by index `index`.
    pub(crate) fn i(&self, index: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Index(index));
        p
    }

    /// A path of plain keys.
    pub(crate) fn keys(keys: &[&str]) -> Self {
        Self(keys.iter().map(|k| Seg::Key((*k).to_owned())).collect())
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// `prefix` is a (not necessarily proper) prefix of `self`.
    pub(crate) fn starts_with(&self, prefix: &KeyPath) -> bool {
        self.0.starts_with(&prefix.0)
    }

    /// The path serde_path_to_error tracked (sequence indices, map keys, enum variants).
    pub(crate) fn from_serde(path: &serde_path_to_error::Path) -> Self {
        use serde_path_to_error::Segment;
        let mut p = Self::default();
        for seg in path.iter() {
            match seg {
                Segment::Seq { index } => p.0.push(Seg::Index(*index)),
                Segment::Map { key } => p.0.push(Seg::Key(key.clone())),
                Segment::Enum { variant } => p.0.push(Seg::Key(variant.clone())),
                Segment::Unknown => break,
            }
        }
        p
    }

    /// Parses `a.b.c`, `a[1].b`, `a.1.b` and `a."quoted.key".b`.
    pub(crate) fn parse(text: &str) -> Result<Self, String> {
        let text = text.trim();
        if text.is_empty() {
            return Err("empty key path".to_owned());
        }
        let chars: Vec<char> = text.chars().collect();
        let mut segs = Vec::new();
        let mut pos = 0;
        loop {
            // One key: quoted or bare.
            if chars.get(pos) == Some(&'"') {
                pos += 1;
                let mut key = String::new();
                loop {
                    match chars.get(pos) {
                        None => return Err(format!("unterminated quote in key path `{text}`")),
                        Some('"') => break,
                        Some('\\') if chars.get(pos + 1).is_some() => {
                            key.extend(chars.get(pos + 1));
                            pos += 2;
                        }
                        Some(c) => {
                            key.push(*c);
                            pos += 1;
                        }
                    }
                }
                pos += 1;
                segs.push(Seg::Key(key));
            } else {
                let start = pos;
                while let Some(c) = chars.get(pos) {
                    if matches!(c, '.' | '[' | ']' | '"') {
                        break;
                    }
                    pos += 1;
                }
                let key: String = chars[start..pos].iter().collect();
                let key = key.trim();
                if key.is_empty() {
                    return Err(format!("empty key in key path `{text}`"));
                }
                segs.push(Seg::Key(key.to_owned()));
            }
            // Index suffixes.
            while chars.get(pos) == Some(&'[') {
                let start = pos + 1;
                let end = chars[start..]
                    .iter()
                    .position(|c| *c == ']')
                    .map(|n| start + n)
                    .ok_or_else(|| format!("unclosed `[` in key path `{text}`"))?;
                let digits: String = chars[start..end].iter().collect();
                let index = digits
                    .trim()
                    .parse::<usize>()
                    .map_err(|_| format!("`[{digits}]` in key path `{text}` is not an index"))?;
                segs.push(Seg::Index(index));
                pos = end + 1;
            }
            match chars.get(pos) {
                None => return Ok(Self(segs)),
                Some('.') => {
                    pos += 1;
                    if pos == chars.len() {
                        return Err(format!("key path `{text}` ends with `.`"));
                    }
                }
                Some(c) => return Err(format!("unexpected `{c}` in key path `{text}`")),
            }
        }
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (n, seg) in self.0.iter().enumerate() {
            match seg {
                Seg::Index(i) => write!(f, "[{i}]")?,
                Seg::Key(k) => {
                    if n > 0 {
                        f.write_str(".")?;
                    }
                    let bare = !k.is_empty()
                        && k.chars()
                            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
                    if bare {
                        f.write_str(k)?;
                    } else {
                        write!(f, "\"{}\"", k.replace('\\', "\\\\").replace('"', "\\\""))?;
                    }
                }
            }
        }
        Ok(())
    }
}

/// 1-based line of byte `offset` in `text`.
pub(crate) fn line_at(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

/// A TOML source with its span-preserving document, for looking up lines of key paths.
#[derive(Debug)]
pub(crate) struct SourceMap<'a> {
    text: &'a str,
    doc: Option<Document<&'a str>>,
}

/// A node of the toml_edit tree while walking a path.
#[derive(Clone, Copy)]
enum Node<'d> {
    Table(&'d dyn TableLike),
    Array(&'d toml_edit::Array),
    Tables(&'d ArrayOfTables),
    Leaf,
}

fn item_node(item: &Item) -> Node<'_> {
    match item {
        Item::Table(t) => Node::Table(t),
        Item::ArrayOfTables(a) => Node::Tables(a),
        Item::Value(v) => value_node(v),
        Item::None => Node::Leaf,
    }
}

fn value_node(value: &Value) -> Node<'_> {
    match value {
        Value::InlineTable(t) => Node::Table(t),
        Value::Array(a) => Node::Array(a),
        _ => Node::Leaf,
    }
}

/// Index of the element of an array addressed by `key`: by `name` field, else by number.
fn element_by_key<'t>(
    names: impl Iterator<Item = Option<&'t str>>,
    len: usize,
    key: &str,
) -> Option<usize> {
    let mut names = names;
    names
        .position(|n| n == Some(key))
        .or_else(|| key.parse::<usize>().ok().filter(|i| *i < len))
}

impl<'a> SourceMap<'a> {
    pub(crate) fn new(text: &'a str) -> Self {
        Self {
            text,
            doc: Document::parse(text).ok(),
        }
    }

    /// 1-based line where `path` (or, when the path goes deeper than the file, its
    /// deepest prefix that the file has) is written; `None` when not even the first key
    /// is in the file.
    pub(crate) fn line_of(&self, path: &KeyPath) -> Option<usize> {
        self.span_of(path).map(|s| line_at(self.text, s.start))
    }

    /// Like [`Self::line_of`], but `None` unless the whole path is in the file.
    pub(crate) fn exact_line_of(&self, path: &KeyPath) -> Option<usize> {
        let (span, complete) = self.walk(path)?;
        complete.then(|| line_at(self.text, span.start))
    }

    fn span_of(&self, path: &KeyPath) -> Option<Range<usize>> {
        self.walk(path).map(|(span, _)| span)
    }

    /// Span of the deepest prefix of `path` present in the document, and whether that
    /// prefix is the whole path.
    fn walk(&self, path: &KeyPath) -> Option<(Range<usize>, bool)> {
        let doc = self.doc.as_ref()?;
        let mut node = item_node(doc.as_item());
        let mut best: Option<Range<usize>> = None;
        for seg in &path.0 {
            let step: Option<(Option<Range<usize>>, Node<'_>)> = match (node, seg) {
                (Node::Table(t), Seg::Key(k)) => t
                    .get_key_value(k)
                    .map(|(key, item)| (key.span().or_else(|| item.span()), item_node(item))),
                (Node::Table(_), Seg::Index(_)) | (Node::Leaf, _) => None,
                (Node::Array(a), seg) => {
                    let index = match seg {
                        Seg::Index(i) => Some(*i),
                        Seg::Key(k) => element_by_key(
                            a.iter().map(|v| {
                                v.as_inline_table()
                                    .and_then(|t| t.get("name"))
                                    .and_then(|n| n.as_str())
                            }),
                            a.len(),
                            k,
                        ),
                    };
                    index
                        .and_then(|i| a.get(i))
                        .map(|v| (v.span(), value_node(v)))
                }
                (Node::Tables(a), seg) => {
                    let index = match seg {
                        Seg::Index(i) => Some(*i),
                        Seg::Key(k) => element_by_key(
                            a.iter().map(|t| t.get("name").and_then(|n| n.as_str())),
                            a.len(),
                            k,
                        ),
                    };
                    index
                        .and_then(|i| a.get(i))
                        .map(|t| (t.span(), Node::Table(t as &dyn TableLike)))
                }
            };
            match step {
                Some((span, next)) => {
                    if span.is_some() {
                        best = span;
                    }
                    node = next;
                }
                None => return best.map(|b| (b, false)),
            }
        }
        best.map(|b| (b, true))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_display() {
        let p = KeyPath::parse("parts[1].spacing").unwrap();
        assert_eq!(
            p,
            KeyPath(vec![
                Seg::Key("parts".into()),
                Seg::Index(1),
                Seg::Key("spacing".into())
            ])
        );
        assert_eq!(p.to_string(), "parts[1].spacing");
        let q = KeyPath::parse(r#"resolutions.fine."sph.spacing""#).unwrap();
        assert_eq!(q.0.len(), 3);
        assert_eq!(q.to_string(), r#"resolutions.fine."sph.spacing""#);
        assert!(KeyPath::parse("").is_err());
        assert!(KeyPath::parse("a..b").is_err());
        assert!(KeyPath::parse("a.").is_err());
        assert!(KeyPath::parse("a[x]").is_err());
    }

    #[test]
    fn lines() {
        let text = "name = 'x'\n[sph]\ncfl = 0.3\n[[parts]]\nname = 'a'\n[[parts]]\nname = 'b'\nspacing = 1\nshape = { box = { min = [0, 0, 0], max = [1, 1, 1] } }\n";
        let map = SourceMap::new(text);
        assert_eq!(map.line_of(&KeyPath::parse("sph.cfl").unwrap()), Some(3));
        assert_eq!(
            map.line_of(&KeyPath::parse("parts[1].spacing").unwrap()),
            Some(8)
        );
        assert_eq!(
            map.line_of(&KeyPath::parse("parts.b.spacing").unwrap()),
            Some(8)
        );
        assert_eq!(map.line_of(&KeyPath::parse("parts[1]").unwrap()), Some(6));
        assert_eq!(
            map.line_of(&KeyPath::parse("parts[1].shape.box.max").unwrap()),
            Some(9)
        );
        // Missing key: deepest prefix.
        assert_eq!(
            map.line_of(&KeyPath::parse("sph.h_factor").unwrap()),
            Some(2)
        );
        assert_eq!(
            map.exact_line_of(&KeyPath::parse("sph.h_factor").unwrap()),
            None
        );
        assert_eq!(map.line_of(&KeyPath::parse("time.end").unwrap()), None);

        let text = "sph.cfl = 0.3\n[[parts]]\nname = 'a'\n[parts.shape.box]\nmin = [0, 0, 0]\nmax = [\n  1,\n  1,\n]\n";
        let map = SourceMap::new(text);
        assert_eq!(map.line_of(&KeyPath::parse("sph.cfl").unwrap()), Some(1));
        assert_eq!(
            map.line_of(&KeyPath::parse("parts[0].shape.box.max").unwrap()),
            Some(6)
        );
        assert_eq!(
            map.line_of(&KeyPath::parse("parts.a.shape.box.max[1]").unwrap()),
            Some(8)
        );
    }
}
