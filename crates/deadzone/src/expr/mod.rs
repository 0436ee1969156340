//! A small expression language for plant definitions in scenario files.
//!
//! A scenario may define a plant's `f`, `g` and `h` as text, e.g.
//! `-(M*g*L/I)*sin(x1) - (ke/I)*(x1 - x3)`. [`parse`] turns such a string into an
//! [`Expr`], which [`Expr::eval`] evaluates over any [`Scalar`]: `f64` for simulation and
//! (nested) dual numbers of `num-dual` for exact Lie derivatives. No existing crate
//! evaluates parsed expressions generically over dual numbers, so the language is
//! hand-written here and deliberately small.
//!
//! # Grammar
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary ('^' unary)?          (right-associative: 2^3^2 = 2^9)
//! primary := number | name | name '(' expr ')' | '(' expr ')'
//! number  := digits ['.' digits] [('e' | 'E') ['+' | '-'] digits]
//!          | '.' digits [exponent]          (1, 2.5, 1e-3, .5)
//! name    := (letter | '_') (letter | digit | '_')*
//! ```
//!
//! `^` binds tighter than unary minus, so `-x^2 = -(x^2)`, and its right operand may carry
//! a sign: `x^-1`. Whitespace is allowed anywhere between tokens. A `name` is, in this
//! order of precedence, a state variable, a parameter (both given to [`parse`]), or one of
//! the constants `pi` and `e`. The functions are `sin cos tan exp ln sqrt tanh atan abs`,
//! each with exactly one argument. Names are resolved when parsing, so evaluation does no
//! string look-ups.
//!
//! Limits, so that no text overflows a thread's stack or makes one evaluation unbounded:
//! parentheses, signs, powers and calls nest at most 100 levels deep, and an expression has
//! at most [`MAX_TERMS`] numbers and names. A chain `a + b - c + …` (or `a * b / c …`) is
//! one flat node evaluated left to right exactly as `((a + b) - c) + …`, so its length
//! never deepens the tree. Error messages quote long names and numbers, and callers quote
//! long expressions ([`excerpt`]), by at most 60 characters.
//!
//! # Evaluation
//!
//! The parsed tree is compiled to a flat postfix program over two small fixed-size stacks:
//! one of `f64` for the parts that depend on parameters and literals only (constant
//! subtrees such as `2*pi` are folded at parse time; parameter-only subtrees like
//! `M*g*L/I` are evaluated in `f64`, not in the dual type), and one of `D` for the parts
//! that depend on the state. Integer literal exponents (`x^2`) use `powi`, other constant
//! exponents `powf`, and state-dependent exponents `powd`. Evaluation does not allocate.
//! When the parameter values are fixed, [`Expr::bind`] folds them into the program too.
//!
//! # Smoothness
//!
//! Dual numbers happily "differentiate" `abs` at 0 or `sqrt` at 0 and return a wrong or
//! infinite derivative. [`Expr::check_smooth`] evaluates in `f64` and reports the first
//! operation applied where it is not differentiable or not defined, so callers can reject
//! such states (e.g. the initial state) instead of silently using wrong derivatives.

use std::f64::consts;
use std::fmt;

use crate::plant::Scalar;

/// Capacity of each evaluation stack (`f64` and `D`).
const STACK: usize = 32;
/// Maximum nesting of parentheses, signs, powers and function calls accepted by the parser.
/// Chains of `+ - * /` are flat nodes and do not nest, so the parsed tree is at most about
/// three times this deep, whatever the length of the text: the recursive compiler and
/// evaluators then need well under 100 kB of stack.
const MAX_NESTING: usize = 100;
/// The most terms (numbers and names) an expression may have: generous for any plant, it
/// bounds the work of one evaluation.
pub const MAX_TERMS: usize = 100_000;
/// The most characters of an expression, a token or a name that an error message quotes.
const QUOTE_CHARS: usize = 60;
/// The function names, as listed in error messages.
const FUNCTION_LIST: &str = "sin, cos, tan, exp, ln, sqrt, tanh, atan, abs";
/// `tan` at `a` is reported as a pole if `|cos(a)|` is at most this.
const TAN_POLE_TOLERANCE: f64 = 1e-12;

