//! Indexed families unrolled into plain statements: [`ast::Model`] to
//! [`ast::Model`], before names are resolved.
//!
//! `field eta[p]: ...` declares the fields `eta_1` .. `eta_p` (likewise `input`
//! and `param`); `update eta[i]' = ...` and `let h[i] = ...` stand for one
//! statement per member with `i` replaced by its number; `eta[2]` is the member
//! `eta_2`, and `sum(j, body)`, `sum(j != i, body)`, `sum(j > i, body)` add the body
//! over the members of the families it indexes by `j`. A bare index name is its
//! number (`theta0 + i pi/3`). What comes out is an ordinary model, so every later
//! stage (ranks, locations, derivatives, the interpreter, the generated code) treats
//! a member like any field, and `eta_2` is the name scenes and outputs use.
//!
//! A sum unrolls left to right, `((b_1 + b_2) + b_3)`, as the same sum written out
//! parses, so a model written with families computes bit for bit what it computes
//! written out.

use crate::ast::*;
use crate::diagnostic::{Diagnostic, ErrorKind};
use crate::span::Span;
use std::collections::HashMap;

/// The most members a family may have: beyond any phase-field model (grain
/// growth runs with a few dozen order parameters).
pub const MAX_MEMBERS: u32 = 1000;

/// The most expression nodes unrolling may produce: the scale of the largest
/// model the later stages accept (`expr::MAX_NODES`), so that nested sums over
/// large families are refused here instead of filling memory.
pub const MAX_UNROLLED_NODES: usize = 1_000_000;

/// The name of member `k` of the family `name`.
pub fn member_name(name: &str, k: u32) -> String {
    format!("{name}_{k}")
}

/// The family a name is a member of (`eta` of `eta_3`), if it reads as one: the
/// inverse of [`member_name`], for the messages and reports that speak of
/// members.
pub fn family_of(name: &str) -> Option<&str> {
    let (stem, k) = name.rsplit_once('_')?;
    (!stem.is_empty() && !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit())).then_some(stem)
}

/// The value of the index `name` where `env` binds it (innermost first).
fn bound(env: &Env, name: &str) -> Option<u32> {
    env.iter()
        .rev()
        .find(|(n, _, _)| n == name)
        .map(|&(_, k, _)| k)
}

/// Unrolls every family of `model`. A model without families comes back as it was.
pub fn unroll(model: &Model) -> Result<Model, Vec<Diagnostic>> {
    let mut u = Unroller::new(model);
    if u.errors.is_empty() {
        u.size_lets(model);
    }
    if !u.errors.is_empty() {
        return Err(u.errors);
    }
    let mut items = Vec::with_capacity(model.items.len());
    for item in &model.items {
        u.item(item, &mut items);
        if u.over_budget {
            break;
        }
    }
    if u.errors.is_empty() {
        Ok(Model {
            name: model.name.clone(),
            doc: model.doc.clone(),
            items,
        })
    } else {
        // A mistake in an update or let family is met once per member: say it once.
        u.errors.sort_by_key(|d| d.span.start);
        u.errors
            .dedup_by(|a, b| a.span == b.span && a.message == b.message);
        Err(u.errors)
    }
}

/// A family: its number of members and where it was declared.
#[derive(Clone, Copy)]
struct Family {
    size: u32,
    span: Span,
}

struct Unroller {
    /// Families by name: declared ones, and `let`s with an index once sized.
    families: HashMap<String, Family>,
    /// Every name a statement declares or the language builds in, with what it
    /// is, for index names that would shadow one.
    declared: HashMap<String, &'static str>,
    /// The constants given as a number (`const p = 3`), which may name a member.
    numbers: HashMap<String, f64>,
    errors: Vec<Diagnostic>,
    /// Nodes made so far, against [`MAX_UNROLLED_NODES`].
    nodes: usize,
    over_budget: bool,
}

/// The indices bound where an expression stands, innermost last: name, value and
/// where it was bound.
type Env = Vec<(String, u32, Span)>;

impl Unroller {
    fn new(model: &Model) -> Self {
        let mut u = Unroller {
            families: HashMap::new(),
            declared: HashMap::new(),
            numbers: HashMap::new(),
            errors: Vec::new(),
            nodes: 0,
            over_budget: false,
        };
        let consts: HashMap<&str, &Expr> = model
            .items
            .iter()
            .filter_map(|i| match i {
                Item::Const {
                    name,
                    value,
                    count: None,
                    ..
                } => Some((name.name.as_str(), value)),
                _ => None,
            })
            .collect();
        for (name, value) in &consts {
            if let ExprKind::Number(v) = value.kind {
                u.numbers.insert(name.to_string(), v);
            }
        }
        for name in ["t", "pi", "dt"] {
            u.declared.insert(name.into(), "a builtin value");
        }
        for name in crate::expand::BUILTIN_FUNCTIONS {
            u.declared.insert(name.to_string(), "a builtin function");
        }
        if !model.items.iter().any(|i| matches!(i, Item::Grid { .. })) {
            u.declared.insert("dx".into(), "the grid spacing");
            u.declared.insert("dy".into(), "the grid spacing");
        }
        for item in &model.items {
            let (name, count, what) = match item {
                Item::Field(f) => (&f.name, f.count.as_ref(), "a field"),
                Item::Input(i) => (&i.name, i.count.as_ref(), "an input"),
                Item::Param { name, count, .. } => (name, count.as_ref(), "a parameter"),
                Item::Const { name, count, .. } => (name, count.as_ref(), "a constant"),
                Item::Switch { name, .. } => (name, None, "a switch"),
                Item::Let(l) => (&l.name, None, "a derived quantity (`let`)"),
                Item::Fn(f) => (&f.name, None, "a function"),
                Item::Grid { dx, dy, .. } => {
                    u.declared.insert(dx.name.clone(), "the grid spacing");
                    u.declared.insert(dy.name.clone(), "the grid spacing");
                    continue;
                }
                Item::Update(_) | Item::Solve(_) => continue,
            };
            u.declared.insert(name.name.clone(), what);
            // A second-order field family's velocities are a family too.
            let velocity = match item {
                Item::Field(f) => f.velocity.as_ref(),
                _ => None,
            };
            if let Some(v) = velocity {
                u.declared.insert(v.name.clone(), "a velocity");
            }
            if let Some(count) = count {
                if let Some(size) = u.size_of(count, &consts) {
                    for n in std::iter::once(name).chain(velocity) {
                        u.families
                            .insert(n.name.clone(), Family { size, span: n.span });
                    }
                }
            }
        }
        u
    }

