//! The derivative of a guard's rate in a direction of time and state,
//!
//! ```text
//! D r = ∂r/∂t · dt + ∇r · w,   r(t, x) = dh/dt|f(t, x) = ∂h/∂t + ∇h · f(t, x),
//! ```
//!
//! the rate along a mode's own field (`hybrid::Model::rate_derivative`; along the flow it is
//! `d²h/dt²`). It is forward-mode symbolic differentiation of a straight-line program: the
//! mode's body (each `let` and each field component followed by its derivative, [`crate::symbolic::rate`])
//! and then the surface's rate, whose field components are locals with known derivatives.
//!
//! The mode's body runs in a block of its own, so that its `let`s cannot shadow the states
//! and parameters the surface's rate names; each derivative is bound before the value it
//! differentiates, whose right-hand side may name what the binding shadows. A `let` whose pattern is not a plain name gives up
//! the whole mode (its names would be untracked); a `let` or field component the
//! differentiator cannot form only makes the guards that need it fall back to the engine's
//! difference.

use super::binding;
use crate::ast::{Binding, BodyItem, ModelDef};
use crate::check::{Checked, CheckedMode};
use crate::symbolic::rate::{derivative_of, Deriv, Names};
use proc_macro2::TokenStream;
use quote::{format_ident, quote, quote_spanned};
use syn::spanned::Spanned;
use syn::{Expr, Ident, Pat, Type};

/// What a `let` says of its value's type.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Typed {
    /// `: f64`.
    Real,
    /// No type: real or not (`Vector2::new(1.0, 2.0) * x` is not); its derivative is bound
    /// without a type, so that it takes the type its expression has.
    Untyped,
    /// Another type: only a constant has a derivative (zero).
    Other,
}

/// The name a plain `let` pattern binds (`name`, `name: T`; not `mut name`), and what it says
/// of its value's type.
fn bound_name(pat: &Pat) -> Option<(&Ident, Typed)> {
    match pat {
        // Not `mut`: a later assignment would change what the derivatives read.
        Pat::Ident(p) if p.by_ref.is_none() && p.subpat.is_none() && p.mutability.is_none() => {
            Some((&p.ident, Typed::Untyped))
        }
        Pat::Type(p) => {
            let real =
                matches!(&*p.ty, Type::Path(t) if t.qself.is_none() && t.path.is_ident("f64"));
            let typed = if real { Typed::Real } else { Typed::Other };
            bound_name(&p.pat).map(|(name, _)| (name, typed))
        }
        _ => None,
    }
}

/// The names a `let` binds with the expression each is bound to: a plain pattern
/// ([`bound_name`]) with its whole value, or a tuple of them with a tuple of as many values
/// (`let (a, b) = (x, y);`), each with what it says of its type. `None` for other patterns.
fn bound_names<'b>(pat: &'b Pat, expr: &'b Expr) -> Option<Vec<(&'b Ident, Typed, &'b Expr)>> {
    if let (Pat::Tuple(p), Expr::Tuple(e)) = (pat, expr) {
        if p.elems.len() != e.elems.len() {
            return None;
        }
        return p
            .elems
            .iter()
            .zip(&e.elems)
            .map(|(p, e)| bound_name(p).map(|(name, typed)| (name, typed, e)))
            .collect();
    }
    bound_name(pat).map(|(name, typed)| vec![(name, typed, expr)])
}

