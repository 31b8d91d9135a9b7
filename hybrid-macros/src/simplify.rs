//! Sums of signed terms: the symbolic difference `fα − fβ` of two modes' fields, for Filippov's
//! sliding velocity.
//!
//! An expression is read as a sum `Σ ±tᵢ` through `+`, `−`, unary minus and parentheses. Inside a
//! term, a unary minus on a factor of a product or quotient moves out to the term's sign
//! (`(−a)·b = −(a·b)` and `a/(−b) = −(a/b)` hold exactly in floating point), and literal zeros
//! are dropped. Terms are compared by their tokens, so a term two fields share — written the
//! same way, every name meaning the same in both — cancels in their difference before anything
//! is evaluated: modes that differ in one force or one input differ by that force or input.
//! The floating-point literals left in a difference are added up at expansion time.
//!
//! A sum can also be read as a polynomial in its factors ([`polynomial`]): each term a product
//! of a coefficient (its literal factors multiplied) and atoms (the other factors, a quotient or
//! a parenthesised sum being one atom), equal products collected whatever the order of their
//! factors. [`cross`] expands `a b + c d`, which for Filippov's numerator
//! `fβ_k (−dn) + (fα − fβ)_k fβn` can collapse to one product: the coefficients are multiplied
//! and added in `f64` at expansion time, so the result differs from evaluating the expression
//! as written by rounding only.

use crate::rate::{derivative, Deriv, Names};
use proc_macro2::TokenStream;
use quote::{quote, ToTokens};
use syn::{BinOp, Expr, Lit, UnOp};

/// One signed term of a sum.
#[derive(Clone)]
pub struct Term<'a> {
    /// The sign of the term.
    pub negative: bool,
    /// The term without its sign, as tokens.
    tokens: TokenStream,
    /// `tokens` as text, the key by which terms are compared.
    key: String,
    /// The term as it appears in the source (with its sign's minus where it had one).
    pub source: &'a Expr,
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
    collect(e, false, &mut out);
    out
}

fn collect<'a>(e: &'a Expr, negative: bool, out: &mut Vec<Term<'a>>) {
    match e {
        Expr::Binary(b) if matches!(b.op, BinOp::Add(_)) => {
            collect(&b.left, negative, out);
            collect(&b.right, negative, out);
        }
        Expr::Binary(b) if matches!(b.op, BinOp::Sub(_)) => {
            collect(&b.left, negative, out);
            collect(&b.right, !negative, out);
        }
        Expr::Paren(p) => collect(&p.expr, negative, out),
        Expr::Group(g) => collect(&g.expr, negative, out),
        Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => collect(&u.expr, !negative, out),
        _ if is_zero_literal(e) => {}
        _ => {
            let (flip, tokens, shape) = unsigned(e);
            out.push(Term {
                negative: negative != flip,
                key: tokens.to_string(),
                tokens,
                source: e,
                shape,
            });
        }
    }
}

/// Whether `e` is a literal zero (`0.0`, `0`).
pub fn is_zero_literal(e: &Expr) -> bool {
    match e {
        Expr::Lit(l) => match &l.lit {
            Lit::Float(f) => f.base10_parse::<f64>().is_ok_and(|v| v == 0.0),
            Lit::Int(i) => i.base10_parse::<u64>().is_ok_and(|v| v == 0),
            _ => false,
        },
        _ => false,
    }
}

