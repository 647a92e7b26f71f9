//! The TextMate grammar in `dsl/editor/` (syntax highlighting for `.pf` model files
//! in editors that read TextMate grammars: VS Code, Sublime Text, Zed, ...) stays in
//! step with the language: every keyword of `grammar.pest`, every builtin function
//! and every word of the shipped model files that the language reserves is
//! highlighted.

const TM: &str = include_str!("../editor/stagger.tmLanguage.json");
const PEST: &str = include_str!("../src/grammar.pest");

/// The words of the alternation `\\b(a|b|c)\\b` in the grammar's rule `name`.
fn alternation(rule: &str) -> Vec<String> {
    let start = TM
        .find(&format!("\"{rule}\""))
        .unwrap_or_else(|| panic!("no rule {rule}"));
    let m = TM[start..].find("\"match\"").unwrap() + start;
    let open = TM[m..].find('(').unwrap() + m + 1;
    let close = TM[open..].find(')').unwrap() + open;
    TM[open..close].split('|').map(str::to_string).collect()
}

/// The keywords of `grammar.pest`'s `keyword` rule.
fn pest_keywords() -> Vec<String> {
    let start = PEST.find("keyword    = @{").expect("the keyword rule");
    let body = &PEST[start..start + PEST[start..].find('}').unwrap()];
    body.split('"')
        .enumerate()
        .filter(|(k, _)| k % 2 == 1)
        .map(|(_, w)| w.to_string())
        .collect()
}

#[test]
fn every_keyword_of_the_language_is_highlighted() {
    let highlighted = alternation("keyword");
    let keywords = pest_keywords();
    assert!(keywords.len() > 20, "read {} keywords", keywords.len());
    for k in &keywords {
        assert!(
            highlighted.contains(k),
            "keyword `{k}` is not in the TextMate grammar"
        );
    }
    for h in &highlighted {
        assert!(
            keywords.contains(h),
            "`{h}` is highlighted but is no keyword"
        );
    }
}

#[test]
fn every_builtin_function_is_highlighted() {
    let names = alternation("operator-name");
    for f in [
        "tanh", "exp", "log", "sqrt", "abs", "sin", "cos", "min", "max", "step",
    ] {
        assert!(
            stagger_dsl::expr::Func::from_name(f).is_some(),
            "{f} is no function"
        );
        assert!(
            names.contains(&f.to_string()),
            "function `{f}` is not highlighted"
        );
    }
    for op in [
        "ddx", "ddy", "grad", "div", "sym_grad", "tr", "lap5", "lap9", "avg", "vec",
    ] {
        assert!(
            names.contains(&op.to_string()),
            "operator `{op}` is not highlighted"
        );
    }
}

#[test]
fn the_shipped_model_files_use_only_highlighted_keywords() {
    let keywords = pest_keywords();
    let highlighted = alternation("keyword");
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let mut files = vec![
        format!("{root}/models/fracture.pf"),
        format!("{root}/models/antiplane.pf"),
    ];
    for e in std::fs::read_dir(format!("{root}/tests/fixtures/models")).unwrap() {
        files.push(e.unwrap().path().display().to_string());
    }
    let mut seen = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for line in text.lines() {
            let code = line.split('#').next().unwrap();
            for w in code.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
                if keywords.iter().any(|k| k == w) {
                    seen += 1;
                    assert!(highlighted.iter().any(|h| h == w), "{f}: `{w}`");
                }
            }
        }
    }
    assert!(
        seen > 50,
        "only {seen} keywords seen in {} files",
        files.len()
    );
}
