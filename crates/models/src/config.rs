//! Run configurations: TOML files, `--set key=value` overrides, validation.
//!
//! A run is described by one TOML document with the sections
//!
//! ```toml
//! model = "schnakenberg"
//! [mesh]      # kind = "disk" (refine, radius, center) | "rectangle" (lower, upper, cells, refine) | "file" (path)
//! [time]      # tau, t_end, steps (optional, overrides t_end), scheme = "sbdf2" | "sbdf1" | "cnab"
//! [numerics]  # quadrature (Gauss points per direction), solver (biochemical: myosin_solver,
//!             # actin_solver, myosin_coefficient, decay)
//! [output]    # every, checkpoint_every, format, plot
//! [params]    # the model's parameters (thesis defaults)
//! [initial]   # the model's initial data
//! ```
//!
//! Every section has defaults, so an empty document (or only `model = "…"`) is a valid thesis
//! run. Unknown keys are errors, as are non-finite numbers and values out of range. Overrides
//! `key.path=value` are applied to the document *before* it is interpreted, so they are checked
//! exactly like the file; the value is read as a TOML literal (`1e-3`, `true`, `[1, 2]`,
//! `"text"`), and a bare word that is not one is taken as a string (`mesh.kind=rectangle`); a
//! value that starts like an array, inline table or quoted string and does not parse is an error.
//! The resolved configuration (defaults filled in) is written next to the results as
//! `config.toml`, and running that file again reproduces the run.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::Num;

/// Errors in a configuration.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The configuration file cannot be read.
    #[error("cannot read configuration {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The TOML is malformed, has an unknown key or a value of the wrong type.
    #[error("invalid configuration{}: {message}", origin.as_ref().map(|p| format!(" {}", p.display())).unwrap_or_default())]
    Toml {
        /// The file, if the document came from one.
        origin: Option<PathBuf>,
        /// The parser's message (names the key and, for files, the line).
        message: String,
    },
    /// An override is not of the form `key.path=value`, or its path runs through a value.
    #[error("invalid override '{text}': {reason}")]
    Override {
        /// The override as given.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// A value is out of range.
    #[error("invalid value for {key}: {reason}")]
    Invalid {
        /// The dotted key.
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A study preset's swept key is set by the user: every run would have the same value.
    #[error(
        "{key} is swept by the study preset '{preset}' (each of its runs has its own value): it \
         cannot be set by --set or --config (leave out --preset to run one value)"
    )]
    Swept {
        /// The dotted key.
        key: String,
        /// The preset.
        preset: String,
    },
    /// A saved configuration lacks a key that its resolved form has: it is not the complete
    /// `config.toml` of a run (empty, truncated or edited), so the defaults would fill it in.
    #[error(
        "{} is not the complete configuration of a run: it has no {key} (a run's config.toml \
         lists every key; was it truncated?)",
        origin.display()
    )]
    Incomplete {
        /// The first missing dotted key.
        key: String,
        /// The saved configuration file.
        origin: PathBuf,
    },
    /// A value out of range (or another error but a parser's) in a configuration file.
    #[error("invalid configuration {}", path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// The error.
        #[source]
        source: Box<ConfigError>,
    },
    /// A resumed run's configuration differs from the saved run's in a key it may not change.
    #[error(
        "cannot resume with another {key}: {saved} in {}, {now} now (a resumed run may change \
         only {})",
        origin.display(),
        crate::run::RESUME_MAY_CHANGE.join(", ")
    )]
    Resume {
        /// The dotted key.
        key: String,
        /// Its value in the saved configuration (TOML), or `not set`.
        saved: String,
        /// Its value now.
        now: String,
        /// The saved configuration file.
        origin: PathBuf,
    },
}

/// Result of configuration handling.
pub type ConfigResult<T> = Result<T, ConfigError>;

impl ConfigError {
    /// The error as one of the configuration file `path`: a parser's error names the file as
    /// its origin (`invalid configuration FILE: invalid type: …`), any other is wrapped in
    /// [`ConfigError::InFile`] (`invalid configuration FILE: invalid value for …`).
    pub fn in_file(self, path: &Path) -> Self {
        match self {
            Self::Toml {
                origin: None,
                message,
            } => Self::Toml {
                origin: Some(path.to_path_buf()),
                message,
            },
            e @ (Self::Toml { .. } | Self::Read { .. } | Self::InFile { .. }) => e,
            other => Self::InFile {
                path: path.to_path_buf(),
                source: Box::new(other),
            },
        }
    }
}

/// Parses a TOML document (from `origin`, for messages).
///
/// # Errors
/// [`ConfigError::Toml`] for malformed TOML.
pub fn parse_document(text: &str, origin: Option<&Path>) -> ConfigResult<toml::Table> {
    text.parse::<toml::Table>().map_err(|e| ConfigError::Toml {
        origin: origin.map(Path::to_path_buf),
        message: one_line(&e.to_string()),
    })
}

/// Reads a TOML document from a file.
///
/// # Errors
/// [`ConfigError::Read`] or [`ConfigError::Toml`].
pub fn read_document(path: &Path) -> ConfigResult<toml::Table> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_document(&text, Some(path))
}

/// Applies one override `a.b.c=value` to a document, creating tables on the way.
///
/// # Errors
/// [`ConfigError::Override`] if there is no `=`, the key is empty, the path runs through a
/// value that is not a table, or the value starts with `[`, `{`, `"` or `'` but is not a TOML
/// literal.
pub fn apply_override(doc: &mut toml::Table, text: &str) -> ConfigResult<()> {
    let bad = |reason: &str| ConfigError::Override {
        text: text.into(),
        reason: reason.into(),
    };
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| bad("expected key=value"))?;
    let key = key.trim();
    let parts: Vec<&str> = key.split('.').map(str::trim).collect();
    if key.is_empty() || parts.iter().any(|p| p.is_empty()) {
        return Err(bad("empty key"));
    }
    let value = parse_value(value.trim()).map_err(|reason| bad(&reason))?;
    let (last, path) = parts.split_last().ok_or_else(|| bad("empty key"))?;
    let mut table = doc;
    for p in path {
        let entry = table
            .entry((*p).to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = entry
            .as_table_mut()
            .ok_or_else(|| bad(&format!("'{p}' is a value, not a section")))?;
    }
    table.insert((*last).to_string(), value);
    Ok(())
}

