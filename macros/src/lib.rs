//! `model!`: compiles a stagger model file into Rust kernels at build time.
//!
//! ```ignore
//! stagger_macros::model!("models/fracture.pf");
//! // optional: a schedule by name and a module name of your own
//! stagger_macros::model!("models/fracture.pf", schedule = "recompute", module = "fracture_plain");
//! ```
//!
//! The path is looked up relative to the file containing the invocation, then to the
//! crate root, then to the directories above it (the workspace root). The expansion
//! is a module named after the model (see `stagger_dsl::codegen`); it includes the
//! file's bytes so that Cargo rebuilds when the model changes. A model with errors
//! expands to `compile_error!`s showing the file, line, column and a caret; this
//! macro never panics. The generated code refers to `::stagger_runtime`, which the
//! invoking crate must depend on.

#![warn(missing_docs)]
use proc_macro::TokenStream;
use proc_macro2::Span;
use quote::quote;
use std::path::{Path, PathBuf};
use syn::parse::{Parse, ParseStream};
use syn::{LitStr, Token};

struct Args {
    path: LitStr,
    schedule: Option<LitStr>,
    module: Option<LitStr>,
}

impl Parse for Args {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let path: LitStr = input.parse()?;
        let mut args = Args {
            path,
            schedule: None,
            module: None,
        };
        while !input.is_empty() {
            input.parse::<Token![,]>()?;
            if input.is_empty() {
                break;
            }
            let key: syn::Ident = input.parse()?;
            input.parse::<Token![=]>()?;
            let value: LitStr = input.parse()?;
            match key.to_string().as_str() {
                "schedule" => args.schedule = Some(value),
                "module" => args.module = Some(value),
                other => {
                    return Err(syn::Error::new(
                        key.span(),
                        format!("unknown option `{other}`: expected `schedule` or `module`"),
                    ));
                }
            }
        }
        Ok(args)
    }
}

/// Compiles the model file at the given path into a module of Rust kernels:
/// `model!("path.pf")`, optionally with `schedule = "fused" | "recompute"` and
/// `module = "name"`. Errors in the model become `compile_error!`s that point
/// into the file.
#[proc_macro]
pub fn model(input: TokenStream) -> TokenStream {
    match expand(input.into()) {
        Ok(t) | Err(t) => t.into(),
    }
}

fn error(span: Span, message: &str) -> proc_macro2::TokenStream {
    quote::quote_spanned! { span => ::core::compile_error!(#message); }
}

/// Places to look for a relative model path, in order.
fn candidates(relative: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if relative.is_absolute() {
        out.push(relative.to_path_buf());
        return out;
    }
    if let Some(file) = proc_macro::Span::call_site().local_file()
        && let Some(dir) = file.parent()
    {
        let dir = if dir.is_absolute() {
            dir.to_path_buf()
        } else {
            std::env::current_dir()
                .map(|c| c.join(dir))
                .unwrap_or_else(|_| dir.to_path_buf())
        };
        out.push(dir.join(relative));
    }
    if let Ok(root) = std::env::var("CARGO_MANIFEST_DIR") {
        let mut dir = Some(PathBuf::from(root));
        while let Some(d) = dir {
            out.push(d.join(relative));
            dir = d.parent().map(Path::to_path_buf);
        }
    }
    out
}

fn expand(
    input: proc_macro2::TokenStream,
) -> Result<proc_macro2::TokenStream, proc_macro2::TokenStream> {
    let args: Args = syn::parse2(input).map_err(|e| e.to_compile_error())?;
    let written = args.path.value();
    let span = args.path.span();
    let tried = candidates(Path::new(&written));
    let Some(path) = tried.iter().find(|p| p.is_file()) else {
        return Err(error(
            span,
            &format!(
                "cannot find model file `{written}`: looked next to this source file, in the \
                 crate root and in the directories above it"
            ),
        ));
    };
    let path = path.canonicalize().unwrap_or_else(|_| path.clone());
    let text = std::fs::read_to_string(&path).map_err(|e| {
        error(
            span,
            &format!("cannot read model file `{}`: {e}", path.display()),
        )
    })?;
    let path_str = path.to_string_lossy().into_owned();
    let strategy = match &args.schedule {
        None => stagger_dsl::schedule::Strategy::Fused,
        Some(s) => stagger_dsl::schedule::Strategy::from_name(&s.value()).ok_or_else(|| {
            error(
                s.span(),
                &format!(
                    "unknown schedule `{}`: expected \"fused\" or \"recompute\"",
                    s.value()
                ),
            )
        })?,
    };
    let include = quote! { const _: &[u8] = include_bytes!(#path_str); };
    match stagger_dsl::compile(&written, &text, strategy) {
        Ok(compiled) => {
            let module = args.module.as_ref().map(|m| m.value());
            Ok(compiled.rust(Some(&path_str), module.as_deref()))
        }
        Err(diagnostics) => {
            // One compile_error! per diagnostic, each with its own rendering; the
            // include keeps Cargo watching the file until it is fixed.
            let errors = diagnostics.errors.iter().map(|d| {
                let text = d.render(&diagnostics.file);
                error(span, &format!("in model file:\n{text}"))
            });
            Err(quote! { #include #(#errors)* })
        }
    }
}
