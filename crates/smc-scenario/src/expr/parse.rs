//! Tokenizer and precedence-climbing parser: expression text → [`Ast`] with the 1-based
//! character column of every node, so that every error can point into the expression.

use super::{ExprError, Func};

/// A parsed expression node with the column (1-based, in characters) where it starts.
#[derive(Clone, Debug, PartialEq)]
pub struct Ast {
    /// 1-based column of the node's first character in the expression text.
    pub col: usize,
    /// The node.
    pub kind: AstKind,
}

/// The node kinds of the grammar (see the module docs of [`super`]).
#[derive(Clone, Debug, PartialEq)]
pub enum AstKind {
    /// A number literal.
    Num(f64),
    /// A name: a variable (t, z1…, u1…, s1…), a parameter or a constant (pi, e).
    Name(String),
    /// `-x`.
    Neg(Box<Ast>),
    /// `a op b`.
    Bin(BinOp, Box<Ast>, Box<Ast>),
    /// `f(args…)`.
    Call(Func, Vec<Ast>),
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `+`.
    Add,
    /// `-`.
    Sub,
    /// `*`.
    Mul,
    /// `/`.
    Div,
    /// `^` (right-associative).
    Pow,
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
    LParen,
    RParen,
    Comma,
    End,
}

struct Lexer {
    toks: Vec<(Tok, usize)>,
}

fn lex(text: &str) -> Result<Lexer, ExprError> {
    let chars: Vec<char> = text.chars().collect();
    let mut toks = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit()
            || (c == '.' && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit()))
        {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    i = j;
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                } else {
                    return Err(ExprError::new(
                        i + 1,
                        "a number's exponent needs digits (write 1e-3, not 1e)",
                    ));
                }
            }
            if i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                return Err(ExprError::new(
                    i + 1,
                    format!(
                        "unexpected `{}` right after a number (write `2*x`, not `2x`)",
                        chars[i]
                    ),
                ));
            }
            let s: String = chars[start..i].iter().collect();
            let x: f64 = s
                .parse()
                .map_err(|_| ExprError::new(col, format!("`{s}` is not a number")))?;
            toks.push((Tok::Num(x), col));
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            toks.push((Tok::Ident(chars[start..i].iter().collect()), col));
        } else {
            let t = match c {
                '+' | '-' | '*' | '/' | '^' => Tok::Op(c),
                '(' => Tok::LParen,
                ')' => Tok::RParen,
                ',' => Tok::Comma,
                _ => {
                    return Err(ExprError::new(
                        col,
                        format!(
                        "unexpected character `{c}` (operators: + - * / ^, parentheses, commas)"
                    ),
                    ))
                }
            };
            // `**` as a power would be a silent surprise: name it.
            if c == '*' && chars.get(i + 1) == Some(&'*') {
                return Err(ExprError::new(
                    col,
                    "`**` is not an operator: write `x^2` for a power",
                ));
            }
            toks.push((t, col));
            i += 1;
        }
    }
    toks.push((Tok::End, chars.len() + 1));
    Ok(Lexer { toks })
}

/// Deepest nesting accepted (parentheses, unary minus, powers): a guard against stack overflow
/// on hostile input, far above any real plant.
pub const MAX_DEPTH: usize = 200;

struct Parser {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    depth: usize,
}

