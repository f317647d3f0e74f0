//! Small formula expressions for fitted design formulas: `1 + a/(L + b)`, `1 + a*ln(f1) - b`,
//! `1 + a*f1^b`, ….
//!
//! Grammar: numbers, the variables `L` (span length, m) and `f1` (fundamental frequency, Hz),
//! parameters (any other identifier: `a`, `b`, `c0`, …, numbered in order of first appearance),
//! `+ - * / ^` (power, right-associative, binding tighter than unary minus on its left:
//! `-a^2 = -(a^2)`), parentheses and the functions `ln`, `log10`, `exp`, `sqrt`.
//! Evaluation carries the exact derivatives with respect to the parameters (forward-mode
//! differentiation), which the least-squares fit uses as its Jacobian.

use anyhow::{anyhow, bail, Result};

/// Most parameters an expression may have.
pub const MAX_PARAMS: usize = 6;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Func {
    Ln,
    Log10,
    Exp,
    Sqrt,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Debug, Clone, PartialEq)]
enum Node {
    Num(f64),
    /// 0: L, 1: f1.
    Var(usize),
    Param(usize),
    Neg(Box<Node>),
    Bin(Op, Box<Node>, Box<Node>),
    Call(Func, Box<Node>),
}

/// A parsed expression.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    pub text: String,
    /// Parameter names in order of first appearance.
    pub params: Vec<String>,
    root: Node,
}

/// The inputs of an expression at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vars {
    /// Span length (m).
    pub l: f64,
    /// Fundamental frequency (Hz).
    pub f1: f64,
}

/// A value with its gradient with respect to the parameters.
#[derive(Debug, Clone, Copy)]
struct Dual {
    v: f64,
    d: [f64; MAX_PARAMS],
}

impl Dual {
    fn constant(v: f64) -> Self {
        Self {
            v,
            d: [0.0; MAX_PARAMS],
        }
    }
    /// f(self) with f′ = `df`.
    fn chain(self, v: f64, df: f64) -> Self {
        Self {
            v,
            d: self.d.map(|x| x * df),
        }
    }
    fn combine(self, o: Self, v: f64, da: f64, db: f64) -> Self {
        let mut d = [0.0; MAX_PARAMS];
        for k in 0..MAX_PARAMS {
            d[k] = da * self.d[k] + db * o.d[k];
        }
        Self { v, d }
    }
}

struct Parser<'a> {
    s: &'a [u8],
    pos: usize,
    text: &'a str,
    params: Vec<String>,
}

impl<'a> Parser<'a> {
    fn err(&self, msg: &str) -> anyhow::Error {
        anyhow!(
            "formula `{}`: {msg} at character {}",
            self.text,
            self.pos + 1
        )
    }

