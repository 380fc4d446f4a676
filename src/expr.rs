//! User formulas such as `2.75*0.0254*exp(0.32*theta+0.2*sin(theta))`.
//!
//! Parsed once into a small tree, then evaluated on any [`Scalar`]: on `f64`
//! for values, on num-dual's `Dual3` for R, R', R'', R''' exactly, and on dual
//! vectors for design gradients. A hand-written parser is used because the
//! crates available either bind unary minus tighter than `^` (exmex: `-x^2`
//! gives +x²) or cannot evaluate on dual numbers; this one is tested for
//! exactly those traps.
//!
//! Safe by construction: no loops, no I/O, no user-defined functions; input
//! length and nesting depth are limited, so evaluation time is bounded by the
//! size of the formula.
//!
//! Grammar (usual precedence, `^` right-associative and above unary minus):
//! `expr = term {(+|-) term}`, `term = unary {(*|/) unary}`,
//! `unary = (-|+) unary | power`, `power = atom [^ unary]`,
//! `atom = number | name | name(args) | (expr)`.

use crate::error::{field_error, Result};
use crate::scalar::Scalar;

/// Longest formula accepted, in characters.
pub const MAX_LEN: usize = 4096;
/// Deepest nesting of parentheses and operators accepted.
pub const MAX_DEPTH: usize = 64;

/// A parsed formula over named variables.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    source: String,
    variables: Vec<String>,
    root: Node,
}

#[derive(Debug, Clone, PartialEq)]
enum Node {
    Number(f64),
    Variable(usize),
    Neg(Box<Node>),
    Binary(BinOp, Box<Node>, Box<Node>),
    Call(Func, Vec<Node>),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Func {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Atan2,
    Sinh,
    Cosh,
    Tanh,
    Exp,
    Ln,
    Log10,
    Sqrt,
    Abs,
    Pow,
    Min,
    Max,
}

const FUNCTIONS: &[(&str, Func, usize)] = &[
    ("sin", Func::Sin, 1),
    ("cos", Func::Cos, 1),
    ("tan", Func::Tan, 1),
    ("asin", Func::Asin, 1),
    ("acos", Func::Acos, 1),
    ("atan", Func::Atan, 1),
    ("atan2", Func::Atan2, 2),
    ("sinh", Func::Sinh, 1),
    ("cosh", Func::Cosh, 1),
    ("tanh", Func::Tanh, 1),
    ("exp", Func::Exp, 1),
    ("ln", Func::Ln, 1),
    ("log", Func::Ln, 1),
    ("log10", Func::Log10, 1),
    ("sqrt", Func::Sqrt, 1),
    ("abs", Func::Abs, 1),
    ("pow", Func::Pow, 2),
    ("min", Func::Min, 2),
    ("max", Func::Max, 2),
];

const CONSTANTS: &[(&str, f64)] = &[("pi", std::f64::consts::PI), ("e", std::f64::consts::E)];

impl Expr {
    /// Parse `source`, allowing the given variable names (e.g. `["theta"]`).
    /// Errors carry no origin; the caller adds it with [`crate::Error::within`].
    pub fn parse(source: &str, variables: &[&str]) -> Result<Self> {
        if source.chars().count() > MAX_LEN {
            return Err(field_error(
                "",
                format!("formula longer than {MAX_LEN} characters"),
            ));
        }
        let tokens = tokenize(source)?;
        let mut parser = Parser {
            tokens: &tokens,
            pos: 0,
            depth: 0,
            variables,
            source,
        };
        let root = parser.expr()?;
        if parser.pos != tokens.len() {
            return Err(parser.unexpected());
        }
        Ok(Expr {
            source: source.to_string(),
            variables: variables.iter().map(|v| v.to_string()).collect(),
            root,
        })
    }

    /// The text it was parsed from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Whether the formula uses variable `name`.
    pub fn uses(&self, name: &str) -> bool {
        match self.variables.iter().position(|v| v == name) {
            Some(index) => self.root.uses(index),
            None => false,
        }
    }

    /// Evaluate with `values[i]` bound to the i-th variable given to `parse`.
    pub fn eval<D: Scalar>(&self, values: &[D]) -> D {
        self.root.eval(values)
    }

    /// Evaluate a formula of one variable.
    pub fn eval1<D: Scalar>(&self, x: D) -> D {
        self.root.eval(&[x])
    }
}

impl Node {
    fn uses(&self, index: usize) -> bool {
        match self {
            Node::Number(_) => false,
            Node::Variable(i) => *i == index,
            Node::Neg(a) => a.uses(index),
            Node::Binary(_, a, b) => a.uses(index) || b.uses(index),
            Node::Call(_, args) => args.iter().any(|a| a.uses(index)),
        }
    }

