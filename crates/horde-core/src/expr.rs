//! Arithmetic expressions over named channels: the cumulants and terminations that a user writes
//! as text, e.g. the power question of thesis §6.1,
//! `abs(MotorVoltage0*MotorCurrent0) + abs(MotorVoltage1*MotorCurrent1) + abs(MotorVoltage2*MotorCurrent2)`,
//! or the event `Light3 >= 1020`.
//!
//! Grammar (usual precedence, left-associative):
//! ```text
//! expr  := or
//! or    := and ("||" and)*
//! and   := cmp ("&&" cmp)*
//! cmp   := sum (("<" | "<=" | ">" | ">=" | "==" | "!=") sum)?
//! sum   := prod (("+" | "-") prod)*
//! prod  := unary (("*" | "/") unary)*
//! unary := ("-" | "!") unary | atom
//! atom  := number | channel | function "(" expr ("," expr)* ")" | "(" expr ")"
//! ```
//! Comparisons and logic give 1.0 (true) or 0.0 (false). Functions: `abs`, `sqrt`, `exp`,
//! `min`, `max`, `clamp(x, lo, hi)`.
//!
//! Channel names are resolved to indices once, when the expression is built, so evaluating it
//! is a walk over a small tree with no lookups and no allocation. This is written by hand rather
//! than with an expression crate because those resolve variables by name at every evaluation,
//! which would put string lookups into the per-tick path of thousands of demons.

use super::HordeError;

/// A compiled expression over channel readings.
#[derive(Clone, Debug, PartialEq)]
pub struct Expression {
    text: String,
    root: Node,
    channels: Vec<usize>,
}

#[derive(Clone, Debug, PartialEq)]
enum Node {
    Number(f64),
    Channel(usize),
    Neg(Box<Node>),
    Not(Box<Node>),
    Binary(BinaryOp, Box<Node>, Box<Node>),
    Call(Function, Vec<Node>),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Function {
    Abs,
    Sqrt,
    Exp,
    Min,
    Max,
    Clamp,
}

impl Function {
    fn by_name(name: &str) -> Option<(Function, usize)> {
        Some(match name {
            "abs" => (Function::Abs, 1),
            "sqrt" => (Function::Sqrt, 1),
            "exp" => (Function::Exp, 1),
            "min" => (Function::Min, 2),
            "max" => (Function::Max, 2),
            "clamp" => (Function::Clamp, 3),
            _ => return None,
        })
    }
}

impl Expression {
    /// Parses `text`, resolving each channel name with `resolve` (name → index into the readings).
    pub fn parse(
        text: &str,
        resolve: &dyn Fn(&str) -> Option<usize>,
        known: &dyn Fn() -> String,
    ) -> Result<Self, HordeError> {
        let mut parser = Parser {
            text,
            pos: 0,
            depth: 0,
            resolve,
            known,
            channels: Vec::new(),
        };
        let root = parser.or()?;
        parser.skip_space();
        if parser.pos < text.len() {
            return Err(parser.error("unexpected input after the end of the expression"));
        }
        let mut channels = parser.channels;
        channels.sort_unstable();
        channels.dedup();
        Ok(Self {
            text: text.to_owned(),
            root,
            channels,
        })
    }

