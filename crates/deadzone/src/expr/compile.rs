//! Syntax trees to a [`Program`]: one graph of operations for all the expressions compiled
//! together, constants folded, repeated subexpressions shared, then linearized into a tape
//! over as few registers as the values alive at once need.
//!
//! Folding and sharing keep every result bit for bit (see the [module documentation](super)):
//! a subtree without a state variable is computed in `f64` once, with the same operations
//! evaluation would apply, and an operation is shared only with an identical one on the same
//! operands. A parameter is a folded constant that keeps the semantics of a parameter: it
//! never makes an exponent an integer literal (`x^n` stays `powf`).

use std::collections::HashMap;
use std::ops::Range;

use super::ast::{integer_exponent, BinOp, Expr, Func, Kind, Node};
use super::error::ExprError;
use super::eval::Program;
use super::nonsmooth::{self, Checks, Nonsmooth, NonsmoothKind, Origin, Probe, ProbeKind};
use super::tape::{Instr, Op, Reg, Value};

/// A value while compiling.
#[derive(Debug, Clone, Copy)]
pub(super) enum Val {
    /// A constant from literals only (it may make an exponent an integer: `powi`).
    Lit(f64),
    /// A constant that depends on a parameter.
    Real(f64),
    /// A value of the graph: a state variable (`< vars`) or an operation.
    Node(Reg),
}

/// The graph of all operations of the expressions compiled together.
struct Graph<'a> {
    params: &'a [f64],
    vars: usize,
    /// Operation `i` is graph value `vars + i`.
    ops: Vec<Op>,
    origins: Vec<Origin>,
    index: HashMap<(u8, u64, u64), Reg>,
    probes: Vec<Probe>,
    /// Whether a variable's first use has been recorded.
    seen: Vec<bool>,
    /// The expression being compiled (its index among those compiled together).
    expr: u32,
}