/// A TOML literal, or a string if the text is a bare word that is not one. Text that starts
/// like an array, an inline table or a quoted string (`[`, `{`, `"`, `'`) must be one: a
/// malformed `[1,` is an error (the parser's message), not the string `"[1,"`.
fn parse_value(text: &str) -> Result<toml::Value, String> {
    let doc = format!("v = {text}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => Ok(t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(text.into()))),
        Err(e) if text.starts_with(['[', '{', '"', '\'']) || malformed_float(text) => {
            Err(format!("not a TOML value: {}", one_line(e.message())))
        }
        Err(_) => Ok(toml::Value::String(text.into())),
    }
}

/// Whether `text`, which TOML does not read, is a float all the same (`1e400`, which
/// overflows, `.5`, `1.`): a number the user meant, not a word. (A whole number too large
/// for TOML stays a word: a seed's message says why it is refused.)
fn malformed_float(text: &str) -> bool {
    let digits = text.trim_start_matches(['+', '-']);
    let whole = digits.chars().all(|c| c.is_ascii_digit() || c == '_');
    let starts_like_a_number = digits.starts_with(|c: char| c.is_ascii_digit() || c == '.');
    !whole && starts_like_a_number && text.replace('_', "").parse::<f64>().is_ok()
}

/// The value at dotted `key` (`time.tau`) in `doc`, if the document sets it.
pub fn lookup<'a>(doc: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let (path, last) = match key.rsplit_once('.') {
        Some((path, last)) => (Some(path), last),
        None => (None, key),
    };
    let table = path.map_or(Some(doc), |p| {
        p.split('.')
            .try_fold(doc, |t, k| t.get(k).and_then(toml::Value::as_table))
    })?;
    table.get(last)
}

/// Merges `over` into `base`: tables are merged key by key (recursively), other values of
/// `over` replace those of `base`. A table whose `kind` differs from the base's (a mesh
/// `kind = "rectangle"` over the default disk) replaces it whole, since its keys differ.
pub fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o))
                if o.get("kind").is_none_or(|kind| b.get("kind") == Some(kind)) =>
            {
                merge(b, o)
            }
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// The first key where `new` differs from `old` (depth first; in a table its `kind` first,
/// then `old`'s keys in order, then keys only in `new`), leaving out the dotted keys in `ignore` (a section name leaves out the whole
/// section): `(dotted key, value in old, value in new)`, a missing key as `None`.
pub fn first_difference(
    old: &toml::Table,
    new: &toml::Table,
    ignore: &[&str],
) -> Option<(String, Option<toml::Value>, Option<toml::Value>)> {
    fn walk(
        prefix: &str,
        old: &toml::Table,
        new: &toml::Table,
        ignore: &[&str],
    ) -> Option<(String, Option<toml::Value>, Option<toml::Value>)> {
        // A tagged section's `kind` first: another kind says more than the keys it lacks.
        let kind = ["kind".to_string()];
        let tagged = kind
            .iter()
            .filter(|k| old.contains_key(*k) || new.contains_key(*k));
        let rest = old
            .keys()
            .chain(new.keys().filter(|k| !old.contains_key(*k)));
        for k in tagged.chain(rest.filter(|k| *k != "kind")) {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if ignore.contains(&key.as_str()) {
                continue;
            }
            match (old.get(k), new.get(k)) {
                (Some(toml::Value::Table(a)), Some(toml::Value::Table(b))) => {
                    if let Some(d) = walk(&key, a, b, ignore) {
                        return Some(d);
                    }
                }
                (a, b) if a == b => {}
                (a, b) => return Some((key, a.cloned(), b.cloned())),
            }
        }
        None
    }
    walk("", old, new, ignore)
}

/// The first key of the TOML document `full` (in the order of its text) that `doc` does not
/// set, as a dotted key (`output.every`); `None` if `doc` sets every key of `full`.
///
/// # Errors
/// [`ConfigError::Toml`] if `full` is not TOML.
pub fn first_missing(full: &str, doc: &toml::Table) -> ConfigResult<Option<String>> {
    use toml::de::{DeTable, DeValue};
    fn leaves(prefix: &str, table: &DeTable<'_>, out: &mut Vec<(usize, String)>) {
        for (k, v) in table.iter() {
            let key = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            match v.get_ref() {
                DeValue::Table(t) => leaves(&key, t, out),
                _ => out.push((k.span().start, key)),
            }
        }
    }
    let parsed = DeTable::parse(full).map_err(|e| ConfigError::Toml {
        origin: None,
        message: one_line(&e.to_string()),
    })?;
    let mut keys = Vec::new();
    leaves("", parsed.get_ref(), &mut keys);
    keys.sort();
    Ok(keys
        .into_iter()
        .map(|(_, key)| key)
        .find(|key| lookup(doc, key).is_none()))
}

/// Interprets `doc` as `T` on top of `defaults`: the document is merged over the defaults
/// (see [`merge`]), so it may leave out any key, and the result is validated by type (unknown
/// keys are errors when `T` denies them).
///
/// # Errors
/// [`ConfigError::Toml`] naming the offending key.
pub fn interpret_over<T: Serialize + DeserializeOwned>(
    defaults: &T,
    doc: toml::Table,
    origin: Option<&Path>,
) -> ConfigResult<T> {
    let mut base = toml::Table::try_from(defaults).map_err(|e| ConfigError::Toml {
        origin: None,
        message: one_line(&e.to_string()),
    })?;
    let array = |path: String| ConfigError::Toml {
        origin: origin.map(Path::to_path_buf),
        message: format!("invalid type: an array, expected a table in `{path}`"),
    };
    // serde takes an array for a table (a struct's fields by position, an internally tagged
    // enum's tag then its fields): `params = [1, 2]` would set `a` and `b`, `mesh =
    // ["rectangle"]` the default rectangle. A table given as an array is refused: those of
    // the defaults before interpreting (serde's message would be `invalid length …`), the
    // others (the tables of an enum's variant) in the interpreted value.
    if let Some(path) = array_for_table(&doc, &base, "") {
        return Err(array(path));
    }
    merge(&mut base, doc);
    let given = base.clone();
    let value: T = interpret(base, origin)?;
    if let Ok(resolved) = toml::Table::try_from(&value)
        && let Some(path) = array_for_table(&given, &resolved, "")
    {
        return Err(array(path));
    }
    Ok(value)
}