    /// Parses `text` over the channels named in `names` (index = position).
    pub fn over_channels(text: &str, names: &[impl AsRef<str>]) -> Result<Self, HordeError> {
        Self::parse(
            text,
            &|name| names.iter().position(|n| n.as_ref() == name),
            &|| {
                names
                    .iter()
                    .map(|n| n.as_ref())
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        )
    }

    /// Evaluates the expression on one observation's readings.
    #[inline]
    pub fn eval(&self, readings: &[f64]) -> f64 {
        eval(&self.root, readings)
    }

    /// The text it was parsed from.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The indices of the channels it reads, sorted.
    pub fn channels(&self) -> &[usize] {
        &self.channels
    }
}

fn truth(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// NaN in, NaN out: a missing or broken reading must reach the demon as NaN (and fault it),
/// never be turned into a plausible number by a comparison, `min`, `max` or a logical operator.
fn eval(node: &Node, r: &[f64]) -> f64 {
    match node {
        Node::Number(v) => *v,
        Node::Channel(i) => r[*i],
        Node::Neg(a) => -eval(a, r),
        Node::Not(a) => {
            let a = eval(a, r);
            if a.is_nan() { a } else { truth(a == 0.0) }
        }
        Node::Binary(op, a, b) => {
            let (a, b) = (eval(a, r), eval(b, r));
            if a.is_nan() || b.is_nan() {
                return f64::NAN;
            }
            match op {
                BinaryOp::Add => a + b,
                BinaryOp::Sub => a - b,
                BinaryOp::Mul => a * b,
                BinaryOp::Div => a / b,
                BinaryOp::Lt => truth(a < b),
                BinaryOp::Le => truth(a <= b),
                BinaryOp::Gt => truth(a > b),
                BinaryOp::Ge => truth(a >= b),
                BinaryOp::Eq => truth(a == b),
                BinaryOp::Ne => truth(a != b),
                BinaryOp::And => truth(a != 0.0 && b != 0.0),
                BinaryOp::Or => truth(a != 0.0 || b != 0.0),
            }
        }
        Node::Call(f, args) => {
            let values: Vec<f64> = args.iter().map(|a| eval(a, r)).collect();
            if values.iter().any(|v| v.is_nan()) {
                return f64::NAN;
            }
            let arg = |k: usize| values[k];
            match f {
                Function::Abs => arg(0).abs(),
                Function::Sqrt => arg(0).sqrt(),
                Function::Exp => arg(0).exp(),
                Function::Min => arg(0).min(arg(1)),
                Function::Max => arg(0).max(arg(1)),
                Function::Clamp => arg(0).max(arg(1)).min(arg(2)),
            }
        }
    }
}

/// Nesting deeper than this is refused (the parser is recursive; scenario files are input).
const MAX_DEPTH: usize = 200;

struct Parser<'a> {
    text: &'a str,
    pos: usize,
    depth: usize,
    resolve: &'a dyn Fn(&str) -> Option<usize>,
    known: &'a dyn Fn() -> String,
    channels: Vec<usize>,
}

impl Parser<'_> {
    fn error(&self, message: impl Into<String>) -> HordeError {
        HordeError::InvalidExpression {
            expr: self.text.to_owned(),
            column: self.text[..self.pos].chars().count() + 1,
            message: message.into(),
        }
    }

    fn skip_space(&mut self) {
        while let Some(c) = self.text[self.pos..].chars().next() {
            if c.is_whitespace() {
                self.pos += c.len_utf8();
            } else {
                break;
            }
        }
    }

    fn eat(&mut self, token: &str) -> bool {
        self.skip_space();
        if self.text[self.pos..].starts_with(token) {
            self.pos += token.len();
            true
        } else {
            false
        }
    }

    fn or(&mut self) -> Result<Node, HordeError> {
        let mut node = self.and()?;
        while self.eat("||") {
            node = Node::Binary(BinaryOp::Or, Box::new(node), Box::new(self.and()?));
        }
        Ok(node)
    }

    fn and(&mut self) -> Result<Node, HordeError> {
        let mut node = self.cmp()?;
        while self.eat("&&") {
            node = Node::Binary(BinaryOp::And, Box::new(node), Box::new(self.cmp()?));
        }
        Ok(node)
    }

    fn cmp(&mut self) -> Result<Node, HordeError> {
        let left = self.sum()?;
        // Two-character operators first.
        for (token, op) in [
            ("<=", BinaryOp::Le),
            (">=", BinaryOp::Ge),
            ("==", BinaryOp::Eq),
            ("!=", BinaryOp::Ne),
            ("<", BinaryOp::Lt),
            (">", BinaryOp::Gt),
        ] {
            if self.eat(token) {
                return Ok(Node::Binary(op, Box::new(left), Box::new(self.sum()?)));
            }
        }
        Ok(left)
    }

    fn sum(&mut self) -> Result<Node, HordeError> {
        let mut node = self.prod()?;
        loop {
            if self.eat("+") {
                node = Node::Binary(BinaryOp::Add, Box::new(node), Box::new(self.prod()?));
            } else if self.eat("-") {
                node = Node::Binary(BinaryOp::Sub, Box::new(node), Box::new(self.prod()?));
            } else {
                return Ok(node);
            }
        }
    }

