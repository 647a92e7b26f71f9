//! Identifiers in generated code: derived from model names, never colliding with
//! Rust keywords, with each other, or with the generator's own names.

use proc_macro2::{Ident, Span};
use std::collections::HashSet;

const RUST_KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "try", "typeof", "unsized", "virtual", "yield",
];

/// Names the generator itself uses inside kernels.
const INTERNAL: &[&str] = &[
    "i", "i0", "i1", "j", "j0", "j1", "r", "o", "inv", "now", "band", "stride", "nx", "ny", "T",
    "rt", "dt", "t", "b", "rings", "saved", "edges", "free", "rows", "n_bands",
];

/// The names in the type namespace that generated modules use unqualified: their
/// own items, the Rust prelude's and the rayon prelude's (`use rayon::prelude::*`).
/// A model's type is never one of them (`model vec` makes `VecModel`): an item of
/// the module would shadow the name and the module would not compile. The test
/// `every_type_name_of_a_generated_module_is_listed` keeps this list complete
/// (all but the names of `use` items, `Real`, which it cannot tell from paths).
#[rustfmt::skip]
pub const TYPE_NAMES: &[&str] = &[
    // the module's own items and imports, its float type and `Self`
    "State", "Params", "Now", "Rings", "Saved", "Band", "Invariants", "Real", "T", "Self",
    // the Rust prelude (2024 edition)
    "Option", "Some", "None", "Result", "Ok", "Err", "Vec", "Box", "String", "ToString",
    "ToOwned", "Clone", "Copy", "Send", "Sync", "Sized", "Unpin", "Drop", "Fn", "FnMut",
    "FnOnce", "AsyncFn", "AsyncFnMut", "AsyncFnOnce", "PartialEq", "Eq", "PartialOrd", "Ord",
    "AsRef", "AsMut", "Into", "From", "TryFrom", "TryInto", "Default", "Iterator",
    "IntoIterator", "DoubleEndedIterator", "ExactSizeIterator", "Extend", "FromIterator",
    "Future", "IntoFuture",
    // rayon's prelude
    "ParallelIterator", "IndexedParallelIterator", "IntoParallelIterator",
    "IntoParallelRefIterator", "IntoParallelRefMutIterator", "FromParallelIterator",
    "ParallelExtend", "ParallelBridge", "ParallelSlice", "ParallelSliceMut", "ParallelString",
    "ParallelDrainFull", "ParallelDrainRange",
];

/// The constants a generated module defines (`pub const HALO`, `static INFO`, the
/// `SLOT_USED` table): a switch's const generic never takes one of these names,
/// or it would shadow the constant inside the module's impls. The test
/// `every_module_constant_is_reserved` keeps the list complete.
pub const MODULE_CONSTS: &[&str] = &["SOURCE", "IR", "HALO", "INFO", "SLOT_USED", "VARIANT"];

/// `u.x` -> `u_x`; anything that is not an identifier character becomes `_`.
pub fn sanitize(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    while s.contains("__") {
        s = s.replace("__", "_");
    }
    let s = s.trim_matches('_').to_string();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        format!("v_{s}")
    } else {
        s
    }
}

/// An identifier with this exact text, at the call site.
pub fn ident(name: &str) -> Ident {
    Ident::new(name, Span::call_site())
}

/// `phi` at (-1, 0) -> `phi_m1_0`; offset zero adds nothing.
pub fn with_offset(base: &str, di: i32, dj: i32) -> String {
    if (di, dj) == (0, 0) {
        base.to_string()
    } else {
        format!("{base}_{}_{}", signed(di), signed(dj))
    }
}

/// An offset as it appears in an identifier: `0`, `m1` for -1, `p2` for +2.
pub fn signed(v: i32) -> String {
    match v {
        0 => "0".into(),
        v if v < 0 => format!("m{}", -v),
        v => format!("p{v}"),
    }
}

/// Hands out unique identifiers within one generated function.
#[derive(Default)]
pub struct Namer {
    used: HashSet<String>,
}

impl Namer {
    /// A namer that never hands out the generator's own kernel names.
    pub fn new() -> Self {
        let mut n = Namer::default();
        n.used.extend(INTERNAL.iter().map(|s| s.to_string()));
        n
    }

    /// A fresh identifier close to `wanted`.
    pub fn fresh(&mut self, wanted: &str) -> Ident {
        let base = {
            let s = sanitize(wanted);
            if RUST_KEYWORDS.contains(&s.as_str()) {
                format!("{s}_")
            } else {
                s
            }
        };
        let mut name = base.clone();
        let mut k = 1;
        while self.used.contains(&name) {
            k += 1;
            name = format!("{base}_{k}");
        }
        self.used.insert(name.clone());
        ident(&name)
    }
}

impl Namer {
    /// A namer that will never hand out these names.
    pub fn reserving(names: &[&str]) -> Self {
        let mut n = Namer::new();
        n.used.extend(names.iter().map(|s| s.to_string()));
        n
    }

    /// Marks a name as taken (a parameter the generator names itself).
    pub fn reserve(&mut self, name: &Ident) {
        self.used.insert(name.to_string());
    }
}

