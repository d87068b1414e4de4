//! The lexer and the Pratt parser.

use super::{BinOp, ExprError, ExprErrorKind, Func, NameSite, Node, MAX_DEPTH};

#[derive(Debug, Clone, Copy, PartialEq)]
enum Tok<'a> {
    Num(f64),
    Ident(&'a str),
    /// One of `+ - * / ^ ( ) ,`.
    Punct(char),
    End,
}

#[derive(Debug, Clone, Copy)]
struct Token<'a> {
    tok: Tok<'a>,
    /// Byte offsets of the token in the text.
    start: usize,
    end: usize,
}

/// Binding powers (left, right) of the binary operators; a unary minus binds its operand with
/// [`NEG_BP`]. `^` has a left power above [`NEG_BP`] (so `-x^2 = -(x^2)`) and a right power
/// below its left one (right associativity) but above the products' (so `2^-1*3 = (2^-1)*3`).
fn infix_bp(c: char) -> Option<(BinOp, u8, u8)> {
    Some(match c {
        '+' => (BinOp::Add, 1, 2),
        '-' => (BinOp::Sub, 1, 2),
        '*' => (BinOp::Mul, 3, 4),
        '/' => (BinOp::Div, 3, 4),
        '^' => (BinOp::Pow, 7, 6),
        _ => return None,
    })
}
const NEG_BP: u8 = 5;

struct Parser<'a> {
    text: &'a str,
    /// Byte position of the lexer.
    pos: usize,
    /// The next token (one token of look-ahead).
    peeked: Token<'a>,
    sites: Vec<NameSite>,
}

pub(super) fn parse(text: &str) -> Result<(Node, Vec<NameSite>), ExprError> {
    let mut p = Parser {
        text,
        pos: 0,
        peeked: Token {
            tok: Tok::End,
            start: 0,
            end: 0,
        },
        sites: Vec::new(),
    };
    p.peeked = p.lex()?;
    if p.peeked.tok == Tok::End {
        return Err(p.error(ExprErrorKind::Empty, p.peeked.start));
    }
    let (node, _) = p.expr(0, 1)?;
    let t = p.peeked;
    if t.tok != Tok::End {
        return Err(p.unexpected(t, "an operator or the end"));
    }
    Ok((node, p.sites))
}

impl<'a> Parser<'a> {
    fn error(&self, kind: ExprErrorKind, offset: usize) -> ExprError {
        ExprError::at(kind, self.text, offset)
    }

    fn unexpected(&self, t: Token<'a>, expected: &'static str) -> ExprError {
        let found = match t.tok {
            Tok::Num(_) => format!("number '{}'", &self.text[t.start..t.end]),
            Tok::Ident(s) => format!("name '{s}'"),
            Tok::Punct(c) => format!("'{c}'"),
            Tok::End => "end of expression".to_string(),
        };
        self.error(ExprErrorKind::UnexpectedToken { found, expected }, t.start)
    }

