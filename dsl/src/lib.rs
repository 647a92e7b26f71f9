//! The stagger model language.
pub mod ast;
pub mod diagnostic;
pub mod expand;
pub mod expr;
pub mod module;
pub mod parse;
pub mod span;
pub mod sym;

use diagnostic::Diagnostics;
use span::SourceFile;

/// Parses and checks a model file: the stages up to the symbolic [`module::Module`].
pub fn check(file_name: &str, text: &str) -> Result<module::Module, Diagnostics> {
    let file = SourceFile::new(file_name, text);
    let ast = parse::parse(text).map_err(|e| Diagnostics {
        file: file.clone(),
        errors: vec![e],
    })?;
    expand::expand(&ast, file.clone()).map_err(|errors| Diagnostics { file, errors })
}
pub mod place;
pub mod stencil;