/// A product or quotient with the minus signs of its factors taken out: `(negative, tokens,
/// shape)`. Factors that are themselves operations are parenthesised, so the tokens evaluate
/// exactly as the source does.
fn unsigned(e: &Expr) -> (bool, TokenStream, Shape<'_>) {
    match e {
        Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => {
            let (n, t, s) = unsigned(&u.expr);
            (!n, t, s)
        }
        Expr::Paren(p) if is_product(&p.expr) || is_negation(&p.expr) => unsigned(&p.expr),
        Expr::Group(g) => unsigned(&g.expr),
        Expr::Binary(b) if is_product(e) => {
            let (nl, l, _) = factor(&b.left);
            let (nr, r, _) = factor(&b.right);
            let op = &b.op;
            let shape = match b.op {
                BinOp::Div(_) => Shape::Quotient(l.clone(), r.clone()),
                _ => Shape::Other,
            };
            (nl != nr, quote! { #l #op #r }, shape)
        }
        Expr::Lit(l) => match &l.lit {
            Lit::Float(f) => match f.base10_parse::<f64>() {
                Ok(v) => (false, e.to_token_stream(), Shape::Literal(v)),
                Err(_) => (false, e.to_token_stream(), Shape::Other),
            },
            _ => (false, e.to_token_stream(), Shape::Other),
        },
        Expr::Path(p) if p.qself.is_none() && p.path.get_ident().is_some() => {
            let ident = p.path.get_ident().map_or(Shape::Other, Shape::Name);
            (false, e.to_token_stream(), ident)
        }
        _ => (false, e.to_token_stream(), Shape::Other),
    }
}

/// A factor of a product: unsigned, in parentheses unless it is a single name or literal.
fn factor(e: &Expr) -> (bool, TokenStream, Shape<'_>) {
    let (n, t, s) = unsigned(e);
    let atom = matches!(s, Shape::Name(_)) || matches!(e, Expr::Lit(_));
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

fn is_product(e: &Expr) -> bool {
    matches!(e, Expr::Binary(b) if matches!(b.op, BinOp::Mul(_) | BinOp::Div(_)))
}

fn is_negation(e: &Expr) -> bool {
    matches!(e, Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)))
}

/// `a − b` as terms: every term of `b` equal to one of `a` (same sign, same tokens) cancels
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
                    source: t.source,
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
        if matches!(derivative(t.source, names)?, Deriv::Zero) {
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

/// A product `c · a₁ · a₂ ⋯` of a coefficient and atoms (factors that are not literals, by
/// their tokens, sorted by text so that equal products compare equal).
#[derive(Clone)]
pub struct Monomial {
    coefficient: f64,
    atoms: Vec<(String, TokenStream)>,
}

/// A sum of terms read as a polynomial in its atoms: each term a product of literals and
/// other factors (a factor that is a sum or a quotient is one atom). `None` when a literal
/// does not parse.
pub fn polynomial(terms: &[Term]) -> Option<Vec<Monomial>> {
    let mut out = Vec::new();
    for t in terms {
        let mut m = Monomial {
            coefficient: 1.0,
            atoms: Vec::new(),
        };
        // The term's sign holds the signs of its factors too: the source's own are multiplied
        // in by `factors`, so only the sign from outside the term is applied here.
        let negative = match t.shape {
            Shape::Literal(v) => {
                m.coefficient = v;
                t.negative
            }
            _ => {
                factors(t.source, &mut m)?;
                t.negative != unsigned(t.source).0
            }
        };
        if negative {
            m.coefficient = -m.coefficient;
        }
        m.atoms.sort_by(|a, b| a.0.cmp(&b.0));
        out.push(m);
    }
    Some(combine(out))
}

/// Multiplies the factors of the product `e` (its signs included) into `m`.
fn factors(e: &Expr, m: &mut Monomial) -> Option<()> {
    match e {
        Expr::Binary(b) if matches!(b.op, BinOp::Mul(_)) => {
            factors(&b.left, m)?;
            factors(&b.right, m)
        }
        Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => {
            m.coefficient = -m.coefficient;
            factors(&u.expr, m)
        }
        Expr::Paren(p)
            if is_product(&p.expr) || is_negation(&p.expr) || matches!(*p.expr, Expr::Lit(_)) =>
        {
            factors(&p.expr, m)
        }
        Expr::Paren(p) => {
            atom(&p.expr, m);
            Some(())
        }
        Expr::Group(g) => factors(&g.expr, m),
        Expr::Lit(l) => match &l.lit {
            Lit::Float(f) => {
                m.coefficient *= f.base10_parse::<f64>().ok()?;
                Some(())
            }
            _ => {
                atom(e, m);
                Some(())
            }
        },
        _ => {
            atom(e, m);
            Some(())
        }
    }
}

/// Multiplies the atom `e` into `m`, its signs into the coefficient.
fn atom(e: &Expr, m: &mut Monomial) {
    let (negative, tokens, _) = factor(e);
    if negative {
        m.coefficient = -m.coefficient;
    }
    m.atoms.push((tokens.to_string(), tokens));
}

/// The monomials with equal atoms added up (coefficients in `f64`, at expansion time), those
/// whose coefficients cancel dropped.
fn combine(monomials: Vec<Monomial>) -> Vec<Monomial> {
    let mut out: Vec<Monomial> = Vec::new();
    for m in monomials {
        let same = |o: &Monomial| {
            o.atoms.len() == m.atoms.len() && o.atoms.iter().zip(&m.atoms).all(|(a, b)| a.0 == b.0)
        };
        match out.iter_mut().find(|o| same(o)) {
            Some(o) => o.coefficient += m.coefficient,
            None => out.push(m),
        }
    }
    out.retain(|m| m.coefficient != 0.0);
    out
}

/// `Σ aᵢ bⱼ + Σ cₖ dₗ`, expanded: the polynomial `a·b + c·d`.
pub fn cross(a: &[Monomial], b: &[Monomial], c: &[Monomial], d: &[Monomial]) -> Vec<Monomial> {
    let mut out = Vec::new();
    for (p, q) in [(a, b), (c, d)] {
        for x in p {
            for y in q {
                let mut atoms: Vec<_> = x.atoms.iter().chain(&y.atoms).cloned().collect();
                atoms.sort_by(|u, v| u.0.cmp(&v.0));
                out.push(Monomial {
                    coefficient: x.coefficient * y.coefficient,
                    atoms,
                });
            }
        }
    }
    combine(out)
}

/// A monomial as an expression, `None` when its coefficient is not finite (a product of
/// literals that overflows is left to the code as written).
pub fn monomial_tokens(m: &Monomial) -> Option<TokenStream> {
    if !m.coefficient.is_finite() {
        return None;
    }
    let c = proc_macro2::Literal::f64_unsuffixed(m.coefficient.abs());
    let mut atoms = m.atoms.iter().map(|(_, t)| t);
    let product = match atoms.next() {
        None => quote! { #c },
        Some(first) if m.coefficient.abs() == 1.0 => quote! { #first #(* #atoms)* },
        Some(first) => quote! { #c * #first #(* #atoms)* },
    };
    Some(if m.coefficient < 0.0 {
        quote! { (-(#product)) }
    } else {
        quote! { (#product) }
    })
}