/// An error in an expression's text. Its `Display` starts with `column N: ` (1-based,
/// in characters) and does not name the field the text came from; callers prefix it,
/// e.g. `format!("plant.f[1]: {err}")`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExprError {
    /// The text is empty or only whitespace.
    #[error("column 1: empty expression")]
    Empty,
    /// An unexpected token (or character, or end of input).
    #[error("column {column}: expected {expected}, found {found}")]
    Syntax {
        /// 1-based column of the offending token.
        column: usize,
        /// What would have been accepted there.
        expected: String,
        /// What was found: a quoted token or `end of input`.
        found: String,
    },
    /// A complete expression is followed by more input.
    #[error("column {column}: expected an operator or end of input, found {found}")]
    Trailing {
        /// 1-based column of the first token after the expression.
        column: usize,
        /// That token, quoted.
        found: String,
    },
    /// A name that is neither a variable, a parameter nor a constant.
    #[error(
        "column {column}: unknown symbol '{}' (variables: {}; parameters: {})",
        clip(.name),
        list(.variables),
        list(.parameters)
    )]
    UnknownSymbol {
        /// 1-based column of the name.
        column: usize,
        /// The name.
        name: String,
        /// The known variable names.
        variables: Vec<String>,
        /// The known parameter names.
        parameters: Vec<String>,
    },
    /// A call of a name that is not a function.
    #[error("column {column}: unknown function '{}' (functions: {FUNCTION_LIST})", clip(.name))]
    UnknownFunction {
        /// 1-based column of the name.
        column: usize,
        /// The name.
        name: String,
    },
    /// A function called with other than exactly one argument.
    #[error("column {column}: '{name}' takes exactly 1 argument, found {found}")]
    ArgumentCount {
        /// 1-based column of the function name.
        column: usize,
        /// The function.
        name: String,
        /// The number of arguments given.
        found: usize,
    },
    /// Parentheses, signs or powers nested more deeply than the parser accepts.
    #[error("column {column}: expression nested more than {MAX_NESTING} levels deep")]
    TooDeep {
        /// 1-based column where the limit was exceeded.
        column: usize,
    },
    /// More than [`MAX_TERMS`] numbers and names.
    #[error("column {column}: expression has {terms} terms; at most {MAX_TERMS}")]
    TooLarge {
        /// 1-based column of the first term beyond the limit.
        column: usize,
        /// The number of terms.
        terms: usize,
    },
    /// The expression needs more evaluation stack than is available (deeply
    /// right-nested operations such as `x^x^x^…`).
    #[error("column 1: expression too complex to evaluate (needs {needed} stack slots, at most {STACK})")]
    TooComplex {
        /// The stack depth the expression would need.
        needed: usize,
    },
}

impl ExprError {
    /// The 1-based column (in characters) the error refers to.
    pub fn column(&self) -> usize {
        match self {
            ExprError::Empty | ExprError::TooComplex { .. } => 1,
            ExprError::Syntax { column, .. }
            | ExprError::Trailing { column, .. }
            | ExprError::UnknownSymbol { column, .. }
            | ExprError::UnknownFunction { column, .. }
            | ExprError::ArgumentCount { column, .. }
            | ExprError::TooDeep { column }
            | ExprError::TooLarge { column, .. } => *column,
        }
    }
}

/// The names for an error message: `none`, or the first 20 (each clipped by [`clip`]) and
/// how many more there are.
fn list(names: &[String]) -> String {
    const MOST: usize = 20;
    if names.is_empty() {
        return "none".to_owned();
    }
    let shown: Vec<String> = names.iter().take(MOST).map(|n| clip(n)).collect();
    let mut s = shown.join(", ");
    if names.len() > MOST {
        s += &format!(" and {} more", names.len() - MOST);
    }
    s
}

/// `s` if it has at most [`QUOTE_CHARS`] characters, else its first [`QUOTE_CHARS`] and `…`.
fn clip(s: &str) -> String {
    match s.char_indices().nth(QUOTE_CHARS) {
        None => s.to_owned(),
        Some((end, _)) => format!("{}…", &s[..end]),
    }
}

/// `src` quoted (escaped as by `{:?}`) for an error message: whole if it has at most 60
/// characters, else the 60 around the 1-based `column` (in characters) with `…` where it
/// is cut, e.g. `"…x1 + x1 + x1 $ x1 + …"`. Callers quote an expression with this, so a
/// 200 kB expression does not end up whole in a message.
pub fn excerpt(src: &str, column: usize) -> String {
    let chars: Vec<char> = src.chars().collect();
    if chars.len() <= QUOTE_CHARS {
        return format!("{src:?}");
    }
    let at = column.saturating_sub(1).min(chars.len());
    let start = at
        .saturating_sub(QUOTE_CHARS / 2)
        .min(chars.len() - QUOTE_CHARS);
    let end = start + QUOTE_CHARS;
    let window: String = chars[start..end].iter().collect();
    format!(
        "\"{}{}{}\"",
        if start > 0 { "…" } else { "" },
        window.escape_debug(),
        if end < chars.len() { "…" } else { "" }
    )
}

/// Why an operation is not smooth at the point where [`Expr::check_smooth`] evaluated it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NonsmoothKind {
    /// Defined but not differentiable (`abs` at 0, `sqrt` at 0, `0^1.5`).
    NotDifferentiable,
    /// Not defined (`ln` at ≤ 0, `sqrt` of a negative number, `(-2)^0.5`).
    Undefined,
    /// Division by zero (`/`, or a negative power of 0).
    DivisionByZero,
    /// `tan` within `1e-12` (in `|cos|`) of a pole.
    Pole,
    /// The operation overflowed to an infinite or NaN result.
    NotFinite,
    /// A variable or parameter value is not finite.
    NonFiniteInput,
}

/// An operation evaluated where it is not differentiable or not defined, found by
/// [`Expr::check_smooth`]. `Display` gives e.g. `column 5: 'abs' is not differentiable at 0`
/// (without a field name, like [`ExprError`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Nonsmooth {
    /// 1-based column of the function name or operator in the source.
    pub column: usize,
    /// The function (`"abs"`), operator (`"/"`, `"^"`, `"+"`, …) or, for
    /// [`NonsmoothKind::NonFiniteInput`], the variable or parameter name.
    pub function: String,
    /// The offending value: the function's argument, the divisor, the base of a power, the
    /// non-finite result ([`NonsmoothKind::NotFinite`]) or input value.
    pub value: f64,
    /// What is wrong.
    pub kind: NonsmoothKind,
}