    /// Reads the token at `self.pos`.
    fn lex(&mut self) -> Result<Token<'a>, ExprError> {
        let text = self.text;
        let bytes = text.as_bytes();
        while let Some(c) = text[self.pos..].chars().next() {
            if !c.is_whitespace() {
                break;
            }
            self.pos += c.len_utf8();
        }
        let start = self.pos;
        let Some(c) = text[start..].chars().next() else {
            return Ok(Token {
                tok: Tok::End,
                start,
                end: start,
            });
        };
        let digit_at = |i: usize| bytes.get(i).is_some_and(u8::is_ascii_digit);
        let tok = if c.is_ascii_digit() || (c == '.' && digit_at(start + 1)) {
            let mut i = start;
            while digit_at(i) {
                i += 1;
            }
            if bytes.get(i) == Some(&b'.') {
                i += 1;
                while digit_at(i) {
                    i += 1;
                }
            }
            if matches!(bytes.get(i), Some(b'e' | b'E')) {
                let sign = usize::from(matches!(bytes.get(i + 1), Some(b'+' | b'-')));
                if digit_at(i + 1 + sign) {
                    i += 1 + sign;
                    while digit_at(i) {
                        i += 1;
                    }
                }
            }
            let literal = &text[start..i];
            self.pos = i;
            match literal.parse::<f64>() {
                Ok(v) if v.is_finite() => Tok::Num(v),
                _ => {
                    return Err(self.error(
                        ExprErrorKind::NumberOutOfRange {
                            text: literal.to_string(),
                        },
                        start,
                    ))
                }
            }
        } else if c.is_ascii_alphabetic() || c == '_' {
            let mut i = start + 1;
            while bytes
                .get(i)
                .is_some_and(|b| b.is_ascii_alphanumeric() || *b == b'_')
            {
                i += 1;
            }
            self.pos = i;
            Tok::Ident(&text[start..i])
        } else if "+-*/^(),".contains(c) {
            self.pos += 1;
            Tok::Punct(c)
        } else {
            return Err(self.error(ExprErrorKind::UnexpectedCharacter { ch: c }, start));
        };
        Ok(Token {
            tok,
            start,
            end: self.pos,
        })
    }

    /// Consumes the peeked token and returns it.
    fn bump(&mut self) -> Result<Token<'a>, ExprError> {
        let t = self.peeked;
        self.peeked = self.lex()?;
        Ok(t)
    }

    fn expect_close(&mut self, expected: &'static str) -> Result<(), ExprError> {
        let t = self.peeked;
        if t.tok == Tok::Punct(')') {
            self.bump()?;
            Ok(())
        } else {
            Err(self.unexpected(t, expected))
        }
    }

    /// Parses an expression whose operators bind at least `min_bp`; `level` counts the
    /// recursion. Returns the tree and its depth.
    fn expr(&mut self, min_bp: u8, level: usize) -> Result<(Node, usize), ExprError> {
        if level > MAX_DEPTH {
            return Err(self.error(ExprErrorKind::TooDeep, self.peeked.start));
        }
        let t = self.bump()?;
        let (mut lhs, mut depth) = match t.tok {
            Tok::Num(v) => (Node::Num(v), 1),
            Tok::Ident(name) => {
                if self.peeked.tok == Tok::Punct('(') {
                    self.call(t, name, level)?
                } else {
                    if !self.sites.iter().any(|s| s.name == name) {
                        let column = self.text[..t.start].chars().count() + 1;
                        self.sites.push(NameSite {
                            name: name.to_string(),
                            offset: t.start,
                            column,
                        });
                    }
                    (Node::name(name), 1)
                }
            }
            Tok::Punct('(') => {
                let inner = self.expr(0, level + 1)?;
                self.expect_close("an operator or ')'")?;
                inner
            }
            Tok::Punct('-') => {
                let (x, d) = self.expr(NEG_BP, level + 1)?;
                (Node::negation(x), d + 1)
            }
            _ => return Err(self.unexpected(t, "an operand")),
        };
        loop {
            let t = self.peeked;
            let Tok::Punct(c) = t.tok else { break };
            let Some((op, l_bp, r_bp)) = infix_bp(c) else {
                break;
            };
            if l_bp < min_bp {
                break;
            }
            self.bump()?;
            let (rhs, d) = self.expr(r_bp, level + 1)?;
            depth = depth.max(d) + 1;
            if depth > MAX_DEPTH {
                return Err(self.error(ExprErrorKind::TooDeep, t.start));
            }
            lhs = Node::binary(op, lhs, rhs);
        }
        Ok((lhs, depth))
    }

    /// Parses the arguments of a call of `name` (the peeked token is its `(`).
    fn call(
        &mut self,
        name_tok: Token<'a>,
        name: &str,
        level: usize,
    ) -> Result<(Node, usize), ExprError> {
        let Some(func) = Func::from_name(name) else {
            let kind = ExprErrorKind::UnknownFunction {
                name: name.to_string(),
            };
            return Err(self.error(kind, name_tok.start));
        };
        self.bump()?; // '('
        let mut args = Vec::new();
        let mut depth = 1;
        if self.peeked.tok == Tok::Punct(')') {
            self.bump()?;
        } else {
            loop {
                let (a, d) = self.expr(0, level + 1)?;
                args.push(a);
                depth = depth.max(d + 1);
                let t = self.peeked;
                match t.tok {
                    Tok::Punct(',') => {
                        self.bump()?;
                    }
                    Tok::Punct(')') => {
                        self.bump()?;
                        break;
                    }
                    _ => return Err(self.unexpected(t, "an operator, ',' or ')'")),
                }
            }
        }
        if args.len() != func.arity() {
            let kind = ExprErrorKind::Arity {
                func,
                got: args.len(),
            };
            return Err(self.error(kind, name_tok.start));
        }
        Ok((Node::Call { func, args }, depth))
    }
}
