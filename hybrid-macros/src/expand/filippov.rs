//! The fused Filippov code: `filippov_point` and `filippov_velocity` for each pair of region
//! modes across a surface, with `fα − fβ` subtracted symbolically where both modes share their
//! bindings, so that sliding costs one field evaluation and a few operations.

use super::contract::field_body;
use super::regions::neighbours;
use super::{binding, bindings, mode_enum};
use crate::ast::*;
use crate::check::{Checked, CheckedMode};
use crate::symbolic::polynomial;
use crate::symbolic::rate::{along_f, derivative, derivative_of, Deriv, Names};
use crate::symbolic::terms;
use proc_macro2::TokenStream;
use quote::{format_ident, quote, quote_spanned, ToTokens};
use syn::spanned::Spanned;
use syn::Ident;

/// A mode's `let` bindings and its derivative expressions by state index, when every binding
/// comes before the first derivative (so that all of them see all the bindings).
fn let_then_derivatives<'a>(
    n: usize,
    mode: &'a CheckedMode,
) -> Option<(Vec<&'a Binding>, Vec<&'a syn::Expr>)> {
    let mut lets = Vec::new();
    let mut exprs = vec![None; n];
    let mut deriv = mode.derivatives.iter();
    for item in &mode.def.body {
        match item {
            BodyItem::Let(b) if exprs.iter().all(Option::is_none) => lets.push(b),
            BodyItem::Let(_) => return None,
            BodyItem::Derivative { expr, .. } => exprs[*deriv.next()?] = Some(expr),
            BodyItem::Jump(_) | BodyItem::Zeno(_) => {}
        }
    }
    Some((lets, exprs.into_iter().collect::<Option<Vec<_>>>()?))
}

/// At most this many components of a sliding velocity are computed with a division each
/// (`(fα − fβ)_k fβn / (−dn)`) rather than by one reciprocal and a product each.
const MAX_VELOCITY_DIVISIONS: usize = 2;