impl Graph<'_> {
    /// The position (in the tape of all operations) the next operation will have.
    fn pos(&self) -> u32 {
        self.ops.len() as u32
    }

    fn emit(&mut self, op: Op, col: usize, name: &'static str) -> Val {
        let key = op.key();
        if let Some(&id) = self.index.get(&key) {
            return Val::Node(id);
        }
        let id = (self.vars + self.ops.len()) as Reg;
        self.ops.push(op);
        self.origins.push(Origin {
            expr: self.expr,
            col: col as u32,
            name,
        });
        self.index.insert(key, id);
        Val::Node(id)
    }

    /// Records a problem of a folded constant, reported by `check_smooth` at this position.
    fn issue(&mut self, col: usize, function: &str, value: f64, kind: NonsmoothKind) {
        self.probes.push(Probe {
            pos: self.pos(),
            expr: self.expr,
            kind: ProbeKind::Static(Nonsmooth {
                column: col,
                function: function.to_owned(),
                value,
                kind,
            }),
        });
    }

    fn node(&mut self, e: &Expr, n: &Node) -> Val {
        match &n.kind {
            Kind::Num(v) | Kind::Const(_, v) => Val::Lit(*v),
            Kind::Param(i) => {
                let v = self.params[*i];
                if !v.is_finite() {
                    self.issue(n.col, &e.params[*i], v, NonsmoothKind::NonFiniteInput);
                }
                Val::Real(v)
            }
            Kind::Var(i) => {
                if !self.seen[*i] {
                    self.seen[*i] = true;
                    self.probes.push(Probe {
                        pos: self.pos(),
                        expr: self.expr,
                        kind: ProbeKind::Var {
                            index: *i as Reg,
                            col: n.col,
                            name: e.vars[*i].clone(),
                        },
                    });
                }
                Val::Node(*i as Reg)
            }
            Kind::Neg(a) => match self.node(e, a) {
                Val::Lit(v) => Val::Lit(-v),
                Val::Real(v) => Val::Real(-v),
                Val::Node(a) => self.emit(Op::Neg(a), n.col, "-"),
            },
            Kind::Call(f, a) => match self.node(e, a) {
                Val::Lit(v) => Val::Lit(self.fold_call(*f, v, n.col)),
                Val::Real(v) => Val::Real(self.fold_call(*f, v, n.col)),
                Val::Node(a) => self.emit(call(*f, a), n.col, f.name()),
            },
            Kind::Bin(op, a, b) => {
                let va = self.node(e, a);
                let vb = self.node(e, b);
                self.binary(*op, va, vb, n.col)
            }
            // The left-deep tree `((a op₁ b) op₂ c) …`, built by a loop.
            Kind::Chain(a, links) => {
                let mut va = self.node(e, a);
                for l in links {
                    let vb = self.node(e, &l.rhs);
                    va = self.binary(l.op, va, vb, l.col);
                }
                va
            }
        }
    }

    fn fold_call(&mut self, f: Func, a: f64, col: usize) -> f64 {
        if let Some(kind) = nonsmooth::call_issue(f, a) {
            self.issue(col, f.name(), a, kind);
        }
        let v = f.apply_f64(a);
        if !v.is_finite() {
            self.issue(col, f.name(), v, NonsmoothKind::NotFinite);
        }
        v
    }

    /// `a op b` of two constants, `integer` if the exponent is an integer literal.
    fn fold_binary(&mut self, op: BinOp, a: f64, b: f64, integer: Option<i32>, col: usize) -> f64 {
        let issue = match op {
            BinOp::Div if b == 0.0 => Some((b, NonsmoothKind::DivisionByZero)),
            BinOp::Pow => nonsmooth::constant_power_issue(a, b).map(|k| (a, k)),
            _ => None,
        };
        if let Some((value, kind)) = issue {
            self.issue(col, op.symbol(), value, kind);
        }
        let v = match integer {
            Some(n) => a.powi(n),
            None => op.rr(a, b),
        };
        if !v.is_finite() {
            self.issue(col, op.symbol(), v, NonsmoothKind::NotFinite);
        }
        v
    }

    /// `va op vb`: a folded constant, or the one operation for the operands' kinds.
    fn binary(&mut self, op: BinOp, va: Val, vb: Val, col: usize) -> Val {
        let name = op.symbol();
        if let Val::Lit(k) = vb {
            if let Some(n) = integer_exponent(op, k) {
                return match va {
                    Val::Lit(v) => Val::Lit(self.fold_binary(op, v, k, Some(n), col)),
                    Val::Real(v) => Val::Real(self.fold_binary(op, v, k, Some(n), col)),
                    Val::Node(a) => self.emit(Op::Powi(a, n), col, name),
                };
            }
        }
        let k_op = |a: Reg, k: f64| match op {
            BinOp::Add => Op::AddK(a, k),
            BinOp::Sub => Op::SubK(a, k),
            BinOp::Mul => Op::MulK(a, k),
            BinOp::Div => Op::DivK(a, k),
            BinOp::Pow => Op::PowK(a, k),
        };
        let op_k = |k: f64, b: Reg| match op {
            BinOp::Add => Op::KAdd(k, b),
            BinOp::Sub => Op::KSub(k, b),
            BinOp::Mul => Op::KMul(k, b),
            BinOp::Div => Op::KDiv(k, b),
            BinOp::Pow => Op::KPow(k, b),
        };
        match (va, vb) {
            (Val::Lit(a), Val::Lit(b)) => Val::Lit(self.fold_binary(op, a, b, None, col)),
            (Val::Lit(a) | Val::Real(a), Val::Lit(b) | Val::Real(b)) => {
                Val::Real(self.fold_binary(op, a, b, None, col))
            }
            (Val::Lit(k) | Val::Real(k), Val::Node(b)) => self.emit(op_k(k, b), col, name),
            (Val::Node(a), Val::Lit(k) | Val::Real(k)) => self.emit(k_op(a, k), col, name),
            (Val::Node(a), Val::Node(b)) => {
                let o = match op {
                    BinOp::Add => Op::Add(a, b),
                    BinOp::Sub => Op::Sub(a, b),
                    BinOp::Mul => Op::Mul(a, b),
                    BinOp::Div => Op::Div(a, b),
                    BinOp::Pow => Op::Pow(a, b),
                };
                self.emit(o, col, name)
            }
        }
    }
}

