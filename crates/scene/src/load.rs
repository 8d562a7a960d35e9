//! Entry points: a scene from a file, from text, or from a command-line argument that is
//! either a path or a built-in name.
//!
//! Promise: TOML syntax errors and type or unknown-key errors come back as [`SceneError`]s
//! at the span toml reports (unknown keys list the accepted ones); everything after that
//! is checked by the build step. Nothing here panics on any input.

use crate::build::{Ctx, build};
use crate::doc::SceneDoc;
use crate::{Scene, SceneError, SpanIndex, builtin};
use serde::Deserialize;
use std::path::Path;
use std::sync::Arc;
use toml::de::DeTable;

/// Reads and validates the scene file at `path` (mesh and height-field paths are relative
/// to its folder).
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| {
        let why = match e.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            _ => e.to_string(),
        };
        SceneError::whole_file(&file, format!("cannot read the scene file: {why}"))
    })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let (line, col) = crate::error::line_column(
            &String::from_utf8_lossy(e.as_bytes()),
            e.utf8_error().valid_up_to(),
        );
        SceneError::whole_file(
            &file,
            format!(
                "the scene file is not UTF-8 text (first bad byte at line {line}, column {col})"
            ),
        )
    })?;
    let base_dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => Path::new(".").to_path_buf(),
    };
    parse_inner(&text, &file, Some(path), &base_dir)
}

/// Validates scene text; `file_name` names it in messages, `base_dir` is the folder
/// relative mesh and height-field paths start from.
pub fn parse(text: &str, file_name: &str, base_dir: &Path) -> Result<Scene, SceneError> {
    parse_inner(text, file_name, None, base_dir)
}

/// A scene from a command-line argument: a path if it names an existing file or ends in
/// `.toml`, else the name of a built-in scene (whose relative paths start at the current
/// folder; a folder of that name, such as a previous run's `lantern/` output, does not
/// hide the built-in). An unknown name is an error that lists the built-ins.
pub fn resolve(arg: &str) -> Result<Scene, SceneError> {
    let path = Path::new(arg);
    if path.is_file() || arg.ends_with(".toml") || (path.exists() && builtin(arg).is_none()) {
        return load(path);
    }
    match builtin(arg) {
        Some(text) => parse(text, &format!("builtin:{arg}"), Path::new(".")),
        None => {
            let names: Vec<&str> = crate::builtins().iter().map(|(n, _)| *n).collect();
            Err(SceneError::whole_file(
                arg,
                format!(
                    "no scene file of that name and no built-in scene `{arg}`; built-in scenes: {}",
                    names.join(", ")
                ),
            )
            .with_help(
                "give the path of a .toml file, or run `snowscape scenes` to list the built-ins",
            ))
        }
    }
}

fn parse_inner(
    text: &str,
    file: &str,
    path: Option<&Path>,
    base_dir: &Path,
) -> Result<Scene, SceneError> {
    let shared: Arc<str> = Arc::from(text);
    let root = DeTable::parse(text).map_err(|e| toml_error(file, &shared, &e))?;
    let spans = SpanIndex::build(&root);
    let doc = SceneDoc::deserialize(toml::de::Deserializer::from(root)).map_err(|e| {
        // Name the key: toml reports type and unknown-key errors by span only.
        let key = e.span().and_then(|s| spans.path_at(&s).map(str::to_string));
        let err = toml_error(file, &shared, &e);
        match key {
            Some(k) => err.with_key_prefix(&k),
            None => err,
        }
    })?;
    build(
        doc,
        Ctx {
            file,
            path,
            text: shared.clone(),
            spans,
            base_dir,
        },
    )
}

/// A toml parse or deserialize error as a scene error at its span.
fn toml_error(file: &str, text: &Arc<str>, e: &toml::de::Error) -> SceneError {
    let span = e.span().unwrap_or(0..0);
    let message = humanize(e.message());
    let label = if message.starts_with("unknown key") {
        "unknown key"
    } else if message.starts_with("missing key") {
        "in this table"
    } else {
        "here"
    };
    let err = SceneError::at(file, text, span, message.clone(), label);
    if message.starts_with("unknown key") {
        err.with_help("unknown keys are errors so that a typo is not silently ignored; see `snowscape new lantern` for every key")
    } else {
        err
    }
}

/// Rust type names in serde messages, in words a scene author knows.
fn humanize(m: &str) -> String {
    let mut s = m.trim_end().to_string();
    for (from, to) in [
        ("a sequence of 2 f32 values", "an array of 2 numbers"),
        ("a sequence of 3 f32 values", "an array of 3 numbers"),
        ("an array of length 3", "an array of 3 numbers"),
        ("expected f32", "expected a number"),
        ("expected f64", "expected a number"),
        ("expected u32", "expected a whole number >= 0"),
        ("expected u64", "expected a whole number >= 0"),
        ("expected a string", "expected a string (in quotes)"),
        ("missing field", "missing key"),
    ] {
        s = s.replace(from, to);
    }
    if let Some(rest) = s.strip_prefix("unknown field") {
        s = format!(
            "unknown key{}",
            rest.replace("expected one of", "expected one of the keys")
        );
    }
    s
}