/// The first dotted key (under `prefix`) that is an array in `doc` and a table in `tables`.
fn array_for_table(doc: &toml::Table, tables: &toml::Table, prefix: &str) -> Option<String> {
    doc.iter().find_map(|(k, v)| {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (v, tables.get(k)?) {
            (toml::Value::Array(_), toml::Value::Table(_)) => Some(path),
            (toml::Value::Table(d), toml::Value::Table(t)) => array_for_table(d, t, &path),
            _ => None,
        }
    })
}

/// Interprets a document as `T` (unknown keys are errors when `T` denies them).
///
/// # Errors
/// [`ConfigError::Toml`] naming the offending key.
pub fn interpret<T: DeserializeOwned>(doc: toml::Table, origin: Option<&Path>) -> ConfigResult<T> {
    T::deserialize(toml::Value::Table(doc.clone())).map_err(|e| {
        let message = in_tagged_section::<T>(&doc, &e)
            .or_else(|| in_enum_variant(&doc, &e))
            .unwrap_or_else(|| one_line(&e.to_string()));
        ConfigError::Toml {
            origin: origin.map(Path::to_path_buf),
            message: in_plain_words::<T>(&doc, message),
        }
    })
}

/// The parser's message without the Rust names it may hold: a value that is not a string where
/// an enum's name is expected (`time.scheme = 3`, which the parser reports as `invalid type:
/// unit variant, expected string only`; `mesh.kind = 3`, `expected variant identifier`) gets
/// the value and the names the key takes (found by giving it a name that is none: `unknown
/// variant …, expected one of …`); the types serde names for a table it expected (`struct
/// TimeConfig`, `struct variant Method::Gmres`, `internally tagged enum MeshConfig`) become
/// `a table`; the primitive types it names ([`plain_primitives`]: `expected u32`, `expected
/// f64`, `expected a boolean`, `expected path string`) say what the key takes (`expected a
/// whole number from 0 to 4294967295`, `expected a number`, `expected true or false`,
/// `expected a file path (a string)`), and serde's names of an unexpected value are TOML's
/// (`sequence`, `map`, `floating point` become `an array`, `a table`, `float`). (The enums of
/// the configuration say what they take themselves, with `#[serde(expecting = …)]`.)
fn in_plain_words<T: DeserializeOwned>(doc: &toml::Table, message: String) -> String {
    let mut message = unit_variant_names::<T>(doc, &message)
        .or_else(|| name_without_table(doc, &message))
        .unwrap_or(message);
    for (serde_name, plain) in [
        ("struct variant ", "a table"),
        ("internally tagged enum ", "a table with a `kind`"),
        ("struct ", "a table"),
        ("enum ", "a name or a table"),
        ("variant identifier", "a name"),
    ] {
        let pattern = format!("expected {serde_name}");
        while let Some(at) = message.find(&pattern) {
            let start = at + "expected ".len();
            let rest = &message[start + serde_name.len()..];
            // The Rust path (`Method::Gmres`) that follows, if any (a type's name starts
            // with a capital: the `in` of `… in `PATH`` is not one).
            let name_len = if serde_name.ends_with(' ')
                && rest.starts_with(|c: char| c.is_ascii_uppercase())
            {
                rest.find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                    .unwrap_or(rest.len())
            } else {
                0
            };
            let end = start + serde_name.len() + name_len;
            message.replace_range(start..end, plain);
        }
    }
    for (serde_name, plain) in [
        ("sequence", "an array"),
        ("map", "a table"),
        ("floating point", "float"),
    ] {
        for what in ["invalid type: ", "invalid value: "] {
            message = replace_words(
                &message,
                &format!("{what}{serde_name}"),
                &format!("{what}{plain}"),
            );
        }
    }
    for (rust, plain) in plain_primitives() {
        message = replace_words(
            &message,
            &format!("expected {rust}"),
            &format!("expected {plain}"),
        );
    }
    message
}

/// `text` with every `from` that ends a word (not followed by a letter, digit or `_`)
/// replaced by `to`.
fn replace_words(text: &str, from: &str, to: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(from) {
        let after = &rest[at + from.len()..];
        let whole = !after
            .chars()
            .next()
            .is_some_and(|c| c.is_alphanumeric() || c == '_');
        out.push_str(&rest[..at]);
        out.push_str(if whole { to } else { from });
        rest = after;
    }
    out.push_str(rest);
    out
}

/// serde's names of the primitive types (as their visitors say what they expect: `u32`,
/// `f64`, `a boolean`, `path string`, …) and what each takes in a TOML configuration.
/// Integers give their range, cut to TOML's (64-bit signed) integers: a `u64` or `usize`
/// takes `0` to `2⁶³ − 1`.
fn plain_primitives() -> Vec<(&'static str, String)> {
    let toml = i128::from(i64::MIN)..=i128::from(i64::MAX);
    let whole = |min: i128, max: i128| {
        let (min, max) = (min.max(*toml.start()), max.min(*toml.end()));
        format!("a whole number from {min} to {max}")
    };
    vec![
        ("u8", whole(0, u8::MAX.into())),
        ("u16", whole(0, u16::MAX.into())),
        ("u32", whole(0, u32::MAX.into())),
        ("u64", whole(0, u64::MAX.into())),
        (
            "usize",
            whole(0, i128::try_from(usize::MAX).unwrap_or(i128::MAX)),
        ),
        ("i8", whole(i8::MIN.into(), i8::MAX.into())),
        ("i16", whole(i16::MIN.into(), i16::MAX.into())),
        ("i32", whole(i32::MIN.into(), i32::MAX.into())),
        // Every TOML integer.
        ("i64", "a whole number".into()),
        ("f32", "a number".into()),
        ("f64", "a number".into()),
        ("a boolean", "true or false".into()),
        ("path string", "a file path (a string)".into()),
        ("a sequence", "an array".into()),
        ("a map", "a table".into()),
    ]
}