    /// The size `[N]` or `[p]` of a declared family, or an error.
    fn size_of(&mut self, count: &IndexArg, consts: &HashMap<&str, &Expr>) -> Option<u32> {
        let (n, span) = match count {
            IndexArg::Number(n, span) => (*n as f64, *span),
            IndexArg::Name(c) => match consts.get(c.name.as_str()).map(|e| &e.kind) {
                Some(ExprKind::Number(v)) => (*v, c.span),
                Some(_) => {
                    self.errors.push(
                        Diagnostic::new(
                            ErrorKind::Invalid,
                            c.span,
                            format!(
                                "the size of a family is a whole number; `{}` is a formula",
                                c.name
                            ),
                        )
                        .label("not a number literal")
                        .help(format!(
                            "write `const {} = 3`, or the number in the brackets",
                            c.name
                        )),
                    );
                    return None;
                }
                None => {
                    self.errors.push(
                        Diagnostic::new(
                            ErrorKind::UnknownName,
                            c.span,
                            format!("`{}` is not a constant", c.name),
                        )
                        .label("the size of a family is a whole number or a `const`")
                        .help(format!(
                            "declare `const {} = 3`, or write the number",
                            c.name
                        )),
                    );
                    return None;
                }
            },
        };
        if n.fract() != 0.0 || !(1.0..=MAX_MEMBERS as f64).contains(&n) {
            self.errors.push(
                Diagnostic::new(
                    ErrorKind::Invalid,
                    span,
                    format!("a family has 1 to {MAX_MEMBERS} members, not {n}"),
                )
                .label("not a number of members"),
            );
            return None;
        }
        Some(n as u32)
    }

    /// Sizes the `let` families from the families their bodies index by their
    /// index, repeating while that sizes more (one may read another declared
    /// later).
    fn size_lets(&mut self, model: &Model) {
        let lets: Vec<&LetDecl> = model
            .items
            .iter()
            .filter_map(|i| match i {
                Item::Let(l) if l.index.is_some() => Some(l),
                _ => None,
            })
            .collect();
        let mut pending: Vec<&LetDecl> = lets.clone();
        loop {
            let before = pending.len();
            let mut mismatched = Vec::new();
            pending.retain(|l| {
                let index = l.index.as_ref().expect("filtered on the index");
                let sizes = self.sizes_indexed_by(&l.expr, &index.name);
                if let Some(&(size, first)) = sizes.first()
                    && let Some(&(other, at)) = sizes.iter().find(|(s, _)| *s != size)
                {
                    mismatched.push(
                        Diagnostic::new(
                            ErrorKind::Invalid,
                            at,
                            format!(
                                "`{}[{}]` indexes families of {size} and of {other} members by `{}`",
                                l.name.name, index.name, index.name
                            ),
                        )
                        .label(format!("{other} members"))
                        .note(first, format!("{size} members"))
                        .help("one index runs over families of one size"),
                    );
                }
                match sizes.first() {
                    Some(&(size, _)) => {
                        self.families.insert(
                            l.name.name.clone(),
                            Family {
                                size,
                                span: l.name.span,
                            },
                        );
                        false
                    }
                    None => true,
                }
            });
            self.errors.extend(mismatched);
            if pending.len() == before {
                break;
            }
        }
        for l in pending {
            let index = l.index.as_ref().expect("filtered on the index");
            self.errors.push(
                Diagnostic::new(
                    ErrorKind::Invalid,
                    index.span,
                    format!(
                        "`{}[{}]`: nothing on the right-hand side is indexed by `{}`, so the number of members is unknown",
                        l.name.name, index.name, index.name
                    ),
                )
                .label("an index with no family")
                .help(format!(
                    "`let {}[{i}] = ...` has one member per member of the families its formula indexes by `{i}`, such as `eta[{i}]`",
                    l.name.name,
                    i = index.name
                )),
            );
        }
    }

