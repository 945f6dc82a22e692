//! Source positions of keys in a TOML document, for error messages that point at the line.
//!
//! The typed structs of [`super::raw`] do not keep spans, so positions are recovered from a
//! second, span-preserving parse (`toml::de::DeTable`). Key paths are dotted with array
//! indices in brackets: `controller.k1`, `plant.a[1][0]`.

use toml::de::{DeTable, DeValue};
use toml::Spanned;

use crate::spec::{Diagnostic, ScenarioError, Source};

/// A 1-based line and column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LineCol {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub col: usize,
}

impl std::fmt::Display for LineCol {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// The line and column of byte offset `offset` in `src`.
pub fn line_col(src: &str, offset: usize) -> LineCol {
    let offset = offset.min(src.len());
    let before = &src[..floor_char_boundary(src, offset)];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = before[line_start..].chars().count() + 1;
    LineCol { line, col }
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

fn parse_path(path: &str) -> Vec<Step<'_>> {
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            steps.push(Step::Key(key));
        }
        while let Some(stripped) = rest.strip_prefix('[') {
            let Some(end) = stripped.find(']') else { break };
            if let Ok(i) = stripped[..end].parse() {
                steps.push(Step::Index(i));
            }
            rest = &stripped[end + 1..];
        }
    }
    steps
}

/// The position of the value at `path` in `src`, or of the deepest existing prefix of the path
/// (so a missing key points at its table). `None` when the document does not parse.
pub fn locate(src: &str, path: &str) -> Option<LineCol> {
    let doc = DeTable::parse(src).ok()?;
    let steps = parse_path(path);
    let mut span = None;
    let mut table: Option<&DeTable<'_>> = Some(doc.get_ref());
    let mut array: Option<&[Spanned<DeValue<'_>>]> = None;
    for step in steps {
        let next: Option<&Spanned<DeValue<'_>>> = match (step, table, array) {
            (Step::Key(k), Some(t), _) => {
                t.iter().find(|(key, _)| key.get_ref() == k).map(|(_, v)| v)
            }
            (Step::Index(i), _, Some(a)) => a.get(i),
            _ => None,
        };
        let Some(v) = next else { break };
        span = Some(v.span());
        table = None;
        array = None;
        match v.get_ref() {
            DeValue::Table(t) => table = Some(t),
            DeValue::Array(a) => array = Some(a),
            _ => {}
        }
    }
    span.map(|s| line_col(src, s.start))
}

/// For a type error that serde reports at a whole table (internally tagged tables such as
/// `[controller]` buffer their fields and lose the field's name): the dotted path of the one
/// direct child of `table` whose value is of the kind serde names in `unexpected` (the text
/// between `invalid type: ` and `, expected`, e.g. `string "15"`, `boolean `true``, `map`).
/// `None` when no child or more than one child fits.
pub fn child_of_kind(src: &str, table: &str, unexpected: &str) -> Option<String> {
    let doc = DeTable::parse(src).ok()?;
    let mut t: &DeTable<'_> = doc.get_ref();
    for step in parse_path(table) {
        let Step::Key(k) = step else { return None };
        let (_, v) = t.iter().find(|(key, _)| key.get_ref() == k)?;
        let DeValue::Table(inner) = v.get_ref() else {
            return None;
        };
        t = inner;
    }
    let fits = |v: &DeValue<'_>| match v {
        DeValue::String(s) => unexpected == format!("string {:?}", s.as_ref()),
        DeValue::Boolean(b) => unexpected == format!("boolean `{b}`"),
        DeValue::Integer(_) => unexpected.starts_with("integer"),
        DeValue::Float(_) => unexpected.starts_with("floating point"),
        DeValue::Array(_) => unexpected == "sequence",
        DeValue::Table(_) => unexpected == "map",
        DeValue::Datetime(_) => unexpected.contains("datetime"),
    };
    let mut hits = t.iter().filter(|(_, v)| fits(v.get_ref()));
    let (k, _) = hits.next()?;
    if hits.next().is_some() {
        return None;
    }
    Some(if table.is_empty() {
        k.get_ref().to_string()
    } else {
        format!("{table}.{}", k.get_ref())
    })
}

/// The dotted key path of the innermost key or value whose span contains `offset`
/// (used to name the key of a toml/serde error that only carries a span).
pub fn path_at(src: &str, offset: usize) -> Option<String> {
    let doc = DeTable::parse(src).ok()?;
    find_in_table(doc.get_ref(), offset)
}

/// Standard tables (`[controller]`) have a span covering only their header, so children are
/// searched whether or not the parent's span contains the offset.
fn find_in_table(t: &DeTable<'_>, offset: usize) -> Option<String> {
    for (k, v) in t.iter() {
        if k.span().contains(&offset) {
            return Some(k.get_ref().to_string());
        }
        if let Some(child) = find_in_value(v, offset) {
            let sep = if child.starts_with('[') { "" } else { "." };
            return Some(format!("{}{sep}{child}", k.get_ref()));
        }
        if v.span().contains(&offset) {
            return Some(k.get_ref().to_string());
        }
    }
    None
}

