//! Model text to [`ast::Model`](crate::ast::Model) with the pest grammar in `grammar.pest`.

use crate::ast::*;
use crate::diagnostic::{Diagnostic, ErrorKind};
use crate::span::Span;
use pest::Parser;
use pest::iterators::Pair;

// pest_derive's generated `Rule::all_rules` carries no doc and cannot be given one.
#[allow(missing_docs)]
mod grammar {
    #[derive(pest_derive::Parser)]
    #[grammar = "grammar.pest"]
    pub struct ModelParser;
}
use grammar::{ModelParser, Rule};

/// Deepest nesting of parentheses and brackets the parser accepts: far beyond
/// any formula, and well within the stack of every stage after it.
pub const MAX_NESTING: usize = 64;

/// Deepest expression tree accepted (a sum of `n` terms is `n` deep).
pub const MAX_DEPTH: usize = 256;

/// Parses a model file. A syntax error stops parsing, so at most one is reported.
pub fn parse(text: &str) -> Result<Model, Diagnostic> {
    check_nesting(text)?;
    check_numbers(text)?;
    pest::set_error_detail(true);
    let mut pairs =
        ModelParser::parse(Rule::file, text).map_err(|e| syntax_error(e, text, true))?;
    let file = pairs.next().expect("the file rule always yields one pair");
    check_line_products(&file, text)?;
    check_repeated_clauses(&file)?;
    let mut inner = file.into_inner();
    let model_decl = inner
        .next()
        .expect("grammar: file starts with a model declaration");
    let mut m = model_decl.into_inner();
    let _kw = m.next();
    let name = ident(m.next().expect("grammar: model has a name"));
    let doc = m.next().map(doc_text);
    let mut items = Vec::new();
    for pair in inner {
        if pair.as_rule() == Rule::EOI {
            break;
        }
        items.push(item(pair));
    }
    for e in items.iter().flat_map(|i| i.exprs()) {
        check_depth(e)?;
    }
    Ok(Model { name, doc, items })
}

/// Refuses a factor that begins a line and so multiplies the line before
/// (`- V'(phi)` on one line, `g'(phi) (E - Ec)` on the next: an operator
/// forgotten at the line break reads as a product). Statements span lines
/// freely; a product across lines is written with `*`.
fn check_line_products(file: &Pair<Rule>, text: &str) -> Result<(), Diagnostic> {
    for p in file.clone().into_inner().flatten() {
        if p.as_rule() != Rule::juxtaposed {
            continue;
        }
        let start = p.as_span().start();
        let before = text[..start].trim_end_matches([' ', '\t', '\r']);
        if before.ends_with('\n') || before.is_empty() {
            let line_end = text[start..].find('\n').map_or(text.len(), |k| start + k);
            let first = text[start..line_end].trim_end();
            return Err(Diagnostic::new(
                ErrorKind::Syntax,
                Span::new(start, start + first.len().max(1)),
                "this line begins with a factor, which would multiply the line before",
            )
            .label("a product across a line break")
            .help("an operator missing at the end of the line before? To multiply, end that line with `*`"));
        }
    }
    Ok(())
}

/// Refuses a clause given twice on one update: a second `by` or `traction`
/// (each names one thing), or a second constraint of one kind under the same
/// guard (`clamp [1, 0]` then `clamp [0, 2]`), of which only one could be meant.
fn check_repeated_clauses(file: &Pair<Rule>) -> Result<(), Diagnostic> {
    for update in file.clone().into_inner().filter(|p| {
        matches!(
            p.as_rule(),
            Rule::update_decl | Rule::solve_decl | Rule::minimize_decl
        )
    }) {
        let mut seen: Vec<(Rule, String, Span)> = Vec::new();
        for c in update.into_inner() {
            let rule = c.as_rule();
            if !matches!(
                rule,
                Rule::by_clause
                    | Rule::traction_clause
                    | Rule::clamp_clause
                    | Rule::irreversible_clause
                    | Rule::hold_clause
            ) {
                continue;
            }
            let guard = c
                .clone()
                .into_inner()
                .find(|p| p.as_rule() == Rule::guard)
                .map(|g| g.as_str().split_whitespace().collect::<Vec<_>>().join(" "))
                .unwrap_or_default();
            let here = span(&c);
            if let Some((_, _, first)) = seen.iter().find(|(r, g, _)| *r == rule && *g == guard) {
                let word = c.as_str().split_whitespace().next().unwrap_or("");
                let same_guard = if guard.is_empty() {
                    ""
                } else {
                    " under the same guard"
                };
                return Err(Diagnostic::new(
                    ErrorKind::Invalid,
                    here,
                    format!("a second `{word}` clause on this update{same_guard}"),
                )
                .label("given again here")
                .note(*first, "first given here")
                .help("keep one; constraints under different switches take `if s` / `if not s`"));
            }
            seen.push((rule, guard, here));
        }
    }
    Ok(())
}

/// Refuses text nested deeper than [`MAX_NESTING`] before the recursive parser
/// sees it (comments and doc strings skipped).
fn check_nesting(text: &str) -> Result<(), Diagnostic> {
    let mut depth = 0usize;
    for (k, c) in code_chars(text) {
        match c {
            '(' | '[' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(Diagnostic::new(
                        ErrorKind::Syntax,
                        Span::new(k, k + 1),
                        format!("parentheses nested more than {MAX_NESTING} deep"),
                    )
                    .label("one level too many")
                    .help("name parts of the formula with `let`"));
                }
            }
            ')' | ']' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    Ok(())
}