/// For the parser's `invalid type: unit variant, expected struct variant in `PATH``: the name
/// of a variant that takes parameters given alone (`method = "gmres"`), which must be a table
/// (`{ gmres = { restart = 30 } }`); `None` for another message.
fn name_without_table(doc: &toml::Table, message: &str) -> Option<String> {
    let path = message
        .strip_prefix("invalid type: unit variant, expected struct variant in `")?
        .strip_suffix('`')?;
    let keys: Vec<String> = path.split('.').map(String::from).collect();
    let (last, parents) = keys.split_last()?;
    let name = table_at(doc, parents)?.get(last)?.as_str()?;
    Some(format!(
        "`{name}` takes parameters: give it as a table, {{ {name} = {{ … }} }} in `{path}`"
    ))
}

/// For the parser's `invalid type: unit variant, expected string only in `PATH`` (an enum's
/// name that is not a string) and serde's `invalid type: …, expected variant identifier in
/// `PATH`` (a `kind` that is not a string): the value at `PATH` and the names the key takes,
/// or `None`.
fn unit_variant_names<T: DeserializeOwned>(doc: &toml::Table, message: &str) -> Option<String> {
    let rest = message.strip_prefix("invalid type: ")?;
    let (path, unit) = if let Some(r) = rest.strip_prefix("unit variant, expected string only") {
        (r, true)
    } else {
        let (_, r) = rest.split_once(", expected variant identifier")?;
        (r, false)
    };
    let path = path.strip_prefix(" in `")?.strip_suffix('`')?;
    let keys: Vec<String> = path.split('.').map(String::from).collect();
    let (last, parents) = keys.split_last()?;
    let value = table_at(doc, parents)?.get(last)?;
    if !unit && matches!(value, toml::Value::String(_)) {
        return None;
    }
    let mut trial = doc.clone();
    table_at_mut(&mut trial, parents)?.insert(last.clone(), toml::Value::String("?".into()));
    let e = T::deserialize(toml::Value::Table(trial)).err()?;
    let names = one_line(e.message());
    let names = names.strip_prefix("unknown variant `?`, expected ")?;
    Some(format!(
        "invalid type: {}, expected {names} in `{path}`",
        unexpected(value)
    ))
}

/// A TOML value as serde describes an unexpected one (`integer `3``).
pub(crate) fn unexpected(value: &toml::Value) -> String {
    use serde::de::Unexpected;
    match value {
        toml::Value::String(s) => Unexpected::Str(s).to_string(),
        toml::Value::Integer(i) => Unexpected::Signed(*i).to_string(),
        toml::Value::Float(x) => Unexpected::Float(*x).to_string(),
        toml::Value::Boolean(b) => Unexpected::Bool(*b).to_string(),
        toml::Value::Datetime(_) => "a date".into(),
        toml::Value::Array(_) => "an array".into(),
        toml::Value::Table(_) => "a table".into(),
    }
}

/// The message of `e` with the variant named in its key when the error lies inside an
/// externally tagged enum's table (`precond = { ssor = { omega = "x" } }`): the parser's path
/// leaves the variant out (`… in numerics.solver.precond.omega`). Walking the document along
/// that path, a key missing from a table that has a single key whose table holds it is the
/// variant's (`numerics.solver.precond.ssor.omega`). An unknown key inside the variant's table
/// is reported at the enum (`unknown field `omga` … in numerics.solver.precond`); then the
/// variant is appended (`… in numerics.solver.precond.ssor`). `None` if the path needs no
/// variant or does not lead through the document.
fn in_enum_variant(doc: &toml::Table, e: &toml::de::Error) -> Option<String> {
    let full = one_line(&e.to_string());
    let message = one_line(e.message());
    let path = full
        .strip_prefix(&message)?
        .strip_prefix(" in `")?
        .strip_suffix('`')?;
    let mut table = doc;
    let mut keys: Vec<&str> = Vec::new();
    let mut inserted = false;
    let mut ends_in_table = true;
    let segments: Vec<&str> = path.split('.').collect();
    for (i, &key) in segments.iter().enumerate() {
        let last = i + 1 == segments.len();
        let value = match table.get(key) {
            Some(v) => v,
            None => {
                // The single variant of an externally tagged enum, holding the key.
                let mut only = table.iter();
                let (variant, inner) = match (only.next(), only.next()) {
                    (Some((k, toml::Value::Table(t))), None) if t.contains_key(key) => (k, t),
                    _ => return None,
                };
                keys.push(variant);
                inserted = true;
                inner.get(key)?
            }
        };
        keys.push(key);
        match value {
            toml::Value::Table(t) => table = t,
            _ if last => ends_in_table = false,
            _ => return None,
        }
    }
    if !inserted {
        // An unknown key inside the variant (`precond = { ssor = { omga = 1 } }`): the path
        // ends at the enum, whose table holds the variant's table, which holds the key.
        // A key of the enum's own table is unknown there, not in the variant.
        let unknown = message.strip_prefix("unknown field `")?.split('`').next()?;
        if !ends_in_table || table.contains_key(unknown) {
            return None;
        }
        let mut only = table.iter();
        match (only.next(), only.next()) {
            (Some((variant, toml::Value::Table(t))), None) if t.contains_key(unknown) => {
                keys.push(variant);
            }
            _ => return None,
        }
    }
    Some(format!("{message} in `{}`", keys.join(".")))
}