fn find_in_value(v: &Spanned<DeValue<'_>>, offset: usize) -> Option<String> {
    match v.get_ref() {
        DeValue::Table(t) => find_in_table(t, offset),
        DeValue::Array(a) => a.iter().enumerate().find_map(|(i, item)| {
            if let Some(child) = find_in_value(item, offset) {
                let sep = if child.starts_with('[') { "" } else { "." };
                Some(format!("[{i}]{sep}{child}"))
            } else if item.span().contains(&offset) {
                Some(format!("[{i}]"))
            } else {
                None
            }
        }),
        _ => None,
    }
}

/// A TOML or schema error as a [`ScenarioError::Syntax`] at the most precise key: serde
/// reports an unknown field or a type error inside a tagged table at the table, so the field
/// is looked up in the text.
pub(crate) fn syntax_error(src: &Source, e: &toml::de::Error) -> ScenarioError {
    let span = e.span();
    let pos = span.as_ref().map(|s| line_col(&src.text, s.start));
    let mut key = span
        .as_ref()
        .and_then(|s| path_at(&src.text, s.start))
        .unwrap_or_default();
    let message = e.message().trim().to_owned();
    let mut pos = pos;
    // serde reports an unknown field of a tagged table at the table; point at the field itself.
    if let Some(field) = message
        .strip_prefix("unknown field `")
        .and_then(|r| r.split('`').next())
    {
        // Plain tables already point at the field itself; tagged ones at the table.
        let full = if key.is_empty() || key == field {
            field.to_owned()
        } else if key.ends_with(&format!(".{field}")) {
            key.clone()
        } else {
            format!("{key}.{field}")
        };
        if let Some(p) = locate(&src.text, &full) {
            pos = Some(p);
            key = full;
        }
    }
    // Likewise a type error inside a tagged table: find the one field of the reported kind.
    if let Some(unexpected) = message
        .strip_prefix("invalid type: ")
        .and_then(|r| r.split(", expected").next())
    {
        if let Some(full) = child_of_kind(&src.text, &key, unexpected) {
            if let Some(p) = locate(&src.text, &full) {
                pos = Some(p);
                key = full;
            }
        }
    }
    ScenarioError::Syntax(Diagnostic {
        file: src.file.clone(),
        key,
        pos,
        message,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "name = \"x\"\n[plant]\nsystem = \"linear\"\na = [[1.0, 2.0],\n     [3.0, 4.0]]\n\n[controller]\nlaw = \"sta\"\nk1 = -1\n";

    #[test]
    fn line_col_counts_from_one() {
        assert_eq!(line_col("ab\ncd", 0), LineCol { line: 1, col: 1 });
        assert_eq!(line_col("ab\ncd", 4), LineCol { line: 2, col: 2 });
    }

    #[test]
    fn locates_scalar_and_matrix_entries() {
        assert_eq!(
            locate(DOC, "controller.k1"),
            Some(LineCol { line: 9, col: 6 })
        );
        assert_eq!(
            locate(DOC, "plant.a[1][0]"),
            Some(LineCol { line: 5, col: 7 })
        );
        // A missing key falls back to its table's position.
        assert_eq!(locate(DOC, "controller.k2").map(|p| p.line), Some(7));
    }

    #[test]
    fn child_of_kind_finds_the_mistyped_field() {
        let doc = "[controller]\nlaw = \"sta\"\nk1 = \"15\"\nk2 = true\nk3 = [1]\n";
        assert_eq!(
            child_of_kind(doc, "controller", "string \"15\"").as_deref(),
            Some("controller.k1")
        );
        assert_eq!(
            child_of_kind(doc, "controller", "boolean `true`").as_deref(),
            Some("controller.k2")
        );
        assert_eq!(
            child_of_kind(doc, "controller", "sequence").as_deref(),
            Some("controller.k3")
        );
        // The tag `law` is a string too, but not this one; nothing is a map.
        assert_eq!(child_of_kind(doc, "controller", "string \"16\""), None);
        assert_eq!(child_of_kind(doc, "controller", "map"), None);
        assert_eq!(child_of_kind(doc, "nothing", "map"), None);
    }

    #[test]
    fn path_at_names_the_key() {
        let off = DOC.find("-1").unwrap();
        assert_eq!(path_at(DOC, off).as_deref(), Some("controller.k1"));
        let off = DOC.find("4.0").unwrap();
        assert_eq!(path_at(DOC, off).as_deref(), Some("plant.a[1][1]"));
    }
}