/// Refuses a number written so that it reads as something else (comments and
/// doc strings skipped): `.2` (a number begins with a digit) and a number that
/// runs into a name, `0x` or `2pi`, which would multiply without a word.
fn check_numbers(text: &str) -> Result<(), Diagnostic> {
    let chars: Vec<(usize, char)> = code_chars(text).collect();
    let is_name = |c: char| c.is_ascii_alphanumeric() || c == '_';
    // The character at `p` if it follows the one before it in the text.
    let next_to = |p: usize| {
        chars
            .get(p)
            .filter(|(k, _)| p > 0 && chars[p - 1].0 + chars[p - 1].1.len_utf8() == *k)
            .map(|(_, c)| *c)
    };
    let digit_at = |p: usize| chars.get(p).is_some_and(|(_, c)| c.is_ascii_digit());
    let mut p = 0;
    while p < chars.len() {
        let (k, c) = chars[p];
        let after_name = next_to(p).is_some() && is_name(chars[p - 1].1);
        if c == '.' && digit_at(p + 1) && next_to(p + 1).is_some() && !after_name {
            let end = (p + 1..chars.len())
                .find(|&q| !digit_at(q) || next_to(q).is_none())
                .unwrap_or(chars.len());
            let digits: String = chars[p + 1..end].iter().map(|(_, c)| c).collect();
            return Err(Diagnostic::new(
                ErrorKind::Syntax,
                Span::new(k, k + 1 + digits.len()),
                "a number begins with a digit",
            )
            .label(format!("write `0.{digits}`")));
        }
        if c.is_ascii_digit() && !after_name {
            // The number: digits, a fraction, an exponent.
            let mut q = p + 1;
            let run = |q: &mut usize, ok: &dyn Fn(char) -> bool| {
                while next_to(*q).is_some_and(|c| ok(c)) {
                    *q += 1;
                }
            };
            run(&mut q, &|c| c.is_ascii_digit());
            if next_to(q) == Some('.') && digit_at(q + 1) && next_to(q + 1).is_some() {
                q += 1;
                run(&mut q, &|c| c.is_ascii_digit());
            }
            if matches!(next_to(q), Some('e' | 'E')) {
                let sign = usize::from(matches!(next_to(q + 1), Some('+' | '-')));
                if digit_at(q + 1 + sign) && next_to(q + 1 + sign).is_some() {
                    q += 1 + sign;
                    run(&mut q, &|c| c.is_ascii_digit());
                }
            }
            if next_to(q).is_some_and(|c| c.is_ascii_alphabetic() || c == '_') {
                let mut end = q;
                run(&mut end, &|c| is_name(c));
                let number: String = chars[p..q].iter().map(|(_, c)| c).collect();
                let name: String = chars[q..end].iter().map(|(_, c)| c).collect();
                let stop = chars[end - 1].0 + chars[end - 1].1.len_utf8();
                return Err(Diagnostic::new(
                    ErrorKind::Syntax,
                    Span::new(k, stop),
                    format!("the number `{number}` runs into the name `{name}`"),
                )
                .label("a number and a name with no space between")
                .help(format!(
                    "a product needs a space, `{number} {name}`; numbers are decimal (there is no `0x`)"
                )));
            }
            p = q;
            continue;
        }
        p += 1;
    }
    Ok(())
}

fn check_depth(e: &Expr) -> Result<(), Diagnostic> {
    let d = e.depth();
    if d > MAX_DEPTH {
        return Err(Diagnostic::new(
            ErrorKind::Syntax,
            e.span,
            format!("this expression nests {d} deep; at most {MAX_DEPTH}"),
        )
        .label("too deep")
        .help("a long sum or product nests one level per term: name parts of it with `let`"));
    }
    Ok(())
}

/// Parses a lone expression in the model language (scene files use these for
/// initial conditions). Spans are byte offsets into `text`.
pub fn parse_expression(text: &str) -> Result<Expr, Diagnostic> {
    check_nesting(text)?;
    check_numbers(text)?;
    pest::set_error_detail(true);
    let mut pairs =
        ModelParser::parse(Rule::expression, text).map_err(|e| syntax_error(e, text, false))?;
    let top = pairs.next().expect("the expression rule yields one pair");
    let e = expr(top.into_inner().next().expect("grammar: an expression"));
    check_depth(&e)?;
    Ok(e)
}

/// The diagnostic of a pest error in `text`, a whole model file (`file`) or a lone
/// expression of a scene.
fn syntax_error(e: pest::error::Error<Rule>, text: &str, file: bool) -> Diagnostic {
    let statement_help = |at: usize| {
        if file {
            statement_without_keyword(text, at)
        } else {
            None
        }
    };
    // One character, however many bytes it takes.
    let one = |p: usize| {
        (
            p,
            p + text
                .get(p..)
                .and_then(|r| r.chars().next())
                .map_or(1, char::len_utf8),
        )
    };
    let (start, end) = match e.location {
        pest::error::InputLocation::Pos(p) => one(p),
        pest::error::InputLocation::Span((s, t)) => (s, t),
    };
    // Pest reports the furthest position a *rule* was tried at; a statement that
    // fails at a literal (`param D 1`, missing `=`) then points at the statement's
    // start. The detailed attempts know the furthest position of any token: where
    // the text really stops making sense, and what would have fitted there.
    // The brackets of a family (`param D[3] = 1`, `update eta[i]' = ...`) are
    // optional wherever they may stand: what was missing is what comes after them.
    let brackets = |r: &Rule| {
        matches!(
            r,
            Rule::family_size | Rule::index_binder | Rule::member_number
        )
    };
    let only_brackets = matches!(&e.variant,
        pest::error::ErrorVariant::ParsingError { positives, .. }
            if !positives.is_empty() && positives.iter().all(brackets));
    if let Some(a) = e.parse_attempts()
        && (a.max_position > start || only_brackets)
    {
        let mut tokens: Vec<String> = a
            .expected_tokens()
            .iter()
            .map(|t| t.to_string())
            .filter(|t| PUNCTUATION.contains(&t.as_str()))
            .filter(|t| !(only_brackets && t == "["))
            .map(|t| format!("`{t}`"))
            .collect();
        tokens.sort();
        tokens.dedup();
        if !tokens.is_empty() {
            let (s, t) = one(a.max_position);
            let d = Diagnostic::new(ErrorKind::Syntax, Span::new(s, t), "syntax error")
                .label(format!("expected {}", join_or(&tokens)));
            if let Some(help) = prime_help(text, s, &tokens) {
                return d.help(help);
            }
            return match statement_help(s) {
                Some(help) => d.help(help),
                None => d,
            };
        }
    }
    let expected = match &e.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => {
            let others = positives.iter().any(|r| !brackets(r));
            let mut names: Vec<String> = positives
                .iter()
                .filter(|r| !(others && brackets(r)))
                .map(|r| rule_name(*r).to_string())
                .collect();
            names.sort();
            names.dedup();
            names
        }
        pest::error::ErrorVariant::CustomError { message } => vec![message.clone()],
    };
    let label = if expected.is_empty() {
        "unexpected text".to_string()
    } else {
        format!("expected {}", join_or(&expected))
    };
    let d = Diagnostic::new(ErrorKind::Syntax, Span::new(start, end), "syntax error").label(label);
    if let Some(help) = prime_help(text, start, &expected) {
        return d.help(help);
    }
    let d = match text.get(start..).and_then(|r| r.chars().next()) {
        Some(c) if !c.is_ascii() => d.help(format!(
            "`{c}` (U+{:04X}) is not part of the language: model files are plain ASCII outside comments and doc strings",
            c as u32
        )),
        Some('"') => d.help("a doc string opens and closes with `\"` on the same line"),
        Some('^') => d.help("a power of a power: write `(a^b)^c` or `a^(b^c)`"),
        // A name was expected and a reserved word stands there.
        _ if expected.iter().any(|e| e == "a name")
            && let Some(word) = KEYWORDS.iter().find(|k| word_at(text, start) == **k) =>
        {
            d.help(format!(
                "`{word}` is a keyword of the language and cannot be a name: choose another (`{word}_`, `my_{word}`)"
            ))
        }
        _ => match statement_help(start) {
            Some(help) => d.help(help),
            None => d,
        },
    };
    // The `(` open where parsing stopped, if no `)` later closes it.
    match unclosed_paren(&text[..start.min(text.len())]).filter(|&p| !closed_later(text, p)) {
        Some(p) => d.note(Span::new(p, p + 1), "this `(` is not closed"),
        None => d,
    }
}