/// The message of `e` naming the full key when the error lies in a section tagged by `kind`
/// (`[mesh]`, `[initial]`). serde reads such a section as a whole before choosing its variant,
/// so the parser's message names only the section (`… expected u32 in mesh`); the first key
/// of the section that alone, with the section's `kind`, gives the same error is the one to
/// name (`… in mesh.refine`). `None` if the error is elsewhere or no single key gives it.
fn in_tagged_section<T: DeserializeOwned>(
    doc: &toml::Table,
    e: &toml::de::Error,
) -> Option<String> {
    let full = one_line(&e.to_string());
    let message = one_line(e.message());
    let mut sections = Vec::new();
    tagged_sections(doc, &mut Vec::new(), &mut sections);
    for path in sections {
        let dotted = path.join(".");
        let place = format!(" in `{dotted}`");
        if full != format!("{message}{place}") {
            continue;
        }
        let section = table_at(doc, &path)?;
        let kind = section.get("kind")?;
        for (key, value) in section.iter().filter(|(k, _)| *k != "kind") {
            let mut alone = toml::Table::new();
            alone.insert("kind".into(), kind.clone());
            alone.insert(key.clone(), value.clone());
            let mut trial = doc.clone();
            *table_at_mut(&mut trial, &path)? = alone;
            if let Err(e2) = T::deserialize(toml::Value::Table(trial))
                && one_line(&e2.to_string()) == full
            {
                return Some(format!("{message} in `{dotted}.{key}`"));
            }
        }
    }
    None
}

/// The paths of the tables in `table` (at `prefix`) that have a `kind` key, depth first.
fn tagged_sections(table: &toml::Table, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    if table.contains_key("kind") && !prefix.is_empty() {
        out.push(prefix.clone());
    }
    for (k, v) in table {
        if let toml::Value::Table(t) = v {
            prefix.push(k.clone());
            tagged_sections(t, prefix, out);
            prefix.pop();
        }
    }
}

fn table_at<'a>(doc: &'a toml::Table, path: &[String]) -> Option<&'a toml::Table> {
    path.iter()
        .try_fold(doc, |t, k| t.get(k).and_then(toml::Value::as_table))
}

fn table_at_mut<'a>(doc: &'a mut toml::Table, path: &[String]) -> Option<&'a mut toml::Table> {
    path.iter()
        .try_fold(doc, |t, k| t.get_mut(k).and_then(toml::Value::as_table_mut))
}

/// Serialises a configuration as TOML.
///
/// # Errors
/// [`ConfigError::Toml`] if the value cannot be represented (never for motile's configs).
pub fn to_toml<T: Serialize>(value: &T) -> ConfigResult<String> {
    toml::to_string_pretty(value).map_err(|e| ConfigError::Toml {
        origin: None,
        message: one_line(&e.to_string()),
    })
}

fn one_line(s: &str) -> String {
    s.split('\n')
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Checks that a number is finite (and optionally positive / non-negative).
///
/// # Errors
/// [`ConfigError::Invalid`] naming `key`.
pub fn check(key: &str, value: f64, rule: Rule) -> ConfigResult<()> {
    let reason = if !value.is_finite() {
        Some(format!("must be finite, got {}", Num(value)))
    } else {
        match rule {
            Rule::Finite => None,
            Rule::Positive if value <= 0.0 => Some(format!("must be positive, got {}", Num(value))),
            Rule::NonNegative if value < 0.0 => {
                Some(format!("must not be negative, got {}", Num(value)))
            }
            _ => None,
        }
    };
    match reason {
        Some(reason) => Err(ConfigError::Invalid {
            key: key.into(),
            reason,
        }),
        None => Ok(()),
    }
}

/// What [`check`] requires of a number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// Finite.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
}

/// The largest seed of the random initial data: 2⁶³ − 1, the largest TOML integer (TOML
/// integers are 64-bit signed, so a larger seed could not be written to `config.toml`).
pub const MAX_SEED: u64 = i64::MAX as u64;

/// What a seed must be, for messages.
const SEED_RANGE: &str = "a seed is an integer from 0 to 9223372036854775807 (2^63 - 1, the \
                          largest TOML integer)";

/// Reads a seed: an integer in `0..=MAX_SEED`. A larger one (given with `--set`, the parser
/// takes it for a bare word) or a negative one is an error saying the range, not serde's
/// `invalid type: string "…", expected u64`.
///
/// # Errors
/// The deserializer's error for anything else.
pub(crate) fn deserialize_seed<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    struct Seed;
    impl serde::de::Visitor<'_> for Seed {
        type Value = u64;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("an integer seed from 0 to 9223372036854775807 (2^63 - 1)")
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<u64, E> {
            u64::try_from(v).map_err(|_| E::custom(format!("seed {v} is negative: {SEED_RANGE}")))
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<u64, E> {
            if v <= MAX_SEED {
                Ok(v)
            } else {
                Err(E::custom(format!("seed {v} is too large: {SEED_RANGE}")))
            }
        }
        fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<u64, E> {
            // An integer out of range as TOML cannot hold it (a quoted one in range is a
            // string like any other).
            let digits = v.strip_prefix(['+', '-']).unwrap_or(v);
            let integer = !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit());
            let small = digits
                .parse::<u128>()
                .is_ok_and(|n| n <= u128::from(MAX_SEED));
            if integer && !small {
                let what = if v.starts_with('-') {
                    "negative"
                } else {
                    "too large"
                };
                Err(E::custom(format!("seed {v} is {what}: {SEED_RANGE}")))
            } else {
                Err(E::invalid_type(serde::de::Unexpected::Str(v), &self))
            }
        }
    }
    d.deserialize_any(Seed)
}

/// Checks that `seed` (of the key `key`) is at most [`MAX_SEED`].
///
/// # Errors
/// [`ConfigError::Invalid`] naming `key` and the range.
pub fn check_seed(key: &str, seed: u64) -> ConfigResult<()> {
    if seed <= MAX_SEED {
        Ok(())
    } else {
        Err(ConfigError::Invalid {
            key: key.into(),
            reason: format!("{seed} is too large: {SEED_RANGE}"),
        })
    }
}

