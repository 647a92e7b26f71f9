//! Expressions in scene files (initial conditions, damping profiles): the model
//! language's expression syntax, evaluated pointwise with named variables.

use stagger_dsl::ast::{BinOp, Expr, ExprKind};
use stagger_dsl::diagnostic::{Diagnostic, ErrorKind};
use stagger_dsl::expr::Func;
use std::collections::BTreeMap;

/// An expression compiled against a list of variables: names are indices now.
#[derive(Clone, Debug)]
enum Node {
    Num(f64),
    Var(usize),
    Neg(Box<Node>),
    Bin(BinOp, Box<Node>, Box<Node>),
    Pow(Box<Node>, Box<Node>),
    Call(Func, Vec<Node>),
    /// `normal(seed)`: the standard normal deviate of the point (its index from
    /// the variables `i` and `j`, at these positions) for that seed.
    Normal(u64, usize, usize),
}

/// A scene expression, ready to evaluate at every point.
#[derive(Clone, Debug)]
pub struct PointExpr {
    root: Node,
}

impl PointExpr {
    /// Parses `text`; every name must be one of `vars` (values given at each point,
    /// in this order) or of `constants` (substituted now). Error spans are byte
    /// offsets into `text`.
    pub fn parse(
        text: &str,
        vars: &[&str],
        constants: &BTreeMap<String, f64>,
    ) -> Result<PointExpr, Diagnostic> {
        let expr = stagger_dsl::parse::parse_expression(text)?;
        Ok(PointExpr {
            root: compile(&expr, vars, constants)?,
        })
    }

    /// The value at a point, given the variables in the order they were declared.
    pub fn eval(&self, values: &[f64]) -> f64 {
        eval(&self.root, values)
    }
}

fn compile(e: &Expr, vars: &[&str], constants: &BTreeMap<String, f64>) -> Result<Node, Diagnostic> {
    let sub = |x: &Expr| compile(x, vars, constants).map(Box::new);
    Ok(match &e.kind {
        ExprKind::Number(v) => Node::Num(*v),
        ExprKind::Name(id) => {
            if let Some(k) = vars.iter().position(|v| *v == id.name) {
                Node::Var(k)
            } else if let Some(v) = constants.get(&id.name) {
                Node::Num(*v)
            } else {
                let mut known: Vec<&str> = vars.to_vec();
                known.extend(constants.keys().map(String::as_str));
                return Err(Diagnostic::new(
                    ErrorKind::UnknownName,
                    id.span,
                    format!("unknown name `{}`", id.name),
                )
                .label("not a variable or constant here")
                .help(format!("names available: {}", known.join(", "))));
            }
        }
        ExprKind::Neg(a) => Node::Neg(sub(a)?),
        ExprKind::Binary(op, a, b) => Node::Bin(*op, sub(a)?, sub(b)?),
        ExprKind::Pow(a, b) => Node::Pow(sub(a)?, sub(b)?),
        ExprKind::Call { name, primes, args } if name.name == "normal" && *primes == 0 => {
            let (Some(i), Some(j)) = (
                vars.iter().position(|v| *v == "i"),
                vars.iter().position(|v| *v == "j"),
            ) else {
                return Err(Diagnostic::new(
                    ErrorKind::Invalid,
                    name.span,
                    "`normal(seed)` is a value per point: it is for initial conditions",
                )
                .label("not in a schedule"));
            };
            let seed = match args.as_slice() {
                [a] => match &a.kind {
                    ExprKind::Number(v) if *v >= 0.0 && v.fract() == 0.0 && *v < 2f64.powi(53) => {
                        *v as u64
                    }
                    _ => {
                        return Err(Diagnostic::new(
                            ErrorKind::Invalid,
                            a.span,
                            "the seed of `normal` is a whole number >= 0",
                        )
                        .label("not a whole number"));
                    }
                },
                _ => {
                    return Err(Diagnostic::new(
                        ErrorKind::Arity,
                        e.span,
                        format!(
                            "`normal` takes 1 argument (a seed), but {} were given",
                            args.len()
                        ),
                    )
                    .label("wrong number of arguments"));
                }
            };
            Node::Normal(seed, i, j)
        }
        ExprKind::Call { name, primes, args } => {
            let Some(f) = Func::from_name(&name.name).filter(|_| *primes == 0) else {
                return Err(Diagnostic::new(
                    ErrorKind::UnknownName,
                    name.span,
                    format!("unknown function `{}`", name.name),
                )
                .label("scene expressions take tanh, exp, log, sqrt, abs, sin, cos, atan, atan2, min, max, step (1 where x >= 0, else 0) and, in initial conditions, normal(seed)"));
            };
            if args.len() != f.arity() {
                return Err(Diagnostic::new(
                    ErrorKind::Arity,
                    e.span,
                    format!(
                        "`{}` takes {} argument(s), but {} were given",
                        f.name(),
                        f.arity(),
                        args.len()
                    ),
                )
                .label("wrong number of arguments"));
            }
            let args = args
                .iter()
                .map(|a| compile(a, vars, constants))
                .collect::<Result<Vec<_>, _>>()?;
            Node::Call(f, args)
        }
        ExprKind::Component(..)
        | ExprKind::Derivative { .. }
        | ExprKind::Variation { .. }
        | ExprKind::If { .. }
        | ExprKind::Indexed { .. }
        | ExprKind::Sum { .. } => {
            return Err(Diagnostic::new(
                ErrorKind::Invalid,
                e.span,
                "not allowed in a scene expression",
            )
            .label("scene expressions are numbers, names, arithmetic and functions"));
        }
    })
}

fn eval(n: &Node, values: &[f64]) -> f64 {
    match n {
        Node::Num(v) => *v,
        Node::Var(k) => values[*k],
        Node::Neg(a) => -eval(a, values),
        Node::Bin(op, a, b) => {
            let (x, y) = (eval(a, values), eval(b, values));
            match op {
                BinOp::Add => x + y,
                BinOp::Sub => x - y,
                BinOp::Mul => x * y,
                BinOp::Div => x / y,
            }
        }
        Node::Pow(a, b) => eval(a, values).powf(eval(b, values)),
        Node::Call(f, args) => {
            let x = eval(&args[0], values);
            let y = args.get(1).map_or(0.0, |b| eval(b, values));
            f.apply(x, y)
        }
        // Slot u64::MAX keeps these apart from the deviates a run draws for its
        // noise inputs.
        Node::Normal(seed, i, j) => {
            stagger_runtime::noise::normal(*seed, u64::MAX, 0, values[*i] as i64, values[*j] as i64)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluates_the_documents_initial_crack() {
        let mut c = BTreeMap::new();
        c.insert("nx".to_string(), 800.0);
        c.insert("ny".to_string(), 400.0);
        let e = PointExpr::parse(
            "1 - exp(-((j - ny/2 + 2.5)^2)^2 / 400) (1 + tanh((nx/8 - 5 - i)/5)) / 2",
            &["i", "j"],
            &c,
        )
        .unwrap();
        // deep inside the crack, on its centre line: broken
        assert!(e.eval(&[10.0, 197.5]) < 1e-6);
        // far to the right: intact
        assert!((e.eval(&[400.0, 197.5]) - 1.0).abs() < 1e-12);
        // far above: intact
        assert!((e.eval(&[10.0, 260.0]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn unknown_names_are_reported_with_what_is_available() {
        let e = PointExpr::parse("2 z", &["i", "j"], &BTreeMap::new()).unwrap_err();
        assert!(e.message.contains("`z`"));
        assert_eq!((e.span.start, e.span.end), (2, 3));
    }
}
