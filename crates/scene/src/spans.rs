//! Key path → place in the text, so any stage can point at the key it objects to.
//!
//! Promise: [`SpanIndex::build`] walks a parsed TOML document once and records, for every
//! key and array item, the byte range of its value (a table's header `[domain]`, an array
//! of tables' item header `[[object]]`, an inline value as written) and of its key.
//! [`SpanIndex::lookup`] answers a dotted path such as `"object.2.cylinder.radius"` with
//! the nearest existing entry: the path itself, or else its closest existing parent (a
//! missing key is reported at the table that lacks it), or else the start of the file.

use std::collections::HashMap;
use std::ops::Range;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// Where one key or array item lies in the text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpanEntry {
    /// Byte range of the key itself (absent for array items).
    pub key: Option<Range<usize>>,
    /// Byte range of the value (for a table: its header, or the inline table).
    pub value: Range<usize>,
}

/// Dotted key path → spans, for a whole document.
#[derive(Clone, Debug, Default)]
pub struct SpanIndex {
    entries: HashMap<String, SpanEntry>,
}

/// Result of a lookup: the span found and how much of the asked path exists.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Found {
    /// The existing path that was found (the asked path or one of its parents; `""` for
    /// the document root).
    pub path: String,
    /// Its spans.
    pub entry: SpanEntry,
}

impl SpanIndex {
    /// Records every key and array item of `root`.
    pub fn build(root: &Spanned<DeTable<'_>>) -> Self {
        let mut index = SpanIndex::default();
        index.walk_table(root.get_ref(), "");
        index
    }

    fn walk_table(&mut self, table: &DeTable<'_>, prefix: &str) {
        for (key, value) in table.iter() {
            let path = join(prefix, key.get_ref());
            self.entries.insert(
                path.clone(),
                SpanEntry {
                    key: Some(key.span()),
                    value: value.span(),
                },
            );
            self.walk_value(value, &path);
        }
    }

    fn walk_value(&mut self, value: &Spanned<DeValue<'_>>, path: &str) {
        match value.get_ref() {
            DeValue::Table(t) => self.walk_table(t, path),
            DeValue::Array(items) => {
                for (n, item) in items.iter().enumerate() {
                    let item_path = join(path, &n.to_string());
                    self.entries.insert(
                        item_path.clone(),
                        SpanEntry {
                            key: None,
                            value: item.span(),
                        },
                    );
                    self.walk_value(item, &item_path);
                }
            }
            _ => {}
        }
    }

    /// The spans of exactly `path`, if it is in the document.
    pub fn get(&self, path: &str) -> Option<&SpanEntry> {
        self.entries.get(path)
    }

    /// True when `path` is written in the document.
    pub fn contains(&self, path: &str) -> bool {
        self.entries.contains_key(path)
    }

    /// The spans of `path` or of its closest existing parent; the file start when none.
    pub fn lookup(&self, path: &str) -> Found {
        let mut p = path;
        loop {
            if let Some(e) = self.entries.get(p) {
                return Found {
                    path: p.to_string(),
                    entry: e.clone(),
                };
            }
            match p.rfind('.') {
                Some(i) => p = &p[..i],
                None => {
                    return Found {
                        path: String::new(),
                        entry: SpanEntry {
                            key: None,
                            value: 0..0,
                        },
                    };
                }
            }
        }
    }

    /// The deepest path whose key or value lies exactly at `span` (for naming the key of an
    /// error that toml reports by span only).
    pub fn path_at(&self, span: &Range<usize>) -> Option<&str> {
        self.entries
            .iter()
            .filter(|(_, e)| e.value == *span || e.key.as_ref() == Some(span))
            .map(|(p, _)| p.as_str())
            .max_by(|a, b| a.len().cmp(&b.len()).then_with(|| b.cmp(a)))
    }

    /// Number of recorded paths.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when the document is empty.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "name = \"x\"\n[domain]\nsize = [1, 2, 3]\n[[object]]\ncylinder = { radius = 0.1 }\n[[object]]\n[[object.part]]\nbox.size = [1, 1, 1]\n";

    fn index() -> SpanIndex {
        SpanIndex::build(&DeTable::parse(DOC).unwrap())
    }

    #[test]
    fn finds_values_tables_and_array_items() {
        let ix = index();
        let s = |p: &str| &DOC[ix.get(p).unwrap().value.clone()];
        assert_eq!(s("name"), "\"x\"");
        assert_eq!(s("domain"), "[domain]");
        assert_eq!(s("domain.size.2"), "3");
        assert_eq!(s("object.0.cylinder.radius"), "0.1");
        assert_eq!(s("object.1"), "[[object]]");
        assert_eq!(s("object.1.part.0.box.size"), "[1, 1, 1]");
        assert_eq!(
            &DOC[ix.get("domain.size").unwrap().key.clone().unwrap()],
            "size"
        );
    }

    #[test]
    fn missing_keys_fall_back_to_the_parent() {
        let ix = index();
        let f = ix.lookup("domain.voxel");
        assert_eq!(f.path, "domain");
        assert_eq!(&DOC[f.entry.value], "[domain]");
        assert_eq!(ix.lookup("melt.hours").path, "");
    }
}
