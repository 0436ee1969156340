//! Lexer and recursive-descent parser: text to the syntax tree of [`Expr`], every name
//! resolved to a variable, a parameter or a constant, with the grammar and limits of the
//! [module documentation](super).

use std::f64::consts;

use super::ast::{BinOp, Expr, Func, Kind, Link, Node};
use super::error::{clip, ExprError, MAX_NESTING, MAX_TERMS};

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
/// grammar in the [module documentation](crate::expr).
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
    Ok(Expr {
        root,
        vars: vars.iter().map(|s| s.to_string()).collect(),
        params: params.iter().map(|s| s.to_string()).collect(),
    })
}