    /// The sizes of the families `e` indexes by `index` (through sums that bind
    /// other indices, not through one that binds `index` again), with where; a
    /// sum compared with `index` (`sum(j != index, ...)`) counts its own range.
    fn sizes_indexed_by(&self, e: &Expr, index: &str) -> Vec<(u32, Span)> {
        let mut out = Vec::new();
        let mut stack = vec![e];
        while let Some(e) = stack.pop() {
            match &e.kind {
                ExprKind::Indexed {
                    name,
                    index: IndexArg::Name(i),
                } if i.name == index => {
                    if let Some(f) = self.families.get(&name.name) {
                        out.push((f.size, e.span));
                    }
                }
                ExprKind::Derivative { of, wrt, wrt_index }
                | ExprKind::Variation { of, wrt, wrt_index } => {
                    if let Some(IndexArg::Name(i)) = wrt_index
                        && i.name == index
                        && let Some(f) = self.families.get(&wrt.name)
                    {
                        out.push((f.size, wrt.span));
                    }
                    stack.push(of);
                }
                ExprKind::Sum { index: j, .. } if j.name == index => {}
                // `sum(j != i, body)` runs i over the members j runs over.
                ExprKind::Sum {
                    index: j,
                    only: Some((_, i)),
                    body,
                } if i.name == index => {
                    out.extend(self.sizes_indexed_by(body, &j.name));
                    stack.push(body);
                }
                _ => stack.extend(children(e)),
            }
        }
        out.sort_by_key(|(_, at)| at.start);
        out
    }

    fn error(&mut self, d: Diagnostic) {
        self.errors.push(d);
    }