/// The binding `let name: f64 = d;` of a derivative (`let name = d;` where the value it
/// differentiates has no declared type), and the derivative as that name.
fn bind_derivative(
    name: Ident,
    d: Option<Deriv>,
    typed: Typed,
    stmts: &mut Vec<TokenStream>,
) -> Option<Deriv> {
    match d? {
        Deriv::Zero => Some(Deriv::Zero),
        Deriv::Expr(e) if typed == Typed::Untyped => {
            stmts.push(quote! { let #name = #e; });
            Some(Deriv::Expr(quote! { #name }))
        }
        Deriv::Expr(e) => {
            stmts.push(quote! { let #name: f64 = #e; });
            Some(Deriv::Expr(quote! { #name }))
        }
    }
}

/// The derivatives of the names the `let` `b` binds ([`bound_names`]), each bound as
/// `{prefix}{k}_{j}` in `stmts` ahead of the binding itself, which follows them (their tokens
/// name what its right-hand side names, before it shadows them). `None` for a pattern beyond
/// [`bound_names`] or where `refuse` rejects a derivative formed.
pub(super) fn let_derivatives(
    b: &Binding,
    (prefix, k): (&str, usize),
    names: &Names,
    stmts: &mut Vec<TokenStream>,
    refuse: impl Fn(&Deriv) -> bool,
) -> Option<Vec<(Ident, Option<Deriv>)>> {
    let mut bound = Vec::new();
    for (j, (name, typed, expr)) in bound_names(&b.pat, &b.expr)?.into_iter().enumerate() {
        let d = derivative_of(expr, names)
            .filter(|d| typed != Typed::Other || matches!(d, Deriv::Zero));
        if d.as_ref().is_some_and(&refuse) {
            return None;
        }
        let d = bind_derivative(format_ident!("{}{}_{}", prefix, k, j), d, typed, stmts);
        bound.push((name.clone(), d));
    }
    stmts.push(binding(b));
    Some(bound)
}

/// The `match __mode` arm of `rate_derivative` for `mode`, over the guards of its jumps the
/// macro can differentiate (`None` when there is none).
fn mode_arm(enum_name: &Ident, def: &ModelDef, mode: &CheckedMode) -> Option<TokenStream> {
    let n = def.states.len();
    let states: Vec<&Ident> = def.states.iter().map(|s| &s.name).collect();
    let params: Vec<&Ident> = def.params.iter().map(|p| &p.name).collect();
    let along_w = |i: usize| quote! { __w[#i] };
    let time = Some(quote! { __dt });
    let mut locals: Vec<(Ident, Option<Deriv>)> = Vec::new();
    let mut stmts = Vec::new();
    let mut field_derivs: Vec<Option<Deriv>> = vec![None; n];
    let mut components = mode.derivatives.iter();
    for (k, item) in mode.def.body.iter().enumerate() {
        let names = Names {
            states: &states,
            params: &params,
            along: Some(&along_w),
            time: time.clone(),
            signs: None,
            locals: &locals,
        };
        match item {
            BodyItem::Let(b) => {
                // The derivative first: its tokens name what the right-hand side names, before
                // the binding shadows it (`let v = v * v;`).
                let bound = let_derivatives(b, ("__hybrid_dl", k), &names, &mut stmts, |_| false)?;
                locals.extend(bound);
            }
            BodyItem::Derivative { expr, .. } => {
                let i = *components.next()?;
                let f = format_ident!("__hybrid_f{}", i);
                stmts.push(quote_spanned! {expr.span()=> let #f: f64 = #expr; });
                let d = derivative_of(expr, &names);
                field_derivs[i] = bind_derivative(
                    format_ident!("__hybrid_df{}", i),
                    d,
                    Typed::Real,
                    &mut stmts,
                );
            }
            BodyItem::Jump(_) | BodyItem::Zeno(_) => {}
        }
    }
    // The surface's rate with the field components as locals of known derivative.
    let along_f = |j: usize| {
        let f = format_ident!("__hybrid_f{}", j);
        quote! { #f }
    };
    let field_locals: Vec<(Ident, Option<Deriv>)> = field_derivs
        .iter()
        .enumerate()
        .map(|(j, d)| (format_ident!("__hybrid_f{}", j), d.clone()))
        .collect();
    let mut guards: Vec<usize> = mode.jumps.iter().map(|j| j.surface).collect();
    guards.sort_unstable();
    guards.dedup();
    let arms: Vec<TokenStream> = guards
        .into_iter()
        .filter_map(|s| {
            let rate_names = Names::of_surface(&states, &params, &along_f, Some(quote! { 1.0 }));
            let rate = match derivative_of(&def.surfaces[s].expr, &rate_names)? {
                Deriv::Zero => return Some(quote! { #s => ::core::option::Option::Some(0.0), }),
                Deriv::Expr(r) => syn::parse2::<Expr>(r).ok()?,
            };
            let names = Names {
                states: &states,
                params: &params,
                along: Some(&along_w),
                time: time.clone(),
                signs: None,
                locals: &field_locals,
            };
            let d = match derivative_of(&rate, &names)? {
                Deriv::Zero => quote! { 0.0 },
                Deriv::Expr(d) => d,
            };
            Some(quote! { #s => ::core::option::Option::Some(#d), })
        })
        .collect();
    if arms.is_empty() {
        return None;
    }
    let f: Vec<Ident> = (0..n).map(|j| format_ident!("__hybrid_f{}", j)).collect();
    let df: Vec<TokenStream> = field_derivs
        .iter()
        .map(|d| match d {
            Some(Deriv::Expr(e)) => e.clone(),
            _ => quote! { 0.0 },
        })
        .collect();
    let df_names: Vec<Ident> = (0..n).map(|j| format_ident!("__hybrid_df{}", j)).collect();
    let name = &mode.def.name;
    Some(quote! {
        #enum_name::#name => {
            let (__hybrid_fs, __hybrid_dfs): ([f64; #n], [f64; #n]) = {
                #(#stmts)*
                ([#(#f),*], [#(#df),*])
            };
            let [#(#f),*] = __hybrid_fs;
            let [#(#df_names),*] = __hybrid_dfs;
            match __surface {
                #(#arms)*
                _ => ::core::option::Option::None,
            }
        }
    })
}

/// The `rate_derivative` method of the contract, or nothing when no guard of a jump can be
/// differentiated (the engine's difference is then the default).
pub fn rate_derivative_fn(checked: &Checked, enum_name: &Ident, bind: &TokenStream) -> TokenStream {
    let def = checked.def;
    let n = def.states.len();
    let arms: Vec<TokenStream> = checked
        .modes
        .iter()
        .filter_map(|m| mode_arm(enum_name, def, m))
        .collect();
    if arms.is_empty() {
        return quote! {};
    }
    let (mode_ty, prelude) = (super::mode_type(def), super::switch_prelude(def));
    quote! {
        /// `D r = ∂r/∂t dt + ∇r · w` of the rate `r = dh/dt|f_mode` on the guards of jumps,
        /// differentiated by the macro; `None` (the engine's difference) elsewhere.
        #[allow(unused_variables, unused_parens, unreachable_patterns, clippy::all)]
        fn rate_derivative(
            &self,
            __mode: #mode_ty,
            __surface: usize,
            t: f64,
            __x: &::__hybrid_root::State<#n>,
            __dt: f64,
            __w: &::__hybrid_root::State<#n>,
        ) -> ::core::option::Option<f64> {
            #bind
            #prelude
            match __mode {
                #(#arms)*
                _ => ::core::option::Option::None,
            }
        }
    }
}
