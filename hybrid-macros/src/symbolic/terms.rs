//! Sums of signed terms: the symbolic difference `fα − fβ` of two modes' fields, for Filippov's
//! sliding velocity.
//!
//! An expression is read as a sum `Σ ±tᵢ` through `+`, `−`, unary minus and parentheses. Inside a
//! term, a unary minus on a factor of a product or quotient moves out to the term's sign
//! (`(−a)·b = −(a·b)` and `a/(−b) = −(a/b)` hold exactly in floating point), and literal zeros
//! are dropped. Terms are compared by their [`Node::key`], so a term two fields share — the same
//! up to the order of its factors, every name meaning the same in both — cancels in their
//! difference before anything is evaluated: modes that differ in one force or one input differ
//! by that force or input.
//! The floating-point literals left in a difference are added up at expansion time.
//!

use super::rate::{derivative, Deriv, Names};
use super::{signed_key, Kind, Node, Op};
use proc_macro2::TokenStream;
use quote::{quote, ToTokens};
use syn::Expr;

/// One signed term of a sum.
#[derive(Clone)]
pub struct Term<'a> {
    /// The sign of the term.
    pub negative: bool,
    /// The term without its sign, as tokens.
    tokens: TokenStream,
    /// The term's key without its sign ([`signed_key`]), by which terms are compared.
    key: String,
    /// The term as it appears in the source (with its sign's minus where it had one).
    pub node: Node<'a>,
    /// The term's shape, for the simplifications that need one.
    pub shape: Shape<'a>,
}

/// What a term is, as far as [`negated_quotient`], [`fold_literals`] and a surface's unit
/// normal need to know.
#[derive(Clone)]
pub enum Shape<'a> {
    /// A bare name.
    Name(&'a syn::Ident),
    /// A quotient `num / den` (signs moved out).
    Quotient(TokenStream, TokenStream),
    /// A floating-point literal (its sign moved out).
    Literal(f64),
    /// Anything else.
    Other,
}

/// The terms of `e`.
pub fn terms(e: &Expr) -> Vec<Term<'_>> {
    let mut out = Vec::new();
    collect(&Node::new(e), false, &mut out);
    out
}

fn collect<'a>(e: &Node<'a>, negative: bool, out: &mut Vec<Term<'a>>) {
    match &e.kind {
        Kind::Binary(Op::Add, l, r) => {
            collect(l, negative, out);
            collect(r, negative, out);
        }
        Kind::Binary(Op::Sub, l, r) => {
            collect(l, negative, out);
            collect(r, !negative, out);
        }
        Kind::Paren(inner) | Kind::Group(inner) => collect(inner, negative, out),
        Kind::Neg(inner) => collect(inner, !negative, out),
        _ if e.is_zero() => {}
        _ => {
            let (flip, tokens, shape) = unsigned(e);
            let key = key_with_sign(e, flip, &tokens);
            out.push(Term {
                negative: negative != flip,
                key,
                tokens,
                node: e.clone(),
                shape,
            });
        }
    }
}

/// `e`'s key without its sign ([`signed_key`]) when that sign is `flip`, the sign taken out of
/// `tokens`; otherwise (a form the two read differently) the text of `tokens`, which only
/// the same tokens with the same sign match.
pub(super) fn key_with_sign(e: &Node, flip: bool, tokens: &TokenStream) -> String {
    match signed_key(e) {
        (sign, key) if sign == flip => key,
        _ => format!("#{tokens}"),
    }
}

/// Whether `e` is a literal zero (`0.0`, `0`).
pub fn is_zero_literal(e: &Expr) -> bool {
    Node::new(e).is_zero()
}

