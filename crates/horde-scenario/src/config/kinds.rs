//! Which keys belong to which `kind` of a table, declared once per table: the one source of both
//! the check (a key that only other kinds take is refused) and the "allowed: …" of its errors.
//! The keys a table holds are read from the document itself, with the spans of their values, so
//! no table lists its keys a second time by hand.

use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::super::error::{Problem, nearest};

/// One kind of a table and the keys that it alone (or with the other kinds listing them) takes.
pub(crate) struct Kind {
    pub name: &'static str,
    /// What it is, shown in brackets after its name in the list of kinds (empty: nothing).
    pub about: &'static str,
    pub keys: &'static [&'static str],
}

/// The kinds of a table. A key that no kind lists is one every kind takes (or one that serde
/// refuses as unknown).
pub(crate) struct Kinds {
    /// The table as messages name it: `robot`, `generator`, `event`.
    pub table: &'static str,
    /// An unknown kind, as messages name it: `robot kind`, `generator`, `event`.
    pub what: &'static str,
    /// The key that names the kind: `kind`, `event`.
    pub tag: &'static str,
    pub kinds: &'static [Kind],
}

impl Kinds {
    /// The kind called `name`, or the problem of naming none of them.
    pub fn get(&self, name: &str) -> Result<&Kind, Problem> {
        self.kinds
            .iter()
            .find(|k| k.name == name)
            .ok_or_else(|| Problem::UnknownKind {
                what: self.what,
                kind: name.to_owned(),
                allowed: self.allowed(),
                nearest: nearest(name, self.kinds.iter().map(|k| k.name)).map(str::to_owned),
            })
    }

    /// Every kind, with what it is: "`a` (about a), `b`".
    pub fn allowed(&self) -> String {
        self.kinds
            .iter()
            .map(|k| {
                if k.about.is_empty() {
                    format!("`{}`", k.name)
                } else {
                    format!("`{}` ({})", k.name, k.about)
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The first of `keys` (with the spans of their values) that `kind` does not take and
    /// another kind does, with its problem.
    pub fn misplaced_key<'k>(
        &self,
        kind: &Kind,
        keys: impl IntoIterator<Item = (&'k str, Range<usize>)>,
    ) -> Option<(Range<usize>, Problem)> {
        for (key, span) in keys {
            if kind.keys.contains(&key) {
                continue;
            }
            let owners: Vec<&'static str> = self
                .kinds
                .iter()
                .filter(|k| k.keys.contains(&key))
                .map(|k| k.name)
                .collect();
            if !owners.is_empty() {
                return Some((
                    span,
                    Problem::KeyNotOfKind {
                        table: self.table,
                        tag: self.tag,
                        kind: kind.name,
                        key: key.to_owned(),
                        takes: kind.keys,
                        owners,
                    },
                ));
            }
        }
        None
    }
}

/// The value of the top-level key `name` of `doc`, with its span.
pub(super) fn value_of<'d, 'i>(
    doc: &'d DeTable<'i>,
    name: &str,
) -> Option<&'d Spanned<DeValue<'i>>> {
    doc.iter()
        .find(|(k, _)| k.get_ref() == name)
        .map(|(_, v)| v)
}

/// The keys of the table `name` of `doc` (of its `index`-th entry for an array of tables), each
/// with the span of its value; none when there is no such table.
pub(super) fn keys_of<'d>(
    doc: &'d DeTable<'_>,
    name: &str,
    index: Option<usize>,
) -> Vec<(&'d str, Range<usize>)> {
    let value = value_of(doc, name).map(Spanned::get_ref);
    let table = match (value, index) {
        (Some(DeValue::Table(t)), None) => Some(t),
        (Some(DeValue::Array(a)), Some(i)) => match a.get(i).map(|v| v.get_ref()) {
            Some(DeValue::Table(t)) => Some(t),
            _ => None,
        },
        _ => None,
    };
    table
        .into_iter()
        .flat_map(|t| t.iter().map(|(k, v)| (k.get_ref().as_ref(), v.span())))
        .collect()
}
