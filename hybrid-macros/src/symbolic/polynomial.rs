//! A sum of terms ([`super::terms`]) read as a polynomial in its factors ([`polynomial`]): each term a product
//! of a coefficient (its literal factors multiplied) and atoms (the other factors, a quotient or
//! a parenthesised sum being one atom), equal products collected whatever the order of their
//! factors. [`cross`] expands `a b + c d`, which for Filippov's numerator
//! `fβ_k (−dn) + (fα − fβ)_k fβn` can collapse to one product: the coefficients are multiplied
//! and added in `f64` at expansion time, so the result differs from evaluating the expression
//! as written by rounding only.

use super::terms::{factor, key_with_sign, unsigned, Shape, Term};
use super::{Kind, Node, Op};
use proc_macro2::TokenStream;
use quote::quote;
use syn::Expr;

/// A product `c · a₁ · a₂ ⋯` of a coefficient and atoms (factors that are not literals),
/// sorted by their text: the order in which the product is written out.
#[derive(Clone)]
pub struct Monomial {
    coefficient: f64,
    atoms: Vec<Atom>,
}

/// A factor of a monomial: its tokens, their text (the order of the product), and its key,
/// by which two monomials' atoms are compared.
#[derive(Clone)]
struct Atom {
    key: String,
    text: String,
    tokens: TokenStream,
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
                factors(&t.node, &mut m)?;
                t.negative != unsigned(&t.node).0
            }
        };
        if negative {
            m.coefficient = -m.coefficient;
        }
        m.atoms.sort_by(|a, b| a.text.cmp(&b.text));
        out.push(m);
    }
    Some(combine(out))
}

/// Multiplies the factors of the product `e` (its signs included) into `m`.
fn factors(e: &Node, m: &mut Monomial) -> Option<()> {
    match &e.kind {
        Kind::Binary(Op::Mul, l, r) => {
            factors(l, m)?;
            factors(r, m)
        }
        Kind::Neg(inner) => {
            m.coefficient = -m.coefficient;
            factors(inner, m)
        }
        Kind::Paren(inner)
            if inner.is_product()
                || inner.is_negation()
                || matches!(inner.source, Expr::Lit(_)) =>
        {
            factors(inner, m)
        }
        Kind::Paren(inner) => {
            atom(inner, m);
            Some(())
        }
        Kind::Group(inner) => factors(inner, m),
        Kind::Float(v) => {
            m.coefficient *= (*v)?;
            Some(())
        }
        _ => {
            atom(e, m);
            Some(())
        }
    }
}

/// Multiplies the atom `e` into `m`, its signs into the coefficient.
fn atom(e: &Node, m: &mut Monomial) {
    let (negative, tokens, _) = factor(e);
    if negative {
        m.coefficient = -m.coefficient;
    }
    m.atoms.push(Atom {
        key: key_with_sign(e, negative, &tokens),
        text: tokens.to_string(),
        tokens,
    });
}

/// The keys of `m`'s atoms, sorted: equal for products of the same atoms (whose texts may
/// sort differently).
fn sorted_keys(m: &Monomial) -> Vec<&str> {
    let mut keys: Vec<&str> = m.atoms.iter().map(|a| a.key.as_str()).collect();
    keys.sort_unstable();
    keys
}

/// The monomials with equal atoms added up (coefficients in `f64`, at expansion time), those
/// whose coefficients cancel dropped.
fn combine(monomials: Vec<Monomial>) -> Vec<Monomial> {
    let mut out: Vec<Monomial> = Vec::new();
    for m in monomials {
        let keys = sorted_keys(&m);
        let same = |o: &Monomial| o.atoms.len() == m.atoms.len() && sorted_keys(o) == keys;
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
                atoms.sort_by(|u, v| u.text.cmp(&v.text));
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
    let mut atoms = m.atoms.iter().map(|a| &a.tokens);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbolic::terms::terms;

    /// `a b + c d` expanded, as compact text of its monomials.
    fn cross(a: &str, b: &str, c: &str, d: &str) -> Vec<String> {
        let poly = |src: &str| {
            let e: syn::Expr = syn::parse_str(src).unwrap();
            polynomial(&terms(&e)).unwrap()
        };
        super::cross(&poly(a), &poly(b), &poly(c), &poly(d))
            .iter()
            .map(|m| {
                let t = monomial_tokens(m).unwrap().to_string();
                t.split_whitespace().collect()
            })
            .collect()
    }

    #[test]
    fn expanded_numerators_collect_like_products() {
        // The 2-D system: 2 (2 − x) + (−2)(1 − x) = 2.
        assert_eq!(cross("2.0", "2.0 - x", "-2.0", "1.0 - x"), ["(2.0)"]);
        // Literal factors multiply into the coefficient; factors commute; signs of factors count.
        assert_eq!(
            cross("-2.0 * a", "2.0", "2.0 * a + 2.0 * a", "1.0 - x * z"),
            ["(-(4.0*a*x*z))"]
        );
        assert_eq!(
            cross("x * z", "1.0", "(-z) * x", "1.0"),
            Vec::<String>::new()
        );
        assert_eq!(cross("(2.0) * x", "y", "y", "x"), ["(3.0*x*y)"]);
        // Atoms equal by key whose texts sort differently combine.
        assert_eq!(
            cross("(b + a) * (a + c)", "1.0", "(a + b) * (a + c)", "-1.0"),
            Vec::<String>::new()
        );
        // A minus inside nested parentheses counts: −a x + a x = 0, not 2 a x.
        assert_eq!(
            cross("x * (((-a)))", "1.0", "a * x", "1.0"),
            Vec::<String>::new()
        );
        // In a product, a quotient or a parenthesised sum is one factor.
        assert_eq!(
            cross("u / v", "y", "3.0 * (p + q)", "2.0"),
            ["((u/v)*y)", "(6.0*(p+q))"]
        );
    }
}