    fn eval<D: Scalar>(&self, values: &[D]) -> D {
        match self {
            Node::Number(c) => D::from(*c),
            Node::Variable(i) => values[*i],
            Node::Neg(a) => -a.eval(values),
            Node::Binary(op, a, b) => binary(*op, a, b, values),
            Node::Call(f, args) => call(*f, args, values),
        }
    }
}

fn binary<D: Scalar>(op: BinOp, a: &Node, b: &Node, values: &[D]) -> D {
    let x = a.eval(values);
    match op {
        BinOp::Add => x + b.eval(values),
        BinOp::Sub => x - b.eval(values),
        BinOp::Mul => x * b.eval(values),
        BinOp::Div => x / b.eval(values),
        BinOp::Pow => power(x, b, values),
    }
}

/// `x^b`: integer and constant exponents keep negative bases valid and
/// derivatives exact; only a variable exponent needs exp(b ln x).
fn power<D: Scalar>(x: D, b: &Node, values: &[D]) -> D {
    match b {
        Node::Number(n) if n.fract() == 0.0 && n.abs() <= i32::MAX as f64 => x.powi(*n as i32),
        Node::Number(n) => x.powf(*n),
        _ => x.powd(b.eval(values)),
    }
}

fn call<D: Scalar>(f: Func, args: &[Node], values: &[D]) -> D {
    let a = args[0].eval(values);
    let second = || args[1].eval(values);
    match f {
        Func::Sin => a.sin(),
        Func::Cos => a.cos(),
        Func::Tan => a.tan(),
        Func::Asin => a.asin(),
        Func::Acos => a.acos(),
        Func::Atan => a.atan(),
        Func::Atan2 => crate::scalar::atan2(a, second()),
        Func::Sinh => a.sinh(),
        Func::Cosh => a.cosh(),
        Func::Tanh => a.tanh(),
        Func::Exp => a.exp(),
        Func::Ln => a.ln(),
        Func::Log10 => a.log10(),
        Func::Sqrt => a.sqrt(),
        Func::Abs => a.abs(),
        Func::Pow => power(a, &args[1], values),
        Func::Min => {
            let b = second();
            if b.re() < a.re() {
                b
            } else {
                a
            }
        }
        Func::Max => {
            let b = second();
            if b.re() > a.re() {
                b
            } else {
                a
            }
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Token {
    Number(f64),
    Name(String),
    Op(char),
}

#[derive(Debug, Clone)]
struct Spanned {
    token: Token,
    at: usize,
}

fn tokenize(source: &str) -> Result<Vec<Spanned>> {
    let chars: Vec<char> = source.chars().collect();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let at = i;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let (value, next) = number(&chars, i)?;
            tokens.push(Spanned {
                token: Token::Number(value),
                at,
            });
            i = next;
        } else if c.is_ascii_alphabetic() || c == '_' {
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            tokens.push(Spanned {
                token: Token::Name(chars[at..i].iter().collect()),
                at,
            });
        } else if "+-*/^(),".contains(c) {
            tokens.push(Spanned {
                token: Token::Op(c),
                at,
            });
            i += 1;
        } else {
            return Err(field_error(
                "",
                format!("unexpected character '{c}' at position {}", at + 1),
            ));
        }
    }
    if tokens.is_empty() {
        return Err(field_error("", "expected a formula, found nothing"));
    }
    Ok(tokens)
}

fn number(chars: &[char], start: usize) -> Result<(f64, usize)> {
    let mut i = start;
    let digits = |i: &mut usize| {
        while *i < chars.len() && chars[*i].is_ascii_digit() {
            *i += 1;
        }
    };
    digits(&mut i);
    if i < chars.len() && chars[i] == '.' {
        i += 1;
        digits(&mut i);
    }
    if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
        let mut j = i + 1;
        if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
            j += 1;
        }
        if j < chars.len() && chars[j].is_ascii_digit() {
            i = j;
            digits(&mut i);
        }
    }
    let text: String = chars[start..i].iter().collect();
    text.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .map(|v| (v, i))
        .ok_or_else(|| {
            field_error(
                "",
                format!("'{text}' at position {} is not a number", start + 1),
            )
        })
}