/// The `filippov_velocity` arm for surface `s` between `a` (α) and `b` (β), when the two
/// fields can be subtracted symbolically: both modes bind the same `let`s (token for token)
/// before their derivatives, so every name means the same in both, and the macro has the
/// surface's exact rate `rate` (in `__f`). Then `fα − fβ` is the difference of the terms
/// ([`crate::symbolic::terms`]) and α's field is never evaluated:
///
/// `v = fβ + (fα − fβ) · q · fβn`, `q = 1/(−dn)`, `dn = fαn − fβn = ∇h · (fα − fβ)`
///
/// (Filippov's `r = fβn/(fβn − fαn)` is `q fβn`). `dn` is the difference's own normal
/// component — symbolic when `∇h` is a unit vector, and then `q` of a single quotient is the
/// inverted quotient — so `q` does not wait for `fβn`. Where `fβn` is cheap, a component is
/// `fβ_k + (fα − fβ)_k fβn / (−dn)` instead, one division that waits for nothing the reduced
/// field would not (see the body), and where `v_k (−dn)` expands to one product
/// ([`polynomial::cross`]) the component is that product over `−dn`. Along a unit normal `±e_k`
/// the component `v_k` is `∓∂h/∂t` exactly.
fn velocity_arm(
    def: &ModelDef,
    n: usize,
    s: usize,
    (a, b): (&CheckedMode, &CheckedMode),
    rate: &TokenStream,
    names: &Names,
) -> Option<TokenStream> {
    let (lets_a, exprs_a) = let_then_derivatives(n, a)?;
    let (lets_b, exprs_b) = let_then_derivatives(n, b)?;
    let text =
        |l: &[&Binding]| -> Vec<String> { l.iter().map(|b| binding(b).to_string()).collect() };
    if text(&lets_a) != text(&lets_b) {
        return None;
    }
    let diffs: Vec<_> = exprs_a
        .iter()
        .zip(&exprs_b)
        .map(|(ea, eb)| terms::fold_literals(terms::difference(terms::terms(ea), terms::terms(eb))))
        .collect();
    let lets = lets_b.iter().map(|l| binding(l));
    let fb: Vec<Ident> = (0..n).map(|k| format_ident!("__hybrid_d{}", k)).collect();
    let fb_stmts = exprs_b
        .iter()
        .zip(&fb)
        .map(|(e, d)| quote_spanned! {e.span()=> let #d: f64 = #e; });
    let dv: Vec<Ident> = (0..n).map(|k| format_ident!("__hybrid_e{}", k)).collect();
    let dv_exprs = diffs.iter().map(|d| terms::sum(d));
    let fixed_time = Names::of_surface(names.states, names.params, &along_f, None);
    let h = &def.surfaces[s].expr;
    let normal = terms::unit_normal(h, &fixed_time);
    // How `(fα − fβ)_k fβn / (−dn)` is computed, for the latency of the stage (every stage
    // waits for it): with `1/(−dn) = num/den` ([`terms::negated_quotient`]), one division
    // per component, `(fα − fβ)_k fβn num / den`, when `fβn` holds no division of its own (so
    // the numerator is ready about when `den` is) and few components need it (divisions
    // pipeline poorly); otherwise `q = num/den` once, beside `fβn`, and `(fα − fβ)_k q fβn` in
    // the order that leaves the operand likely to come last for last: `q` is a division by the
    // state unless the difference is constant, `fβn` comes late when it holds a division.
    let constant = diffs
        .iter()
        .flatten()
        .all(|t| matches!(derivative(&t.node, &fixed_time), Some(Deriv::Zero)));
    let nb_divides = match normal {
        Some((k, _)) => exprs_b[k]
            .to_token_stream()
            .into_iter()
            .any(|t| matches!(t, proc_macro2::TokenTree::Punct(p) if p.as_char() == '/')),
        None => true,
    };
    let scaled_components = diffs
        .iter()
        .enumerate()
        .filter(|&(k, d)| !d.is_empty() && normal.is_none_or(|(j, _)| j != k))
        .count();
    let divide = !nb_divides && scaled_components <= MAX_VELOCITY_DIVISIONS;
    let q_last = !constant && !nb_divides;
    // `dn`, and `num`, `den` of `1/(−dn)`: these are computed with the fields (they may need the
    // `let`s), the rates outside their scope (a `let` may shadow a state or parameter).
    let (dn, num, den) = match normal {
        Some((k, positive)) => {
            let (num, den) = terms::negated_quotient(terms::signed(diffs[k].clone(), !positive));
            let dn = if positive {
                quote! { __hybrid_diff[#k] }
            } else {
                quote! { (-__hybrid_diff[#k]) }
            };
            (dn, num, den)
        }
        None => {
            let d = match derivative_of(h, &fixed_time)? {
                Deriv::Zero => quote! { 0.0 },
                Deriv::Expr(d) => d,
            };
            (
                quote! { { let __f: &::__hybrid_root::State<#n> = &__hybrid_diff; #d } },
                None,
                quote! { f64::NAN },
            )
        }
    };
    // Where the denominator is a plain sum and `h` does not move with time, components whose
    // numerator collapses to one product are that product over `−dn` ([`cross_numerator`]).
    let steady = terms::unit_normal(h, names).is_some();
    let cross: Vec<Option<TokenStream>> = (0..n)
        .map(|k| match normal {
            Some((j, positive))
                if j != k
                    && steady
                    && num.is_none()
                    && !diffs[k].is_empty()
                    && scaled_components <= MAX_VELOCITY_DIVISIONS =>
            {
                cross_numerator(&exprs_b, &diffs, k, (j, positive))
            }
            _ => None,
        })
        .collect();
    let cross_names: Vec<Ident> = (0..n)
        .filter(|&k| cross[k].is_some())
        .map(|k| format_ident!("__hybrid_c{}", k))
        .collect();
    let cross_exprs = cross.iter().flatten();
    let unit_numerator = num.is_none();
    let num = num.unwrap_or_else(|| quote! { 1.0 });
    let den_outside = match normal {
        Some(_) => quote! { __hybrid_den },
        None => quote! { (-__hybrid_dn) },
    };
    let scaled = |k: usize| {
        if divide && unit_numerator {
            quote! { __hybrid_diff[#k] * __hybrid_nb / __hybrid_den }
        } else if divide {
            quote! { __hybrid_diff[#k] * __hybrid_nb * __hybrid_num / __hybrid_den }
        } else if q_last {
            quote! { __hybrid_diff[#k] * __hybrid_nb * __hybrid_q }
        } else {
            quote! { __hybrid_diff[#k] * __hybrid_q * __hybrid_nb }
        }
    };
    // `v_k = fβ_k + r (fα − fβ)_k`, without the sum where a part is zero; along a unit normal
    // `±e_k` the motion keeps `h` constant exactly: `v_k = ∓∂h/∂t` (the rate of `h` along a zero
    // field), so the sliding state does not drift off a flat surface by rounding.
    let velocity = diffs.iter().enumerate().map(|(k, d)| match normal {
        Some((j, positive)) if j == k => {
            let dt =
                quote! {{ let __f: &::__hybrid_root::State<#n> = &::__hybrid_root::State::<#n>::zeros(); #rate }};
            if positive {
                quote! { 0.0 - #dt }
            } else {
                quote! { #dt }
            }
        }
        _ if d.is_empty() => quote! { __hybrid_fb[#k] },
        _ if cross[k].is_some() => {
            let c = format_ident!("__hybrid_c{}", k);
            quote! { #c / __hybrid_den }
        }
        _ if terms::is_zero_literal(exprs_b[k]) => scaled(k),
        _ => {
            let scaled = scaled(k);
            quote! { __hybrid_fb[#k] + #scaled }
        }
    });
    let reciprocal =
        (!divide).then(|| quote! { let __hybrid_q: f64 = __hybrid_num / __hybrid_den; });
    let enum_name = mode_enum(def);
    let (an, bn) = (&a.def.name, &b.def.name);
    Some(quote! {
        (#s, #enum_name::#an, #enum_name::#bn) => {
            let (__hybrid_fb, __hybrid_diff, __hybrid_num, __hybrid_den, (#(#cross_names,)*)) = {
                #(#lets)*
                #(#fb_stmts)*
                #(let #dv: f64 = #dv_exprs;)*
                (
                    ::__hybrid_root::State::<#n>::from([#(#fb),*]),
                    ::__hybrid_root::State::<#n>::from([#(#dv),*]),
                    #num,
                    #den,
                    (#(#cross_exprs,)*),
                )
            };
            let __hybrid_nb: f64 = { let __f: &::__hybrid_root::State<#n> = &__hybrid_fb; #rate };
            let __hybrid_dn: f64 = #dn;
            let __hybrid_den: f64 = #den_outside;
            #reciprocal
            ::__hybrid_root::FilippovVelocity {
                velocity: ::__hybrid_root::State::<#n>::from([#(#velocity),*]),
                diff: __hybrid_diff,
                na: __hybrid_nb + __hybrid_dn,
                nb: __hybrid_nb,
            }
        }
    })
}

/// The numerator of component `k` of the sliding velocity along the unit normal `±e_j`
/// (`(j, positive)`) of a surface that does not move with time, when it is one product:
/// `fβ_k (−dn) + (fα − fβ)_k fβn` (Filippov's `v_k` times `−dn`, the determinant
/// `fα_k fβn − fβ_k fαn`) expanded as a polynomial ([`polynomial::cross`]), with `fβn = ±fβ_j` and
/// `−dn = ∓(fα − fβ)_j`. Then `v_k` is one division, as in a hand-reduced field (for constant
/// fields, `2/(2 − x₁)`); `0.0` when the numerator cancels altogether; `None` otherwise.
fn cross_numerator(
    exprs_b: &[&syn::Expr],
    diffs: &[Vec<terms::Term>],
    k: usize,
    (j, positive): (usize, bool),
) -> Option<TokenStream> {
    let fb_k = polynomial::polynomial(&terms::terms(exprs_b[k]))?;
    let minus_dn = polynomial::polynomial(&terms::signed(diffs[j].clone(), positive))?;
    let d_k = polynomial::polynomial(&diffs[k])?;
    let nb = polynomial::polynomial(&terms::signed(terms::terms(exprs_b[j]), !positive))?;
    match polynomial::cross(&fb_k, &minus_dn, &d_k, &nb).as_slice() {
        [] => Some(quote! { 0.0 }),
        [m] => polynomial::monomial_tokens(m),
        _ => None,
    }
}

/// The most pairs of neighbouring modes times states whose fused Filippov functions are
/// forced inline into the stepper's stages; beyond, they are kept out of line.
const INLINE_BUDGET: usize = 1024;

/// `Model::filippov_point`: one arm per surface and ordered pair of neighbouring region modes,
/// with both fields and both rates in straight-line code so that what the fields share is
/// computed once; other arguments take the generic path. `None` without region surfaces.
pub(super) fn filippov_fn(
    checked: &Checked,
    n: usize,
    rates: &[Option<TokenStream>],
    names: &Names,
) -> Option<TokenStream> {
    let def = checked.def;
    let enum_name = mode_enum(def);
    let s_count = def.surfaces.len();
    let mut arms = Vec::new();
    let mut velocity_arms = Vec::new();
    for (s, rate) in rates.iter().enumerate() {
        let rate_of = |f: &Ident| match rate {
            Some(d) => quote! { { let __f: &::__hybrid_root::State<#n> = &#f; #d } },
            None => quote! {
                <Self as ::__hybrid_root::Model<#n, #s_count>>::surface_rate(self, #s, t, __x, &#f)
            },
        };
        for a in &checked.modes {
            for b in &checked.modes {
                if !neighbours(a, b, s) {
                    continue;
                }
                let (an, bn) = (&a.def.name, &b.def.name);
                let (fa, fb) = (format_ident!("__hybrid_fa"), format_ident!("__hybrid_fb"));
                let (body_a, body_b) = (field_body(n, def, a), field_body(n, def, b));
                let (na, nb) = (rate_of(&fa), rate_of(&fb));
                if let Some(rate) = rate {
                    velocity_arms.extend(velocity_arm(def, n, s, (a, b), rate, names));
                }
                arms.push(quote! {
                    (#s, #enum_name::#an, #enum_name::#bn) => {
                        let #fa: ::__hybrid_root::State<#n> = { #body_a };
                        let #fb: ::__hybrid_root::State<#n> = { #body_b };
                        ::__hybrid_root::FilippovPoint { na: #na, nb: #nb, fa: #fa, fb: #fb }
                    }
                });
            }
        }
    }
    if arms.is_empty() {
        return None;
    }
    let bind = bindings(def);
    // Forced inlining puts every pair's fields into each stage of the stepper: for a small
    // model that is the speed of a hand-written one; for a large one (many pairs of many
    // states) it multiplies the code LLVM optimises, and one call per stage costs nothing
    // beside the fields (BENCHMARKS.md, compile time).
    let inline = if arms.len() * n <= INLINE_BUDGET {
        quote! { #[inline(always)] }
    } else {
        quote! { #[inline(never)] }
    };
    let velocity = (!velocity_arms.is_empty()).then(|| {
        quote! {
            /// Filippov's sliding velocity from the symbolic difference of the fields, per pair
            /// of neighbouring modes whose fields the macro can subtract.
            #inline
            #[allow(unused_variables, unused_parens, clippy::all)]
            fn filippov_velocity(
                &self,
                __surface: usize,
                __alpha: #enum_name,
                __beta: #enum_name,
                t: f64,
                __x: &::__hybrid_root::State<#n>,
            ) -> ::__hybrid_root::FilippovVelocity<#n> {
                #bind
                match (__surface, __alpha, __beta) {
                    #(#velocity_arms)*
                    _ => <Self as ::__hybrid_root::Model<#n, #s_count>>::filippov_point(
                        self, __surface, __alpha, __beta, t, __x,
                    )
                    .into(),
                }
            }
        }
    });
    Some(quote! {
        #velocity
        /// Both fields and rates of Filippov sliding, fused per pair of neighbouring modes.
        #inline
        #[allow(unused_variables, unused_parens, clippy::all)]
        fn filippov_point(
            &self,
            __surface: usize,
            __alpha: #enum_name,
            __beta: #enum_name,
            t: f64,
            __x: &::__hybrid_root::State<#n>,
        ) -> ::__hybrid_root::FilippovPoint<#n> {
            #bind
            match (__surface, __alpha, __beta) {
                #(#arms)*
                _ => {
                    let fa = <Self as ::__hybrid_root::Model<#n, #s_count>>::field(self, __alpha, t, __x);
                    let fb = <Self as ::__hybrid_root::Model<#n, #s_count>>::field(self, __beta, t, __x);
                    ::__hybrid_root::FilippovPoint {
                        na: <Self as ::__hybrid_root::Model<#n, #s_count>>::surface_rate(
                            self, __surface, t, __x, &fa,
                        ),
                        nb: <Self as ::__hybrid_root::Model<#n, #s_count>>::surface_rate(
                            self, __surface, t, __x, &fb,
                        ),
                        fa,
                        fb,
                    }
                }
            }
        }
    })
}