/// The help where a prime is missing or out of place: `update u = ...` (an
/// update's left side is a rate) and `u' / 2` on a right-hand side (a prime
/// after a name is a model function's derivative, `g'(phi)`, and takes its
/// argument next).
fn prime_help(text: &str, at: usize, expected: &[String]) -> Option<&'static str> {
    let before = &text[..at.min(text.len())];
    let line = before.rsplit('\n').next().unwrap_or("").trim_start();
    match expected {
        [only] if only == "`'`" && line.starts_with("update") => Some(
            "an update's left side is the field's rate, `update u' = ...` (`u''` for a second-order field); a field without a time derivative is declared `equilibrium` and given by `solve ... for u` or `minimize E over u`",
        ),
        [only]
            if only == "`(`"
                && line.starts_with("update")
                && line.contains('=')
                && before.ends_with('\'') =>
        {
            Some(
                "a prime after a name is the derivative of a model function, `g'(phi)`, and takes its argument next; a field's rate cannot be read on a right-hand side",
            )
        }
        _ => None,
    }
}

/// The word (letters, digits, `_`) that starts at byte `at` of `text`.
fn word_at(text: &str, at: usize) -> &str {
    let rest = text.get(at..).unwrap_or("");
    let end = rest
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(rest.len());
    &rest[..end]
}

/// The reserved words of `grammar.pest` (its `keyword` rule).
const KEYWORDS: [&str; 30] = [
    "model",
    "grid",
    "spacing",
    "param",
    "const",
    "switch",
    "field",
    "input",
    "let",
    "energy",
    "fn",
    "update",
    "order",
    "velocity",
    "by",
    "clamp",
    "irreversible",
    "below",
    "hold",
    "until",
    "traction",
    "if",
    "then",
    "else",
    "not",
    "solve",
    "for",
    "equilibrium",
    "minimize",
    "over",
];

/// The help for a line that begins with a name where a statement was expected:
/// every statement starts with its keyword, and the text after the name says which
/// one was meant: `phi' = lap9(phi)` (`update` forgotten), `b = 2 a` or `e @ cell =
/// ...` (`let`). The error may stand at the name or just after it, since a name
/// after a finished expression first reads as a factor of it (`param a = 1` then
/// `b = 2 a`). A line that continues an expression or a declaration, or that
/// begins with a keyword (a misplaced clause), gets none; a first line that is not
/// the `model` statement gets its own.
fn statement_without_keyword(text: &str, start: usize) -> Option<String> {
    let start = start.min(text.len());
    let line_start = text[..start].rfind('\n').map_or(0, |k| k + 1);
    let line = &text[line_start..];
    let line = line.split('\n').next().unwrap_or("");
    let code = line.split('#').next().unwrap_or("");
    let indent = code.len() - code.trim_start_matches([' ', '\t', '\u{FEFF}']).len();
    let rest = &code[indent..];
    let name = word_at(rest, 0);
    let after_name = &rest[name.len()..];
    let primes = after_name.len() - after_name.trim_start_matches('\'').len();
    let after = after_name[primes..].trim_start_matches([' ', '\t']);
    let error_at = start - line_start;
    // The last character of code before this line (comments and doc strings
    // skipped); none on the file's first line of code.
    let last_before = code_chars(&text[..line_start])
        .map(|(_, c)| c)
        .filter(|c| !c.is_whitespace() && *c != '\u{FEFF}')
        .last();
    if last_before.is_none() && error_at == indent && name != "model" {
        return Some("a model file begins with `model NAME \"doc\"`".to_string());
    }
    if name.is_empty()
        || name.starts_with(|c: char| c.is_ascii_digit())
        || KEYWORDS.contains(&name)
        || error_at < indent
        || error_at > indent + (rest.len() - after.len())
        || unclosed_paren(&text[..start]).is_some()
    {
        return None;
    }
    // A line that continues an expression or a declaration (the code before it
    // ends with an operator, `(`, `,`, `=`, `:` or `@`) does not begin a statement.
    if last_before.is_some_and(|c| "+-*/^(,=:@".contains(c)) {
        return None;
    }
    let keywords = "every statement starts with a keyword: `param`, `const`, `switch`, `field`, `input`, `let`, `energy`, `fn` or `update`";
    let located = after.strip_prefix('@').is_some_and(|r| {
        let r = r.trim_start();
        Location::ALL.iter().any(|l| {
            r.strip_prefix(l.keyword())
                .is_some_and(|r| r.trim_start().starts_with('='))
        })
    });
    // `g(p) = ...`: parameters in parentheses, then `=`.
    let function = after.strip_prefix('(').is_some_and(|r| {
        r.find(')')
            .is_some_and(|close| r[close + 1..].trim_start().starts_with('='))
    });
    if primes > 0 && after.starts_with('=') {
        Some(format!(
            "{keywords}; an equation of motion is `update {}`",
            rest.trim_end()
        ))
    } else if primes == 0 && function {
        Some(format!(
            "{keywords}; a function is `fn {}`",
            rest.trim_end()
        ))
    } else if primes == 0 && (after.starts_with('=') || located) {
        Some(format!(
            "{keywords}; a derived value is `let {}`",
            rest.trim_end()
        ))
    } else if error_at == indent {
        Some(keywords.to_string())
    } else {
        None
    }
}

