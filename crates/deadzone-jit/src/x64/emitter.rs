//! The steps of a program, recorded ([`Emitter`]) until it is finished: then the registers
//! each call must keep are known, and the steps are assembled into a [`Function`].

use super::code::Code;
use super::function::Function;
use super::step::Step;
use crate::{Arith, Binary, Error, Operand, Unary, WithInt};

/// The steps of a program, then its code.
#[derive(Debug)]
pub(crate) struct Emitter {
    vars: usize,
    registers: usize,
    steps: Vec<Step>,
}

impl Emitter {
    pub(crate) fn new(vars: usize, registers: usize) -> Result<Self, Error> {
        Ok(Emitter {
            vars,
            registers,
            steps: Vec::new(),
        })
    }

    pub(crate) fn load(&mut self, x: Operand) {
        self.steps.push(Step::Load(x));
    }
    pub(crate) fn arith(&mut self, op: Arith, x: Operand) {
        self.steps.push(Step::Arith(op, x));
    }
    pub(crate) fn arith_product(&mut self, op: Arith, x: Operand, k: Operand) {
        self.steps.push(Step::Product(op, x, k));
    }
    pub(crate) fn neg(&mut self) {
        self.steps.push(Step::Neg);
    }
    pub(crate) fn abs(&mut self) {
        self.steps.push(Step::Abs);
    }
    pub(crate) fn sqrt(&mut self) {
        self.steps.push(Step::Sqrt);
    }
    pub(crate) fn call(&mut self, f: Unary) {
        self.steps.push(Step::Call(f));
    }
    pub(crate) fn call_with(&mut self, f: Binary, x: Operand) {
        self.steps.push(Step::CallWith(f, x));
    }
    pub(crate) fn call_int(&mut self, f: WithInt, n: i32) {
        self.steps.push(Step::CallInt(f, n));
    }
    pub(crate) fn store(&mut self, r: u32) {
        self.steps.push(Step::Store(r));
    }
    pub(crate) fn output(&mut self, index: usize, x: Operand) {
        self.steps.push(Step::Output(index, x));
    }

    /// For each step that calls, the registers read after it before they are stored again
    /// (the values that must outlive the call).
    fn live_across_calls(&self) -> Vec<Vec<u32>> {
        let mut live = vec![false; self.registers];
        let mut across = vec![Vec::new(); self.steps.len()];
        for (i, step) in self.steps.iter().enumerate().rev() {
            if step.is_call() {
                across[i] = (0..self.registers as u32)
                    .filter(|&r| live[r as usize])
                    .collect();
            }
            if let Step::Store(r) = *step {
                live[r as usize] = false;
            }
            for r in step.reads() {
                live[r as usize] = true;
            }
        }
        across
    }

    pub(crate) fn finish(self, outputs: usize) -> Result<Function, Error> {
        let across = self.live_across_calls();
        let mut code = Code::new(self.registers);
        code.prologue(self.vars);
        let mut i = 0;
        while i < self.steps.len() {
            // Outputs 2j and 2j + 1 given one after the other: one 16-byte store, which a
            // caller's 16-byte load of the pair (how Rust copies an array of f64) can take
            // straight from the store buffer; two 8-byte stores under one load cannot be
            // forwarded, and the load waits for both to reach the cache.
            if let (Step::Output(k, x), Some(&Step::Output(k1, y))) =
                (self.steps[i], self.steps.get(i + 1))
            {
                if k % 2 == 0 && k1 == k + 1 {
                    code.output_pair(k, x, y);
                    i += 2;
                    continue;
                }
            }
            code.step(self.steps[i], &across[i]);
            i += 1;
        }
        code.finish(self.vars, outputs)
    }
}