    /// Counts `n` nodes made; false (and one error) past the budget.
    fn spend(&mut self, n: usize, span: Span) -> bool {
        self.nodes += n;
        if self.nodes > MAX_UNROLLED_NODES {
            if !self.over_budget {
                self.over_budget = true;
                self.error(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        span,
                        format!(
                            "unrolling the families makes more than {MAX_UNROLLED_NODES} terms"
                        ),
                    )
                    .label("the sums unroll past here")
                    .help(
                        "fewer members, or a sum computed once in a `let` and read by every member",
                    ),
                );
            }
            return false;
        }
        true
    }

    /// The statements `item` stands for.
    fn item(&mut self, item: &Item, out: &mut Vec<Item>) {
        let env = Env::new();
        match item {
            Item::Field(f) => match f.count.as_ref().and(self.families.get(&f.name.name)) {
                Some(&fam) => {
                    for k in 1..=fam.size {
                        let mut m = f.clone();
                        m.count = None;
                        m.name = renamed(&f.name, k);
                        m.velocity = f.velocity.as_ref().map(|v| renamed(v, k));
                        out.push(Item::Field(m));
                    }
                }
                None => out.push(item.clone()),
            },
            Item::Input(i) => match i.count.as_ref().and(self.families.get(&i.name.name)) {
                Some(&fam) => {
                    for k in 1..=fam.size {
                        let mut m = i.clone();
                        m.count = None;
                        m.name = renamed(&i.name, k);
                        out.push(Item::Input(m));
                    }
                }
                None => out.push(item.clone()),
            },
            Item::Param {
                name,
                count,
                default,
                each,
                doc,
            } => {
                let family = count.as_ref().and(self.families.get(&name.name)).copied();
                for (name, value) in self.members_of(name, family, default, each) {
                    out.push(Item::Param {
                        name,
                        count: None,
                        default: value,
                        each: Vec::new(),
                        doc: doc.clone(),
                    });
                }
            }
            Item::Const {
                name,
                count,
                value,
                each,
                doc,
            } => {
                let family = count.as_ref().and(self.families.get(&name.name)).copied();
                for (name, value) in self.members_of(name, family, value, each) {
                    out.push(Item::Const {
                        name,
                        count: None,
                        value,
                        each: Vec::new(),
                        doc: doc.clone(),
                    });
                }
            }
            Item::Let(l) => match &l.index {
                Some(index) => {
                    let Some(size) = self.families.get(&l.name.name).map(|f| f.size) else {
                        return; // reported by size_lets
                    };
                    if !self.binds(index, &env) {
                        return;
                    }
                    for k in 1..=size {
                        let env = vec![(index.name.clone(), k, index.span)];
                        if let Some(expr) = self.expr(&l.expr, &env) {
                            let mut m = l.clone();
                            m.index = None;
                            m.name = renamed(&l.name, k);
                            m.expr = expr;
                            out.push(Item::Let(m));
                        }
                    }
                }
                None => {
                    if let Some(expr) = self.expr(&l.expr, &env) {
                        let mut m = l.clone();
                        m.expr = expr;
                        out.push(Item::Let(m));
                    }
                }
            },
            Item::Fn(f) => {
                if let Some(body) = self.expr(&f.body, &env) {
                    let mut m = f.clone();
                    m.body = body;
                    out.push(Item::Fn(m));
                }
            }
            Item::Update(u) => self.update(u, out),
            Item::Solve(s) => {
                let lhs = self.expr(&s.lhs, &env);
                let rhs = s.rhs.as_ref().map(|r| self.expr(r, &env));
                if let (Some(lhs), None | Some(Some(_))) = (lhs, &rhs) {
                    let mut m = s.clone();
                    m.lhs = lhs;
                    m.rhs = rhs.flatten();
                    out.push(Item::Solve(m));
                }
            }
            Item::Grid { .. } | Item::Switch { .. } => out.push(item.clone()),
        }
    }

    /// The members of a `param` or `const` (itself when it is no family) with
    /// their values: one value for all, or a list `[v1, ..., vN]` of one per
    /// member.
    fn members_of(
        &mut self,
        name: &Ident,
        family: Option<Family>,
        value: &Expr,
        each: &[Expr],
    ) -> Vec<(Ident, Expr)> {
        let env = Env::new();
        match (family, each) {
            (None, []) => self
                .expr(value, &env)
                .map(|v| (name.clone(), v))
                .into_iter()
                .collect(),
            (None, [first, ..]) => {
                let at = first.span.join(each[each.len() - 1].span);
                self.error(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        at,
                        format!(
                            "a list of values for `{}`, which is not a family",
                            name.name
                        ),
                    )
                    .label("one value per member of a family")
                    .help(format!(
                        "declare the family with its size, `{}[{}] = [...]`, or give one value",
                        name.name,
                        each.len()
                    )),
                );
                Vec::new()
            }
            (Some(fam), []) => match self.expr(value, &env) {
                Some(v) => (1..=fam.size)
                    .map(|k| (renamed(name, k), v.clone()))
                    .collect(),
                None => Vec::new(),
            },
            (Some(fam), list) => {
                if list.len() != fam.size as usize {
                    let at = list[0].span.join(list[list.len() - 1].span);
                    self.error(
                        Diagnostic::new(
                            ErrorKind::Invalid,
                            at,
                            format!(
                                "{} values for the {} members of `{}`",
                                list.len(),
                                fam.size,
                                name.name
                            ),
                        )
                        .label(format!("{} values", list.len()))
                        .note(fam.span, format!("{} members", fam.size))
                        .help("one value per member, in order, or one value for all"),
                    );
                    return Vec::new();
                }
                let mut out = Vec::new();
                for (k, v) in (1..=fam.size).zip(list) {
                    if let Some(v) = self.expr(v, &env) {
                        out.push((renamed(name, k), v));
                    }
                }
                out
            }
        }
    }

    /// `update eta[i]' = ...`: one update per member; an update of a whole family
    /// without an index is refused.
    fn update(&mut self, u: &UpdateDecl, out: &mut Vec<Item>) {
        let family = self.families.get(&u.target.name).copied();
        // `update eta[p]'` with `p` a whole-number constant: member p.
        let by_constant = u
            .index
            .as_ref()
            .filter(|i| self.numbers.contains_key(&i.name))
            .map(|i| IndexArg::Name(i.clone()));
        if let Some(k) = u.member.as_ref().or(by_constant.as_ref()) {
            // `update eta[2]' = ...`: member 2 alone.
            let at = u.target.span.join(k.span());
            if let Some(target) = self.member(&u.target, k, &Env::new(), at) {
                let mut m = u.clone();
                m.member = None;
                m.target = Ident {
                    name: target.name,
                    span: u.target.span,
                };
                let single = UpdateDecl { index: None, ..m };
                self.update(&single, out);
            }
            return;
        }
        let members = match (&u.index, family) {
            (None, None) => vec![(Env::new(), u.target.clone())],
            (None, Some(fam)) => {
                self.error(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        u.target_span,
                        format!("`{}` is a family of {} fields", u.target.name, fam.size),
                    )
                    .label("updated without an index")
                    .note(fam.span, "declared here")
                    .help(format!(
                        "write `update {n}[i]{p} = ...` for every member (with `{n}[i]` on the right), or `update {n}_1{p} = ...` for one",
                        n = u.target.name,
                        p = "'".repeat(u.order.max(1) as usize)
                    )),
                );
                return;
            }
            (Some(index), None) => {
                self.error(
                    Diagnostic::new(
                        ErrorKind::Invalid,
                        u.target.span,
                        format!("`{}` is not a family", u.target.name),
                    )
                    .label(format!(
                        "`[{}]` needs a field declared `{}[N]`",
                        index.name, u.target.name
                    ))
                    .help(format!(
                        "declare `field {}[3]: ...` for three members, or update it without `[{}]`",
                        u.target.name, index.name
                    )),
                );
                return;
            }
            (Some(index), Some(fam)) => {
                if !self.binds(index, &Env::new()) {
                    return;
                }
                (1..=fam.size)
                    .map(|k| {
                        (
                            vec![(index.name.clone(), k, index.span)],
                            renamed(&u.target, k),
                        )
                    })
                    .collect()
            }
        };
        for (env, target) in members {
            let expr = self.expr(&u.expr, &env);
            let mut constraints = Vec::new();
            for c in &u.constraints {
                let kind = match &c.kind {
                    ConstraintKind::Clamp { lo, hi } => {
                        match (self.expr(lo, &env), self.expr(hi, &env)) {
                            (Some(lo), Some(hi)) => ConstraintKind::Clamp { lo, hi },
                            _ => continue,
                        }
                    }
                    ConstraintKind::Irreversible { below } => match self.expr(below, &env) {
                        Some(below) => ConstraintKind::Irreversible { below },
                        None => continue,
                    },
                    ConstraintKind::HoldUntil { time } => match self.expr(time, &env) {
                        Some(time) => ConstraintKind::HoldUntil { time },
                        None => continue,
                    },
                };
                constraints.push(Constraint {
                    kind,
                    guard: c.guard.clone(),
                    span: c.span,
                });
            }
            let Some(expr) = expr else { continue };
            let mut m = u.clone();
            m.target = target;
            m.index = None;
            m.expr = expr;
            m.constraints = constraints;
            out.push(Item::Update(m));
        }
    }

    /// Whether `index` may be bound here: not a declared name, not bound already.
    fn binds(&mut self, index: &Ident, env: &Env) -> bool {
        if let Some(what) = self.declared.get(&index.name) {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                index.span,
                format!("the index `{}` is also the name of {what}", index.name),
            )
            .label("an index needs a name of its own")
            .help("use a letter no statement declares, such as `i`, `j` or `k`");
            self.error(d);
            return false;
        }
        if let Some((_, _, at)) = env.iter().find(|(n, _, _)| *n == index.name) {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                index.span,
                format!("the index `{}` is bound already", index.name),
            )
            .label("bound again here")
            .note(*at, "bound here")
            .help("an inner sum needs an index of its own: `sum(j != i, ...)`");
            self.error(d);
            return false;
        }
        true
    }

    /// The value of a member index (`[2]` or a bound `[i]`), checked against the
    /// family's size.
    fn member(&mut self, family: &Ident, index: &IndexArg, env: &Env, at: Span) -> Option<Ident> {
        let Some(fam) = self.families.get(&family.name).copied() else {
            let what = self.declared.get(&family.name).copied();
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                family.span,
                format!("`{}` is not a family", family.name),
            )
            .label(match what {
                Some(what) if what.starts_with("a builtin") => what.to_string(),
                Some(what) => format!("{what}, declared without `[N]`"),
                None => "no statement declares it".to_string(),
            })
            .help(format!(
                "brackets pick a member of a family declared `field {}[N]: ...` (or `input`, `param`, `let {}[i]`)",
                family.name, family.name
            ));
            self.error(d);
            return None;
        };
        let k = match index {
            IndexArg::Number(k, _) => *k,
            IndexArg::Name(i) => match bound(env, &i.name) {
                Some(k) => k,
                // A constant given as a whole number names that member: `eta[p]`.
                None if self.numbers.get(&i.name).is_some_and(|v| {
                    v.fract() == 0.0 && (1.0..=MAX_MEMBERS as f64).contains(v)
                }) =>
                {
                    self.numbers[&i.name] as u32
                }
                None => {
                    let d = Diagnostic::new(
                        ErrorKind::UnknownName,
                        i.span,
                        format!("the index `{}` is not bound here", i.name),
                    )
                    .label("no update, let or sum binds it")
                    .help(format!(
                        "an index is bound by `update {f}[{i}]' = ...`, `let h[{i}] = ...` or `sum({i}, ...)`; a member is picked by its number, `{f}[1]`",
                        f = family.name,
                        i = i.name
                    ));
                    self.error(d);
                    return None;
                }
            },
        };
        if !(1..=fam.size).contains(&k) {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                index.span(),
                format!("`{}` has members 1 to {}, not {k}", family.name, fam.size),
            )
            .label("no such member")
            .note(fam.span, "declared here");
            self.error(d);
            return None;
        }
        Some(Ident {
            name: member_name(&family.name, k),
            span: at,
        })
    }

    /// `e` with its families unrolled under the bound indices `env`; `None` after
    /// an error (reported).
    fn expr(&mut self, e: &Expr, env: &Env) -> Option<Expr> {
        if !self.spend(1, e.span) {
            return None;
        }
        let kind = match &e.kind {
            ExprKind::Number(v) => ExprKind::Number(*v),
            ExprKind::Name(n) => {
                if let Some(k) = bound(env, &n.name) {
                    ExprKind::Number(k as f64)
                } else if let Some(fam) = self.families.get(&n.name).copied() {
                    let d = Diagnostic::new(
                        ErrorKind::Invalid,
                        n.span,
                        format!("`{}` is a family of {}", n.name, fam.size),
                    )
                    .label("read without an index")
                    .note(fam.span, "declared here")
                    .help(format!(
                        "pick a member, `{n}[1]` or `{n}[i]` in a statement that binds `i`, or add them up, `sum(j, {n}[j])`",
                        n = n.name
                    ));
                    self.error(d);
                    return None;
                } else {
                    ExprKind::Name(n.clone())
                }
            }
            ExprKind::Indexed { name, index } => {
                ExprKind::Name(self.member(name, index, env, e.span)?)
            }
            ExprKind::Component(a, c) => {
                ExprKind::Component(Box::new(self.expr(a, env)?), c.clone())
            }
            ExprKind::Neg(a) => ExprKind::Neg(Box::new(self.expr(a, env)?)),
            ExprKind::Binary(op, a, b) => {
                let (a, b) = (self.expr(a, env), self.expr(b, env));
                ExprKind::Binary(*op, Box::new(a?), Box::new(b?))
            }
            ExprKind::Pow(a, b) => {
                let (a, b) = (self.expr(a, env), self.expr(b, env));
                ExprKind::Pow(Box::new(a?), Box::new(b?))
            }
            ExprKind::Call { name, primes, args } => {
                if name.name == "sum" && *primes == 0 {
                    let d = Diagnostic::new(
                        ErrorKind::Invalid,
                        e.span,
                        "`sum` adds a formula over the members of a family",
                    )
                    .label("not a sum over an index")
                    .help("write `sum(j, eta[j]^2)` (every member), `sum(j != i, eta[j]^2)` or `sum(j > i, ...)`; to add two values, `a + b`");
                    self.error(d);
                    return None;
                }
                let args: Vec<Option<Expr>> = args.iter().map(|a| self.expr(a, env)).collect();
                ExprKind::Call {
                    name: name.clone(),
                    primes: *primes,
                    args: args.into_iter().collect::<Option<_>>()?,
                }
            }
            ExprKind::Derivative { of, wrt, wrt_index } => {
                let of = self.expr(of, env);
                let wrt = self.wrt(wrt, wrt_index, env, "d(...)/d")?;
                ExprKind::Derivative {
                    of: Box::new(of?),
                    wrt,
                    wrt_index: None,
                }
            }
            ExprKind::Variation { of, wrt, wrt_index } => {
                let of = self.expr(of, env);
                let wrt = self.wrt(wrt, wrt_index, env, "delta(...)/delta")?;
                ExprKind::Variation {
                    of: Box::new(of?),
                    wrt,
                    wrt_index: None,
                }
            }
            ExprKind::If {
                cond,
                then,
                otherwise,
            } => {
                let then = self.expr(then, env);
                let otherwise = otherwise.as_ref().map(|o| self.expr(o, env));
                ExprKind::If {
                    cond: cond.clone(),
                    then: Box::new(then?),
                    otherwise: match otherwise {
                        Some(o) => Some(Box::new(o?)),
                        None => None,
                    },
                }
            }
            ExprKind::Sum { index, only, body } => return self.sum(e, index, only, body, env),
        };
        Some(Expr { kind, span: e.span })
    }

    /// What a derivative is by: a name, or a member (`eta[i]`); a whole family
    /// is refused.
    fn wrt(
        &mut self,
        wrt: &Ident,
        index: &Option<IndexArg>,
        env: &Env,
        form: &str,
    ) -> Option<Ident> {
        match index {
            Some(i) => self.member(wrt, i, env, wrt.span.join(i.span())),
            None => match self.families.get(&wrt.name).copied() {
                Some(fam) => {
                    let d = Diagnostic::new(
                        ErrorKind::Invalid,
                        wrt.span,
                        format!("`{}` is a family of {}", wrt.name, fam.size),
                    )
                    .label("a derivative is by one member")
                    .note(fam.span, "declared here")
                    .help(format!(
                        "write `{form}({n}[i])` in a statement that binds `i`, or `{form}({n}[1])`",
                        n = wrt.name
                    ));
                    self.error(d);
                    None
                }
                None => Some(wrt.clone()),
            },
        }
    }

    /// `sum(j [cmp i], body)` unrolled left to right.
    fn sum(
        &mut self,
        e: &Expr,
        index: &Ident,
        only: &Option<(IndexCmp, Ident)>,
        body: &Expr,
        env: &Env,
    ) -> Option<Expr> {
        if !self.binds(index, env) {
            return None;
        }
        let sizes = self.sizes_indexed_by(body, &index.name);
        let Some(&(size, first)) = sizes.first() else {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                index.span,
                format!("nothing in this sum is indexed by `{}`", index.name),
            )
            .label("a sum with no family")
            .help(format!(
                "a sum runs over the members of the families its body indexes by its index: `sum({i}, eta[{i}]^2)`",
                i = index.name
            ));
            self.error(d);
            return None;
        };
        if let Some(&(other, at)) = sizes.iter().find(|(s, _)| *s != size) {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                at,
                format!(
                    "this sum over `{}` indexes families of {size} and of {other} members",
                    index.name
                ),
            )
            .label(format!("{other} members"))
            .note(first, format!("{size} members"))
            .help("one index runs over families of one size");
            self.error(d);
            return None;
        }
        let other = match only {
            None => None,
            Some((cmp, i)) => match bound(env, &i.name) {
                Some(v) => Some((*cmp, v)),
                None => {
                    let d = Diagnostic::new(
                        ErrorKind::UnknownName,
                        i.span,
                        format!("the index `{}` is not bound here", i.name),
                    )
                    .label("compared with an index no statement binds")
                    .help(format!(
                        "`sum({j} != {i}, ...)` skips the member of an index bound outside it, as in `update eta[{i}]' = ...`",
                        j = index.name,
                        i = i.name
                    ));
                    self.error(d);
                    return None;
                }
            },
        };
        let mut acc: Option<Expr> = None;
        for k in (1..=size).filter(|&k| other.is_none_or(|(c, v)| c.holds(k, v))) {
            let mut inner = env.clone();
            inner.push((index.name.clone(), k, index.span));
            let term = self.expr(body, &inner)?;
            acc = Some(match acc {
                None => term,
                Some(a) => Expr {
                    kind: ExprKind::Binary(BinOp::Add, Box::new(a), Box::new(term)),
                    span: e.span,
                },
            });
        }
        // No member satisfies the condition (`sum(j != i, ...)` over one member).
        Some(acc.unwrap_or(Expr {
            kind: ExprKind::Number(0.0),
            span: e.span,
        }))
    }
}

