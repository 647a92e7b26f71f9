//! Names: declaring them once, and what a name that is not declared may have
//! meant (the suggestion of an error message).

use super::*;

impl Expander<'_> {
    pub(super) fn define(&mut self, ident: &ast::Ident, sym: Symbol) {
        if BUILTIN_FUNCTIONS.contains(&ident.name.as_str()) || ident.name == "t" {
            self.error(
                Diagnostic::new(
                    ErrorKind::Duplicate,
                    ident.span,
                    format!("`{}` is a builtin name and cannot be redefined", ident.name),
                )
                .label("choose another name")
                .help(format!(
                    "the builtin names are {} and `t`",
                    BUILTIN_FUNCTIONS
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            );
            // The name still stands for what was declared, so that its uses add
            // no errors of their own (the model is refused anyway).
            self.names
                .entry(ident.name.clone())
                .or_insert((sym, ident.span));
            return;
        }
        if let Some((prev, prev_span)) = self.names.get(&ident.name) {
            let d = Diagnostic::new(
                ErrorKind::Duplicate,
                ident.span,
                format!("`{}` is defined twice", ident.name),
            )
            .label("second definition")
            .note(
                *prev_span,
                format!("first defined here as {}", prev.describe()),
            );
            self.error(d);
            return;
        }
        self.names.insert(ident.name.clone(), (sym, ident.span));
    }

    /// An unknown name, with the nearest declared name of the kind asked for (a
    /// function for a call, a switch for a condition, a field for an update) as a
    /// suggestion.
    pub(super) fn unknown(&self, ident: &ast::Ident, what: &str) -> Diagnostic {
        let mut d = Diagnostic::new(
            ErrorKind::UnknownName,
            ident.span,
            format!("unknown {what} `{}`", ident.name),
        )
        .label("not declared in this model");
        let fits = |sym: &Symbol| match what {
            "function" => matches!(sym, Symbol::Fn(_)),
            "switch" => matches!(sym, Symbol::Switch(_)),
            "field" => matches!(sym, Symbol::Field(_)),
            _ => !matches!(sym, Symbol::Fn(_) | Symbol::Switch(_)),
        };
        // A one-letter value is one edit from every other short name, which is
        // no hint: only the same letter in the other case is suggested.
        let one_letter = what != "function" && ident.name.chars().count() == 1;
        let declared = self
            .names
            .iter()
            .filter(|(_, (sym, _))| fits(sym))
            .map(|(n, _)| n.as_str())
            .filter(|n| !one_letter || n.eq_ignore_ascii_case(&ident.name));
        // The model's own names first; a builtin function only if none is close.
        let builtins = BUILTIN_FUNCTIONS
            .iter()
            .copied()
            .filter(|_| what == "function");
        if let Some(best) =
            closest(&ident.name, declared).or_else(|| closest(&ident.name, builtins))
        {
            d = d.help(format!("did you mean `{best}`?"));
        }
        d
    }
}

/// The declared name nearest to a misspelt one, if any is close: a few edits away
/// (one per three letters), or one that begins with it (`bound` for `bounded`).
/// Ties go to the alphabetically first, so the message does not depend on the
/// order of a hash map.
fn closest<'b>(name: &str, candidates: impl Iterator<Item = &'b str>) -> Option<&'b str> {
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = edit_distance(name, c);
        let prefix = name.len() >= 3 && c.starts_with(name);
        let close = d <= (name.len() / 3).max(1) || prefix;
        if close && best.is_none_or(|(bd, bc)| d < bd || (d == bd && c < bc)) {
            best = Some((d, c));
        }
    }
    best.map(|b| b.1)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}