/// The mesh of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    tag = "kind",
    rename_all = "lowercase",
    deny_unknown_fields,
    expecting = "a mesh: a table with kind = \"disk\", \"rectangle\" or \"file\""
)]
pub enum MeshConfig {
    /// The disk: deal.II `hyper_ball` refined `refine` times.
    Disk {
        /// Global refinements (5 = the thesis mesh, 5120 cells).
        #[serde(default = "default_refine")]
        refine: u32,
        /// Radius.
        #[serde(default = "one")]
        radius: f64,
        /// Centre.
        #[serde(default)]
        center: [f64; 2],
    },
    /// A rectangle of `cells[0] × cells[1]` cells, refined `refine` times.
    Rectangle {
        /// Lower-left corner.
        #[serde(default)]
        lower: [f64; 2],
        /// Upper-right corner.
        #[serde(default = "unit_corner")]
        upper: [f64; 2],
        /// Cells in x and y.
        #[serde(default = "default_cells")]
        cells: [usize; 2],
        /// Uniform refinements applied afterwards.
        #[serde(default)]
        refine: u32,
    },
    /// A mesh file (`.vtu` with quads, Gmsh `.msh`).
    File {
        /// The file.
        path: PathBuf,
    },
}

fn default_refine() -> u32 {
    5
}
fn one() -> f64 {
    1.0
}
fn unit_corner() -> [f64; 2] {
    [1.0, 1.0]
}
fn default_cells() -> [usize; 2] {
    [16, 16]
}

impl Default for MeshConfig {
    fn default() -> Self {
        Self::Disk {
            refine: 5,
            radius: 1.0,
            center: [0.0, 0.0],
        }
    }
}

impl MeshConfig {
    /// Checks the sizes the generators need: a radius whose square is positive and finite, a
    /// finite centre; finite corners with `upper > lower` in x and y, at least one cell each way.
    /// (A mesh too large for memory is refused when it is built.)
    ///
    /// # Errors
    /// [`ConfigError::Invalid`] naming the key (`mesh.radius`).
    pub fn validate(&self) -> ConfigResult<()> {
        let invalid = |key: &str, reason: String| {
            Err(ConfigError::Invalid {
                key: key.into(),
                reason,
            })
        };
        match self {
            Self::Disk { radius, center, .. } => {
                let r2 = radius * radius;
                let ok = *radius > 0.0 && r2 > 0.0 && r2.is_finite();
                if !ok {
                    return invalid(
                        "mesh.radius",
                        format!(
                            "must be positive and finite (and so its square), got {}",
                            Num(*radius)
                        ),
                    );
                }
                for c in center {
                    check("mesh.center", *c, Rule::Finite)?;
                }
            }
            Self::Rectangle {
                lower,
                upper,
                cells,
                ..
            } => {
                for (key, corner) in [("mesh.lower", lower), ("mesh.upper", upper)] {
                    for c in corner {
                        check(key, *c, Rule::Finite)?;
                    }
                }
                let ok = upper[0] > lower[0] && upper[1] > lower[1];
                if !ok {
                    return invalid(
                        "mesh.upper",
                        format!(
                            "must exceed mesh.lower = [{}, {}] in x and y, got [{}, {}]",
                            Num(lower[0]),
                            Num(lower[1]),
                            Num(upper[0]),
                            Num(upper[1])
                        ),
                    );
                }
                if cells.contains(&0) {
                    return invalid(
                        "mesh.cells",
                        format!(
                            "need at least one cell in each direction, got [{}, {}]",
                            cells[0], cells[1]
                        ),
                    );
                }
            }
            Self::File { .. } => {}
        }
        Ok(())
    }

    /// The number of cells of this mesh (`None` for a file, not known before it is read; a
    /// count that overflows is `u128::MAX`).
    pub fn cells(&self) -> Option<u128> {
        let refined = |coarse: u128, refine: u32| {
            4u128
                .checked_pow(refine)
                .and_then(|f| f.checked_mul(coarse))
                .unwrap_or(u128::MAX)
        };
        match self {
            Self::Disk { refine, .. } => Some(refined(5, *refine)),
            Self::Rectangle { cells, refine, .. } => {
                Some(refined(cells[0] as u128 * cells[1] as u128, *refine))
            }
            Self::File { .. } => None,
        }
    }

    /// The key that sets this mesh's size, for messages.
    fn size_key(&self) -> &'static str {
        match self {
            Self::Disk { .. } | Self::Rectangle { refine: 1.., .. } => "mesh.refine",
            Self::Rectangle { .. } => "mesh.cells",
            Self::File { .. } => "mesh.path",
        }
    }

    /// Builds the mesh (refusing one that would not fit in `bytes_limit`), with the warnings of
    /// reading a mesh file, each prefixed by the file's path (`two.msh: 1 clockwise cell(s)
    /// reoriented …`).
    ///
    /// # Errors
    /// The mesh crate's errors (invalid sizes, unreadable or invalid files, too large).
    pub fn build(&self) -> Result<(motile_mesh::QuadMesh, Vec<String>), motile_mesh::MeshError> {
        use motile_mesh::{Point2, Polygonal};
        match self {
            Self::Disk {
                refine,
                radius,
                center,
            } => {
                let m = motile_mesh::disk(Point2::new(center[0], center[1]), *radius, *refine)?;
                Ok((m, Vec::new()))
            }
            Self::Rectangle {
                lower,
                upper,
                cells,
                refine,
            } => {
                let m = motile_mesh::rectangle(*lower, *upper, cells[0], cells[1])?;
                let m = m.refined_times(&Polygonal, *refine, motile_mesh::DEFAULT_MEMORY_LIMIT)?;
                Ok((m, Vec::new()))
            }
            Self::File { path } => {
                let read = motile_mesh::io::read_mesh(path)?;
                // The warnings do not name the file (`motile mesh info` prefixes it too).
                let warnings = read
                    .warnings
                    .into_iter()
                    .map(|w| format!("{}: {w}", path.display()))
                    .collect();
                Ok((read.mesh, warnings))
            }
        }
    }
}