/// `name` renamed to its member `k`, at the same place.
fn renamed(name: &Ident, k: u32) -> Ident {
    Ident {
        name: member_name(&name.name, k),
        span: name.span,
    }
}

/// The direct subexpressions of `e`.
fn children(e: &Expr) -> Vec<&Expr> {
    match &e.kind {
        ExprKind::Number(_) | ExprKind::Name(_) | ExprKind::Indexed { .. } => Vec::new(),
        ExprKind::Component(a, _) | ExprKind::Neg(a) => vec![a],
        ExprKind::Binary(_, a, b) | ExprKind::Pow(a, b) => vec![a, b],
        ExprKind::Call { args, .. } => args.iter().collect(),
        ExprKind::Derivative { of, .. }
        | ExprKind::Variation { of, .. }
        | ExprKind::Sum { body: of, .. } => vec![of],
        ExprKind::If {
            then, otherwise, ..
        } => std::iter::once(&**then)
            .chain(otherwise.as_deref())
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use crate::span::SourceFile;

    /// The rendered errors of checking `text` (empty when it checks).
    fn errors(text: &str) -> String {
        match crate::check("m.pf", text) {
            Ok(_) => String::new(),
            Err(d) => format!("{d}"),
        }
    }

    /// The placed program of `text`, printed without its first line (the name)
    /// and its source comments.
    fn program(text: &str) -> String {
        let m = crate::check("m.pf", text).unwrap_or_else(|d| panic!("{d}"));
        let p = crate::place::place(&m).unwrap_or_else(|e| {
            panic!(
                "{}",
                crate::diagnostic::Diagnostics {
                    file: SourceFile::new("m.pf", text),
                    errors: e
                }
            )
        });
        p.print()
            .lines()
            .skip(1)
            .map(|l| l.split('#').next().unwrap().trim_end())
            .collect::<Vec<_>>()
            .join("\n")
    }

    const HEAD: &str =
        "model m\ngrid spacing dx, dy\nconst p = 3\nfield eta[p]: scalar @ cell, order 1\n";

    #[test]
    fn a_family_is_its_members_written_out() {
        let families = format!(
            "{HEAD}update eta[i]' = lap5(eta[i]) - eta[i] sum(j != i, eta[j]^2) + i + eta[1] sum(j, sum(k > j, eta[j] eta[k]))\n"
        );
        let mut written = String::from("model m\ngrid spacing dx, dy\n");
        for k in 1..=3 {
            written += &format!("field eta_{k}: scalar @ cell, order 1\n");
        }
        let others = |i: u32| {
            let t: Vec<String> = (1..=3)
                .filter(|&j| j != i)
                .map(|j| format!("eta_{j}^2"))
                .collect();
            t.join(" + ")
        };
        for i in 1..=3 {
            written += &format!(
                "update eta_{i}' = lap5(eta_{i}) - eta_{i} ({}) + {i} + eta_1 ((eta_1 eta_2 + eta_1 eta_3) + eta_2 eta_3)\n",
                others(i)
            );
        }
        assert_eq!(program(&families), program(&written));
    }

    #[test]
    fn sums_over_no_member_and_over_one_are_zero_and_the_member() {
        let one = "model m\ngrid spacing dx, dy\nfield a[1]: scalar @ cell, order 1\nupdate a[i]' = sum(j != i, a[j]) + sum(j, a[j])\n";
        let written = "model m\ngrid spacing dx, dy\nfield a_1: scalar @ cell, order 1\nupdate a_1' = 0 + a_1\n";
        assert_eq!(program(one), program(written));
    }

    #[test]
    fn mistakes_in_families_say_what_to_write() {
        let cases: [(&str, &str); 11] = [
            ("update eta' = lap5(eta)", "write `update eta[i]' = ...`"),
            ("update eta[i]' = lap5(eta)", "`eta` is a family of 3"),
            ("update eta[i]' = eta[4]", "`eta` has members 1 to 3, not 4"),
            ("update eta[i]' = eta[j]", "the index `j` is not bound here"),
            (
                "update eta[i]' = sum(i, eta[i])",
                "the index `i` is bound already",
            ),
            (
                "update eta[i]' = sum(j, 1)",
                "nothing in this sum is indexed by `j`",
            ),
            (
                "update eta[i]' = sum(a, b)",
                "nothing in this sum is indexed by `a`",
            ),
            (
                "update eta[i]' = sum(a + b, c)",
                "`sum` adds a formula over the members",
            ),
            (
                "update eta[i]' = sum(p, eta[p])",
                "the index `p` is also the name of a constant",
            ),
            ("param q = 1\nupdate eta[i]' = q[i]", "`q` is not a family"),
            (
                "let h[i] = 2\nupdate eta[i]' = h[i]",
                "nothing on the right-hand side is indexed by `i`",
            ),
        ];
        for (body, want) in cases {
            let e = errors(&format!("{HEAD}{body}\n"));
            assert!(e.contains(want), "{body:?}:\n{e}");
        }
        let sizes = [
            (
                "field a[0]: scalar @ cell, order 1",
                "a family has 1 to 1000 members, not 0",
            ),
            (
                "field a[n]: scalar @ cell, order 1",
                "`n` is not a constant",
            ),
            (
                "const n = 2 + 1\nfield a[n]: scalar @ cell, order 1",
                "`n` is a formula",
            ),
            (
                "field b[2]: scalar @ cell, order 1\nupdate b[i]' = sum(j, b[j] eta[j])",
                "families of 2 and of 3 members",
            ),
        ];
        for (body, want) in sizes {
            let e = errors(&format!("{HEAD}{body}\n"));
            assert!(e.contains(want), "{body:?}:\n{e}");
        }
    }

    #[test]
    fn a_members_name_gives_its_family() {
        assert_eq!(
            super::family_of(&super::member_name("eta", 12)),
            Some("eta")
        );
        assert_eq!(super::family_of("grain_growth_3"), Some("grain_growth"));
        assert_eq!(super::family_of("eta_x"), None);
        assert_eq!(super::family_of("_1"), None);
        assert_eq!(super::family_of("eta_"), None);
    }

    #[test]
    fn members_by_number_velocities_and_spaces() {
        // `update eta[2]'` is that member's update; a constant names a member;
        // spaces may stand inside the brackets.
        let families = format!(
            "{HEAD}update eta[1]' = lap5(eta[ 1 ])\nupdate eta[2]' = eta[p]\nupdate eta[p]' = eta[ 2 ]\n"
        );
        let written = "model m\ngrid spacing dx, dy\nfield eta_1: scalar @ cell, order 1\n\
                       field eta_2: scalar @ cell, order 1\nfield eta_3: scalar @ cell, order 1\n\
                       update eta_1' = lap5(eta_1)\nupdate eta_2' = eta_3\nupdate eta_3' = eta_2\n";
        assert_eq!(program(&families), program(written));
        // The velocities of a second-order family are a family.
        let waves = "model m\ngrid spacing dx, dy\nfield u[2]: scalar @ cell, order 2, velocity v\n\
                     update u[i]'' = lap5(u[i]) - 0.1 v[i]\n";
        let written = "model m\ngrid spacing dx, dy\nfield u_1: scalar @ cell, order 2, velocity v_1\n\
                       field u_2: scalar @ cell, order 2, velocity v_2\n\
                       update u_1'' = lap5(u_1) - 0.1 v_1\nupdate u_2'' = lap5(u_2) - 0.1 v_2\n";
        assert_eq!(program(waves), program(written));
    }

    #[test]
    fn an_index_may_not_take_a_builtin_name_and_a_family_is_no_variable() {
        for (body, want) in [
            (
                "update eta[t]' = eta[t] + t",
                "the index `t` is also the name of a builtin value",
            ),
            (
                "update eta[pi]' = eta[pi]",
                "the index `pi` is also the name of a builtin value",
            ),
            (
                "update eta[dx]' = eta[dx]",
                "the index `dx` is also the name of the grid spacing",
            ),
            (
                "update eta[i]' = eta[i] + sum(exp, eta[exp])",
                "the index `exp` is also the name of a builtin function",
            ),
            (
                "energy F = sum(i, eta[i]^2)\nupdate eta[i]' = d(F)/d(eta)",
                "`eta` is a family of 3",
            ),
            (
                "field c[2]: scalar @ cell, order 1\nupdate c[i]' = c[i]\nlet h[i] = eta[i] + c[i]\nupdate eta[i]' = h[i]",
                "`h[i]` indexes families of 3 and of 2 members",
            ),
        ] {
            let e = errors(&format!("{HEAD}{body}\n"));
            assert!(e.contains(want), "{body:?}:\n{e}");
        }
        let e =
            errors("model m\nfield eta[2]: scalar @ cell, order 1\nupdate eta[dy]' = eta[dy]\n");
        assert!(
            e.contains("the index `dy` is also the name of the grid spacing"),
            "{e}"
        );
    }

    #[test]
    fn a_list_gives_each_member_its_value() {
        let families = "model m\ngrid spacing dx, dy\nparam k[3] = [1, 2.5, -1]\nconst w[2] = [0.5, 2]\n\
                        field a[3]: scalar @ cell, order 1\nupdate a[i]' = k[i] lap5(a[i]) + w[2] a[i]\n";
        let written = "model m\ngrid spacing dx, dy\nparam k_1 = 1\nparam k_2 = 2.5\nparam k_3 = -1\n\
                       const w_1 = 0.5\nconst w_2 = 2\nfield a_1: scalar @ cell, order 1\n\
                       field a_2: scalar @ cell, order 1\nfield a_3: scalar @ cell, order 1\n\
                       update a_1' = k_1 lap5(a_1) + w_2 a_1\nupdate a_2' = k_2 lap5(a_2) + w_2 a_2\n\
                       update a_3' = k_3 lap5(a_3) + w_2 a_3\n";
        assert_eq!(program(families), program(written));
        let m = crate::check("m.pf", families).unwrap();
        let defaults: Vec<f64> = m.decl.params.iter().map(|p| p.default).collect();
        assert_eq!(defaults, [1.0, 2.5, -1.0]);
        for (body, want) in [
            ("param k[3] = [1, 2]", "2 values for the 3 members of `k`"),
            (
                "param k = [1, 2]",
                "a list of values for `k`, which is not a family",
            ),
        ] {
            let e = errors(&format!("{HEAD}{body}\nupdate eta[i]' = k[1]\n"));
            assert!(e.contains(want), "{body:?}:\n{e}");
        }
    }

    #[test]
    fn nested_sums_over_large_families_are_refused_before_they_fill_memory() {
        let text = "model m\ngrid spacing dx, dy\nfield a[1000]: scalar @ cell, order 1\n\
                    update a[i]' = sum(j, sum(k, sum(l, a[j] a[k] a[l])))\n";
        let t = std::time::Instant::now();
        let e = errors(text);
        assert!(e.contains("unrolling the families makes more than"), "{e}");
        // Refused at the budget of 1e6 nodes, not after 1e12.
        assert!(t.elapsed().as_secs() < 60, "{:?}", t.elapsed());
    }
}