    fn skip_ws(&mut self) {
        while self.pos < self.s.len() && self.s[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.s.get(self.pos).copied()
    }

    fn expr(&mut self) -> Result<Node> {
        let mut lhs = self.term()?;
        while let Some(c @ (b'+' | b'-')) = self.peek() {
            self.pos += 1;
            let rhs = self.term()?;
            let op = if c == b'+' { Op::Add } else { Op::Sub };
            lhs = Node::Bin(op, Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }

    fn term(&mut self) -> Result<Node> {
        let mut lhs = self.unary()?;
        while let Some(c @ (b'*' | b'/')) = self.peek() {
            self.pos += 1;
            let rhs = self.unary()?;
            let op = if c == b'*' { Op::Mul } else { Op::Div };
            lhs = Node::Bin(op, Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }

    fn unary(&mut self) -> Result<Node> {
        if self.peek() == Some(b'-') {
            self.pos += 1;
            return Ok(Node::Neg(Box::new(self.unary()?)));
        }
        let base = self.atom()?;
        if self.peek() == Some(b'^') {
            self.pos += 1;
            let exp = self.unary()?;
            return Ok(Node::Bin(Op::Pow, Box::new(base), Box::new(exp)));
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<Node> {
        match self.peek() {
            Some(b'(') => {
                self.pos += 1;
                let e = self.expr()?;
                if self.peek() != Some(b')') {
                    return Err(self.err("expected `)`"));
                }
                self.pos += 1;
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => {
                let start = self.pos;
                while self.pos < self.s.len()
                    && (self.s[self.pos].is_ascii_digit() || self.s[self.pos] == b'.')
                {
                    self.pos += 1;
                }
                if self.pos < self.s.len() && (self.s[self.pos] | 0x20) == b'e' {
                    let save = self.pos;
                    self.pos += 1;
                    if self.pos < self.s.len() && matches!(self.s[self.pos], b'+' | b'-') {
                        self.pos += 1;
                    }
                    if self.pos < self.s.len() && self.s[self.pos].is_ascii_digit() {
                        while self.pos < self.s.len() && self.s[self.pos].is_ascii_digit() {
                            self.pos += 1;
                        }
                    } else {
                        self.pos = save;
                    }
                }
                let t = &self.text[start..self.pos];
                t.parse::<f64>()
                    .map(Node::Num)
                    .map_err(|_| self.err(&format!("`{t}` is not a number")))
            }
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                let start = self.pos;
                while self.pos < self.s.len()
                    && (self.s[self.pos].is_ascii_alphanumeric() || self.s[self.pos] == b'_')
                {
                    self.pos += 1;
                }
                let name = &self.text[start..self.pos];
                let func = match name {
                    "ln" => Some(Func::Ln),
                    "log10" => Some(Func::Log10),
                    "exp" => Some(Func::Exp),
                    "sqrt" => Some(Func::Sqrt),
                    _ => None,
                };
                if let Some(f) = func {
                    if self.peek() != Some(b'(') {
                        return Err(self.err(&format!("`{name}` needs an argument in parentheses")));
                    }
                    self.pos += 1;
                    let arg = self.expr()?;
                    if self.peek() != Some(b')') {
                        return Err(self.err("expected `)`"));
                    }
                    self.pos += 1;
                    return Ok(Node::Call(f, Box::new(arg)));
                }
                Ok(match name {
                    "L" => Node::Var(0),
                    "f1" => Node::Var(1),
                    _ => {
                        let k = match self.params.iter().position(|p| p == name) {
                            Some(k) => k,
                            None => {
                                if self.params.len() == MAX_PARAMS {
                                    return Err(
                                        self.err(&format!("more than {MAX_PARAMS} parameters"))
                                    );
                                }
                                self.params.push(name.to_string());
                                self.params.len() - 1
                            }
                        };
                        Node::Param(k)
                    }
                })
            }
            Some(c) => Err(self.err(&format!("unexpected `{}`", c as char))),
            None => Err(self.err("unexpected end")),
        }
    }
}

impl Expr {
    /// Parses a formula; variables `L` and `f1`, every other identifier a parameter.
    pub fn parse(text: &str) -> Result<Self> {
        let mut p = Parser {
            s: text.as_bytes(),
            pos: 0,
            text,
            params: vec![],
        };
        let root = p.expr()?;
        if p.peek().is_some() {
            return Err(p.err("unexpected text after the formula"));
        }
        if p.params.is_empty() {
            bail!("formula `{text}` has no parameter to fit (use names like a, b)");
        }
        Ok(Self {
            text: text.to_string(),
            params: p.params,
            root,
        })
    }

    /// Whether the formula uses L (0) or f1 (1).
    pub fn uses(&self, var: usize) -> bool {
        fn walk(n: &Node, var: usize) -> bool {
            match n {
                Node::Var(v) => *v == var,
                Node::Num(_) | Node::Param(_) => false,
                Node::Neg(a) | Node::Call(_, a) => walk(a, var),
                Node::Bin(_, a, b) => walk(a, var) || walk(b, var),
            }
        }
        walk(&self.root, var)
    }

    /// The value at `x` for parameters `p`.
    pub fn eval(&self, x: Vars, p: &[f64]) -> f64 {
        self.eval_grad(x, p).0
    }

    /// The value and its derivatives with respect to each parameter.
    pub fn eval_grad(&self, x: Vars, p: &[f64]) -> (f64, Vec<f64>) {
        let d = eval(&self.root, x, p);
        (d.v, d.d[..self.params.len()].to_vec())
    }

    /// The formula with the parameter values written in (for printing).
    pub fn with_values(&self, p: &[f64]) -> String {
        let mut out = String::new();
        let b = self.text.as_bytes();
        let mut i = 0;
        while i < b.len() {
            if b[i].is_ascii_alphabetic() || b[i] == b'_' {
                let start = i;
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                let name = &self.text[start..i];
                let preceded_by_number = start > 0
                    && (b[start - 1].is_ascii_digit() || b[start - 1] == b'.')
                    && (name.starts_with('e') || name.starts_with('E'));
                match self.params.iter().position(|q| q == name) {
                    Some(k) if !preceded_by_number => out += &significant(p[k], 4),
                    _ => out += name,
                }
            } else {
                out.push(b[i] as char);
                i += 1;
            }
        }
        out.replace("+ -", "- ").replace("- -", "+ ")
    }
}

/// `x` with `digits` significant digits, without an exponent for 1e-4 ≤ |x| < 1e6.
fn significant(x: f64, digits: i32) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..6).contains(&mag) {
        return format!("{:.*e}", (digits - 1) as usize, x);
    }
    format!("{:.*}", (digits - 1 - mag).max(0) as usize, x)
}

fn eval(n: &Node, x: Vars, p: &[f64]) -> Dual {
    match n {
        Node::Num(v) => Dual::constant(*v),
        Node::Var(0) => Dual::constant(x.l),
        Node::Var(_) => Dual::constant(x.f1),
        Node::Param(k) => {
            let mut d = Dual::constant(p[*k]);
            d.d[*k] = 1.0;
            d
        }
        Node::Neg(a) => {
            let a = eval(a, x, p);
            a.chain(-a.v, -1.0)
        }
        Node::Call(f, a) => {
            let a = eval(a, x, p);
            match f {
                Func::Ln => a.chain(a.v.ln(), 1.0 / a.v),
                Func::Log10 => a.chain(a.v.log10(), 1.0 / (a.v * std::f64::consts::LN_10)),
                Func::Exp => {
                    let e = a.v.exp();
                    a.chain(e, e)
                }
                Func::Sqrt => {
                    let s = a.v.sqrt();
                    a.chain(s, 0.5 / s)
                }
            }
        }
        Node::Bin(op, a, b) => {
            let (a, b) = (eval(a, x, p), eval(b, x, p));
            match op {
                Op::Add => a.combine(b, a.v + b.v, 1.0, 1.0),
                Op::Sub => a.combine(b, a.v - b.v, 1.0, -1.0),
                Op::Mul => a.combine(b, a.v * b.v, b.v, a.v),
                Op::Div => a.combine(b, a.v / b.v, 1.0 / b.v, -a.v / (b.v * b.v)),
                Op::Pow => {
                    let v = a.v.powf(b.v);
                    let da = if a.v == 0.0 {
                        0.0
                    } else {
                        b.v * a.v.powf(b.v - 1.0)
                    };
                    // d/db a^b = a^b ln a (only where the exponent depends on a parameter)
                    let db = if b.d.iter().any(|&g| g != 0.0) {
                        v * a.v.ln()
                    } else {
                        0.0
                    };
                    a.combine(b, v, da, db)
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_differentiates() {
        let e = Expr::parse("1 + a/(L + b)").unwrap();
        assert_eq!(e.params, vec!["a", "b"]);
        assert!(e.uses(0) && !e.uses(1));
        let (v, g) = e.eval_grad(Vars { l: 30.0, f1: 3.0 }, &[15.0, 40.0]);
        assert!((v - (1.0 + 15.0 / 70.0)).abs() < 1e-15);
        assert!((g[0] - 1.0 / 70.0).abs() < 1e-15);
        assert!((g[1] + 15.0 / 4900.0).abs() < 1e-15);
        let e = Expr::parse("1 + a*ln(f1) - b").unwrap();
        let (v, g) = e.eval_grad(Vars { l: 0.0, f1: 5.0 }, &[0.1767, 0.0157]);
        assert!((v - 1.2687).abs() < 1e-4, "{v}");
        assert!((g[0] - 5f64.ln()).abs() < 1e-15 && (g[1] + 1.0).abs() < 1e-15);
        // power, functions, precedence, exponents in numbers
        let e = Expr::parse("-c^2 + 2.5e-1*sqrt(L)*exp(f1/10) + log10(100)").unwrap();
        let p = [3.0];
        let want = -9.0 + 0.25 * 2.0 * (0.5f64).exp() + 2.0;
        assert!((e.eval(Vars { l: 4.0, f1: 5.0 }, &p) - want).abs() < 1e-14);
        // derivative of a power with a parameter exponent against a difference quotient
        let e = Expr::parse("a*L^b").unwrap();
        let x = Vars { l: 40.0, f1: 0.0 };
        let (_, g) = e.eval_grad(x, &[2.0, -0.5]);
        let h = 1e-6;
        let fd = (e.eval(x, &[2.0, -0.5 + h]) - e.eval(x, &[2.0, -0.5 - h])) / (2.0 * h);
        assert!((g[1] - fd).abs() < 1e-8, "{} {fd}", g[1]);
        assert_eq!(e.with_values(&[2.0, -0.5]), "2.000*L^-0.5000");
        let e = Expr::parse("1 + a*ln(f1) - b").unwrap();
        assert_eq!(
            e.with_values(&[-0.03744, -0.13874]),
            "1 - 0.03744*ln(f1) + 0.1387"
        );
    }

    #[test]
    fn errors_say_where() {
        for (t, want) in [
            ("1 + a/(L + b", "expected `)`"),
            ("1 + ", "unexpected end"),
            ("1 + 2", "no parameter"),
            ("$a", "unexpected `$`"),
            ("ln a", "needs an argument"),
            ("a b", "unexpected text"),
        ] {
            let e = Expr::parse(t).unwrap_err().to_string();
            assert!(e.contains(want), "{t}: {e}");
        }
    }
}
