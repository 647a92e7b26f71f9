//! Expressions: names, arithmetic and ranks, one symbolic scalar per component.

use super::*;

impl Expander<'_> {
    pub(super) fn expand(&mut self, e: &Expr) -> Result<Value, ()> {
        // Past an arena limit nothing more is expanded: the first expression to
        // go past it has said so.
        if self.module.arena.overflow().is_some() {
            return Err(());
        }
        let span = e.span;
        let saved = std::mem::replace(&mut self.module.arena.current_span, span);
        let v = self.expand_inner(e);
        self.module.arena.current_span = saved;
        if let Some((_, what)) = self.module.arena.overflow() {
            // The innermost expression that went past it: the call being expanded.
            if !self.overflow_reported {
                self.overflow_reported = true;
                let d = overflow_error(span, what);
                self.error(d);
            }
            return Err(());
        }
        v
    }

    pub(super) fn expand_inner(&mut self, e: &Expr) -> Result<Value, ()> {
        match &e.kind {
            ExprKind::Number(v) => Ok(Value::scalar(self.module.arena.num(*v))),
            ExprKind::Name(ident) => self.name(ident),
            ExprKind::Component(base, comp) => {
                let v = self.expand(base)?;
                let index = match (v.rank, comp.name.as_str()) {
                    (Rank::Vector, "x") => 0,
                    (Rank::Vector, "y") => 1,
                    (Rank::SymTensor, "xx") => 0,
                    (Rank::SymTensor, "xy" | "yx") => 1,
                    (Rank::SymTensor, "yy") => 2,
                    (rank, c) => {
                        let d = Diagnostic::new(
                            ErrorKind::Rank,
                            comp.span,
                            format!("a {} has no component `{c}`", rank.keyword()),
                        )
                        .label(match rank {
                            Rank::Scalar => "scalars have no components".to_string(),
                            r => format!(
                                "components of a {} are {}",
                                r.keyword(),
                                r.components().join(", ")
                            ),
                        });
                        self.error(d);
                        return Err(());
                    }
                };
                Ok(Value::scalar(v.comps[index]))
            }
            ExprKind::Neg(a) => {
                let v = self.expand(a)?;
                let comps = v.comps.iter().map(|&c| self.module.arena.neg(c)).collect();
                Ok(Value {
                    rank: v.rank,
                    comps,
                })
            }
            ExprKind::Binary(op, a, b) => {
                let va = self.expand(a);
                let vb = self.expand(b);
                let (va, vb) = (va?, vb?);
                self.binary(*op, va, vb, a, b, e.span)
            }
            ExprKind::Pow(a, b) => {
                let va = self.expand(a);
                let vb = self.expand(b);
                let (va, vb) = (va?, vb?);
                for (v, x) in [(&va, a), (&vb, b)] {
                    if v.rank != Rank::Scalar {
                        let d = rank_error(x.span, "powers take scalars".into(), v.rank);
                        self.error(d);
                        return Err(());
                    }
                }
                Ok(Value::scalar(
                    self.module.arena.pow(va.comps[0], vb.comps[0]),
                ))
            }
            ExprKind::Call { name, primes, args } => self.call(name, *primes, args, e.span),
            ExprKind::Derivative { of, wrt, .. } => self.derivative(of, wrt, e.span),
            ExprKind::Variation { of, wrt, .. } => self.variation(of, wrt, e.span),
            // `crate::family::unroll` replaces both before expansion.
            ExprKind::Indexed { .. } | ExprKind::Sum { .. } => {
                let d = Diagnostic::new(
                    ErrorKind::Invalid,
                    e.span,
                    "a family member or sum that was not unrolled",
                )
                .label("expand runs after `family::unroll`");
                self.error(d);
                Err(())
            }
            ExprKind::If {
                cond,
                then,
                otherwise,
            } => {
                let c = self.condition(cond);
                let vt = self.expand(then);
                let vo = otherwise.as_ref().map(|o| self.expand(o));
                let vt = vt?;
                let vo = match vo {
                    Some(v) => v?,
                    None => Value {
                        rank: vt.rank,
                        comps: vec![self.module.arena.num(0.0); vt.comps.len()],
                    },
                };
                let c = c.ok_or(())?;
                // A literal zero stands for the zero of any rank: `else 0`.
                let zero_of = |v: &Value, other: &Value, arena: &SymArena| {
                    v.rank == Rank::Scalar
                        && arena.is_num(v.comps[0], 0.0)
                        && other.rank != Rank::Scalar
                };
                let (vt, vo) = if zero_of(&vo, &vt, &self.module.arena) {
                    let z = vec![vo.comps[0]; vt.comps.len()];
                    let rank = vt.rank;
                    (vt, Value { rank, comps: z })
                } else if zero_of(&vt, &vo, &self.module.arena) {
                    let z = vec![vt.comps[0]; vo.comps.len()];
                    (
                        Value {
                            rank: vo.rank,
                            comps: z,
                        },
                        vo,
                    )
                } else {
                    (vt, vo)
                };
                if vt.rank != vo.rank {
                    let d = Diagnostic::new(
                        ErrorKind::Rank,
                        e.span,
                        format!(
                            "the branches of this `if` differ in rank: {} and {}",
                            vt.rank.keyword(),
                            vo.rank.keyword()
                        ),
                    )
                    .label("both branches must have the same rank");
                    self.error(d);
                    return Err(());
                }
                let comps = vt
                    .comps
                    .iter()
                    .zip(&vo.comps)
                    .map(|(&a, &b)| self.module.arena.select(c, a, b))
                    .collect();
                Ok(Value {
                    rank: vt.rank,
                    comps,
                })
            }
        }
    }

    pub(super) fn name(&mut self, ident: &ast::Ident) -> Result<Value, ()> {
        if let Some(args) = &self.fn_args
            && let Some(k) = args.iter().position(|a| *a == ident.name)
        {
            return Ok(Value::scalar(
                self.module.arena.leaf(SymLeaf::Arg(k as u32)),
            ));
        }
        if ident.name == "t" {
            return Ok(Value::scalar(self.module.arena.time()));
        }
        // The time step, unless the model names something `dt` itself.
        if ident.name == "dt" && !self.names.contains_key("dt") {
            return Ok(Value::scalar(self.module.arena.time_step()));
        }
        // The circle constant, likewise.
        if ident.name == "pi" && !self.names.contains_key("pi") {
            return Ok(Value::scalar(self.module.arena.num(std::f64::consts::PI)));
        }
        let Some(&(sym, _)) = self.names.get(&ident.name) else {
            let d = if BUILTIN_FUNCTIONS.contains(&ident.name.as_str()) {
                Diagnostic::new(
                    ErrorKind::Role,
                    ident.span,
                    format!("`{}` is a builtin function and has no value", ident.name),
                )
                .label("call it: write the argument in parentheses right after the name")
            } else {
                self.unknown(ident, "name")
            };
            self.error(d);
            return Err(());
        };
        if self.fn_args.is_some()
            && matches!(sym, Symbol::Field(_) | Symbol::Velocity(_) | Symbol::Let(_))
        {
            let d = Diagnostic::new(
                ErrorKind::Invalid,
                ident.span,
                format!(
                    "function bodies are pointwise in their arguments, but this uses {}",
                    sym.describe()
                ),
            )
            .label(format!("`{}` is not an argument", ident.name))
            .help("pass it as an argument");
            self.error(d);
            return Err(());
        }
        match sym {
            Symbol::Param(p) => Ok(Value::scalar(self.module.arena.param(p))),
            Symbol::Const(k) => {
                let v = self.const_value(k).ok_or(())?;
                Ok(Value::scalar(self.module.arena.num(v)))
            }
            Symbol::Spacing(a) => Ok(Value::scalar(self.module.arena.spacing(a))),
            Symbol::Field(_) | Symbol::Velocity(_) => {
                let (rank, slots) = self.slots_of(sym);
                let comps = slots
                    .iter()
                    .map(|&s| self.module.arena.leaf(SymLeaf::Slot(s)))
                    .collect();
                Ok(Value { rank, comps })
            }
            Symbol::Let(k) => self.let_value(k, ident.span),
            Symbol::Switch(_) | Symbol::Fn(_) => {
                let d = Diagnostic::new(
                    ErrorKind::Role,
                    ident.span,
                    format!("`{}` is {} and has no value", ident.name, sym.describe()),
                )
                .label(match sym {
                    Symbol::Fn(_) => {
                        "call it: write the argument in parentheses right after the name"
                    }
                    _ => "use it in `(if switch then ... else ...)`",
                });
                self.error(d);
                Err(())
            }
        }
    }

    pub(super) fn binary(
        &mut self,
        op: AstOp,
        va: Value,
        vb: Value,
        a: &Expr,
        b: &Expr,
        span: Span,
    ) -> Result<Value, ()> {
        use crate::expr::BinOp;
        let arena = &mut self.module.arena;
        match op {
            AstOp::Add | AstOp::Sub => {
                if va.rank != vb.rank {
                    let verb = if op == AstOp::Add { "add" } else { "subtract" };
                    let d = Diagnostic::new(
                        ErrorKind::Rank,
                        span,
                        format!(
                            "cannot {verb} a {} and a {}",
                            va.rank.keyword(),
                            vb.rank.keyword()
                        ),
                    )
                    .label(format!(
                        "{} on the left, {} on the right",
                        va.rank.keyword(),
                        vb.rank.keyword()
                    ));
                    self.error(d);
                    return Err(());
                }
                let bop = if op == AstOp::Add {
                    BinOp::Add
                } else {
                    BinOp::Sub
                };
                let comps = va
                    .comps
                    .iter()
                    .zip(&vb.comps)
                    .map(|(&x, &y)| arena.bin(bop, x, y))
                    .collect();
                Ok(Value {
                    rank: va.rank,
                    comps,
                })
            }
            AstOp::Mul => {
                let left_scalar = va.rank == Rank::Scalar;
                let (s, other) = if va.rank == Rank::Scalar {
                    (va.comps[0], vb)
                } else if vb.rank == Rank::Scalar {
                    (vb.comps[0], va)
                } else {
                    let d = Diagnostic::new(
                        ErrorKind::Rank,
                        span,
                        format!(
                            "cannot multiply a {} by a {}",
                            va.rank.keyword(),
                            vb.rank.keyword()
                        ),
                    )
                    .label("one factor must be a scalar")
                    .help("use dot(a, b) for vectors, or write the components");
                    self.error(d);
                    return Err(());
                };
                let comps = other
                    .comps
                    .iter()
                    .map(|&c| {
                        if left_scalar {
                            arena.mul(s, c)
                        } else {
                            arena.mul(c, s)
                        }
                    })
                    .collect();
                Ok(Value {
                    rank: other.rank,
                    comps,
                })
            }
            AstOp::Div => {
                if vb.rank != Rank::Scalar {
                    let d = rank_error(b.span, "the divisor must be a scalar".into(), vb.rank);
                    self.error(d);
                    return Err(());
                }
                let _ = a;
                let comps = va
                    .comps
                    .iter()
                    .map(|&c| arena.div(c, vb.comps[0]))
                    .collect();
                Ok(Value {
                    rank: va.rank,
                    comps,
                })
            }
        }
    }

    pub(super) fn expect_rank(
        &mut self,
        v: &Value,
        want: &[Rank],
        e: &Expr,
        what: &str,
    ) -> Result<(), ()> {
        if want.contains(&v.rank) {
            return Ok(());
        }
        let names: Vec<&str> = want.iter().map(|r| r.keyword()).collect();
        let d = Diagnostic::new(
            ErrorKind::Rank,
            e.span,
            format!(
                "{what} takes a {}, not a {}",
                names.join(" or a "),
                v.rank.keyword()
            ),
        )
        .label(format!("this is a {}", v.rank.keyword()));
        self.error(d);
        Err(())
    }
}

/// The error of an expression that went past an arena limit, at `at`.
fn overflow_error(at: Span, what: crate::expr::Overflow) -> Diagnostic {
    match what {
        crate::expr::Overflow::Depth => Diagnostic::new(
            ErrorKind::Invalid,
            at,
            format!(
                "this expression is nested more than {} deep once its function calls are expanded",
                crate::expr::MAX_DEPTH
            ),
        )
        .label("expanding this went past the limit")
        .help(
            "a function call is replaced by the function's body, so functions of functions nest their \
             bodies: name the inner values with `let` (a let is computed once and read, not expanded)",
        ),
        crate::expr::Overflow::Size => Diagnostic::new(
            ErrorKind::Invalid,
            at,
            format!(
                "the model expands to more than {} expression nodes",
                crate::expr::MAX_NODES
            ),
        )
        .label("expanding this went past the limit")
        .help(
            "a function call is replaced by the function's body, so a function that calls another \
             twice doubles in size with each level, and so can each prime of a derivative (the \
             product rule): name the inner values with `let`, or write the derivative out",
        ),
    }
}
