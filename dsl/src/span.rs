//! Byte spans into a model file and their line/column positions.

/// A half-open byte range `start..end` into the model source.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Span {
    /// Byte offset of the first byte.
    pub start: usize,
    /// Byte offset one past the last byte.
    pub end: usize,
}

impl Span {
    /// The span `start..end`.
    pub fn new(start: usize, end: usize) -> Self {
        Span { start, end }
    }

    /// The smallest span covering both.
    pub fn join(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }

    /// The same byte range as a pest span.
    pub fn from_pest(span: pest::Span<'_>) -> Span {
        Span::new(span.start(), span.end())
    }
}

/// A model file: its display name and its text.
#[derive(Clone, Debug)]
pub struct SourceFile {
    /// The name diagnostics print before line and column (`fracture.pf`).
    pub name: String,
    /// The whole text of the file.
    pub text: String,
}

impl SourceFile {
    /// A file with this display name and text.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        SourceFile {
            name: name.into(),
            text: text.into(),
        }
    }

    /// One-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |p| p + 1);
        // A byte order mark opening the file is not a column.
        let col = self.text[line_start..offset]
            .chars()
            .filter(|&c| !(line_start == 0 && c == '\u{FEFF}'))
            .count()
            + 1;
        (line, col)
    }

    /// The text of a one-based line, without its newline (nor the byte order mark
    /// that may open the file).
    pub fn line_text(&self, line: usize) -> &str {
        let text = self.text.strip_prefix('\u{FEFF}').unwrap_or(&self.text);
        text.lines().nth(line - 1).unwrap_or("")
    }

    /// The trimmed source line a span starts on, for comments in generated code.
    pub fn line_of(&self, span: Span) -> (usize, &str) {
        let (line, _) = self.line_col(span.start);
        (line, self.line_text(line).trim())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based() {
        let f = SourceFile::new("m.pf", "ab\ncdé f\n");
        assert_eq!(f.line_col(0), (1, 1));
        assert_eq!(f.line_col(3), (2, 1));
        // é is two bytes but one column
        let f_offset = f.text.find('f').unwrap();
        assert_eq!(f.line_col(f_offset), (2, 5));
        assert_eq!(f.line_text(2), "cdé f");
    }
}