struct Parser<'a> {
    tokens: &'a [Spanned],
    pos: usize,
    depth: usize,
    variables: &'a [&'a str],
    source: &'a str,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.pos).map(|s| &s.token)
    }

    fn eat(&mut self, op: char) -> bool {
        if self.peek() == Some(&Token::Op(op)) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn unexpected(&self) -> crate::Error {
        match self.tokens.get(self.pos) {
            Some(s) => field_error(
                "",
                format!(
                    "unexpected '{}' at position {} in '{}'",
                    show(&s.token),
                    s.at + 1,
                    self.source
                ),
            ),
            None => field_error("", format!("formula '{}' ends too early", self.source)),
        }
    }

    fn descend(&mut self) -> Result<()> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(field_error(
                "",
                format!("formula nested deeper than {MAX_DEPTH} levels"),
            ));
        }
        Ok(())
    }

    fn expr(&mut self) -> Result<Node> {
        self.descend()?;
        let mut left = self.term()?;
        loop {
            let op = if self.eat('+') {
                BinOp::Add
            } else if self.eat('-') {
                BinOp::Sub
            } else {
                break;
            };
            left = Node::Binary(op, Box::new(left), Box::new(self.term()?));
        }
        self.depth -= 1;
        Ok(left)
    }

    fn term(&mut self) -> Result<Node> {
        let mut left = self.unary()?;
        loop {
            let op = if self.eat('*') {
                BinOp::Mul
            } else if self.eat('/') {
                BinOp::Div
            } else {
                break;
            };
            left = Node::Binary(op, Box::new(left), Box::new(self.unary()?));
        }
        Ok(left)
    }

    fn unary(&mut self) -> Result<Node> {
        self.descend()?;
        let node = if self.eat('-') {
            Node::Neg(Box::new(self.unary()?))
        } else if self.eat('+') {
            self.unary()?
        } else {
            self.power()?
        };
        self.depth -= 1;
        Ok(node)
    }

    fn power(&mut self) -> Result<Node> {
        let base = self.atom()?;
        if self.eat('^') {
            // Right-associative, and the exponent may carry its own sign: 2^-x.
            let exponent = self.unary()?;
            return Ok(Node::Binary(BinOp::Pow, Box::new(base), Box::new(exponent)));
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<Node> {
        let Some(token) = self.peek().cloned() else {
            return Err(self.unexpected());
        };
        match token {
            Token::Number(v) => {
                self.pos += 1;
                Ok(Node::Number(v))
            }
            Token::Op('(') => {
                self.pos += 1;
                let inner = self.expr()?;
                if !self.eat(')') {
                    return Err(self.unexpected());
                }
                Ok(inner)
            }
            Token::Name(name) => {
                self.pos += 1;
                self.named(&name)
            }
            Token::Op(_) => Err(self.unexpected()),
        }
    }

    fn named(&mut self, name: &str) -> Result<Node> {
        if self.eat('(') {
            return self.function(name);
        }
        if let Some(i) = self.variables.iter().position(|v| *v == name) {
            return Ok(Node::Variable(i));
        }
        if let Some((_, value)) = CONSTANTS.iter().find(|(n, _)| *n == name) {
            return Ok(Node::Number(*value));
        }
        Err(field_error(
            "",
            format!(
                "unknown name '{name}' in '{}': expected a variable ({}) or a constant (pi, e)",
                self.source,
                self.variables.join(", ")
            ),
        ))
    }

    fn function(&mut self, name: &str) -> Result<Node> {
        let Some(&(_, func, arity)) = FUNCTIONS.iter().find(|(n, _, _)| *n == name) else {
            let known: Vec<&str> = FUNCTIONS.iter().map(|(n, _, _)| *n).collect();
            return Err(field_error(
                "",
                format!(
                    "unknown function '{name}' in '{}': expected one of {}",
                    self.source,
                    known.join(", ")
                ),
            ));
        };
        let mut args = vec![self.expr()?];
        while self.eat(',') {
            args.push(self.expr()?);
        }
        if !self.eat(')') {
            return Err(self.unexpected());
        }
        if args.len() != arity {
            return Err(field_error(
                "",
                format!(
                    "{name}() takes {arity} argument(s), got {} in '{}'",
                    args.len(),
                    self.source
                ),
            ));
        }
        Ok(Node::Call(func, args))
    }
}

fn show(token: &Token) -> String {
    match token {
        Token::Number(v) => v.to_string(),
        Token::Name(n) => n.clone(),
        Token::Op(c) => c.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(src: &str, theta: f64) -> f64 {
        Expr::parse(src, &["theta"]).unwrap().eval1(theta)
    }

    #[test]
    fn unary_minus_binds_below_power() {
        assert_eq!(at("-theta^2", 3.0), -9.0);
        assert_eq!(at("2^-1", 0.0), 0.5);
        assert_eq!(at("2^3^2", 0.0), 512.0);
        assert_eq!(at("-2^2", 0.0), -4.0);
        assert_eq!(at("(-2)^2", 0.0), 4.0);
        assert!((at("exp(-((theta-1)/2)^2)", 3.0) - (-1.0f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn precedence_and_constants() {
        assert_eq!(at("1+2*3-4/2", 0.0), 5.0);
        assert_eq!(at("2*pi", 0.0), 2.0 * std::f64::consts::PI);
        assert_eq!(at("1.5e-3*theta", 2.0), 3.0e-3);
        assert_eq!(at("max(theta, 1) + min(2, 3)", 0.5), 3.0);
    }

    #[test]
    fn bad_formulas_are_refused() {
        for bad in [
            "", "1+", "sin(", "foo(1)", "x+1", "1 $ 2", "atan2(1)", "(1", "1)",
        ] {
            assert!(Expr::parse(bad, &["theta"]).is_err(), "{bad}");
        }
        let deep = format!("{}1{}", "(".repeat(100), ")".repeat(100));
        assert!(Expr::parse(&deep, &["theta"]).is_err());
    }
}
