//! `solve` statements: the residual of an equilibrium field, checked linear in
//! the field, with its linear part (the operator), method and `traction` clause.

use super::*;
use crate::linear::LinearPart;
use crate::variation::Variation;

impl Expander<'_> {
    pub(super) fn solve(&mut self, s: &ast::SolveDecl, solved: &mut HashMap<usize, Span>) {
        let field_index = match self.names.get(&s.target.name).copied() {
            Some((Symbol::Field(f), _)) => f,
            Some((sym, def_span)) => {
                let d = Diagnostic::new(
                    ErrorKind::Role,
                    s.target.span,
                    format!(
                        "`{}` is {} and cannot be solved for",
                        s.target.name,
                        sym.describe()
                    ),
                )
                .label("`solve ... for` names an `equilibrium` field")
                .note(def_span, "declared here");
                self.error(d);
                return;
            }
            None => {
                let d = self.unknown(&s.target, "field");
                self.error(d);
                return;
            }
        };
        let field = self.module.decl.fields[field_index].clone();
        if field.role != Role::Equilibrium {
            let what = match field.role {
                Role::Input => "an input: the scene prescribes it",
                _ => "evolved in time by its update",
            };
            let d = Diagnostic::new(
                ErrorKind::Role,
                s.target.span,
                format!("`{}` is {what}, so no `solve` determines it", field.name),
            )
            .label("not an equilibrium field")
            .note(field.span, "declared here")
            .help(format!(
                "declare it `field {}: {} @ {}, equilibrium`",
                field.name,
                field.rank.keyword(),
                field.location.keyword()
            ));
            self.error(d);
            return;
        }
        if let Some(prev) = solved.get(&field_index) {
            let d = Diagnostic::new(
                ErrorKind::Duplicate,
                s.target.span,
                format!("`{}` has two `solve` or `minimize` statements", field.name),
            )
            .label("the second")
            .note(*prev, "first solve here");
            self.error(d);
            return;
        }
        solved.insert(field_index, s.target.span);
        let method = match s.method.as_ref().map(|m| m.name.as_str()) {
            None | Some("cg") => SolveMethod::ConjugateGradients,
            Some("bicgstab") => SolveMethod::BiCgStab,
            Some(other) => {
                let d = Diagnostic::new(
                    ErrorKind::Invalid,
                    s.method.as_ref().unwrap().span,
                    format!("no solver `{other}`"),
                )
                .label("unknown solver")
                .help("`by cg` (conjugate gradients, a symmetric operator) or `by bicgstab` (any)");
                self.error(d);
                return;
            }
        };
        let (residual, fluxes) = match &s.rhs {
            Some(rhs) => match self.balance(s, rhs, &field) {
                Some(r) => (r, Vec::new()),
                None => return,
            },
            None => match self.first_variation(s, &field) {
                Some(r) => r,
                None => return,
            },
        };
        let let_values = self.module.let_values();
        let mut lp = LinearPart::new(
            &mut self.module.arena,
            &let_values,
            &field.slots,
            &field.name,
        );
        let mut linear = Vec::new();
        let mut failed = None;
        for &r in &residual {
            match lp.of(r) {
                Ok(l) => linear.push(l),
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
        let linear_lets = std::mem::take(&mut lp.lets);
        let minimum = s.rhs.is_none();
        if let Some(e) = failed {
            let d = if minimum {
                Diagnostic::new(
                    ErrorKind::Invalid,
                    e.span,
                    format!(
                        "the energy is not quadratic in `{}`, so its minimum is not a linear equation: its variation has {}",
                        field.name, e.what
                    ),
                )
                .label("not quadratic")
                .note(s.equation_span, "the energy minimised")
                .help("the solver takes an energy quadratic in the field (an elastic energy at a given damage, a gradient energy); hold what is nonlinear in terms of other fields")
            } else {
                Diagnostic::new(
                    ErrorKind::Invalid,
                    e.span,
                    format!(
                        "the equation for `{}` is not linear in it: this is {}",
                        field.name, e.what
                    ),
                )
                .label("not linear")
                .note(s.equation_span, "the equation")
                .help("the solver takes a residual linear in the field (an elastic equilibrium, an implicit diffusion); move what is nonlinear into the terms it does not read")
            };
            self.error(d);
            return;
        }
        let none = linear.iter().all(|&l| self.module.arena.is_num(l, 0.0));
        let (n, what) = (
            field.slots.len(),
            if minimum { "energy" } else { "equation" },
        );
        for (k, &l) in linear.iter().enumerate() {
            if self.module.arena.is_num(l, 0.0) {
                let slot = &self.module.decl.slots[field.slots[k] as usize].name;
                let d = Diagnostic::new(
                    ErrorKind::Invalid,
                    s.equation_span,
                    if minimum && (n == 1 || none) {
                        format!(
                            "the energy has no part quadratic in `{}`: nothing determines its minimum",
                            field.name
                        )
                    } else if minimum {
                        format!(
                            "the energy has no part quadratic in component `{slot}` of `{}`: nothing determines its minimum",
                            field.name
                        )
                    } else if n == 1 || none {
                        format!(
                            "the {what} does not involve `{}`: nothing determines it",
                            field.name
                        )
                    } else {
                        format!(
                            "component `{slot}` of the {what} does not involve `{}`: nothing determines it",
                            field.name
                        )
                    },
                )
                .label("nothing here restores the field")
                .help(if minimum {
                    format!(
                        "the energy must be quadratic in `{}` and bounded below, e.g. `minimize psi over {}` with `psi` an elastic energy of its strain",
                        field.name, field.name
                    )
                } else {
                    format!(
                        "the equation must read `{}`, e.g. `solve div(sigma) = 0 for {}` with `sigma` a stress of its strain",
                        field.name, field.name
                    )
                });
                self.error(d);
                return;
            }
        }
        let traction = s.traction.as_ref().and_then(|name| self.traction_let(name));
        if let (Some(k), Some(name)) = (traction, &s.traction)
            && !self.reads_let(&residual, k)
        {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                name.span,
                format!("this equation does not read `{}`", name.name),
            )
            .label("not in the equation")
            .help("`traction s` zeroes the stress `s` the equation differences beyond free sides: name the `let` inside `div(...)`");
            self.error(d);
        }
        self.module.solves.push(SolveDef {
            field: field_index,
            method,
            residual,
            linear,
            linear_lets,
            traction,
            fluxes,
            span: s.span,
            implicit: false,
        });
    }

    /// The residual `LHS - RHS` of `solve LHS = RHS for FIELD`, one per component.
    fn balance(
        &mut self,
        s: &ast::SolveDecl,
        rhs_expr: &Expr,
        field: &FieldDef,
    ) -> Option<Vec<SymId>> {
        let (Ok(lhs), Ok(rhs)) = (self.expand(&s.lhs), self.expand(rhs_expr)) else {
            return None;
        };
        for (side, v) in [(&s.lhs, &lhs), (rhs_expr, &rhs)] {
            // `= 0` is a zero of any rank.
            let zero = v.rank == Rank::Scalar && self.module.arena.is_num(v.comps[0], 0.0);
            if v.rank != field.rank && !zero {
                let d = Diagnostic::new(
                    ErrorKind::Rank,
                    side.span,
                    format!(
                        "`{}` is a {} but this side of its equation is a {}",
                        field.name,
                        field.rank.keyword(),
                        v.rank.keyword()
                    ),
                )
                .label(format!("this is a {}", v.rank.keyword()));
                self.error(d);
                return None;
            }
        }
        let n = field.slots.len();
        let comp = |v: &Value, k: usize| {
            if v.comps.len() == n {
                v.comps[k]
            } else {
                v.comps[0]
            }
        };
        let residual = (0..n)
            .map(|k| {
                let (a, b) = (comp(&lhs, k), comp(&rhs, k));
                self.module
                    .arena
                    .with_span(s.equation_span, |ar| ar.sub(a, b))
            })
            .collect();
        Some(residual)
    }

    /// The residual of `minimize E over FIELD`: the first variation of the
    /// summed energy by each component, with the fluxes it makes (`let`s zero
    /// beyond the field's free sides).
    fn first_variation(
        &mut self,
        s: &ast::SolveDecl,
        field: &FieldDef,
    ) -> Option<(Vec<SymId>, Vec<usize>)> {
        if let Some(t) = &s.traction {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                t.span,
                "a minimised energy takes no `traction` clause",
            )
            .label("not needed")
            .help("the energy is summed over the plate, so beyond a free side its fluxes are zero already");
            self.error(d);
            return None;
        }
        let energy = self.expand(&s.lhs).ok()?;
        if energy.rank != Rank::Scalar {
            let d = Diagnostic::new(
                ErrorKind::Rank,
                s.lhs.span,
                format!(
                    "an energy to minimise is a scalar, but this is a {}",
                    energy.rank.keyword()
                ),
            )
            .label(format!("this is a {}", energy.rank.keyword()));
            self.error(d);
            return None;
        }
        let name = match &s.lhs.kind {
            ExprKind::Name(n) => n.name.clone(),
            _ => "E".to_string(),
        };
        let mut variation = Variation::new(&mut self.module, &name, s.lhs.span);
        let mut residual = Vec::new();
        for &slot in &field.slots {
            match variation.of(energy.comps[0], slot) {
                Ok(r) => residual.push(r),
                Err(d) => {
                    self.error(d);
                    return None;
                }
            }
        }
        let fluxes = std::mem::take(&mut variation.fluxes);
        Some((residual, fluxes))
    }

    /// Splits an update's rate into its explicit part (returned) and the terms
    /// marked `implicit(...)`, which become a solve after the step: backward Euler
    /// `x = x* + dt I(x)` from the explicitly stepped `x*`, one Newton step of
    /// `x - x* - dt I(x) = 0` (exact: `I` must be linear in the field).
    pub(super) fn split_implicit(
        &mut self,
        u: &ast::UpdateDecl,
        field_index: usize,
        rates: &mut [SymId],
        terms: &[(SymId, f64)],
        constraints: &[Constraint],
        integrator: Integrator,
    ) -> Option<Vec<SymId>> {
        let field = self.module.decl.fields[field_index].clone();
        if field.role != Role::FirstOrder
            || integrator != Integrator::ForwardEuler
            || !constraints.is_empty()
        {
            let why = if field.role != Role::FirstOrder {
                "an implicit or Crank-Nicolson term needs a first-order field (`x' = ...`)"
            } else if integrator != Integrator::ForwardEuler {
                "the explicit part of an update with implicit terms is stepped by forward Euler"
            } else {
                "an update with implicit terms takes no `clamp`, `irreversible` or `hold` yet (the solve after the step would undo them)"
            };
            let d = Diagnostic::new(ErrorKind::Invalid, u.target_span, why.to_string())
                .label("an update with `implicit(...)` or `crank_nicolson(...)` terms")
                .note(u.expr.span, "the rate");
            self.error(d);
            return None;
        }
        let mut explicit = Vec::new();
        let mut implicit = Vec::new();
        let lets = self.module.let_values();
        for &r in rates.iter() {
            let arena = &mut self.module.arena;
            let zero = arena.num(0.0);
            // What the explicit step keeps of each term: none of a backward-Euler
            // one, half of a Crank-Nicolson one (at the old state, as the rate is).
            let kept: Vec<SymId> = terms
                .iter()
                .map(|&(term, theta)| {
                    if theta == 1.0 {
                        zero
                    } else {
                        let w = arena.num(1.0 - theta);
                        arena.mul(w, term)
                    }
                })
                .collect();
            let e = substitute(arena, r, &|l| match l {
                SymLeaf::Arg(k) if *k >= IMPLICIT => Some(kept[(*k - IMPLICIT) as usize]),
                _ => None,
            });
            explicit.push(e);
            // The implicit part: the rate's derivative by each marker times the term.
            let mut sum = self.module.arena.num(0.0);
            for (k, &(term, theta)) in terms.iter().enumerate() {
                let var = Var::Arg(IMPLICIT + k as u32);
                let mut dd = Differentiator::new(&mut self.module.arena, &lets);
                let coef = match dd.diff(r, var) {
                    Ok(c) => c,
                    Err(d) => {
                        self.error(d);
                        return None;
                    }
                };
                let marked = self.module.any_leaf(&[coef], |l| {
                    matches!(l, SymLeaf::Arg(a) if *a >= IMPLICIT)
                        || matches!(l, SymLeaf::Slot(s) if field.slots.contains(s))
                });
                if marked {
                    let d = Diagnostic::new(
                        ErrorKind::Invalid,
                        u.expr.span,
                        format!(
                            "an implicit term of `{}` is multiplied by something that depends on `{}` or on another implicit term",
                            field.name, field.name
                        ),
                    )
                    .label("not linear in the implicit terms")
                    .help("write the implicit terms as a sum, each `implicit(L(x))` with L linear, times numbers or parameters at most");
                    self.error(d);
                    return None;
                }
                let arena = &mut self.module.arena;
                let p = arena.mul(coef, term);
                let p = if theta == 1.0 {
                    p
                } else {
                    let w = arena.num(theta);
                    arena.mul(w, p)
                };
                sum = arena.add(sum, p);
            }
            implicit.push(sum);
        }
        let mut lp = LinearPart::new(&mut self.module.arena, &lets, &field.slots, &field.name);
        let mut linear = Vec::new();
        for &i in &implicit {
            match lp.of(i) {
                Ok(l) => linear.push(l),
                Err(e) => {
                    let d = Diagnostic::new(
                        ErrorKind::Invalid,
                        e.span,
                        format!(
                            "the implicit part of `{}` is not linear in it: this is {}",
                            field.name, e.what
                        ),
                    )
                    .label("not linear")
                    .help("backward Euler here takes a linear implicit part: a diffusion, a fourth-order term; keep the nonlinear terms outside `implicit(...)`");
                    self.error(d);
                    return None;
                }
            }
        }
        let linear_lets = std::mem::take(&mut lp.lets);
        let arena = &mut self.module.arena;
        let dt = arena.time_step();
        let mut residual = Vec::new();
        let mut operator = Vec::new();
        for (k, (&i, &l)) in implicit.iter().zip(&linear).enumerate() {
            let dti = arena.mul(dt, i);
            residual.push(arena.neg(dti));
            let w = arena.leaf(SymLeaf::Slot(field.slots[k]));
            let dtl = arena.mul(dt, l);
            operator.push(arena.sub(w, dtl));
        }
        // `w` itself: the slot leaf is linear; the `let`s reached keep their parts.
        let traction = u.traction.as_ref().and_then(|name| self.traction_let(name));
        self.module.solves.push(SolveDef {
            field: field_index,
            method: SolveMethod::ConjugateGradients,
            residual,
            linear: operator,
            linear_lets,
            traction,
            fluxes: Vec::new(),
            span: u.span,
            implicit: true,
        });
        Some(explicit)
    }
}
