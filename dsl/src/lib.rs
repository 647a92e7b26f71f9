//! The stagger model language: a model file in, Rust kernels out.
//!
//! The pipeline, one module per stage:
//! [`parse`] (pest grammar to [`ast`]) -> [`family`] (indexed families unrolled)
//! -> [`expand`] (names, ranks, symbolic
//! expansion into [`module::Module`], with [`sym`] derivatives) -> [`place`]
//! (locations and staggered averaging into the [`stencil`] IR) -> [`schedule`]
//! (row buffers, stages, halo) -> [`codegen`] (Rust tokens). [`interp`] evaluates the
//! IR directly, as the reference the generated code is tested against. Every error
//! is a [`diagnostic::Diagnostic`] pointing into the model file.
#![warn(missing_docs)]
pub mod ast;
pub mod diagnostic;
pub mod expand;
pub mod expr;
pub mod family;
pub mod linear;
pub mod module;
pub mod parse;
pub mod span;
pub mod sym;
pub mod variation;

use diagnostic::Diagnostics;
use span::SourceFile;

/// The stack the stages run on (see [`on_compiler_stack`]).
const STACK_BYTES: usize = 256 << 20;

/// Runs `f` on a thread of its own with a stack of [`STACK_BYTES`] (reserved, not
/// touched until used), so that the recursive passes over the deepest expression
/// the arenas allow ([`expr::MAX_DEPTH`]) fit whatever thread calls the
/// compiler: a proc-macro runs on the compiler's thread, a test on one of 2 MB.
/// If no thread can be made, `f` runs on the caller's.
pub fn on_compiler_stack<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    let slot = std::sync::Mutex::new(Some(f));
    let take = || {
        slot.lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .take()
    };
    let spawned = std::thread::scope(|scope| {
        std::thread::Builder::new()
            .name("stagger-compile".into())
            .stack_size(STACK_BYTES)
            .spawn_scoped(scope, || take().map(|f| f()))
            .map(|handle| handle.join())
    });
    match spawned {
        Ok(Ok(Some(r))) => r,
        Ok(Err(panic)) => std::panic::resume_unwind(panic),
        // No thread could be made: run here.
        Ok(Ok(None)) | Err(_) => (take().expect("run once"))(),
    }
}

/// Parses and checks a model file: the stages up to the symbolic [`module::Module`].
pub fn check(file_name: &str, text: &str) -> Result<module::Module, Diagnostics> {
    on_compiler_stack(|| check_here(file_name, text))
}

fn check_here(file_name: &str, text: &str) -> Result<module::Module, Diagnostics> {
    let file = SourceFile::new(file_name, text);
    let ast = parse::parse(text).map_err(|e| Diagnostics {
        file: file.clone(),
        errors: vec![e],
    })?;
    expand::expand(&ast, file.clone()).map_err(|errors| Diagnostics { file, errors })
}
pub mod codegen;
pub mod equilibrium;
pub mod interp;
pub mod place;
pub mod schedule;
pub mod stencil;

/// Every stage of one compilation, for inspection and for code generation.
pub struct Compiled {
    /// The checked, symbolically expanded model.
    pub module: module::Module,
    /// The placed stencil IR.
    pub program: stencil::Program,
    /// Row buffers, stages and halo of the program.
    pub schedule: schedule::Schedule,
    /// The kernels of each `solve` statement, in the module's order.
    pub solves: Vec<equilibrium::Kernels>,
}

/// Compiles a model file through placement and scheduling.
pub fn compile(
    file_name: &str,
    text: &str,
    strategy: schedule::Strategy,
) -> Result<Compiled, Diagnostics> {
    on_compiler_stack(|| compile_here(file_name, text, strategy))
}

fn compile_here(
    file_name: &str,
    text: &str,
    strategy: schedule::Strategy,
) -> Result<Compiled, Diagnostics> {
    let module = check_here(file_name, text)?;
    let program = place::place(&module).map_err(|errors| Diagnostics {
        file: module.decl.file.clone(),
        errors,
    })?;
    let schedule = schedule::Schedule::new(&program, strategy);
    let mut solves = Vec::new();
    for k in 0..module.solves.len() {
        let kernels = equilibrium::kernels(&module, k, strategy).map_err(|errors| Diagnostics {
            file: module.decl.file.clone(),
            errors,
        })?;
        solves.push(kernels);
    }
    let mut schedule = schedule;
    // The model and its solves' kernels exchange whole arrays: one halo for all.
    let halo = solves
        .iter()
        .flat_map(|k| [&k.residual, &k.operator, &k.diagonal])
        .map(|k| k.schedule.halo)
        .fold(schedule.halo, usize::max);
    schedule.halo = halo;
    for k in &mut solves {
        for kernel in [&mut k.residual, &mut k.operator, &mut k.diagonal] {
            kernel.schedule.halo = halo;
        }
    }
    Ok(Compiled {
        module,
        program,
        schedule,
        solves,
    })
}

impl Compiled {
    /// The generated Rust module; `source_path` is included so Cargo tracks it;
    /// `module_name` replaces the model's name as the module's.
    pub fn rust(
        &self,
        source_path: Option<&str>,
        module_name: Option<&str>,
    ) -> proc_macro2::TokenStream {
        // Not on a thread of its own: a token stream made in a proc-macro belongs
        // to the compiler's thread. The expressions it walks are at most
        // `expr::MAX_DEPTH` deep.
        codegen::generate(
            &self.program,
            &self.schedule,
            source_path,
            module_name,
            &self.solves,
        )
    }
}