impl fmt::Display for Nonsmooth {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (c, name, v) = (self.column, &self.function, self.value);
        let base = if name == "^" { "base " } else { "" };
        match self.kind {
            NonsmoothKind::NotDifferentiable => {
                write!(f, "column {c}: '{name}' is not differentiable at {base}{v}")
            }
            NonsmoothKind::Undefined => {
                write!(f, "column {c}: '{name}' is not defined at {base}{v}")
            }
            NonsmoothKind::DivisionByZero => write!(f, "column {c}: '{name}' divides by zero"),
            NonsmoothKind::Pole => write!(f, "column {c}: '{name}' has a pole at {v}"),
            NonsmoothKind::NotFinite => {
                write!(f, "column {c}: '{name}' gives a non-finite result ({v})")
            }
            NonsmoothKind::NonFiniteInput => write!(f, "column {c}: '{name}' is not finite ({v})"),
        }
    }
}

impl std::error::Error for Nonsmooth {}

// ---------------------------------------------------------------------------------------
// Tree
// ---------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Func {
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

    fn name(self) -> &'static str {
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

    fn from_name(name: &str) -> Option<Func> {
        Func::ALL.into_iter().find(|f| f.name() == name)
    }

    #[inline]
    fn apply_f64(self, a: f64) -> f64 {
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

    #[inline]
    fn apply<D: Scalar>(self, a: D) -> D {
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
enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

impl BinOp {
    fn symbol(self) -> &'static str {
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
    fn rr(self, a: f64, b: f64) -> f64 {
        match self {
            BinOp::Add => a + b,
            BinOp::Sub => a - b,
            BinOp::Mul => a * b,
            BinOp::Div => a / b,
            BinOp::Pow => a.powf(b),
        }
    }

    /// `a op b` for a state-dependent `a` and a real `b`; a power is `powf`.
    #[inline]
    fn dr<D: Scalar>(self, a: D, b: f64) -> D {
        match self {
            BinOp::Add => a + b,
            BinOp::Sub => a - b,
            BinOp::Mul => a * b,
            BinOp::Div => a / b,
            BinOp::Pow => a.powf(b),
        }
    }

    /// `a op b` for a real `a` and a state-dependent `b`; a power is `powd`.
    #[inline]
    fn rd<D: Scalar>(self, a: f64, b: D) -> D {
        match self {
            BinOp::Add => b + a,
            BinOp::Sub => -b + a,
            BinOp::Mul => b * a,
            BinOp::Div => b.recip() * a,
            BinOp::Pow => D::from(a).powd(b),
        }
    }

    /// `a op b` for state-dependent `a` and `b`; a power is `powd`.
    #[inline]
    fn dd<D: Scalar>(self, a: D, b: D) -> D {
        match self {
            BinOp::Add => a + b,
            BinOp::Sub => a - b,
            BinOp::Mul => a * b,
            BinOp::Div => a / b,
            BinOp::Pow => a.powd(b),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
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
struct Link {
    op: BinOp,
    /// 1-based column of the operator.
    col: usize,
    rhs: Node,
}

#[derive(Debug, Clone, PartialEq)]
struct Node {
    kind: Kind,
    /// 1-based column of the literal, name, operator or function name.
    col: usize,
}

impl Node {
    fn visit(&self, f: &mut impl FnMut(&Node)) {
        f(self);
        match &self.kind {
            Kind::Num(_) | Kind::Const(..) | Kind::Var(_) | Kind::Param(_) => {}
            Kind::Neg(a) | Kind::Call(_, a) => a.visit(f),
            Kind::Bin(_, a, b) => {
                a.visit(f);
                b.visit(f);
            }
            Kind::Chain(a, links) => {
                a.visit(f);
                for l in links {
                    l.rhs.visit(f);
                }
            }
        }
    }

    fn any(&self, pred: &impl Fn(&Kind) -> bool) -> bool {
        pred(&self.kind)
            || match &self.kind {
                Kind::Num(_) | Kind::Const(..) | Kind::Var(_) | Kind::Param(_) => false,
                Kind::Neg(a) | Kind::Call(_, a) => a.any(pred),
                Kind::Bin(_, a, b) => a.any(pred) || b.any(pred),
                Kind::Chain(a, links) => a.any(pred) || links.iter().any(|l| l.rhs.any(pred)),
            }
    }

    fn has_var(&self) -> bool {
        self.any(&|k| matches!(k, Kind::Var(_)))
    }
}

/// `Some(n)` if `op` is a power with the integer exponent `n` (as an `i32`).
fn integer_exponent(op: BinOp, b: f64) -> Option<i32> {
    (op == BinOp::Pow && b.fract() == 0.0 && b.abs() <= f64::from(i32::MAX)).then_some(b as i32)
}

// ---------------------------------------------------------------------------------------
// Compiled program
// ---------------------------------------------------------------------------------------

/// One postfix instruction. `R…` work on the `f64` stack, `D…` on the `D` stack; `K` is an
/// immediate literal operand.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Instr {
    RConst(f64),
    RParam(u32),
    RNeg,
    RCall(Func),
    /// r: a b → a op b.
    RBin(BinOp),
    /// r: a → a op k.
    RBinK(BinOp, f64),
    /// r: a → k op a.
    RKBin(BinOp, f64),
    RPowi(i32),
    DVar(u32),
    DNeg,
    DCall(Func),
    /// d: a b → a op b.
    DBin(BinOp),
    /// d: a, r: b → d: a op b.
    DBinR(BinOp),
    /// r: a, d: b → d: a op b.
    RBinD(BinOp),
    /// d: a → a op k.
    DBinK(BinOp, f64),
    /// d: a → k op a.
    KBinD(BinOp, f64),
    DPowi(i32),
}

enum Class {
    /// A folded literal, not yet emitted.
    Lit(f64),
    /// Emitted; on the `f64` stack.
    Real,
    /// Emitted; on the `D` stack.
    Dual,
}

#[derive(Default)]
struct Compiler {
    code: Vec<Instr>,
    r: usize,
    r_max: usize,
    d: usize,
    d_max: usize,
}

impl Compiler {
    fn emit(&mut self, ins: Instr) {
        use Instr::*;
        match ins {
            RConst(_) | RParam(_) => self.r += 1,
            RBin(_) | DBinR(_) | RBinD(_) => self.r -= 1,
            DVar(_) => self.d += 1,
            DBin(_) => self.d -= 1,
            RNeg | RCall(_) | RBinK(..) | RKBin(..) | RPowi(_) | DNeg | DCall(_) | DBinK(..)
            | KBinD(..) | DPowi(_) => {}
        }
        self.r_max = self.r_max.max(self.r);
        self.d_max = self.d_max.max(self.d);
        self.code.push(ins);
    }

    fn compile(&mut self, n: &Node) -> Class {
        match &n.kind {
            Kind::Num(v) | Kind::Const(_, v) => Class::Lit(*v),
            Kind::Param(i) => {
                self.emit(Instr::RParam(*i as u32));
                Class::Real
            }
            Kind::Var(i) => {
                self.emit(Instr::DVar(*i as u32));
                Class::Dual
            }
            Kind::Neg(a) => match self.compile(a) {
                Class::Lit(v) => Class::Lit(-v),
                Class::Real => {
                    self.emit(Instr::RNeg);
                    Class::Real
                }
                Class::Dual => {
                    self.emit(Instr::DNeg);
                    Class::Dual
                }
            },
            Kind::Call(f, a) => match self.compile(a) {
                Class::Lit(v) => Class::Lit(f.apply_f64(v)),
                Class::Real => {
                    self.emit(Instr::RCall(*f));
                    Class::Real
                }
                Class::Dual => {
                    self.emit(Instr::DCall(*f));
                    Class::Dual
                }
            },
            Kind::Bin(op, a, b) => {
                let ca = self.compile(a);
                let cb = self.compile(b);
                self.binary(*op, ca, cb)
            }
            // The code of the left-deep tree `((a op₁ b) op₂ c) …`, built by a loop.
            Kind::Chain(a, links) => {
                let mut ca = self.compile(a);
                for l in links {
                    let cb = self.compile(&l.rhs);
                    ca = self.binary(l.op, ca, cb);
                }
                ca
            }
        }
    }

    /// Combines the operands `ca op cb`, whose code (if any) is already emitted in that
    /// order: folds two literals, else emits the one instruction for the operand classes.
    fn binary(&mut self, op: BinOp, ca: Class, cb: Class) -> Class {
        if let Class::Lit(k) = cb {
            if let Some(n) = integer_exponent(op, k) {
                return match ca {
                    Class::Lit(v) => Class::Lit(v.powi(n)),
                    Class::Real => {
                        self.emit(Instr::RPowi(n));
                        Class::Real
                    }
                    Class::Dual => {
                        self.emit(Instr::DPowi(n));
                        Class::Dual
                    }
                };
            }
        }
        let (ins, class) = match (ca, cb) {
            (Class::Lit(a), Class::Lit(b)) => return Class::Lit(op.rr(a, b)),
            (Class::Lit(a), Class::Real) => (Instr::RKBin(op, a), Class::Real),
            (Class::Real, Class::Lit(b)) => (Instr::RBinK(op, b), Class::Real),
            (Class::Real, Class::Real) => (Instr::RBin(op), Class::Real),
            (Class::Lit(a), Class::Dual) => (Instr::KBinD(op, a), Class::Dual),
            (Class::Dual, Class::Lit(b)) => (Instr::DBinK(op, b), Class::Dual),
            (Class::Real, Class::Dual) => (Instr::RBinD(op), Class::Dual),
            (Class::Dual, Class::Real) => (Instr::DBinR(op), Class::Dual),
            (Class::Dual, Class::Dual) => (Instr::DBin(op), Class::Dual),
        };
        self.emit(ins);
        class
    }
}

/// Compiles a tree: the program, whether its result is on the `D` stack, and the stack
/// depth it needs.
fn compile(root: &Node) -> (Vec<Instr>, bool, usize) {
    let mut c = Compiler::default();
    let dual_result = match c.compile(root) {
        Class::Lit(v) => {
            c.emit(Instr::RConst(v));
            false
        }
        Class::Real => false,
        Class::Dual => true,
    };
    let needed = c.r_max.max(c.d_max);
    (c.code, dual_result, needed)
}

/// A parsed expression over state variables and parameters, compiled for evaluation.
///
/// Created by [`parse`]; evaluated with [`Expr::eval`]; checked for non-differentiable
/// points with [`Expr::check_smooth`]. `Display` prints it back, fully parenthesized.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    root: Node,
    code: Vec<Instr>,
    /// Whether the result is on the `D` stack (else on the `f64` stack).
    dual_result: bool,
    vars: Vec<String>,
    params: Vec<String>,
}

impl Expr {
    /// Evaluates the expression at the state `x` with parameter values `params`, over any
    /// [`Scalar`] (`f64` or nested dual numbers). `x` and `params` are indexed in the order
    /// of the names given to [`parse`]. Does not allocate.
    ///
    /// # Panics
    ///
    /// If `x` or `params` is too short for an index the expression uses.
    pub fn eval<D: Scalar>(&self, x: &[D], params: &[f64]) -> D {
        // Stack machine with the top of each stack cached in a local (`rt`, `dt`); the
        // arrays hold the values below it. Depths were checked against `STACK` at parse time.
        let mut r = [0.0_f64; STACK];
        let mut d = [D::from(0.0); STACK];
        let (mut rp, mut dp) = (0_usize, 0_usize);
        let mut rt = 0.0_f64;
        let mut dt = D::from(0.0);
        for ins in &self.code {
            match *ins {
                Instr::RConst(v) => {
                    r[rp] = rt;
                    rp += 1;
                    rt = v;
                }
                Instr::RParam(i) => {
                    r[rp] = rt;
                    rp += 1;
                    rt = params[i as usize];
                }
                Instr::RNeg => rt = -rt,
                Instr::RCall(f) => rt = f.apply_f64(rt),
                Instr::RBin(op) => {
                    rp -= 1;
                    rt = op.rr(r[rp], rt);
                }
                Instr::RBinK(op, k) => rt = op.rr(rt, k),
                Instr::RKBin(op, k) => rt = op.rr(k, rt),
                Instr::RPowi(n) => rt = rt.powi(n),
                Instr::DVar(i) => {
                    d[dp] = dt;
                    dp += 1;
                    dt = x[i as usize];
                }
                Instr::DNeg => dt = -dt,
                Instr::DCall(f) => dt = f.apply(dt),
                Instr::DBin(op) => {
                    dp -= 1;
                    dt = op.dd(d[dp], dt);
                }
                Instr::DBinR(op) => {
                    dt = op.dr(dt, rt);
                    rp -= 1;
                    rt = r[rp];
                }
                Instr::RBinD(op) => {
                    dt = op.rd(rt, dt);
                    rp -= 1;
                    rt = r[rp];
                }
                Instr::DBinK(op, k) => dt = op.dr(dt, k),
                Instr::KBinD(op, k) => dt = op.rd(k, dt),
                Instr::DPowi(n) => dt = dt.powi(n),
            }
        }
        if self.dual_result {
            dt
        } else {
            D::from(rt)
        }
    }

    /// Evaluates the expression in `f64` at `x` and reports the first operation (in
    /// evaluation order) applied where it is not differentiable or not defined: `abs` at 0,
    /// `sqrt` at ≤ 0, `ln` at ≤ 0, division by 0, `tan` within `1e-12` (in `|cos|`) of a
    /// pole, a power with base ≤ 0 and a non-integer or state-dependent exponent (or base 0
    /// and a negative exponent), a non-finite intermediate result, or a non-finite input.
    ///
    /// # Panics
    ///
    /// If `x` or `params` is too short for an index the expression uses.
    pub fn check_smooth(&self, x: &[f64], params: &[f64]) -> Result<(), Nonsmooth> {
        self.checked(&self.root, x, params).map(|_| ())
    }

    fn checked(&self, n: &Node, x: &[f64], params: &[f64]) -> Result<f64, Nonsmooth> {
        let fail = |function: &str, value: f64, kind| {
            Err(Nonsmooth {
                column: n.col,
                function: function.to_owned(),
                value,
                kind,
            })
        };
        let (name, v) = match &n.kind {
            Kind::Num(v) | Kind::Const(_, v) => return Ok(*v),
            Kind::Var(i) => {
                let v = x[*i];
                if !v.is_finite() {
                    return fail(&self.vars[*i], v, NonsmoothKind::NonFiniteInput);
                }
                return Ok(v);
            }
            Kind::Param(i) => {
                let v = params[*i];
                if !v.is_finite() {
                    return fail(&self.params[*i], v, NonsmoothKind::NonFiniteInput);
                }
                return Ok(v);
            }
            Kind::Neg(a) => ("-", -self.checked(a, x, params)?),
            Kind::Call(f, a) => {
                let a = self.checked(a, x, params)?;
                let bad = match f {
                    Func::Abs if a == 0.0 => Some(NonsmoothKind::NotDifferentiable),
                    Func::Sqrt if a == 0.0 => Some(NonsmoothKind::NotDifferentiable),
                    Func::Sqrt | Func::Ln if a <= 0.0 => Some(NonsmoothKind::Undefined),
                    Func::Tan if a.cos().abs() <= TAN_POLE_TOLERANCE => Some(NonsmoothKind::Pole),
                    _ => None,
                };
                if let Some(kind) = bad {
                    return fail(f.name(), a, kind);
                }
                (f.name(), f.apply_f64(a))
            }
            Kind::Bin(op, a, b) => {
                let va = self.checked(a, x, params)?;
                return self.checked_binary(*op, n.col, va, b, x, params);
            }
            // As the left-deep tree it stands for: each step checked in order.
            Kind::Chain(a, links) => {
                let mut va = self.checked(a, x, params)?;
                for l in links {
                    va = self.checked_binary(l.op, l.col, va, &l.rhs, x, params)?;
                }
                return Ok(va);
            }
        };
        if v.is_finite() {
            Ok(v)
        } else {
            fail(name, v, NonsmoothKind::NotFinite)
        }
    }

    /// `va op b` for [`Expr::checked`], the operator at column `col`: checks `b`, then the
    /// operation, then that its result is finite.
    fn checked_binary(
        &self,
        op: BinOp,
        col: usize,
        va: f64,
        b: &Node,
        x: &[f64],
        params: &[f64],
    ) -> Result<f64, Nonsmooth> {
        let fail = |function: &str, value: f64, kind| {
            Err(Nonsmooth {
                column: col,
                function: function.to_owned(),
                value,
                kind,
            })
        };
        let vb = self.checked(b, x, params)?;
        let v = match op {
            BinOp::Div if vb == 0.0 => {
                return fail("/", vb, NonsmoothKind::DivisionByZero);
            }
            BinOp::Pow => {
                let bad = if b.has_var() {
                    // `powd` = exp(ln(a) * b).
                    match va {
                        _ if va > 0.0 => None,
                        _ if va == 0.0 => Some(NonsmoothKind::NotDifferentiable),
                        _ => Some(NonsmoothKind::Undefined),
                    }
                } else if vb.fract() == 0.0 {
                    (va == 0.0 && vb < 0.0).then_some(NonsmoothKind::DivisionByZero)
                } else if va < 0.0 || (va == 0.0 && vb < 0.0) {
                    Some(NonsmoothKind::Undefined)
                } else if va == 0.0 {
                    Some(NonsmoothKind::NotDifferentiable)
                } else {
                    None
                };
                if let Some(kind) = bad {
                    return fail("^", va, kind);
                }
                match integer_exponent(op, vb) {
                    Some(n) => va.powi(n),
                    None => va.powf(vb),
                }
            }
            _ => op.rr(va, vb),
        };
        if v.is_finite() {
            Ok(v)
        } else {
            fail(op.symbol(), v, NonsmoothKind::NotFinite)
        }
    }

    /// The expression specialized to fixed parameter values: every parameter becomes a
    /// literal and constant subtrees are folded, so evaluation does only the state-dependent
    /// work. The result evaluates like `self` with these `params` (its own `eval` and
    /// `check_smooth` ignore their `params` argument, which may be empty), reports the same
    /// columns, and prints the values in place of the parameter names.
    ///
    /// Folding never deepens the evaluation stacks, so this cannot fail.
    ///
    /// # Panics
    ///
    /// If `params` is too short for an index the expression uses.
    pub fn bind(&self, params: &[f64]) -> Expr {
        fn subst(n: &Node, params: &[f64]) -> Node {
            let kind = match &n.kind {
                Kind::Param(i) => Kind::Num(params[*i]),
                Kind::Num(_) | Kind::Const(..) | Kind::Var(_) => n.kind.clone(),
                Kind::Neg(a) => Kind::Neg(Box::new(subst(a, params))),
                Kind::Call(f, a) => Kind::Call(*f, Box::new(subst(a, params))),
                Kind::Bin(op, a, b) => {
                    Kind::Bin(*op, Box::new(subst(a, params)), Box::new(subst(b, params)))
                }
                Kind::Chain(a, links) => Kind::Chain(
                    Box::new(subst(a, params)),
                    links
                        .iter()
                        .map(|l| Link {
                            op: l.op,
                            col: l.col,
                            rhs: subst(&l.rhs, params),
                        })
                        .collect(),
                ),
            };
            Node { kind, col: n.col }
        }
        let root = subst(&self.root, params);
        let (code, dual_result, _) = compile(&root);
        Expr {
            root,
            code,
            dual_result,
            vars: self.vars.clone(),
            params: self.params.clone(),
        }
    }

    /// The indices of the state variables the expression uses, ascending, without repeats.
    pub fn variables_used(&self) -> Vec<usize> {
        let mut used = Vec::new();
        self.root.visit(&mut |n| {
            if let Kind::Var(i) = n.kind {
                used.push(i);
            }
        });
        used.sort_unstable();
        used.dedup();
        used
    }

    /// The indices of the parameters the expression uses, ascending, without repeats.
    pub fn parameters_used(&self) -> Vec<usize> {
        let mut used = Vec::new();
        self.root.visit(&mut |n| {
            if let Kind::Param(i) = n.kind {
                used.push(i);
            }
        });
        used.sort_unstable();
        used.dedup();
        used
    }

    /// Whether the expression mentions state variable `i` (syntactically: `x1 - x1` counts).
    pub fn depends_on_var(&self, i: usize) -> bool {
        self.root.any(&|k| matches!(k, Kind::Var(j) if *j == i))
    }

    /// Whether the expression mentions no state variable (it may use parameters).
    pub fn is_state_independent(&self) -> bool {
        !self.root.has_var()
    }

    fn fmt_node(&self, n: &Node, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &n.kind {
            Kind::Num(v) => {
                // Negative numbers only come from `bind`; parenthesize them so that
                // `(-2) ^ 2` prints back as such.
                let (open, close) = if v.is_sign_negative() {
                    ("(", ")")
                } else {
                    ("", "")
                };
                if v.fract() == 0.0 && v.abs() < 1e15 {
                    write!(f, "{open}{v}{close}")
                } else {
                    write!(f, "{open}{v:?}{close}")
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

// ---------------------------------------------------------------------------------------
// Lexer and parser
// ---------------------------------------------------------------------------------------

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    /// One of `+ - * / ^ ( ) ,`.
    Sym(char),
    /// Any other character.
    Bad(char),
    End,
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    col: usize,
    text: String,
}

impl Token {
    fn found(&self) -> String {
        match self.tok {
            Tok::End => "end of input".to_owned(),
            _ => format!("'{}'", clip(&self.text)),
        }
    }
}

fn lex(src: &str) -> Result<Vec<Token>, ExprError> {
    let chars: Vec<char> = src.chars().collect();
    let mut tokens = Vec::new();
    let mut i = 0;
    let found_at = |i: usize| match chars.get(i) {
        Some(c) => format!("'{c}'"),
        None => "end of input".to_owned(),
    };
    while i < chars.len() {
        let c = chars[i];
        let start = i;
        let tok = if c.is_whitespace() {
            i += 1;
            continue;
        } else if c.is_ascii_digit()
            || (c == '.' && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit()))
        {
            while chars.get(i).is_some_and(|d| d.is_ascii_digit()) {
                i += 1;
            }
            if chars.get(i) == Some(&'.') {
                i += 1;
                while chars.get(i).is_some_and(|d| d.is_ascii_digit()) {
                    i += 1;
                }
            }
            if matches!(chars.get(i), Some('e' | 'E')) {
                i += 1;
                if matches!(chars.get(i), Some('+' | '-')) {
                    i += 1;
                }
                if !chars.get(i).is_some_and(|d| d.is_ascii_digit()) {
                    return Err(ExprError::Syntax {
                        column: i + 1,
                        expected: "a digit in the exponent of a number".to_owned(),
                        found: found_at(i),
                    });
                }
                while chars.get(i).is_some_and(|d| d.is_ascii_digit()) {
                    i += 1;
                }
            }
            let text: String = chars[start..i].iter().collect();
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Tok::Num(v),
                _ => {
                    return Err(ExprError::Syntax {
                        column: start + 1,
                        expected: "a finite number".to_owned(),
                        found: format!("'{}'", clip(&text)),
                    });
                }
            }
        } else if c.is_alphabetic() || c == '_' {
            while chars
                .get(i)
                .is_some_and(|d| d.is_alphanumeric() || *d == '_')
            {
                i += 1;
            }
            Tok::Ident(chars[start..i].iter().collect())
        } else {
            i += 1;
            if "+-*/^(),".contains(c) {
                Tok::Sym(c)
            } else {
                Tok::Bad(c)
            }
        };
        tokens.push(Token {
            tok,
            col: start + 1,
            text: chars[start..i].iter().collect(),
        });
    }
    tokens.push(Token {
        tok: Tok::End,
        col: chars.len() + 1,
        text: String::new(),
    });
    Ok(tokens)
}

struct Parser<'a> {
    tokens: Vec<Token>,
    pos: usize,
    depth: usize,
    vars: &'a [&'a str],
    params: &'a [&'a str],
}

impl Parser<'_> {
    fn peek(&self) -> &Token {
        &self.tokens[self.pos]
    }

    fn next(&mut self) -> Token {
        let t = self.tokens[self.pos].clone();
        if t.tok != Tok::End {
            self.pos += 1;
        }
        t
    }

    fn at(&self, c: char) -> bool {
        self.peek().tok == Tok::Sym(c)
    }

    fn syntax(&self, expected: &str) -> ExprError {
        ExprError::Syntax {
            column: self.peek().col,
            expected: expected.to_owned(),
            found: self.peek().found(),
        }
    }

    fn expect_close(&mut self) -> Result<(), ExprError> {
        if self.at(')') {
            self.next();
            Ok(())
        } else {
            Err(self.syntax("')' or an operator"))
        }
    }

    fn expr(&mut self) -> Result<Node, ExprError> {
        let first = self.term()?;
        self.chain(first, Self::term, |t| match t {
            Tok::Sym('+') => Some(BinOp::Add),
            Tok::Sym('-') => Some(BinOp::Sub),
            _ => None,
        })
    }

    fn term(&mut self) -> Result<Node, ExprError> {
        let first = self.unary()?;
        self.chain(first, Self::unary, |t| match t {
            Tok::Sym('*') => Some(BinOp::Mul),
            Tok::Sym('/') => Some(BinOp::Div),
            _ => None,
        })
    }

    /// `first (op operand)*` as one flat [`Kind::Chain`] (or `first` alone): the tree stays
    /// as deep as the nesting, however long the chain.
    fn chain(
        &mut self,
        first: Node,
        operand: fn(&mut Self) -> Result<Node, ExprError>,
        op_of: fn(&Tok) -> Option<BinOp>,
    ) -> Result<Node, ExprError> {
        let mut links = Vec::new();
        while let Some(op) = op_of(&self.peek().tok) {
            let col = self.next().col;
            let rhs = operand(self)?;
            links.push(Link { op, col, rhs });
        }
        if links.is_empty() {
            return Ok(first);
        }
        let col = first.col;
        Ok(Node {
            kind: Kind::Chain(Box::new(first), links),
            col,
        })
    }

    fn unary(&mut self) -> Result<Node, ExprError> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(ExprError::TooDeep {
                column: self.peek().col,
            });
        }
        let node = if self.at('-') {
            let col = self.next().col;
            let a = self.unary()?;
            Node {
                kind: Kind::Neg(Box::new(a)),
                col,
            }
        } else if self.at('+') {
            self.next();
            self.unary()?
        } else {
            self.power()?
        };
        self.depth -= 1;
        Ok(node)
    }

    fn power(&mut self) -> Result<Node, ExprError> {
        let base = self.primary()?;
        if !self.at('^') {
            return Ok(base);
        }
        let col = self.next().col;
        let exponent = self.unary()?;
        Ok(Node {
            kind: Kind::Bin(BinOp::Pow, Box::new(base), Box::new(exponent)),
            col,
        })
    }

    fn primary(&mut self) -> Result<Node, ExprError> {
        let t = self.peek().clone();
        match t.tok {
            Tok::Num(v) => {
                self.next();
                Ok(Node {
                    kind: Kind::Num(v),
                    col: t.col,
                })
            }
            Tok::Sym('(') => {
                self.next();
                let inner = self.expr()?;
                self.expect_close()?;
                Ok(inner)
            }
            Tok::Ident(name) => {
                self.next();
                if self.at('(') {
                    self.call(&name, t.col)
                } else {
                    self.symbol(&name, t.col)
                }
            }
            _ => Err(self.syntax("a number, a name or '('")),
        }
    }

    fn call(&mut self, name: &str, col: usize) -> Result<Node, ExprError> {
        let Some(func) = Func::from_name(name) else {
            return Err(ExprError::UnknownFunction {
                column: col,
                name: name.to_owned(),
            });
        };
        self.next(); // '('
        let mut args = Vec::new();
        if !self.at(')') {
            args.push(self.expr()?);
            while self.at(',') {
                self.next();
                args.push(self.expr()?);
            }
        }
        self.expect_close()?;
        if args.len() != 1 {
            return Err(ExprError::ArgumentCount {
                column: col,
                name: name.to_owned(),
                found: args.len(),
            });
        }
        let arg = args.pop().expect("one argument");
        Ok(Node {
            kind: Kind::Call(func, Box::new(arg)),
            col,
        })
    }

    fn symbol(&self, name: &str, col: usize) -> Result<Node, ExprError> {
        let kind = if let Some(i) = self.vars.iter().position(|v| *v == name) {
            Kind::Var(i)
        } else if let Some(i) = self.params.iter().position(|p| *p == name) {
            Kind::Param(i)
        } else if name == "pi" {
            Kind::Const("pi", consts::PI)
        } else if name == "e" {
            Kind::Const("e", consts::E)
        } else if Func::from_name(name).is_some() {
            return Err(self.syntax(&format!("'(' after '{name}'")));
        } else {
            return Err(ExprError::UnknownSymbol {
                column: col,
                name: name.to_owned(),
                variables: self.vars.iter().map(|s| s.to_string()).collect(),
                parameters: self.params.iter().map(|s| s.to_string()).collect(),
            });
        };
        Ok(Node { kind, col })
    }
}