/// Time stepping of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeConfig {
    /// The time step τ.
    pub tau: f64,
    /// The final time.
    pub t_end: f64,
    /// Number of steps; when given it overrides `t_end` (the run ends at `steps · τ`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
    /// The IMEX scheme (`sbdf2`, `sbdf1` or `cnab`).
    #[serde(default)]
    pub scheme: motile_solvers::ImexScheme,
}

impl TimeConfig {
    /// Checks τ > 0, t_end ≥ 0, both finite, and that the run takes at most
    /// [`MAX_STEPS`](crate::driver::MAX_STEPS) steps to a finite end: `steps` when given, else
    /// `t_end / τ`.
    ///
    /// # Errors
    /// [`ConfigError::Invalid`] naming the key: `time.steps` for too many steps when `steps`
    /// is given (it sets the end), `time.t_end` otherwise.
    pub fn validate(&self) -> ConfigResult<()> {
        check("time.tau", self.tau, Rule::Positive)?;
        check("time.t_end", self.t_end, Rule::NonNegative)?;
        let too_many = |key: &str, reason: String| ConfigError::Invalid {
            key: key.into(),
            reason,
        };
        match self.steps {
            Some(n) if n > crate::driver::MAX_STEPS => Err(too_many(
                "time.steps",
                format!(
                    "{n} steps is too many (at most {})",
                    crate::driver::MAX_STEPS
                ),
            )),
            Some(n) if !self.end().is_finite() => Err(too_many(
                "time.steps",
                format!("{n} steps of time.tau = {} end at t = inf", Num(self.tau)),
            )),
            Some(_) => Ok(()),
            None => match crate::driver::num_steps(self.t_end, self.tau) {
                Ok(_) => Ok(()),
                Err(crate::ModelError::Config(e)) => Err(e),
                Err(other) => Err(too_many("time.t_end", other.to_string())),
            },
        }
    }

    /// The final time: `steps · τ` if `steps` is given, else `t_end`.
    pub fn end(&self) -> f64 {
        self.steps.map_or(self.t_end, |n| n as f64 * self.tau)
    }

    /// With `steps` given, sets `t_end` to the end it implies (`steps · τ`), so that the resolved
    /// configuration says where the run ends. `t_end_given` says whether the document set
    /// `t_end` itself: if it did, to another time, the returned note says that it is ignored.
    pub fn settle_end(&mut self, t_end_given: bool) -> Option<String> {
        let n = self.steps?;
        let end = n as f64 * self.tau;
        if !end.is_finite() {
            return None;
        }
        let differs = !same_time(end, self.t_end);
        let before = std::mem::replace(&mut self.t_end, end);
        (t_end_given && differs).then(|| {
            format!(
                "time.t_end = {} is ignored: time.steps = {n} ends the run at t = {} (change time.steps to end elsewhere)",
                Num(before),
                Num(end)
            )
        })
    }

    /// A note when `t_end` (without `steps`) is not a whole number of steps: the run takes
    /// `round(t_end / τ)` steps and so ends at another time, which the note names.
    pub fn rounding_note(&self) -> Option<String> {
        if self.steps.is_some() {
            return None;
        }
        let n = crate::driver::num_steps(self.t_end, self.tau).ok()?;
        let end = n as f64 * self.tau;
        if same_time(end, self.t_end) {
            return None;
        }
        // 12 significant digits: 3 × 0.3 is shown as 0.9.
        let shown: f64 = format!("{end:.11e}").parse().unwrap_or(end);
        Some(format!(
            "time.t_end = {} is not a multiple of time.tau = {}: the run takes {n} step{}, to t = {}",
            Num(self.t_end),
            Num(self.tau),
            if n == 1 { "" } else { "s" },
            Num(shown)
        ))
    }
}

/// Whether two end times agree up to the rounding of `steps · τ` (relative 10⁻⁹ of the larger).
/// The scale is the times', not τ's: with τ far above `t_end` (τ = 10¹⁰, `t_end` = 10) the run
/// takes no step, which must be noted, not passed as "within 10⁻⁹ τ".
fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// Discretisation choices: quadrature and linear solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumericsConfig {
    /// Gauss points per direction on cells (2 = deal.II's `QGauss(2)`, exact for Q1 mass
    /// matrices).
    #[serde(default = "default_quadrature")]
    pub quadrature: usize,
    /// The linear solver of the implicit systems.
    pub solver: motile_solvers::SolverConfig,
}

fn default_quadrature() -> usize {
    2
}

impl NumericsConfig {
    /// Numerics with 2×2 Gauss and the given solver.
    pub fn with_solver(solver: motile_solvers::SolverConfig) -> Self {
        Self {
            quadrature: 2,
            solver,
        }
    }

    /// Checks the quadrature order (2..=10, see [`check_quadrature`]) and the solver
    /// configuration.
    ///
    /// # Errors
    /// [`ConfigError::Invalid`] naming the key.
    pub fn validate(&self) -> ConfigResult<()> {
        check_quadrature(self.quadrature)?;
        self.solver
            .validate()
            .map_err(|e| solver_error("numerics.solver", e))
    }
}