fn call(f: Func, a: Reg) -> Op {
    match f {
        Func::Sin => Op::Sin(a),
        Func::Cos => Op::Cos(a),
        Func::Tan => Op::Tan(a),
        Func::Exp => Op::Exp(a),
        Func::Ln => Op::Ln(a),
        Func::Sqrt => Op::Sqrt(a),
        Func::Tanh => Op::Tanh(a),
        Func::Atan => Op::Atan(a),
        Func::Abs => Op::Abs(a),
    }
}

/// `exprs` compiled together with the parameter values `params` (indexed as the names given
/// to [`parse`](fn@super::parse)), and a program for each of `selections` (ranges of `exprs`)
/// from the same shared graph: the first for all of them, which [`Program::check_smooth`]
/// can check; the others evaluate only (their checks are empty).
pub(crate) fn compile(
    exprs: &[&Expr],
    params: &[f64],
    selections: &[Range<usize>],
) -> Result<Vec<Program>, ExprError> {
    let vars = exprs.iter().map(|e| e.vars.len()).max().unwrap_or(0);
    let named = exprs.iter().map(|e| e.params.len()).max().unwrap_or(0);
    if named > params.len() {
        return Err(ExprError::ParameterValues {
            named,
            given: params.len(),
        });
    }
    let mut g = Graph {
        params,
        vars,
        ops: Vec::new(),
        origins: Vec::new(),
        index: HashMap::new(),
        probes: Vec::new(),
        seen: vec![false; vars],
        expr: 0,
    };
    let mut outputs = Vec::with_capacity(exprs.len());
    for (k, e) in exprs.iter().enumerate() {
        g.expr = k as u32;
        outputs.push(g.node(e, &e.root));
    }
    let all = Checks {
        origins: g.origins.clone(),
        probes: std::mem::take(&mut g.probes),
    };
    Ok(selections
        .iter()
        .enumerate()
        .map(|(i, range)| {
            let checks = if i == 0 {
                all.clone()
            } else {
                Checks::default()
            };
            // The programs that only evaluate fuse products by a constant into the sum or
            // difference that reads them; the first keeps one instruction an operation, the
            // positions its checks name.
            linearize(g.vars, &g.ops, &outputs[range.clone()], checks, i > 0)
        })
        .collect())
}

/// `Op::KMul(k, c)` or `Op::MulK(c, k)`: `c·k`, as `(c, k)`.
fn scaled(op: &Op) -> Option<(Reg, f64)> {
    match *op {
        Op::KMul(k, c) | Op::MulK(c, k) => Some((c, k)),
        _ => None,
    }
}

/// Fuses each `Add` or `Sub` with an operand `c·k` (a product by a constant that nothing else
/// reads) into one operation on `c` (`Op::SubMulK` and the like), and marks the product not
/// `needed`. Both compute `c·k` and then the sum or difference, with the operands in their
/// order: the same values bit for bit, one dispatch and one register write fewer.
fn fuse(ops: &mut [Op], needed: &mut [bool], vars: usize, outputs: &[Val]) {
    let node = |r: Reg| (r as usize).checked_sub(vars);
    let mut uses = vec![0usize; ops.len()];
    for i in (0..ops.len()).filter(|&i| needed[i]) {
        let (a, b) = ops[i].operands();
        for j in std::iter::once(a).chain(b).filter_map(node) {
            uses[j] += 1;
        }
    }
    for v in outputs {
        if let Val::Node(id) = *v {
            if let Some(j) = node(id) {
                uses[j] += 1;
            }
        }
    }
    for i in 0..ops.len() {
        if !needed[i] {
            continue;
        }
        let lone = |r: Reg| {
            node(r)
                .filter(|&j| uses[j] == 1)
                .and_then(|j| scaled(&ops[j]).map(|s| (j, s)))
        };
        let fused = match ops[i] {
            Op::Sub(a, b) => match (lone(b), lone(a)) {
                (Some((j, (c, k))), _) => Some((j, Op::SubMulK(a, c, k))),
                (None, Some((j, (c, k)))) => Some((j, Op::MulKSub(c, k, b))),
                _ => None,
            },
            Op::Add(a, b) => match (lone(b), lone(a)) {
                (Some((j, (c, k))), _) => Some((j, Op::AddMulK(a, c, k))),
                (None, Some((j, (c, k)))) => Some((j, Op::MulKAdd(c, k, b))),
                _ => None,
            },
            _ => None,
        };
        if let Some((j, op)) = fused {
            ops[i] = op;
            needed[j] = false;
        }
    }
}