    fn prod(&mut self) -> Result<Node, HordeError> {
        let mut node = self.unary()?;
        loop {
            if self.eat("*") {
                node = Node::Binary(BinaryOp::Mul, Box::new(node), Box::new(self.unary()?));
            } else if self.eat("/") {
                node = Node::Binary(BinaryOp::Div, Box::new(node), Box::new(self.unary()?));
            } else {
                return Ok(node);
            }
        }
    }

    fn unary(&mut self) -> Result<Node, HordeError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.error(format!("nested more than {MAX_DEPTH} levels deep")));
        }
        let node = self.unary_inner();
        self.depth -= 1;
        node
    }

    fn unary_inner(&mut self) -> Result<Node, HordeError> {
        if self.eat("-") {
            return Ok(Node::Neg(Box::new(self.unary()?)));
        }
        self.skip_space();
        if self.text[self.pos..].starts_with('!') && !self.text[self.pos..].starts_with("!=") {
            self.pos += 1;
            return Ok(Node::Not(Box::new(self.unary()?)));
        }
        self.atom()
    }

    fn atom(&mut self) -> Result<Node, HordeError> {
        self.skip_space();
        let rest = &self.text[self.pos..];
        let Some(c) = rest.chars().next() else {
            return Err(self.error("expected a number, a channel name or `(`"));
        };
        if c == '(' {
            self.pos += 1;
            let node = self.or()?;
            if !self.eat(")") {
                return Err(self.error("expected `)`"));
            }
            return Ok(node);
        }
        if c.is_ascii_digit() || c == '.' {
            let len = number_len(rest);
            let literal = &rest[..len];
            let value: f64 = literal
                .parse()
                .map_err(|_| self.error(format!("`{literal}` is not a number")))?;
            self.pos += len;
            return Ok(Node::Number(value));
        }
        if c.is_alphabetic() || c == '_' {
            let len = rest
                .char_indices()
                .find(|&(_, c)| !(c.is_alphanumeric() || c == '_' || c == '.'))
                .map_or(rest.len(), |(i, _)| i);
            let name = &rest[..len];
            let start = self.pos;
            self.pos += len;
            if self.eat("(") {
                let Some((function, arity)) = Function::by_name(name) else {
                    self.pos = start;
                    return Err(self.error(format!(
                        "unknown function `{name}` (known: abs, sqrt, exp, min, max, clamp)"
                    )));
                };
                let mut args = vec![self.or()?];
                while self.eat(",") {
                    args.push(self.or()?);
                }
                if !self.eat(")") {
                    return Err(self.error("expected `,` or `)`"));
                }
                if args.len() != arity {
                    self.pos = start;
                    return Err(self.error(format!(
                        "`{name}` takes {arity} argument(s), got {}",
                        args.len()
                    )));
                }
                return Ok(Node::Call(function, args));
            }
            return match (self.resolve)(name) {
                Some(index) => {
                    self.channels.push(index);
                    Ok(Node::Channel(index))
                }
                None => {
                    self.pos = start;
                    Err(self.error(format!(
                        "unknown channel `{name}` (known channels: {})",
                        (self.known)()
                    )))
                }
            };
        }
        Err(self.error(format!("unexpected `{c}`")))
    }
}

