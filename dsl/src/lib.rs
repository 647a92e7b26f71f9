//! The stagger model language.
pub mod ast;
pub mod diagnostic;
pub mod expr;
pub mod parse;
pub mod span;