/// The tape of the operations `outputs` need, in graph order (every operand before its
/// use), each value in a register that is reused once the value is dead. Graph value `i`
/// is variable `i` for `i < vars` and operation `ops[i − vars]` after them.
pub(super) fn linearize(
    vars: usize,
    ops: &[Op],
    outputs: &[Val],
    checks: Checks,
    fused: bool,
) -> Program {
    let n = ops.len();
    let mut ops = ops.to_vec();
    let mut needed = vec![false; n];
    for v in outputs {
        if let Val::Node(id) = *v {
            if id as usize >= vars {
                needed[id as usize - vars] = true;
            }
        }
    }
    for i in (0..n).rev() {
        if needed[i] {
            let (a, b) = ops[i].operands();
            for r in std::iter::once(a).chain(b) {
                if r as usize >= vars {
                    needed[r as usize - vars] = true;
                }
            }
        }
    }
    if fused {
        fuse(&mut ops, &mut needed, vars, outputs);
    }
    // The last operation reading each value (outputs are read at the end, `n`).
    let mut last = vec![0usize; n];
    for i in (0..n).filter(|&i| needed[i]) {
        let (a, b) = ops[i].operands();
        for r in std::iter::once(a).chain(b) {
            if r as usize >= vars {
                last[r as usize - vars] = i;
            }
        }
    }
    for v in outputs {
        if let Val::Node(id) = *v {
            if id as usize >= vars {
                last[id as usize - vars] = n;
            }
        }
    }
    let mut reg = vec![0 as Reg; n];
    let mut free: Vec<Reg> = Vec::new();
    let mut registers = vars;
    let mut code = Vec::new();
    let map = |reg: &[Reg], r: Reg| {
        if (r as usize) < vars {
            r
        } else {
            reg[r as usize - vars]
        }
    };
    for i in (0..n).filter(|&i| needed[i]) {
        let op = ops[i].map(|r| map(&reg, r));
        // Operands whose last use this is: their registers may take the result.
        let (a, b) = ops[i].operands();
        for r in std::iter::once(a).chain(b.filter(|&b| b != a)) {
            if r as usize >= vars && last[r as usize - vars] == i {
                free.push(reg[r as usize - vars]);
            }
        }
        let dst = free.pop().unwrap_or_else(|| {
            registers += 1;
            (registers - 1) as Reg
        });
        reg[i] = dst;
        code.push(Instr { op, dst });
    }
    let outputs = outputs
        .iter()
        .map(|v| match *v {
            Val::Lit(c) | Val::Real(c) => Value::Const(c),
            Val::Node(id) => Value::Reg(map(&reg, id)),
        })
        .collect();
    Program {
        code,
        outputs,
        vars,
        registers,
        checks,
        native: Default::default(),
    }
}

impl Program {
    /// Compiles `exprs` together, with the parameter values `params` (indexed in the order
    /// of the parameter names given to [`parse`](fn@super::parse)), into one program with an
    /// output per expression, in order.
    ///
    /// Fails only if an expression names more parameters than `params` has values.
    pub fn new(exprs: &[&Expr], params: &[f64]) -> Result<Program, ExprError> {
        let all: Range<usize> = 0..exprs.len();
        let mut p = compile(exprs, params, std::slice::from_ref(&all))?;
        Ok(p.remove(0))
    }
}
