//! The one error type of scene files: what is wrong, and where.
//!
//! Promise: every [`SceneError`] names the file and, whenever the problem lies in the text,
//! the 1-based line and column of the offending key or value. Its `Display` is exactly
//! `"{file}:{line}:{column}: {message}"` (or `"{file}: {message}"` for problems with no
//! place in the text, such as a file that cannot be read), so a plain `eprintln!` already
//! names the line; as a [`miette::Diagnostic`] it also carries the source text, a label on
//! the offending span, a help line and further problems found in the same pass.

use miette::{Diagnostic, LabeledSpan, NamedSource, SourceCode, SourceSpan};
use std::fmt;
use std::ops::Range;
use std::sync::Arc;

/// A bad scene: file, line, column, message, and the pieces of a pretty report.
#[derive(Clone, Debug)]
pub struct SceneError {
    // Boxed: a `Result<Scene, SceneError>` stays small.
    inner: Box<Inner>,
}

#[derive(Clone, Debug)]
struct Inner {
    file: String,
    line: usize,
    column: usize,
    message: String,
    label: String,
    help: Option<String>,
    span: Option<Range<usize>>,
    source: Option<NamedSource<Arc<str>>>,
    related: Vec<SceneError>,
}

impl SceneError {
    /// An error at byte range `span` of `text` (the scene file named `file`).
    pub fn at(
        file: &str,
        text: &Arc<str>,
        span: Range<usize>,
        message: impl Into<String>,
        label: impl Into<String>,
    ) -> Self {
        let start = span.start.min(text.len());
        let end = span.end.clamp(start, text.len());
        let (line, column) = line_column(text, start);
        Self {
            inner: Box::new(Inner {
                file: file.to_string(),
                line,
                column,
                message: message.into(),
                label: label.into(),
                help: None,
                span: Some(start..end),
                source: Some(NamedSource::new(file, text.clone()).with_language("toml")),
                related: Vec::new(),
            }),
        }
    }

    /// An error about the file as a whole (unreadable, unknown built-in name): no line.
    pub fn whole_file(file: &str, message: impl Into<String>) -> Self {
        Self {
            inner: Box::new(Inner {
                file: file.to_string(),
                line: 0,
                column: 0,
                message: message.into(),
                label: String::new(),
                help: None,
                span: None,
                source: None,
                related: Vec::new(),
            }),
        }
    }

    /// Adds a help line (what to do about it).
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.inner.help = Some(help.into());
        self
    }

    /// Prefixes the message with the key path it is about; for an unknown key, the path of
    /// the table that holds it (`"object.0.cylinder: unknown key `radius2`, …"`).
    pub fn with_key_prefix(mut self, path: &str) -> Self {
        let path = if self.inner.message.starts_with("unknown key") {
            path.rsplit_once('.').map_or("", |(table, _)| table)
        } else {
            path
        };
        if !path.is_empty() {
            self.inner.message = format!("{path}: {}", self.inner.message);
        }
        self
    }

    /// Attaches further problems found in the same pass.
    pub fn with_related(mut self, related: Vec<SceneError>) -> Self {
        self.inner.related = related;
        self
    }

    /// The scene file as named on the command line (or `builtin:NAME`).
    pub fn file(&self) -> &str {
        &self.inner.file
    }

    /// 1-based line of the offending text; 0 when the error has no place in the text.
    pub fn line(&self) -> usize {
        self.inner.line
    }

    /// 1-based column (in characters) of the offending text; 0 when there is none.
    pub fn column(&self) -> usize {
        self.inner.column
    }

    /// What is wrong and what was expected.
    pub fn message(&self) -> &str {
        &self.inner.message
    }

    /// The help line, if any.
    pub fn help_text(&self) -> Option<&str> {
        self.inner.help.as_deref()
    }

    /// Byte range of the offending text, if any.
    pub fn span(&self) -> Option<Range<usize>> {
        self.inner.span.clone()
    }

    /// Further problems found in the same pass (not including this one).
    pub fn related_errors(&self) -> &[SceneError] {
        &self.inner.related
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.inner.line == 0 {
            write!(f, "{}: {}", self.inner.file, self.inner.message)
        } else {
            write!(
                f,
                "{}:{}:{}: {}",
                self.inner.file, self.inner.line, self.inner.column, self.inner.message
            )
        }
    }
}

impl std::error::Error for SceneError {}

impl Diagnostic for SceneError {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new("snowscape::scene"))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.inner
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.inner.source.as_ref().map(|s| s as &dyn SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let span = self.inner.span.clone()?;
        let label = (!self.inner.label.is_empty()).then(|| self.inner.label.clone());
        let span = SourceSpan::from(span.start..span.end.max(span.start));
        Some(Box::new(std::iter::once(
            LabeledSpan::new_primary_with_span(label, span),
        )))
    }

    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn Diagnostic> + 'a>> {
        if self.inner.related.is_empty() {
            None
        } else {
            Some(Box::new(
                self.inner.related.iter().map(|e| e as &dyn Diagnostic),
            ))
        }
    }
}

/// 1-based line and column (in characters) of byte offset `offset` in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text[line_start..offset].chars().count() + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_file_line_and_column() {
        let text: Arc<str> = Arc::from("a = 1\nbb = \"x\"\n");
        let e = SceneError::at("s.toml", &text, 11..14, "expected a number", "here");
        assert_eq!((e.line(), e.column()), (2, 6));
        assert_eq!(e.to_string(), "s.toml:2:6: expected a number");
        assert_eq!(SceneError::whole_file("f", "gone").to_string(), "f: gone");
    }

    #[test]
    fn columns_count_characters_not_bytes() {
        // "é" is two bytes; the value after it starts at column 6.
        assert_eq!(line_column("\"é\" = 1", 7), (1, 7));
        assert_eq!(line_column("x\né = 2", 6), (2, 4));
    }
}