/// Whether the `(` at `open` is matched by a `)` somewhere after it.
fn closed_later(text: &str, open: usize) -> bool {
    let mut depth = 0i64;
    for (_, c) in code_chars(&text[open..]) {
        match c {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return true;
                }
            }
            _ => {}
        }
    }
    false
}

/// The grammar's punctuation: what a statement may lack where it stops parsing.
const PUNCTUATION: &[&str] = &["=", ",", ":", "(", ")", "[", "]", "@", "^", "/", "d("];

/// The characters of `text` outside comments (`#` to the end of the line) and
/// doc strings (`"` to the next `"` or the end of the line), with their offsets.
fn code_chars(text: &str) -> impl Iterator<Item = (usize, char)> + '_ {
    let mut chars = text.char_indices();
    std::iter::from_fn(move || {
        loop {
            let (k, c) = chars.next()?;
            let end = match c {
                '#' => |c: char| c == '\n',
                '"' => |c: char| c == '"' || c == '\n',
                _ => return Some((k, c)),
            };
            for (_, c) in chars.by_ref() {
                if end(c) {
                    break;
                }
            }
        }
    })
}

/// The innermost `(` of `text` left open (comments and doc strings skipped).
fn unclosed_paren(text: &str) -> Option<usize> {
    let mut open = Vec::new();
    for (k, c) in code_chars(text) {
        match c {
            '(' => open.push(k),
            ')' => {
                open.pop();
            }
            _ => {}
        }
    }
    open.pop()
}

fn join_or(names: &[String]) -> String {
    match names {
        [] => String::new(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} or {}", rest.join(", "), last),
    }
}

fn rule_name(rule: Rule) -> &'static str {
    match rule {
        Rule::ident => "a name",
        Rule::number => "a number",
        Rule::expr
        | Rule::sum
        | Rule::term
        | Rule::unary
        | Rule::power
        | Rule::postfix
        | Rule::primary => "an expression",
        Rule::add_op | Rule::mul_op => "an operator",
        Rule::location => "a location (vertex, cell, xedge, yedge)",
        Rule::rank => "a rank (scalar, vector, sym_tensor)",
        Rule::order => "`order N`",
        Rule::primes => "`'`",
        Rule::doc => "a doc string",
        Rule::EOI => "the end of the file",
        Rule::kw_model => "`model`",
        Rule::kw_then => "`then`",
        Rule::kw_spacing => "`spacing`",
        Rule::kw_below => "`below`",
        Rule::kw_until => "`until`",
        Rule::kw_by
        | Rule::kw_clamp
        | Rule::kw_irreversible
        | Rule::kw_hold
        | Rule::kw_traction => "a clause (by, clamp, irreversible, hold, traction)",
        Rule::component_name => "a component (x, y, xx, xy, yx, yy)",
        Rule::family_size => "`[N]` (a family of N)",
        Rule::index_binder => "`[i]` (one per member)",
        Rule::member_number => "`[N]` (one member)",
        Rule::index_arg => "an index or a whole number",
        Rule::index_cmp => "`!=`, `<` or `>`",
        Rule::member_values => "`[v1, v2, ...]`",
        Rule::grid_decl
        | Rule::param_decl
        | Rule::const_decl
        | Rule::switch_decl
        | Rule::field_decl
        | Rule::input_decl
        | Rule::let_decl
        | Rule::energy_decl
        | Rule::fn_decl
        | Rule::update_decl
        | Rule::solve_decl
        | Rule::minimize_decl => {
            "a statement (grid, param, const, switch, field, input, let, energy, fn, update, solve, minimize)"
        }
        Rule::kw_for => "`for FIELD`",
        Rule::kw_over => "`over FIELD`",
        Rule::equilibrium => "`equilibrium`",
        Rule::by_clause
        | Rule::clamp_clause
        | Rule::irreversible_clause
        | Rule::hold_clause
        | Rule::traction_clause => "a clause (by, clamp, irreversible, hold, traction)",
        _ => "more input",
    }
}

fn span(pair: &Pair<Rule>) -> Span {
    Span::from_pest(pair.as_span())
}

fn ident(pair: Pair<Rule>) -> Ident {
    debug_assert_eq!(pair.as_rule(), Rule::ident);
    Ident {
        name: pair.as_str().to_string(),
        span: span(&pair),
    }
}

/// A family's size `[N]` or a member's index `[i]`: a whole number or a name.
fn index_arg(pair: Pair<Rule>) -> IndexArg {
    let inner = pair
        .into_inner()
        .next()
        .expect("grammar: brackets hold a number or a name");
    match inner.as_rule() {
        Rule::ident => IndexArg::Name(ident(inner)),
        Rule::index_arg => index_arg(inner),
        // Too many digits for a u32: a size or member no family has.
        _ => IndexArg::Number(inner.as_str().parse().unwrap_or(u32::MAX), span(&inner)),
    }
}

