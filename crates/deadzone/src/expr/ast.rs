//! The syntax tree [`parse`](fn@super::parse) builds: literals, names resolved to indices, and
//! operations with the column they were written at. [`Expr`] holds it with the names, and
//! prints it back.

use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Func {
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Sqrt,
    Tanh,
    Atan,
    Abs,
}

impl Func {
    const ALL: [Func; 9] = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Exp,
        Func::Ln,
        Func::Sqrt,
        Func::Tanh,
        Func::Atan,
        Func::Abs,
    ];

    pub(crate) fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Sqrt => "sqrt",
            Func::Tanh => "tanh",
            Func::Atan => "atan",
            Func::Abs => "abs",
        }
    }

    pub(crate) fn from_name(name: &str) -> Option<Func> {
        Func::ALL.into_iter().find(|f| f.name() == name)
    }

    #[inline]
    pub(crate) fn apply_f64(self, a: f64) -> f64 {
        match self {
            Func::Sin => a.sin(),
            Func::Cos => a.cos(),
            Func::Tan => a.tan(),
            Func::Exp => a.exp(),
            Func::Ln => a.ln(),
            Func::Sqrt => a.sqrt(),
            Func::Tanh => a.tanh(),
            Func::Atan => a.atan(),
            Func::Abs => a.abs(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

impl BinOp {
    pub(crate) fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Pow => "^",
        }
    }

    /// `a op b` in `f64`; a power is `powf`.
    #[inline]
    pub(crate) fn rr(self, a: f64, b: f64) -> f64 {
        match self {
            BinOp::Add => a + b,
            BinOp::Sub => a - b,
            BinOp::Mul => a * b,
            BinOp::Div => a / b,
            BinOp::Pow => a.powf(b),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Kind {
    Num(f64),
    Const(&'static str, f64),
    Var(usize),
    Param(usize),
    Neg(Box<Node>),
    /// `a ^ b` (the only binary node: `+ - * /` form [`Kind::Chain`]s).
    Bin(BinOp, Box<Node>, Box<Node>),
    /// A left-associative chain `((a op₁ b) op₂ c) …` of `+`/`-` or of `*`/`/`, flat, so
    /// that a sum of 100 000 terms is one node of depth 1, not a tree 100 000 deep (which
    /// the recursive compiler, evaluators and `Drop` would overflow the stack on). It
    /// evaluates exactly as the left-deep tree it stands for, in the same order.
    Chain(Box<Node>, Vec<Link>),
    Call(Func, Box<Node>),
}

/// One `op rhs` step of a [`Kind::Chain`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Link {
    pub(crate) op: BinOp,
    /// 1-based column of the operator.
    pub(crate) col: usize,
    pub(crate) rhs: Node,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Node {
    pub(crate) kind: Kind,
    /// 1-based column of the literal, name, operator or function name.
    pub(crate) col: usize,
}

/// `Some(n)` if `op` is a power with the integer exponent `n` (as an `i32`).
pub(crate) fn integer_exponent(op: BinOp, b: f64) -> Option<i32> {
    (op == BinOp::Pow && b.fract() == 0.0 && b.abs() <= f64::from(i32::MAX)).then_some(b as i32)
}

/// A parsed expression over state variables and parameters: the syntax tree, with every
/// name resolved to the index of a variable or a parameter.
///
/// Created by [`parse`](fn@super::parse); compiled (with the parameter values) into a
/// [`Program`](super::Program), which evaluates it. `Display` prints it back, fully
/// parenthesized.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    pub(crate) root: Node,
    pub(crate) vars: Vec<String>,
    pub(crate) params: Vec<String>,
}

impl Expr {
    fn fmt_node(&self, n: &Node, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &n.kind {
            // Literals are never negative (a sign is a node of its own).
            Kind::Num(v) => {
                if v.fract() == 0.0 && v.abs() < 1e15 {
                    write!(f, "{v}")
                } else {
                    write!(f, "{v:?}")
                }
            }
            Kind::Const(name, _) => f.write_str(name),
            Kind::Var(i) => f.write_str(&self.vars[*i]),
            Kind::Param(i) => f.write_str(&self.params[*i]),
            Kind::Neg(a) => {
                f.write_str("(-")?;
                self.fmt_node(a, f)?;
                f.write_str(")")
            }
            Kind::Bin(op, a, b) => {
                f.write_str("(")?;
                self.fmt_node(a, f)?;
                write!(f, " {} ", op.symbol())?;
                self.fmt_node(b, f)?;
                f.write_str(")")
            }
            // Flat, `(a + b - c)`: it parses back to the same chain (left-associative), and
            // a long chain does not print as deeply nested parentheses.
            Kind::Chain(a, links) => {
                f.write_str("(")?;
                self.fmt_node(a, f)?;
                for l in links {
                    write!(f, " {} ", l.op.symbol())?;
                    self.fmt_node(&l.rhs, f)?;
                }
                f.write_str(")")
            }
            Kind::Call(func, a) => {
                write!(f, "{}(", func.name())?;
                self.fmt_node(a, f)?;
                f.write_str(")")
            }
        }
    }
}

impl fmt::Display for Expr {
    /// Prints the expression back with the names it was parsed with, every operation in
    /// parentheses except that a chain of `+`/`-` (or of `*`/`/`) is one group,
    /// `(a + b - c)`; the output parses to an expression that evaluates identically, unless
    /// that text is nested too deeply (each sign and call prints its own parentheses, so
    /// an input near the nesting limit can print beyond it).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.fmt_node(&self.root, f)
    }
}
