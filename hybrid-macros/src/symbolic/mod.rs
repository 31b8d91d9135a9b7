//! One expression IR for the macro's symbolic work: a model's expressions read once from
//! their `syn::Expr` into a [`Node`] tree, on which the rates are differentiated ([`rate`]),
//! sums of terms are subtracted and simplified ([`terms`]) and products are read as
//! polynomials ([`polynomial`]).
//!
//! Every node keeps the source expression it was read from, and the generated code is written
//! from those sources: a term the macro passes through evaluates as the user wrote it, and
//! what it rearranges (a difference's terms, the literals it adds up, an expanded product)
//! differs from the expression as written by rounding only. Comparisons go through
//! [`Node::key`], a canonical text in which the operands of `+` and `·` are sorted: `a·b`
//! and `b·a` are one product, `a + b` and `b + a` one sum.

pub mod polynomial;
pub mod rate;
pub mod terms;

use quote::ToTokens;
use syn::{BinOp, Expr, Ident, Lit, Member, UnOp};

/// An expression of the model, read from its source.
#[derive(Clone)]
pub struct Node<'a> {
    /// The expression this node was read from.
    pub source: &'a Expr,
    /// What it is.
    pub kind: Kind<'a>,
}

/// The operations of [`Node`].
#[derive(Clone)]
pub enum Kind<'a> {
    /// A floating-point literal, with its value when it parses.
    Float(Option<f64>),
    /// An integer literal, with its value when it parses.
    Int(Option<u64>),
    /// A bare name: a state, parameter, `t`, a `let` binding or a switch's sign.
    Name(&'a Ident),
    /// `−a`.
    Neg(Box<Node<'a>>),
    /// `(a)`.
    Paren(Box<Node<'a>>),
    /// An invisible group (from a `macro_rules!` fragment), transparent like parentheses.
    Group(Box<Node<'a>>),
    /// `a + b`, `a − b`, `a · b`, `a / b`.
    Binary(Op, Box<Node<'a>>, Box<Node<'a>>),
    /// `a.method(args)`, or with `part`, field `.0`/`.1` of `a.sin_cos()`.
    Method {
        method: &'a Ident,
        receiver: Box<Node<'a>>,
        args: Vec<Node<'a>>,
        part: Option<u32>,
    },
    /// `a as T`.
    Cast(Box<Node<'a>>),
    /// Anything else (a call, a block, an index, a path, another literal): opaque.
    Opaque,
}

/// A binary operator of [`Kind::Binary`].
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Op {
    Add,
    Sub,
    Mul,
    Div,
}

impl<'a> Node<'a> {
    /// `e` read as a tree.
    pub fn new(e: &'a Expr) -> Self {
        let boxed = |e: &'a Expr| Box::new(Node::new(e));
        let kind = match e {
            Expr::Lit(l) => match &l.lit {
                Lit::Float(f) => Kind::Float(f.base10_parse().ok()),
                Lit::Int(i) => Kind::Int(i.base10_parse().ok()),
                _ => Kind::Opaque,
            },
            Expr::Path(p) if p.qself.is_none() => match p.path.get_ident() {
                Some(ident) => Kind::Name(ident),
                None => Kind::Opaque,
            },
            Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => Kind::Neg(boxed(&u.expr)),
            Expr::Paren(p) => Kind::Paren(boxed(&p.expr)),
            Expr::Group(g) => Kind::Group(boxed(&g.expr)),
            Expr::Binary(b) => {
                let op = match b.op {
                    BinOp::Add(_) => Op::Add,
                    BinOp::Sub(_) => Op::Sub,
                    BinOp::Mul(_) => Op::Mul,
                    BinOp::Div(_) => Op::Div,
                    _ => {
                        return Node {
                            source: e,
                            kind: Kind::Opaque,
                        }
                    }
                };
                Kind::Binary(op, boxed(&b.left), boxed(&b.right))
            }
            Expr::MethodCall(m) => Kind::Method {
                method: &m.method,
                receiver: boxed(&m.receiver),
                args: m.args.iter().map(Node::new).collect(),
                part: None,
            },
            // `a.sin_cos().0` and `.1`.
            Expr::Field(f) => match (&*f.base, &f.member) {
                (Expr::MethodCall(m), Member::Unnamed(index))
                    if m.method == "sin_cos" && m.args.is_empty() =>
                {
                    Kind::Method {
                        method: &m.method,
                        receiver: boxed(&m.receiver),
                        args: Vec::new(),
                        part: Some(index.index),
                    }
                }
                _ => Kind::Opaque,
            },
            Expr::Cast(c) => Kind::Cast(boxed(&c.expr)),
            _ => Kind::Opaque,
        };
        Node { source: e, kind }
    }

    /// Whether the node is a literal zero (`0.0`, `0`).
    pub fn is_zero(&self) -> bool {
        matches!(self.kind, Kind::Float(Some(v)) if v == 0.0)
            || matches!(self.kind, Kind::Int(Some(0)))
    }

    /// The node inside any parentheses and invisible groups around it.
    pub fn bare(&self) -> &Node<'a> {
        match &self.kind {
            Kind::Paren(inner) | Kind::Group(inner) => inner.bare(),
            _ => self,
        }
    }

    /// Whether the node is a product or quotient.
    pub fn is_product(&self) -> bool {
        matches!(self.kind, Kind::Binary(Op::Mul | Op::Div, ..))
    }

    /// Whether the node is a negation.
    pub fn is_negation(&self) -> bool {
        matches!(self.kind, Kind::Neg(_))
    }

    /// The canonical text by which nodes are compared: equal keys are the same expression up
    /// to the order and grouping of the operands of `+` and `·`, parentheses, and where the
    /// minus signs of a sum's terms and of a product's or quotient's factors stand (a minus
    /// in front of a sum is distributed over its terms). Everything else — a method call, a
    /// cast, a call, a literal — is compared by its text: a method's receiver is not
    /// rearranged, since `signum` or `atan2` tell `−0` from `+0`, which a rearranged sum can
    /// turn into each other.
    pub fn key(&self) -> String {
        match &self.kind {
            Kind::Paren(inner) | Kind::Group(inner) => inner.key(),
            Kind::Binary(Op::Add | Op::Sub, ..) | Kind::Neg(_) => {
                let mut terms = Vec::new();
                summands(self, false, &mut terms);
                terms.sort();
                // One positive term is that term itself.
                match terms.as_slice() {
                    [t] if t.starts_with('+') => t[1..].to_string(),
                    _ => format!("({})", terms.join(" ")),
                }
            }
            Kind::Binary(Op::Mul | Op::Div, ..) => match signed_key(self) {
                (false, key) => key,
                (true, key) => format!("(-{key})"),
            },
            Kind::Name(ident) => ident.to_string(),
            Kind::Float(_) | Kind::Int(_) | Kind::Method { .. } | Kind::Cast(_) | Kind::Opaque => {
                self.source.to_token_stream().to_string()
            }
        }
    }
}

/// The signed terms of a sum, each as `±key`.
fn summands(n: &Node, negative: bool, out: &mut Vec<String>) {
    match &n.kind {
        Kind::Binary(Op::Add, l, r) => {
            summands(l, negative, out);
            summands(r, negative, out);
        }
        Kind::Binary(Op::Sub, l, r) => {
            summands(l, negative, out);
            summands(r, !negative, out);
        }
        Kind::Paren(inner) | Kind::Group(inner) => summands(inner, negative, out),
        Kind::Neg(inner) => summands(inner, !negative, out),
        _ => {
            let (flip, key) = signed_key(n);
            let sign = if negative != flip { '-' } else { '+' };
            out.push(format!("{sign}{key}"));
        }
    }
}

/// `(negative, key)`: the key of `n` with the minus signs of its factors taken out (of a
/// product's factors, a quotient's numerator and denominator, a negation).
pub fn signed_key(n: &Node) -> (bool, String) {
    match &n.kind {
        Kind::Paren(inner) | Kind::Group(inner) => signed_key(inner),
        Kind::Neg(inner) => {
            let (negative, key) = signed_key(inner);
            (!negative, key)
        }
        Kind::Binary(Op::Mul, ..) => {
            let (mut negative, mut factors) = (false, Vec::new());
            multiplicands(n, &mut negative, &mut factors);
            factors.sort();
            (negative, format!("{{{}}}", factors.join("*")))
        }
        Kind::Binary(Op::Div, l, r) => {
            let ((a, num), (b, den)) = (signed_key(l), signed_key(r));
            (a != b, format!("({num} / {den})"))
        }
        _ => (false, n.key()),
    }
}

/// The factors of a product, by key, with their minus signs multiplied into `negative`.
fn multiplicands(n: &Node, negative: &mut bool, out: &mut Vec<String>) {
    match &n.kind {
        Kind::Binary(Op::Mul, l, r) => {
            multiplicands(l, negative, out);
            multiplicands(r, negative, out);
        }
        Kind::Paren(inner) | Kind::Group(inner) => multiplicands(inner, negative, out),
        _ => {
            let (flip, key) = signed_key(n);
            *negative ^= flip;
            out.push(key);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(src: &str) -> String {
        let e: Expr = syn::parse_str(src).unwrap();
        Node::new(&e).key()
    }

    #[test]
    fn keys_are_equal_up_to_the_order_of_sums_and_products() {
        assert_eq!(key("a * b"), key("b * a"));
        assert_eq!(key("a * (b * c)"), key("(c * a) * b"));
        assert_eq!(key("x + y - z"), key("-z + (y + x)"));
        assert_eq!(key("(-a) * b"), key("-(b * a)"));
        assert_eq!(key("k * (x1 - x2)"), key("(-x2 + x1) * k"));
        assert_eq!(key("a.sin() * 2.0"), key("2.0 * a.sin()"));
        assert_eq!(key("(-a) / b"), key("-(a / b)"));
        assert_eq!(key("a / (-b) * c"), key("-(c * (a / b))"));
        // Not the same expression: different keys.
        assert_ne!(key("a * b"), key("a * c"));
        assert_ne!(key("a / b"), key("b / a"));
        assert_ne!(key("a - b"), key("b - a"));
        assert_ne!(key("a * b + c"), key("a * (b + c)"));
        assert_ne!(key("-a"), key("a"));
        assert_ne!(key("2.0 * a"), key("2 * a"));
        // Method calls by their text: a receiver that is zero with either sign is not
        // rearranged, nor a turbofish dropped.
        assert_ne!(key("(-(a - b)).signum()"), key("(b - a).signum()"));
        assert_ne!(key("x.scaled::<2>()"), key("x.scaled::<3>()"));
    }
}