/// Checks `numerics.quadrature`, the Gauss points per direction of the models' matrices and
/// loads: 2 to 10. One point is refused: it under-integrates the Q1 mass and stiffness
/// matrices. On a mesh whose vertices can be signed `±1` alternately around every cell (the
/// disk, the rectangles and their refinements) that checkerboard (hourglass) vector is in the
/// kernel of both — the field `(1 − 2ξ)(1 − 2η)` it interpolates vanishes with its gradient at
/// each cell's centre — so every system `αM + βK` of the models is singular; on the Gmsh disk
/// of the tests Cholesky fails too. The factorisation would refuse it at the first step, with
/// a less telling message.
///
/// # Errors
/// [`ConfigError::Invalid`] naming `numerics.quadrature`.
pub fn check_quadrature(points: usize) -> ConfigResult<()> {
    if (2..=10).contains(&points) {
        return Ok(());
    }
    let why = if points == 1 {
        " (one point under-integrates the Q1 mass and stiffness matrices: their hourglass \
         mode makes the systems singular)"
    } else {
        ""
    };
    Err(ConfigError::Invalid {
        key: "numerics.quadrature".into(),
        reason: format!("must be between 2 and 10 points, got {points}{why}"),
    })
}

/// A solver configuration's validation error as the configuration error of its key under
/// `section` (`numerics.solver` + `params.rel_tol`).
pub(crate) fn solver_error(section: &str, e: motile_solvers::SolverError) -> ConfigError {
    match e {
        motile_solvers::SolverError::InvalidParameter { key, reason } => ConfigError::Invalid {
            key: format!("{section}.{key}"),
            reason,
        },
        other => ConfigError::Invalid {
            key: section.into(),
            reason: other.to_string(),
        },
    }
}

/// Encoding of `.vtu` output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VtuEncoding {
    /// Base64 binary (smaller, exact).
    #[default]
    Binary,
    /// ASCII (readable, exact too).
    Ascii,
}

/// What a run writes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Steps between `.vtu` field outputs (0: none).
    #[serde(default = "default_every")]
    pub every: usize,
    /// Steps between checkpoints (0: only at the end).
    #[serde(default = "default_checkpoint")]
    pub checkpoint_every: usize,
    /// Encoding of the `.vtu` files.
    #[serde(default)]
    pub format: VtuEncoding,
    /// Whether to draw the PNG plots at the end.
    #[serde(default = "yes")]
    pub plot: bool,
}

fn default_every() -> usize {
    500
}
fn default_checkpoint() -> usize {
    1000
}
fn yes() -> bool {
    true
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            every: default_every(),
            checkpoint_every: default_checkpoint(),
            format: VtuEncoding::Binary,
            plot: true,
        }
    }
}

/// A model parameter's [`ModelError::InvalidParameter`] as the configuration error of its key
/// `params.<name>`, like every other configuration value; other errors unchanged.
pub(crate) fn as_params_error(e: crate::ModelError) -> crate::ModelError {
    match e {
        crate::ModelError::InvalidParameter {
            name,
            value,
            reason,
        } => ConfigError::Invalid {
            key: format!("params.{name}"),
            reason: format!("{reason}, got {}", Num(value)),
        }
        .into(),
        other => other,
    }
}

/// Bytes a run needs per mesh cell without a factorisation: fields, mass and stiffness
/// matrices, the assembly plan, the time-stepper's history, the mesh (measured: 1.8 KB a cell
/// for the Schnakenberg model with CG on the r = 8 disk).
const RUN_BYTES_PER_CELL: u128 = 2048;

/// Bytes per mesh cell of one factorised system (a Cholesky factor; LU counts twice): the
/// Schnakenberg model's two Cholesky factors bring it to 3.3 KB a cell on the r = 8 disk.
const FACTOR_BYTES_PER_CELL: u128 = 1024;

/// How many [`FACTOR_BYTES_PER_CELL`] a system solved by `solver` takes: 1 for Cholesky, 2 for
/// LU, 0 for the Krylov methods.
pub(crate) fn factor_weight(solver: &motile_solvers::SolverConfig) -> u32 {
    use motile_solvers::Method;
    match solver.method {
        Method::Cholesky => 1,
        Method::Lu => 2,
        _ => 0,
    }
}

/// Refuses a run on `mesh` (of `cells` cells, if known: else the mesh's own count) that would
/// need more than `bytes_limit` bytes, before the mesh is built: a run needs 2 KiB a cell
/// and 1 KiB a cell for each unit of `factors` (1 per system factorised by Cholesky, 2 by LU,
/// 0 for a Krylov solver) — some ten times the mesh, which the mesh's own check
/// ([`motile_mesh::DEFAULT_MEMORY_LIMIT`] at 400 bytes a cell) lets through up to r = 11.
///
/// # Errors
/// [`ConfigError::Invalid`] naming the key that sets the size (`mesh.refine`, `mesh.cells`
/// or `mesh.path`).
pub fn check_run_size(
    mesh: &MeshConfig,
    cells: Option<usize>,
    factors: u32,
    bytes_limit: u128,
) -> ConfigResult<()> {
    let Some(cells) = cells.map(|c| c as u128).or_else(|| mesh.cells()) else {
        return Ok(());
    };
    let per_cell = RUN_BYTES_PER_CELL + FACTOR_BYTES_PER_CELL * u128::from(factors);
    let bytes = cells.checked_mul(per_cell);
    if bytes.is_some_and(|b| b <= bytes_limit) {
        return Ok(());
    }
    let cells_shown = if cells == u128::MAX {
        "more than 3e38".to_string()
    } else {
        Num(cells as f64).to_string()
    };
    let needed = bytes.map_or_else(
        || "more than 3e38".to_string(),
        |b| format!("about {}", Num(b as f64)),
    );
    Err(ConfigError::Invalid {
        key: mesh.size_key().into(),
        reason: format!(
            "a run on a mesh of {cells_shown} cells needs {needed} bytes ({per_cell} a \
             cell), more than the limit of {} bytes",
            Num(bytes_limit as f64)
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::replace_words;

    #[test]
    fn replace_words_replaces_only_whole_words() {
        let text =
            "expected u32 in `a`, expected u32x, expected u32_b, expected u320, expected u32";
        assert_eq!(
            replace_words(text, "expected u32", "expected N"),
            "expected N in `a`, expected u32x, expected u32_b, expected u320, expected N"
        );
        assert_eq!(replace_words("", "a", "b"), "");
        assert_eq!(
            replace_words("map map", "map", "a table"),
            "a table a table"
        );
    }
}