/// Parses `src` into an [`Expr`] over the state variables `vars` (evaluated from
/// `x[i]` for `vars[i]`) and the parameters `params` (from `params[i]`), following the
/// grammar in the [module documentation](self).
///
/// Names resolve to a variable first, then a parameter, then the constants `pi` and `e`.
/// Errors carry the 1-based column and say what was expected and found, e.g.
/// `column 7: expected ')' or an operator, found 'y'`.
pub fn parse(src: &str, vars: &[&str], params: &[&str]) -> Result<Expr, ExprError> {
    let tokens = lex(src)?;
    if tokens.len() == 1 {
        return Err(ExprError::Empty);
    }
    let mut terms = tokens
        .iter()
        .filter(|t| matches!(t.tok, Tok::Num(_) | Tok::Ident(_)));
    if let Some(beyond) = terms.nth(MAX_TERMS) {
        return Err(ExprError::TooLarge {
            column: beyond.col,
            terms: MAX_TERMS + 1 + terms.count(),
        });
    }
    let mut parser = Parser {
        tokens,
        pos: 0,
        depth: 0,
        vars,
        params,
    };
    let root = parser.expr()?;
    let t = parser.peek();
    if t.tok != Tok::End {
        return Err(ExprError::Trailing {
            column: t.col,
            found: t.found(),
        });
    }
    let (code, dual_result, needed) = compile(&root);
    if needed > STACK {
        return Err(ExprError::TooComplex { needed });
    }
    Ok(Expr {
        root,
        code,
        dual_result,
        vars: vars.iter().map(|s| s.to_string()).collect(),
        params: params.iter().map(|s| s.to_string()).collect(),
    })
}

#[cfg(test)]
mod tests;