/// Every identifier the generated module derives from model names, made once so
/// that none collides with another or with the generator's own.
pub struct ModelNames {
    /// `State` field of each slot.
    pub slots: Vec<Ident>,
    /// Row buffer of each intermediate (`buf_sigma_xx`).
    pub rings: Vec<Ident>,
    /// Row function evaluating each intermediate as a derived quantity.
    pub derived: Vec<Ident>,
    /// Const generic of each switch (`THERMAL`).
    pub switches: Vec<Ident>,
    /// `Params` field of each parameter.
    pub params: Vec<Ident>,
    /// The model type (`Fracture`).
    pub type_name: Ident,
    /// Per slot, the names the step gives it when it overwrites it in place.
    pub in_place: Vec<InPlaceNames>,
}

/// The names of one slot overwritten in place (`codegen::in_place`): locals of the
/// sweep and of `advance`, kept apart from the slot and ring names they sit beside,
/// and the fields of the band's `Saved` rows.
pub struct InPlaceNames {
    /// `advance`: the halo rows below row 0.
    pub below: Ident,
    /// `advance`: the halo rows above the last row.
    pub above: Ident,
    /// `advance`: the interior rows, cut into bands.
    pub rows: Ident,
    /// The sweep: the old rows beside the update loop's call.
    pub old: Ident,
    /// The sweep: the row the update loop's call writes.
    pub new: Ident,
    /// `Saved` field: the rows of the neighbouring bands.
    pub saved: Ident,
    /// `Saved` field: the ring of kept old rows.
    pub kept: Ident,
}

impl ModelNames {
    /// Every name for the program, each kind from its own namer.
    pub fn new(prog: &crate::stencil::Program) -> Self {
        let mut fields = Namer::new();
        let slots = prog
            .decl
            .slots
            .iter()
            .map(|s| fields.fresh(&s.name))
            .collect();
        let mut rings = Namer::new();
        let rings = prog
            .intermediates
            .iter()
            .map(|i| rings.fresh(&format!("buf_{}", sanitize(&i.name))))
            .collect();
        let mut fns = Namer::new();
        let derived = prog
            .intermediates
            .iter()
            .map(|i| fns.fresh(&format!("derived_{}", sanitize(&i.name))))
            .collect();
        // Const generics shadow the module's own constants inside its impls.
        let mut generics = Namer::reserving(&[&["T"], MODULE_CONSTS].concat());
        let switches = prog
            .decl
            .switches
            .iter()
            .map(|s| generics.fresh(&sanitize(&s.name).to_ascii_uppercase()))
            .collect();
        let mut params = Namer::new();
        let params = prog
            .decl
            .params
            .iter()
            .map(|p| params.fresh(&p.name))
            .collect();
        let ty = type_name(&prog.decl.name);
        let slots: Vec<Ident> = slots;
        let rings: Vec<Ident> = rings;
        let mut locals = Namer::new();
        for n in slots.iter().chain(&rings) {
            locals.reserve(n);
        }
        let mut saved_fields = Namer::reserving(&["_float"]);
        let saved: Vec<Ident> = slots
            .iter()
            .map(|f| saved_fields.fresh(&f.to_string()))
            .collect();
        let in_place = slots
            .iter()
            .zip(saved)
            .map(|(f, saved)| InPlaceNames {
                below: locals.fresh(&format!("{f}_below")),
                above: locals.fresh(&format!("{f}_above")),
                rows: locals.fresh(&format!("{f}_rows")),
                old: locals.fresh(&format!("{f}_old")),
                new: locals.fresh(&format!("{f}_new")),
                saved,
                kept: saved_fields.fresh(&format!("kept_{f}")),
            })
            .collect();
        ModelNames {
            in_place,
            slots,
            rings,
            derived,
            switches,
            params,
            type_name: ident(&ty),
        }
    }
}

/// A type or const-generic name: `fracture` -> `Fracture`, `thermal` -> `THERMAL`.
pub fn camel(name: &str) -> String {
    sanitize(name)
        .split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            match c.next() {
                Some(f) => f.to_ascii_uppercase().to_string() + c.as_str(),
                None => String::new(),
            }
        })
        .collect()
}

/// The type of the model named `name`: its camel-case form, with `Model` appended
/// where that is a name the generated module uses itself ([`TYPE_NAMES`]).
pub fn type_name(name: &str) -> String {
    let ty = camel(name);
    if ty.is_empty() || TYPE_NAMES.contains(&ty.as_str()) {
        format!("{ty}Model")
    } else {
        ty
    }
}

/// A struct field or method name for a model name: snake case, never a keyword.
pub fn field_name(name: &str) -> Ident {
    let s = sanitize(name);
    if RUST_KEYWORDS.contains(&s.as_str()) {
        ident(&format!("{s}_"))
    } else {
        ident(&s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_avoid_keywords_and_each_other() {
        let mut n = Namer::new();
        assert_eq!(n.fresh("u.x").to_string(), "u_x");
        assert_eq!(n.fresh("u.x").to_string(), "u_x_2");
        assert_eq!(n.fresh("type").to_string(), "type_");
        assert_eq!(n.fresh("i").to_string(), "i_2");
        assert_eq!(with_offset("phi", -1, 0), "phi_m1_0");
        assert_eq!(camel("allen_cahn"), "AllenCahn");
    }
}
