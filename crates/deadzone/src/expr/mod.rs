//! A small expression language for plant definitions in scenario files.
//!
//! A scenario may define a plant's `f`, `g` and `h` as text, e.g.
//! `-(M*g*L/I)*sin(x1) - (ke/I)*(x1 - x3)`. [`parse`] turns such a string into an
//! [`Expr`]; [`Program::new`] compiles expressions with their parameter values into one
//! program, which [`Program::eval`] evaluates over any [`Scalar`](crate::scalar::Scalar):
//! `f64` for simulation and (nested) dual numbers of `num-dual` for exact Lie derivatives.
//! No existing crate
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
//! # Stages
//!
//! One module a stage, each feeding the next:
//!
//! - `parse`: text to a syntax tree ([`Expr`], in `ast`), names resolved.
//! - `compile`: syntax trees (with the parameter values) to a [`Program`]: a flat tape
//!   of instructions over registers, with every subexpression that does not depend on the
//!   state folded to a constant and every repeated subexpression computed once, across all
//!   the expressions compiled together (a plant's `f`, `g` and `h`). Folding and sharing
//!   never change a result: a folded constant is computed with the same `f64` operations
//!   evaluation would do, a shared subexpression is the same operations on the same
//!   operands, and nothing is reassociated or simplified (`0*x` stays a product). The
//!   programs that only evaluate (not the one [`Program::check_smooth`] runs) fuse a
//!   product by a constant into the sum or difference that alone reads it (`a - k*b` is one
//!   instruction): the same two operations in the same order, one dispatch fewer.
//! - `eval`: the one evaluator of a [`Program`], over any [`Scalar`](crate::scalar::Scalar)
//!   (`f64` for simulation, nested dual numbers of `num-dual` for exact Lie derivatives),
//!   without allocation for programs of up to 64 registers (any plant of a few states).
//! - `native`: a program in `f64` as machine code (x86-64, by `deadzone-jit`): each
//!   instruction the `f64` operations `eval` applies, in the same order, without its
//!   dispatch; made for the programs a run evaluates at every step (a text plant's `f + g·u`
//!   and its traced normal form), and interpreted where it cannot be made or with
//!   `DEADZONE_JIT=off`. The same values bit for bit.
//! - `smooth`: the same evaluation in `f64` with a check before every instruction:
//!   [`Program::check_smooth`] reports the first operation applied where it is not
//!   differentiable or not defined.
//! - `trace`: a computation over dual numbers (the engine's normal form of a text plant:
//!   its program run over the jets of the Lie derivative chain) run once over a scalar
//!   that records the `f64` operations the dual numbers apply, into one [`Program`] in
//!   `f64` that computes the same values bit for bit. Equal operations on equal operands
//!   are recorded once and what no output reads is dropped, so the arm's normal form
//!   (three evaluations of its `f` over dual numbers of 3, 6 and 9 components) becomes
//!   18 instructions. A computation that branches on a value (`abs` of a dual number) is
//!   not traced; the engine then evaluates its jets through the interpreter.
//!
//! Beneath the stages, `tape` holds the words of a program (registers, operations,
//! instructions, where outputs are) and `nonsmooth` what the smoothness check reports and
//! needs. The imports between the files point one way, from the later stages down:
//! `compile`, `smooth` and `trace` import `eval`, which imports `native` and `nonsmooth`,
//! and those two import only `tape` (and `ast`, for the functions of the syntax tree).
//! `error` holds [`ExprError`], the parser's limits and the quoting of names in messages,
//! for `parse` and `compile`; `mod.rs` only declares and re-exports.
//!
//! Integer literal exponents (`x^2`) use `powi`, other constant exponents `powf`, and
//! state-dependent exponents `powd`. A parameter is folded as a constant but keeps the
//! semantics it has as a parameter: `x^n` with a parameter `n = 2` is `powf`, as it would
//! be for any other value of `n`.
//!
//! # Smoothness
//!
//! Dual numbers happily "differentiate" `abs` at 0 or `sqrt` at 0 and return a wrong or
//! infinite derivative. [`Program::check_smooth`] evaluates in `f64` and reports the first
//! operation applied where it is not differentiable or not defined, so callers can reject
//! such states (e.g. the initial state) instead of silently using wrong derivatives.

mod ast;
mod compile;
mod error;
mod eval;
mod native;
mod nonsmooth;
mod parse;
mod smooth;
mod tape;
mod trace;

pub use ast::Expr;
pub(crate) use compile::compile as compile_many;
pub use error::{excerpt, ExprError, MAX_TERMS};
pub use eval::Program;
#[cfg(test)]
pub(crate) use native::enabled as native_enabled;
pub use nonsmooth::{Nonsmooth, NonsmoothKind};
pub use parse::parse;
pub(crate) use trace::{trace, Sym};

#[cfg(test)]
pub(crate) mod tests;