/// The index name of `[i]` after a `let`'s name or an update's target.
fn binder(pair: Pair<Rule>) -> Ident {
    ident(
        pair.into_inner()
            .next()
            .expect("grammar: an index binder names its index"),
    )
}

/// `eta` or `eta[i]` (an `indexed`): the name and the member, if any.
fn member(pair: Pair<Rule>) -> (Ident, Option<IndexArg>) {
    if pair.as_rule() == Rule::ident {
        return (ident(pair), None);
    }
    let mut parts = pair.into_inner();
    let name = ident(parts.next().expect("grammar: an indexed name"));
    let index = parts.next().map(index_arg);
    (name, index)
}

fn doc_text(pair: Pair<Rule>) -> String {
    let s = pair.as_str();
    s[1..s.len() - 1].to_string()
}

fn condition(pair: Pair<Rule>) -> Condition {
    let sp = span(&pair);
    let mut negated = false;
    let mut switch = None;
    for p in pair.into_inner() {
        match p.as_rule() {
            Rule::negation => negated = true,
            Rule::ident => switch = Some(ident(p)),
            _ => {}
        }
    }
    Condition {
        negated,
        switch: switch.expect("grammar: a condition names a switch"),
        span: sp,
    }
}

fn guard(pair: Pair<Rule>) -> Condition {
    let c = pair.into_inner().find(|p| p.as_rule() == Rule::condition);
    condition(c.expect("grammar: a guard has a condition"))
}

fn location(pair: Pair<Rule>) -> (Location, Span) {
    let sp = span(&pair);
    let loc = match pair.as_str() {
        "vertex" => Location::Vertex,
        "cell" => Location::Cell,
        "xedge" => Location::XEdge,
        _ => Location::YEdge,
    };
    (loc, sp)
}

fn at_location(pair: Pair<Rule>) -> (Location, Span) {
    location(
        pair.into_inner()
            .next()
            .expect("grammar: @ is followed by a location"),
    )
}

fn rank(pair: Pair<Rule>) -> Rank {
    match pair.as_str() {
        "scalar" => Rank::Scalar,
        "vector" => Rank::Vector,
        _ => Rank::SymTensor,
    }
}

/// Skips keyword tokens, which carry no information once the rule is known.
fn significant(pair: Pair<Rule>) -> impl Iterator<Item = Pair<Rule>> {
    pair.into_inner().filter(|p| !is_keyword(p.as_rule()))
}

fn is_keyword(rule: Rule) -> bool {
    use Rule::*;
    matches!(
        rule,
        kw_model
            | kw_grid
            | kw_spacing
            | kw_param
            | kw_const
            | kw_switch
            | kw_field
            | kw_input
            | kw_let
            | kw_energy
            | kw_fn
            | kw_update
            | kw_order
            | kw_velocity
            | kw_by
            | kw_clamp
            | kw_irreversible
            | kw_below
            | kw_hold
            | kw_traction
            | kw_until
            | kw_if
            | kw_then
            | kw_else
            | kw_not
            | kw_solve
            | kw_for
            | kw_equilibrium
            | kw_minimize
            | kw_over
    )
}

fn item(pair: Pair<Rule>) -> Item {
    let sp = span(&pair);
    let rule = pair.as_rule();
    let mut parts = significant(pair);
    match rule {
        Rule::grid_decl => {
            let dx = ident(parts.next().unwrap());
            let dy = ident(parts.next().unwrap());
            Item::Grid { dx, dy, span: sp }
        }
        Rule::param_decl | Rule::const_decl => {
            let name = ident(parts.next().unwrap());
            let mut parts = parts.peekable();
            let count = parts
                .next_if(|p| p.as_rule() == Rule::family_size)
                .map(index_arg);
            let value_pair = parts.next().unwrap();
            let each: Vec<Expr> = if value_pair.as_rule() == Rule::member_values {
                value_pair.clone().into_inner().map(expr).collect()
            } else {
                Vec::new()
            };
            let value = match each.first() {
                Some(first) => first.clone(),
                None => expr(value_pair),
            };
            let doc = parts.next().map(doc_text);
            if rule == Rule::param_decl {
                Item::Param {
                    name,
                    count,
                    default: value,
                    each,
                    doc,
                }
            } else {
                Item::Const {
                    name,
                    count,
                    value,
                    each,
                    doc,
                }
            }
        }
        Rule::switch_decl => {
            let name = ident(parts.next().unwrap());
            let doc = parts.next().map(doc_text);
            Item::Switch { name, doc }
        }
        Rule::field_decl => {
            let name = ident(parts.next().unwrap());
            let mut parts = parts.peekable();
            let count = parts
                .next_if(|p| p.as_rule() == Rule::family_size)
                .map(index_arg);
            let rank = rank(parts.next().unwrap());
            let (location, _) = at_location(parts.next().unwrap());
            let order_pair = parts.next().unwrap();
            let order_span = span(&order_pair);
            let order = if order_pair.as_rule() == Rule::equilibrium {
                0
            } else {
                significant(order_pair)
                    .next()
                    .unwrap()
                    .as_str()
                    .parse()
                    .unwrap_or(u32::MAX)
            };
            let mut decl = FieldDecl {
                name,
                count,
                rank,
                location,
                order,
                order_span,
                velocity: None,
                guard: None,
                doc: None,
                span: sp,
            };
            for p in parts {
                match p.as_rule() {
                    Rule::velocity => decl.velocity = significant(p).next().map(ident),
                    Rule::guard => decl.guard = Some(guard(p)),
                    Rule::doc => decl.doc = Some(doc_text(p)),
                    _ => {}
                }
            }
            Item::Field(decl)
        }
        Rule::input_decl => {
            let name = ident(parts.next().unwrap());
            let mut parts = parts.peekable();
            let count = parts
                .next_if(|p| p.as_rule() == Rule::family_size)
                .map(index_arg);
            let rank = rank(parts.next().unwrap());
            let (location, _) = at_location(parts.next().unwrap());
            let mut decl = InputDecl {
                name,
                count,
                rank,
                location,
                noise: false,
                guard: None,
                doc: None,
                span: sp,
            };
            for p in parts {
                match p.as_rule() {
                    Rule::noise => decl.noise = true,
                    Rule::guard => decl.guard = Some(guard(p)),
                    Rule::doc => decl.doc = Some(doc_text(p)),
                    _ => {}
                }
            }
            Item::Input(decl)
        }
        Rule::let_decl | Rule::energy_decl => {
            let name = ident(parts.next().unwrap());
            let mut index = None;
            let mut location = None;
            let mut value = None;
            for p in parts {
                match p.as_rule() {
                    Rule::index_binder => index = Some(binder(p)),
                    Rule::at_location => location = Some(at_location(p)),
                    Rule::expr => value = Some(expr(p)),
                    _ => {}
                }
            }
            Item::Let(LetDecl {
                name,
                index,
                location,
                expr: value.unwrap(),
                is_energy: rule == Rule::energy_decl,
                span: sp,
            })
        }
        Rule::fn_decl => {
            let name = ident(parts.next().unwrap());
            let mut params = Vec::new();
            let mut body = None;
            for p in parts {
                match p.as_rule() {
                    Rule::ident => params.push(ident(p)),
                    Rule::expr => body = Some(expr(p)),
                    _ => {}
                }
            }
            Item::Fn(FnDecl {
                name,
                params,
                body: body.unwrap(),
                span: sp,
            })
        }
        Rule::update_decl => {
            let target_pair = parts.next().unwrap();
            let target_span = span(&target_pair);
            let mut t = target_pair.into_inner();
            let target = ident(t.next().unwrap());
            let mut t = t.peekable();
            let index = t.next_if(|p| p.as_rule() == Rule::index_binder).map(binder);
            let member = t
                .next_if(|p| p.as_rule() == Rule::member_number)
                .map(index_arg);
            let order = t.next().map_or(0, |p| p.as_str().len() as u32);
            let value = expr(parts.next().unwrap());
            let mut decl = UpdateDecl {
                target,
                index,
                member,
                order,
                target_span,
                expr: value,
                integrator: None,
                constraints: Vec::new(),
                traction: None,
                span: sp,
            };
            for p in parts {
                constraint_or_by(p, &mut decl);
            }
            Item::Update(decl)
        }
        Rule::solve_decl | Rule::minimize_decl => {
            let lhs = expr(parts.next().unwrap());
            let rhs = (rule == Rule::solve_decl).then(|| expr(parts.next().unwrap()));
            let target = ident(parts.next().unwrap());
            let mut decl = SolveDecl {
                equation_span: lhs.span.join(target.span),
                target,
                lhs,
                rhs,
                method: None,
                traction: None,
                span: sp,
            };
            for p in parts {
                let rule = p.as_rule();
                let name = significant(p).next().map(ident);
                match rule {
                    Rule::by_clause => decl.method = name,
                    _ => decl.traction = name,
                }
            }
            Item::Solve(decl)
        }
        r => unreachable!("grammar: unexpected statement rule {r:?}"),
    }
}

