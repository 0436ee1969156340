//! The back end of targets without one: nothing is built ([`Error::Unsupported`]).

use crate::{Arith, Binary, Error, Operand, Unary, WithInt};

/// Whether this target has a back end: no ([`Builder::new`](crate::Builder::new) returns
/// [`Error::Unsupported`]).
pub const SUPPORTED: bool = false;

/// A native function (never made on this target).
#[derive(Debug)]
pub struct Function {
    never: core::convert::Infallible,
}

impl Function {
    /// Values the function reads.
    pub fn vars(&self) -> usize {
        match self.never {}
    }

    /// Values it writes.
    pub fn outputs(&self) -> usize {
        match self.never {}
    }

    /// `out[..outputs] = program(x[..vars])`.
    ///
    /// # Errors
    /// Never made on this target.
    pub fn call(&self, _: &[f64], _: &mut [f64]) -> Result<(), Error> {
        match self.never {}
    }
}

#[derive(Debug)]
pub(crate) struct Emitter {
    never: core::convert::Infallible,
}

impl Emitter {
    pub(crate) fn new(_: usize, _: usize) -> Result<Self, Error> {
        Err(Error::Unsupported)
    }
    pub(crate) fn load(&mut self, _: Operand) {
        match self.never {}
    }
    pub(crate) fn arith(&mut self, _: Arith, _: Operand) {
        match self.never {}
    }
    pub(crate) fn arith_product(&mut self, _: Arith, _: Operand, _: Operand) {
        match self.never {}
    }
    pub(crate) fn neg(&mut self) {
        match self.never {}
    }
    pub(crate) fn abs(&mut self) {
        match self.never {}
    }
    pub(crate) fn sqrt(&mut self) {
        match self.never {}
    }
    pub(crate) fn call(&mut self, _: Unary) {
        match self.never {}
    }
    pub(crate) fn call_with(&mut self, _: Binary, _: Operand) {
        match self.never {}
    }
    pub(crate) fn call_int(&mut self, _: WithInt, _: i32) {
        match self.never {}
    }
    pub(crate) fn store(&mut self, _: u32) {
        match self.never {}
    }
    pub(crate) fn output(&mut self, _: usize, _: Operand) {
        match self.never {}
    }
    pub(crate) fn finish(self, _: usize) -> Result<Function, Error> {
        match self.never {}
    }
}