impl Parser {
    fn peek(&self) -> &(Tok, usize) {
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }
    fn next(&mut self) -> (Tok, usize) {
        let t = self.peek().clone();
        self.pos += 1;
        t
    }
    fn enter(&mut self, col: usize) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(ExprError::new(
                col,
                format!("nested deeper than {MAX_DEPTH} levels"),
            ));
        }
        Ok(())
    }

    /// sum := product (('+' | '-') product)*
    fn sum(&mut self) -> Result<Ast, ExprError> {
        let mut lhs = self.product()?;
        loop {
            let op = match self.peek().0 {
                Tok::Op('+') => BinOp::Add,
                Tok::Op('-') => BinOp::Sub,
                _ => return Ok(lhs),
            };
            self.next();
            let rhs = self.product()?;
            let col = lhs.col;
            lhs = Ast {
                col,
                kind: AstKind::Bin(op, Box::new(lhs), Box::new(rhs)),
            };
        }
    }

    /// product := unary (('*' | '/') unary)*
    fn product(&mut self) -> Result<Ast, ExprError> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.peek().0 {
                Tok::Op('*') => BinOp::Mul,
                Tok::Op('/') => BinOp::Div,
                _ => return Ok(lhs),
            };
            self.next();
            let rhs = self.unary()?;
            let col = lhs.col;
            lhs = Ast {
                col,
                kind: AstKind::Bin(op, Box::new(lhs), Box::new(rhs)),
            };
        }
    }

    /// unary := ('-' | '+') unary | power
    fn unary(&mut self) -> Result<Ast, ExprError> {
        let (tok, col) = self.peek().clone();
        match tok {
            Tok::Op('-') => {
                self.next();
                self.enter(col)?;
                let x = self.unary()?;
                self.depth -= 1;
                Ok(Ast {
                    col,
                    kind: AstKind::Neg(Box::new(x)),
                })
            }
            Tok::Op('+') => {
                self.next();
                self.enter(col)?;
                let x = self.unary()?;
                self.depth -= 1;
                Ok(x)
            }
            _ => self.power(),
        }
    }

    /// power := atom ('^' unary)?   (right-associative; `-x^2` = `-(x^2)`, `2^-1` allowed)
    fn power(&mut self) -> Result<Ast, ExprError> {
        let base = self.atom()?;
        if self.peek().0 == Tok::Op('^') {
            let (_, col) = self.next();
            self.enter(col)?;
            let exp = self.unary()?;
            self.depth -= 1;
            let c = base.col;
            return Ok(Ast {
                col: c,
                kind: AstKind::Bin(BinOp::Pow, Box::new(base), Box::new(exp)),
            });
        }
        Ok(base)
    }

    /// atom := number | name | name '(' args ')' | '(' sum ')'
    fn atom(&mut self) -> Result<Ast, ExprError> {
        let (tok, col) = self.next();
        match tok {
            Tok::Num(x) => Ok(Ast {
                col,
                kind: AstKind::Num(x),
            }),
            Tok::Ident(name) => {
                if self.peek().0 != Tok::LParen {
                    return Ok(Ast {
                        col,
                        kind: AstKind::Name(name),
                    });
                }
                let Some(f) = Func::from_name(&name) else {
                    return Err(ExprError::new(
                        col,
                        format!(
                            "unknown function `{name}` (functions: {})",
                            Func::names().join(", ")
                        ),
                    ));
                };
                self.next(); // (
                self.enter(col)?;
                let mut args = Vec::new();
                if self.peek().0 != Tok::RParen {
                    loop {
                        args.push(self.sum()?);
                        match self.next() {
                            (Tok::Comma, _) => continue,
                            (Tok::RParen, _) => break,
                            (t, c) => return Err(unexpected(&t, c, "`,` or `)`")),
                        }
                    }
                } else {
                    self.next();
                }
                self.depth -= 1;
                let (lo, hi) = f.arity();
                if args.len() < lo || hi.is_some_and(|h| args.len() > h) {
                    let want = match hi {
                        Some(h) if h == lo => format!("{lo}"),
                        Some(h) => format!("{lo} to {h}"),
                        None => format!("at least {lo}"),
                    };
                    return Err(ExprError::new(
                        col,
                        format!("`{name}` takes {want} argument(s), got {}", args.len()),
                    ));
                }
                Ok(Ast {
                    col,
                    kind: AstKind::Call(f, args),
                })
            }
            Tok::LParen => {
                self.enter(col)?;
                let x = self.sum()?;
                self.depth -= 1;
                match self.next() {
                    (Tok::RParen, _) => Ok(x),
                    (t, c) => Err(unexpected(
                        &t,
                        c,
                        &format!("`)` closing the `(` at column {col}"),
                    )),
                }
            }
            t => Err(unexpected(
                &t,
                col,
                "a number, a name, a function call or `(`",
            )),
        }
    }
}

fn unexpected(t: &Tok, col: usize, want: &str) -> ExprError {
    let got = match t {
        Tok::Num(x) => format!("the number {x}"),
        Tok::Ident(s) => format!("`{s}`"),
        Tok::Op(c) => format!("`{c}`"),
        Tok::LParen => "`(`".into(),
        Tok::RParen => "`)`".into(),
        Tok::Comma => "`,`".into(),
        Tok::End => "the end of the expression".into(),
    };
    ExprError::new(col, format!("expected {want}, found {got}"))
}

/// Parses one expression.
pub fn parse(text: &str) -> Result<Ast, ExprError> {
    let lx = lex(text)?;
    if lx.toks.len() == 1 {
        return Err(ExprError::new(1, "the expression is empty"));
    }
    let mut p = Parser {
        toks: lx.toks,
        pos: 0,
        depth: 0,
    };
    let ast = p.sum()?;
    match p.next() {
        (Tok::End, _) => Ok(ast),
        (t, c) => Err(unexpected(
            &t,
            c,
            "an operator or the end of the expression",
        )),
    }
}