/// A product or quotient with the minus signs of its factors taken out: `(negative, tokens,
/// shape)`. Factors that are themselves operations are parenthesised, so the tokens evaluate
/// exactly as the source does.
pub(super) fn unsigned<'a>(e: &Node<'a>) -> (bool, TokenStream, Shape<'a>) {
    match &e.kind {
        Kind::Neg(inner) => {
            let (n, t, s) = unsigned(inner);
            (!n, t, s)
        }
        Kind::Paren(inner) if inner.bare().is_product() || inner.bare().is_negation() => {
            unsigned(inner)
        }
        Kind::Group(inner) => unsigned(inner),
        Kind::Binary(op @ (Op::Mul | Op::Div), l, r) => {
            let (nl, l, _) = factor(l);
            let (nr, r, _) = factor(r);
            let (tokens, shape) = match (op, e.source) {
                (Op::Div, Expr::Binary(b)) => {
                    let op = &b.op;
                    (quote! { #l #op #r }, Shape::Quotient(l.clone(), r.clone()))
                }
                (_, Expr::Binary(b)) => {
                    let op = &b.op;
                    (quote! { #l #op #r }, Shape::Other)
                }
                (Op::Div, _) => (quote! { #l / #r }, Shape::Quotient(l.clone(), r.clone())),
                _ => (quote! { #l * #r }, Shape::Other),
            };
            (nl != nr, tokens, shape)
        }
        Kind::Float(Some(v)) => (false, e.source.to_token_stream(), Shape::Literal(*v)),
        Kind::Name(ident) => (false, e.source.to_token_stream(), Shape::Name(ident)),
        _ => (false, e.source.to_token_stream(), Shape::Other),
    }
}

/// A factor of a product: unsigned, in parentheses unless it is a single name or literal.
pub(super) fn factor<'a>(e: &Node<'a>) -> (bool, TokenStream, Shape<'a>) {
    let (n, t, s) = unsigned(e);
    let atom = matches!(s, Shape::Name(_)) || matches!(e.source, Expr::Lit(_));
    (
        n,
        if atom {
            t
        } else {
            quote! { (#t) }
        },
        s,
    )
}

/// `a − b` as terms: every term of `b` equal to one of `a` (same sign, same key) cancels
/// with it; the rest of `a` follows, then the rest of `b` with its signs flipped.
pub fn difference<'a>(a: Vec<Term<'a>>, b: Vec<Term<'a>>) -> Vec<Term<'a>> {
    let mut a: Vec<Option<Term>> = a.into_iter().map(Some).collect();
    let mut rest = Vec::new();
    for t in b {
        let twin = a.iter().position(|u| {
            u.as_ref()
                .is_some_and(|u| u.negative == t.negative && u.key == t.key)
        });
        match twin {
            Some(i) => a[i] = None,
            None => rest.push(Term {
                negative: !t.negative,
                ..t
            }),
        }
    }
    a.into_iter().flatten().chain(rest).collect()
}

/// The terms with their floating-point literals added up into one (in the place of the first;
/// none when they cancel). The sum is taken in `f64` at expansion time, so it rounds once where
/// the generated code would have rounded at every addition.
pub fn fold_literals(terms: Vec<Term<'_>>) -> Vec<Term<'_>> {
    let literal = |t: &Term| match t.shape {
        Shape::Literal(v) => Some(if t.negative { -v } else { v }),
        _ => None,
    };
    if terms.iter().filter(|t| literal(t).is_some()).count() < 2 {
        return terms;
    }
    let total: f64 = terms.iter().filter_map(literal).sum();
    if !total.is_finite() {
        // Literals that overflow `f64` together stay as written.
        return terms;
    }
    let mut out = Vec::new();
    let mut placed = false;
    for t in terms {
        if literal(&t).is_none() {
            out.push(t);
        } else if !placed {
            placed = true;
            if total != 0.0 {
                let lit = proc_macro2::Literal::f64_unsuffixed(total.abs());
                out.push(Term {
                    negative: total < 0.0,
                    key: lit.to_string(),
                    tokens: lit.to_token_stream(),
                    node: t.node.clone(),
                    shape: Shape::Literal(total.abs()),
                });
            }
        }
    }
    out
}

/// The terms with every sign flipped when `negate`.
pub fn signed(terms: Vec<Term<'_>>, negate: bool) -> Vec<Term<'_>> {
    terms
        .into_iter()
        .map(|t| Term {
            negative: t.negative != negate,
            ..t
        })
        .collect()
}

/// The sum as an expression (`0.0` when empty).
pub fn sum(terms: &[Term]) -> TokenStream {
    let mut out = TokenStream::new();
    for (i, t) in terms.iter().enumerate() {
        let tokens = &t.tokens;
        out.extend(match (i, t.negative) {
            (0, false) => quote! { (#tokens) },
            (0, true) => quote! { -(#tokens) },
            (_, false) => quote! { + (#tokens) },
            (_, true) => quote! { - (#tokens) },
        });
    }
    if out.is_empty() {
        quote! { 0.0 }
    } else {
        out
    }
}

/// `1/(−Σ)` as a quotient `num/den`: for a single quotient `±a/b` the inverted quotient
/// `∓b/a` (`num = ∓b`, `den = a`: one division instead of two), otherwise `num = 1` (`None`)
/// and `den = Σ'`, the sum of the terms with their signs flipped.
pub fn negated_quotient(terms: Vec<Term>) -> (Option<TokenStream>, TokenStream) {
    if let [t] = terms.as_slice() {
        if let Shape::Quotient(a, b) = &t.shape {
            let inverted = if t.negative {
                quote! { #b }
            } else {
                quote! { (-#b) }
            };
            return (Some(inverted), quote! { #a });
        }
    }
    let s = sum(&signed(terms, true));
    (None, quote! { (#s) })
}

/// `Some((k, positive))` when the gradient of `h` is `±e_k`: `h = ±x_k + c` with `c` constant
/// in the state (and in time when `names` says time advances).
pub fn unit_normal(h: &Expr, names: &Names) -> Option<(usize, bool)> {
    let mut found = None;
    for t in terms(h) {
        if matches!(derivative(&t.node, names)?, Deriv::Zero) {
            continue;
        }
        let Shape::Name(ident) = t.shape else {
            return None;
        };
        let k = names.states.iter().position(|s| *s == ident)?;
        if found.replace((k, !t.negative)).is_some() {
            return None;
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The symbolic difference of two expressions, as compact text.
    fn difference(a: &str, b: &str) -> String {
        let (a, b): (syn::Expr, syn::Expr) =
            (syn::parse_str(a).unwrap(), syn::parse_str(b).unwrap());
        let d = fold_literals(super::difference(terms(&a), terms(&b)));
        let text = sum(&d).to_string();
        text.split_whitespace().collect()
    }

    #[test]
    fn symbolic_differences_cancel_shared_terms_and_add_literals() {
        // Shared terms cancel whatever their position; minus signs move out of quotients.
        assert_eq!(
            difference("-p / (i * c) - l / (r * c) + f / c", "-l / (r * c) + f / c"),
            "-(p/(i*c))"
        );
        assert_eq!(difference("a + a", "a"), "(a)");
        assert_eq!(difference("x - (y - z)", "z"), "(x)-(y)");
        // Nothing left: an exact zero. Literal zeros are dropped.
        assert_eq!(difference("u * v + 0.0", "u * v"), "0.0");
        // Literals are added up where the first one stood; those that would overflow stay.
        assert_eq!(difference("1.0 - x", "-1.0"), "(2.0)-(x)");
        assert_eq!(difference("1e308 + x", "-1e308"), "(1e308)+(x)+(1e308)");
        // The same product, its factors in another order, cancels; so does a sum in a factor.
        assert_eq!(difference("a * b", "b * a"), "0.0");
        assert_eq!(difference("k * (x - y) + c", "(-y + x) * k"), "(c)");
        assert_eq!(difference("(-a) / b", "-(a / b)"), "0.0");
        // Different products do not.
        assert_eq!(difference("a * b", "a * c"), "(a*b)-(a*c)");
        assert_eq!(difference("a / b", "b / a"), "(a/b)-(b/a)");
    }

    #[test]
    fn minus_signs_inside_nested_parentheses_are_not_lost() {
        // The sign a term's tokens take out and the sign its key takes out agree however
        // deep the parentheses around a factor's minus.
        for src in [
            "k * ((-a))",
            "a / ((-b))",
            "(-(-(a))) * b",
            "(-(a * b)) / (-c)",
            "((a)) * (-(b / c))",
            "(((-x))) * (((y)))",
        ] {
            let e: Expr = syn::parse_str(src).unwrap();
            let n = Node::new(&e);
            assert_eq!(unsigned(&n).0, signed_key(&n).0, "{src}");
        }
        // So these do not cancel: their values have opposite signs.
        assert_eq!(difference("k * ((-a))", "a * k"), "-(k*a)-(a*k)");
        assert_eq!(difference("a / ((-b))", "a / b"), "-(a/b)-(a/b)");
        assert_eq!(difference("k * ((-a))", "-(a * k)"), "0.0");
    }

    #[test]
    fn the_reciprocal_of_a_single_quotient_is_inverted() {
        let quotient = |src: &str| {
            let e: syn::Expr = syn::parse_str(src).unwrap();
            let (num, den) = negated_quotient(terms(&e));
            let text = |t: proc_macro2::TokenStream| -> String {
                t.to_string().split_whitespace().collect()
            };
            (num.map(text), text(den))
        };
        // 1/(−dn) for dn = −p/(I C) and dn = p/(I C).
        assert_eq!(
            quotient("-(p / (i * c))"),
            (Some("(i*c)".into()), "p".into())
        );
        assert_eq!(
            quotient("p / (i * c)"),
            (Some("(-(i*c))".into()), "p".into())
        );
        // Otherwise 1 over the sum with its signs flipped.
        assert_eq!(quotient("2.0 - x"), (None, "(-(2.0)+(x))".into()));
    }
}