fn constraint_or_by(pair: Pair<Rule>, decl: &mut UpdateDecl) {
    let sp = span(&pair);
    let rule = pair.as_rule();
    let mut parts = significant(pair);
    let mut exprs = Vec::new();
    let mut guard_cond = None;
    if rule == Rule::by_clause {
        decl.integrator = parts.next().map(ident);
        return;
    }
    if rule == Rule::traction_clause {
        decl.traction = parts.next().map(ident);
        return;
    }
    for p in parts {
        match p.as_rule() {
            Rule::expr => exprs.push(expr(p)),
            Rule::guard => guard_cond = Some(guard(p)),
            _ => {}
        }
    }
    let mut exprs = exprs.into_iter();
    let kind = match rule {
        Rule::clamp_clause => ConstraintKind::Clamp {
            lo: exprs.next().unwrap(),
            hi: exprs.next().unwrap(),
        },
        Rule::irreversible_clause => ConstraintKind::Irreversible {
            below: exprs.next().unwrap(),
        },
        _ => ConstraintKind::HoldUntil {
            time: exprs.next().unwrap(),
        },
    };
    decl.constraints.push(Constraint {
        kind,
        guard: guard_cond,
        span: sp,
    });
}

fn expr(pair: Pair<Rule>) -> Expr {
    let sp = span(&pair);
    match pair.as_rule() {
        Rule::expr | Rule::juxtaposed | Rule::primary => expr(pair.into_inner().next().unwrap()),
        Rule::if_expr => {
            let mut parts = significant(pair);
            let cond = condition(parts.next().unwrap());
            let then = Box::new(expr(parts.next().unwrap()));
            let otherwise = parts.next().map(|p| Box::new(expr(p)));
            Expr {
                kind: ExprKind::If {
                    cond,
                    then,
                    otherwise,
                },
                span: sp,
            }
        }
        Rule::sum => {
            let mut parts = pair.into_inner();
            let mut acc = expr(parts.next().unwrap());
            while let Some(op) = parts.next() {
                let rhs = expr(parts.next().unwrap());
                let op = if op.as_str() == "+" {
                    BinOp::Add
                } else {
                    BinOp::Sub
                };
                let s = acc.span.join(rhs.span);
                acc = Expr {
                    kind: ExprKind::Binary(op, Box::new(acc), Box::new(rhs)),
                    span: s,
                };
            }
            acc
        }
        Rule::term => {
            let mut parts = pair.into_inner().peekable();
            let mut acc = expr(parts.next().unwrap());
            while let Some(p) = parts.next() {
                let (op, rhs) = match p.as_rule() {
                    Rule::mul_op => {
                        let op = if p.as_str() == "*" {
                            BinOp::Mul
                        } else {
                            BinOp::Div
                        };
                        (op, expr(parts.next().unwrap()))
                    }
                    _ => (BinOp::Mul, expr(p)),
                };
                let s = acc.span.join(rhs.span);
                acc = Expr {
                    kind: ExprKind::Binary(op, Box::new(acc), Box::new(rhs)),
                    span: s,
                };
            }
            acc
        }
        Rule::unary | Rule::exponent => {
            let parts: Vec<_> = pair.into_inner().collect();
            let negs = parts.iter().filter(|p| p.as_rule() == Rule::neg).count();
            let mut e = expr(parts.last().unwrap().clone());
            for _ in 0..negs {
                e = Expr {
                    kind: ExprKind::Neg(Box::new(e)),
                    span: sp,
                };
            }
            e
        }
        Rule::power => {
            let mut parts = pair.into_inner();
            let base = expr(parts.next().unwrap());
            match parts.next() {
                None => base,
                Some(exp) => Expr {
                    kind: ExprKind::Pow(Box::new(base), Box::new(expr(exp))),
                    span: sp,
                },
            }
        }
        Rule::postfix => {
            let mut parts = pair.into_inner();
            let mut e = expr(parts.next().unwrap());
            for c in parts {
                let name_pair = c.into_inner().next().unwrap();
                let comp = Ident {
                    name: name_pair.as_str().to_string(),
                    span: span(&name_pair),
                };
                let s = e.span.join(comp.span);
                e = Expr {
                    kind: ExprKind::Component(Box::new(e), comp),
                    span: s,
                };
            }
            e
        }
        Rule::number => Expr {
            kind: ExprKind::Number(pair.as_str().parse().unwrap_or(f64::NAN)),
            span: sp,
        },
        Rule::ident => Expr {
            kind: ExprKind::Name(ident(pair)),
            span: sp,
        },
        Rule::paren => {
            let inner = expr(pair.into_inner().next().unwrap());
            Expr {
                kind: inner.kind,
                span: sp,
            }
        }
        Rule::derivative | Rule::variation => {
            let rule = pair.as_rule();
            let mut parts = pair.into_inner();
            let of = Box::new(expr(parts.next().unwrap()));
            let (wrt, wrt_index) = member(parts.next().unwrap());
            let kind = if rule == Rule::derivative {
                ExprKind::Derivative { of, wrt, wrt_index }
            } else {
                ExprKind::Variation { of, wrt, wrt_index }
            };
            Expr { kind, span: sp }
        }
        Rule::indexed => {
            let (name, index) = member(pair);
            Expr {
                kind: ExprKind::Indexed {
                    name,
                    index: index.expect("grammar: an indexed name has an index"),
                },
                span: sp,
            }
        }
        Rule::sum_over => {
            let mut parts = pair.into_inner();
            let index = ident(parts.next().unwrap());
            let mut only = None;
            let mut body = None;
            while let Some(p) = parts.next() {
                match p.as_rule() {
                    Rule::index_cmp => {
                        let cmp = match p.as_str() {
                            "!=" => IndexCmp::Ne,
                            "<" => IndexCmp::Lt,
                            _ => IndexCmp::Gt,
                        };
                        only = Some((cmp, ident(parts.next().unwrap())));
                    }
                    _ => body = Some(Box::new(expr(p))),
                }
            }
            Expr {
                kind: ExprKind::Sum {
                    index,
                    only,
                    body: body.expect("grammar: a sum has a body"),
                },
                span: sp,
            }
        }
        Rule::call => {
            let mut parts = pair.into_inner();
            let mut head = parts.next().unwrap().into_inner();
            let name = ident(head.next().unwrap());
            let primes = head.next().map_or(0, |p| p.as_str().len() as u32);
            let args = parts.map(expr).collect();
            Expr {
                kind: ExprKind::Call { name, primes, args },
                span: sp,
            }
        }
        r => unreachable!("grammar: unexpected expression rule {r:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_expr(src: &str) -> Expr {
        let text = format!("model m\nlet a = {src}\n");
        let m = parse(&text).unwrap_or_else(|d| panic!("{d:?}"));
        match m.items.into_iter().next().unwrap() {
            Item::Let(l) => l.expr,
            _ => unreachable!(),
        }
    }

    /// Prints an expression fully parenthesised, to check precedence.
    fn show(e: &Expr) -> String {
        match &e.kind {
            ExprKind::Number(v) => format!("{v}"),
            ExprKind::Name(n) => n.name.clone(),
            ExprKind::Component(b, c) => format!("{}.{}", show(b), c.name),
            ExprKind::Neg(b) => format!("(-{})", show(b)),
            ExprKind::Binary(op, a, b) => {
                let o = match op {
                    BinOp::Add => "+",
                    BinOp::Sub => "-",
                    BinOp::Mul => "*",
                    BinOp::Div => "/",
                };
                format!("({} {o} {})", show(a), show(b))
            }
            ExprKind::Pow(a, b) => format!("({}^{})", show(a), show(b)),
            ExprKind::Call { name, primes, args } => format!(
                "{}{}({})",
                name.name,
                "'".repeat(*primes as usize),
                args.iter().map(show).collect::<Vec<_>>().join(", ")
            ),
            ExprKind::Derivative { of, wrt, .. } => format!("d({})/d({})", show(of), wrt.name),
            ExprKind::Variation { of, wrt, .. } => {
                format!("delta({})/delta({})", show(of), wrt.name)
            }
            ExprKind::Indexed { name, index } => match index {
                IndexArg::Number(k, _) => format!("{}[{k}]", name.name),
                IndexArg::Name(i) => format!("{}[{}]", name.name, i.name),
            },
            ExprKind::Sum { index, only, body } => format!(
                "sum({}{}, {})",
                index.name,
                only.as_ref().map_or(String::new(), |(c, i)| format!(
                    " {} {}",
                    match c {
                        IndexCmp::Ne => "!=",
                        IndexCmp::Lt => "<",
                        IndexCmp::Gt => ">",
                    },
                    i.name
                )),
                show(body)
            ),
            ExprKind::If {
                cond,
                then,
                otherwise,
            } => format!(
                "if {}{} then {} else {}",
                if cond.negated { "not " } else { "" },
                cond.switch.name,
                show(then),
                otherwise.as_ref().map_or("0".into(), |o| show(o))
            ),
        }
    }

    #[test]
    fn juxtaposition_multiplies_left_to_right() {
        assert_eq!(
            show(&parse_expr("mu/2 g'(phi) (E - Ec)")),
            "(((mu / 2) * g'(phi)) * (E - Ec))"
        );
        assert_eq!(
            show(&parse_expr("4 p^3 - 3 p^4")),
            "((4 * (p^3)) - (3 * (p^4)))"
        );
        assert_eq!(show(&parse_expr("D lap9(phi)")), "(D * lap9(phi))");
    }

    #[test]
    fn unary_minus_binds_looser_than_power() {
        assert_eq!(show(&parse_expr("-x^2")), "(-(x^2))");
        assert_eq!(show(&parse_expr("x^-2")), "(x^(-2))");
        assert_eq!(show(&parse_expr("a -b")), "(a - b)");
        assert_eq!(show(&parse_expr("a * -b")), "(a * (-b))");
    }

    #[test]
    fn components_derivatives_and_conditionals() {
        assert_eq!(show(&parse_expr("2 eps.xy^2")), "(2 * (eps.xy^2))");
        assert_eq!(show(&parse_expr("d(E)/d(eps)")), "d(E)/d(eps)");
        assert_eq!(
            show(&parse_expr("a - (if not s then b c)")),
            "(a - if not s then (b * c) else 0)"
        );
    }

    #[test]
    fn a_call_needs_its_parenthesis_right_after_the_name() {
        assert_eq!(show(&parse_expr("g (phi)")), "(g * phi)");
    }

    #[test]
    fn statements_span_lines_and_take_clauses() {
        let m = parse(
            "model m \"doc\"\ngrid spacing dx, dy\nfield phi: scalar @ cell, order 1 \"phase\"\n\
             update phi' = lap9(phi)\n  - phi\n  by forward_euler\n  clamp [0, 1]\n  irreversible below 0.5 if heal\n  hold until t0\n",
        )
        .unwrap();
        assert_eq!(m.doc.as_deref(), Some("doc"));
        let Item::Update(u) = &m.items[2] else {
            panic!()
        };
        assert_eq!(u.order, 1);
        assert_eq!(u.integrator.as_ref().unwrap().name, "forward_euler");
        assert_eq!(u.constraints.len(), 3);
        assert!(u.constraints[1].guard.is_some());
    }

    #[test]
    fn a_syntax_error_at_a_non_ascii_character_renders() {
        let text = "model m\nparam λ = 1\n";
        let e = parse(text).unwrap_err();
        let file = crate::span::SourceFile::new("m.pf", text);
        assert!(e.render(&file).contains("m.pf:2:7"), "{}", e.render(&file));
    }

    #[test]
    fn a_byte_order_mark_is_skipped_and_positions_stay_right() {
        let text = "\u{FEFF}model m\nfield phi: scalar @ cell, order 1\nupdate phi' = lap5(phi)\n";
        assert_eq!(parse(text).unwrap().name.name, "m");
        let bad = "\u{FEFF}model m\nparam a 1\n";
        let e = parse(bad).unwrap_err();
        let file = crate::span::SourceFile::new("m.pf", bad);
        assert!(e.render(&file).contains("m.pf:2:9"), "{}", e.render(&file));
        // On the first line the mark is no column: the name expected at 7.
        let bad = "\u{FEFF}model 1\n";
        let e = parse(bad).unwrap_err();
        let file = crate::span::SourceFile::new("m.pf", bad);
        assert!(e.render(&file).contains("m.pf:1:7"), "{}", e.render(&file));
    }

    #[test]
    fn the_keyword_list_is_the_grammars() {
        let grammar = include_str!("grammar.pest");
        let rule = &grammar[grammar.find("keyword    = @{").unwrap()..];
        let rule = &rule[..rule.find('}').unwrap()];
        let mut words: Vec<&str> = rule.split('"').skip(1).step_by(2).collect();
        words.sort_unstable();
        let mut ours = KEYWORDS.to_vec();
        ours.sort_unstable();
        assert_eq!(words, ours);
    }

    /// The help of the syntax error in a model file (empty if none).
    fn help_of(text: &str) -> String {
        parse(text).unwrap_err().help.unwrap_or_default()
    }

    #[test]
    fn a_statement_without_its_keyword_is_named() {
        let phi = "model m\nfield phi: scalar @ cell, order 1\n";
        let help = help_of(&format!("{phi}phi' = lap5(phi)\n"));
        assert!(help.contains("`update phi' = lap5(phi)`"), "{help}");
        let help = help_of("model m\nparam a = 1\nb = 2 a\n");
        assert!(help.contains("`let b = 2 a`"), "{help}");
        let help = help_of(&format!("{phi}e @ cell = 2 phi\n"));
        assert!(help.contains("`let e @ cell = 2 phi`"), "{help}");
        // A comment is not part of the equation suggested.
        let help = help_of(&format!("{phi}phi' = lap5(phi) # rate\n"));
        assert!(help.contains("`update phi' = lap5(phi)`"), "{help}");
        // A first line that is not the model statement.
        for text in [
            "\u{FEFF}modle m\n",
            "grid spacing dx, dy\n",
            "# a comment\nmodle m\n",
        ] {
            let help = help_of(text);
            assert!(help.contains("begins with `model"), "{text:?}: {help}");
        }
        // A line that continues an expression (also with a prime, or after `:`)
        // or begins with a clause is not a statement.
        for text in [
            "model m\nlet e = 1 +\n  g' (phi)\n",
            "model m\nparam a = 1\n  g' (phi)\n",
            "model m\nfield phi:\n  scalr @ cell, order 1\n",
            "model m\nfield phi: scalar @ cell, order 1\n  clamp 0, 1\n",
        ] {
            assert_eq!(help_of(text), "", "{text:?}");
        }
        // A scene's expression is not a model file.
        for text in ["phi = 0.5", ".5"] {
            let e = parse_expression(text).unwrap_err();
            assert_eq!(e.help, None, "{e:?}");
        }
    }

    #[test]
    fn syntax_errors_point_at_the_offending_text() {
        let e = parse("model m\nlet a = (b + \n").unwrap_err();
        assert_eq!(e.kind, ErrorKind::Syntax);
        assert!(e.label.contains("expression"), "{}", e.label);
    }
}