/// Length of the number literal at the start of `s` (digits, one dot, an exponent).
fn number_len(s: &str) -> usize {
    let b = s.as_bytes();
    let mut i = 0;
    while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
        i += 1;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        if j < b.len() && b[j].is_ascii_digit() {
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
            i = j;
        }
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAMES: [&str; 4] = ["MotorVoltage0", "MotorCurrent0", "Light3", "IRDistance0"];

    fn eval(text: &str, readings: &[f64]) -> f64 {
        Expression::over_channels(text, &NAMES)
            .unwrap()
            .eval(readings)
    }

    #[test]
    fn arithmetic_and_precedence() {
        let r = [2.0, -3.0, 10.0, 0.5];
        assert_eq!(eval("abs(MotorVoltage0 * MotorCurrent0)", &r), 6.0);
        assert_eq!(eval("1 + 2 * 3 - 4 / 2", &r), 5.0);
        assert_eq!(eval("-(1 + 2) * 2", &r), -6.0);
        assert_eq!(eval("2.5e1 + .5", &r), 25.5);
        assert_eq!(eval("min(Light3, 4) + max(1, IRDistance0)", &r), 5.0);
        assert_eq!(eval("clamp(Light3, 0, 1)", &r), 1.0);
    }

    #[test]
    fn comparisons_and_logic() {
        let r = [2.0, -3.0, 1020.0, 0.5];
        assert_eq!(eval("Light3 >= 1020", &r), 1.0);
        assert_eq!(eval("Light3 > 1020", &r), 0.0);
        assert_eq!(eval("Light3 >= 1020 && IRDistance0 < 0.1", &r), 0.0);
        assert_eq!(eval("Light3 >= 1020 || IRDistance0 < 0.1", &r), 1.0);
        assert_eq!(eval("!(Light3 != 1020)", &r), 1.0);
    }

    #[test]
    fn errors_name_the_column_and_what_is_known() {
        let err = Expression::over_channels("Light3 + Ligth2", &NAMES).unwrap_err();
        let message = err.to_string();
        assert!(message.contains("column 10"), "{message}");
        assert!(message.contains("unknown channel `Ligth2`"), "{message}");
        assert!(message.contains("Light3"), "{message}");
        assert!(Expression::over_channels("abs(1, 2)", &NAMES).is_err());
        assert!(Expression::over_channels("(1 + 2", &NAMES).is_err());
        assert!(Expression::over_channels("1 + ", &NAMES).is_err());
        assert!(Expression::over_channels("foo(1)", &NAMES).is_err());
        assert!(Expression::over_channels("1 2", &NAMES).is_err());
    }

    #[test]
    fn nan_propagates_instead_of_turning_into_a_number() {
        let r = [f64::NAN, 1.0, 2.0, 3.0];
        for text in [
            "MotorVoltage0 > 1",
            "max(MotorVoltage0, 0)",
            "min(MotorVoltage0, 0)",
            "clamp(MotorVoltage0, 0, 1)",
            "MotorVoltage0 && 1",
            "MotorVoltage0 || 1",
            "!MotorVoltage0",
            "MotorVoltage0 == MotorVoltage0",
        ] {
            assert!(eval(text, &r).is_nan(), "{text}");
        }
    }

    #[test]
    fn numbers_dotted_names_and_operator_edge_cases() {
        let names = ["a", "b", "sensor.x"];
        let e = |t: &str, r: &[f64]| Expression::over_channels(t, &names).unwrap().eval(r);
        assert_eq!(e("1e-3 * 1000", &[0.0; 3]), 1.0);
        assert_eq!(e("2.5E+2", &[0.0; 3]), 250.0);
        assert_eq!(e("sensor.x * 2", &[0.0, 0.0, 4.0]), 8.0);
        // `!` binds tighter than `!=`: (!a) != b.
        assert_eq!(e("!a != b", &[0.0, 1.0, 0.0]), 0.0);
        assert_eq!(e("!a != b", &[0.0, 0.0, 0.0]), 1.0);
        // A single `=` is not an operator.
        assert!(Expression::over_channels("a = b", &names).is_err());
        let arity = Expression::over_channels("1 + max(a)", &names)
            .unwrap_err()
            .to_string();
        assert!(arity.contains("column 5"), "{arity}");
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let deep = format!("{}1{}", "(".repeat(10_000), ")".repeat(10_000));
        let err = Expression::over_channels(&deep, &NAMES)
            .unwrap_err()
            .to_string();
        assert!(err.contains("nested more than"), "{err}");
        assert!(Expression::over_channels(&"-".repeat(10_000), &NAMES).is_err());
    }

    #[test]
    fn records_the_channels_it_reads() {
        let e = Expression::over_channels("Light3 * Light3 + MotorVoltage0", &NAMES).unwrap();
        assert_eq!(e.channels(), &[0, 2]);
    }
}
