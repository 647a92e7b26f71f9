//! The generated module's type names: a model's type never takes a name the module
//! uses itself (its own items, the Rust and rayon preludes), whatever the model is
//! called. `tests/src/lib.rs` compiles models named `vec` and `now` to show it.

use proc_macro2::{TokenStream, TokenTree};
use stagger_dsl::codegen::names::{MODULE_CONSTS, TYPE_NAMES, type_name};
use stagger_dsl::schedule::Strategy;

/// Derive macros live in the macro namespace: a struct named `Debug` does not
/// shadow `#[derive(Debug)]`.
const DERIVES: &[&str] = &[
    "Debug",
    "Clone",
    "Copy",
    "Default",
    "PartialEq",
    "Eq",
    "Hash",
];

/// Every camel-case identifier of `tokens` not preceded by `::` (path segments
/// such as `rt::Model` name items outside the module) or `.` (fields), other than
/// the model's parameters (`Ec`: struct fields and locals, not types).
fn unqualified_types(tokens: TokenStream, params: &[String], out: &mut Vec<String>) {
    let mut colons = 0;
    let mut after_dot = false;
    for t in tokens {
        let dot = matches!(&t, TokenTree::Punct(p) if p.as_char() == '.');
        match t {
            TokenTree::Group(g) => {
                unqualified_types(g.stream(), params, out);
                colons = 0;
            }
            TokenTree::Punct(p) if p.as_char() == ':' => colons += 1,
            TokenTree::Ident(i) => {
                let s = i.to_string();
                let camel = s.starts_with(|c: char| c.is_ascii_uppercase())
                    && s.contains(|c: char| c.is_ascii_lowercase())
                    && !s.contains('_');
                if camel
                    && colons < 2
                    && !after_dot
                    && s != "Self"
                    && !DERIVES.contains(&s.as_str())
                    && !params.contains(&s)
                {
                    out.push(s);
                }
                colons = 0;
            }
            _ => colons = 0,
        }
        after_dot = dot;
    }
}

fn models() -> Vec<String> {
    let dir = format!("{}/../models", env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<String> = ["fracture.pf", "antiplane.pf"]
        .iter()
        .map(|f| format!("{dir}/{f}"))
        .collect();
    for e in std::fs::read_dir(format!("{dir}/../tests/fixtures/models")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "pf") {
            files.push(p.to_string_lossy().into_owned());
        }
    }
    files
}

/// If the generator starts using a new unqualified type name, this fails until the
/// name is in `TYPE_NAMES` (so that no model type can take it).
#[test]
fn every_type_name_of_a_generated_module_is_listed() {
    for file in models() {
        let text = std::fs::read_to_string(&file).unwrap();
        for strategy in [Strategy::Fused, Strategy::Recompute] {
            let c = stagger_dsl::compile(&file, &text, strategy).unwrap_or_else(|d| panic!("{d}"));
            let own = type_name(&c.program.decl.name);
            // The kernels of a solve are models of their own, each in its own module.
            let kernels: Vec<String> = c
                .solves
                .iter()
                .flat_map(|k| [&k.residual, &k.operator, &k.diagonal])
                .map(|k| type_name(&k.program.decl.name))
                .collect();
            let mut names = Vec::new();
            let params: Vec<String> = c
                .program
                .decl
                .params
                .iter()
                .map(|p| p.name.clone())
                .collect();
            unqualified_types(c.rust(None, None), &params, &mut names);
            assert!(
                names.contains(&own),
                "{file}: the model type {own} is not used"
            );
            for n in names {
                assert!(
                    n == own || kernels.contains(&n) || TYPE_NAMES.contains(&n.as_str()),
                    "{file} ({strategy:?}): the generated module uses `{n}` unqualified, \
                     which is not in codegen::names::TYPE_NAMES"
                );
            }
        }
    }
}

#[test]
fn a_model_never_takes_a_type_name_the_module_uses() {
    for n in TYPE_NAMES {
        // the snake-case model name whose camel case is `n`
        let mut snake = String::new();
        for (k, c) in n.chars().enumerate() {
            if c.is_ascii_uppercase() && k > 0 {
                snake.push('_');
            }
            snake.push(c.to_ascii_lowercase());
        }
        let ty = type_name(&snake);
        assert_eq!(ty, format!("{n}Model"), "model `{snake}`");
        assert!(!TYPE_NAMES.contains(&ty.as_str()));
    }
    assert_eq!(type_name("allen_cahn"), "AllenCahn");
}

/// The names after `const` or `static` at the module's top level and in its impls
/// (`const SLOT_USED: ...`), other than const generics (`const THERMAL: bool` in
/// a generic parameter list, which come after `<` or `,`).
fn declared_constants(tokens: TokenStream, out: &mut Vec<String>) {
    let tokens: Vec<TokenTree> = tokens.into_iter().collect();
    for (k, t) in tokens.iter().enumerate() {
        match t {
            TokenTree::Group(g) => declared_constants(g.stream(), out),
            TokenTree::Ident(i) if i == "const" || i == "static" => {
                // `<const X: bool, ...>` is a generic, `'static` a lifetime.
                let generic = k > 0
                    && matches!(&tokens[k - 1], TokenTree::Punct(p) if matches!(p.as_char(), '<' | ',' | '\''));
                if let (false, Some(TokenTree::Ident(name)), Some(TokenTree::Punct(p))) =
                    (generic, tokens.get(k + 1), tokens.get(k + 2))
                    && p.as_char() == ':'
                    && p.spacing() == proc_macro2::Spacing::Alone
                {
                    out.push(name.to_string());
                }
            }
            _ => {}
        }
    }
}

/// If the generator starts defining a new constant, this fails until the name is
/// in `MODULE_CONSTS` (so that no switch's const generic can take it).
#[test]
fn every_module_constant_is_reserved() {
    for file in models() {
        let text = std::fs::read_to_string(&file).unwrap();
        let c =
            stagger_dsl::compile(&file, &text, Strategy::Fused).unwrap_or_else(|d| panic!("{d}"));
        let switches: Vec<String> = c
            .program
            .decl
            .switches
            .iter()
            .map(|s| s.name.to_ascii_uppercase())
            .collect();
        let mut names = Vec::new();
        declared_constants(c.rust(None, None), &mut names);
        assert!(names.iter().any(|n| n == "SLOT_USED"), "{file}: {names:?}");
        for n in names {
            assert!(
                MODULE_CONSTS.contains(&n.as_str()) || switches.contains(&n),
                "{file}: the generated module defines the constant `{n}`, which is not in \
                 codegen::names::MODULE_CONSTS"
            );
        }
    }
}
