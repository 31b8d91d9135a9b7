//! `Model::field_sign_derivative`: the derivative of a mode's field in the signs of its
//! switches, in a direction `dσ`,
//!
//! ```text
//! D f = Σᵢ dσᵢ ∂f/∂σᵢ (t, x, σ),   on a field affine in the signs:  Σᵢ dσᵢ gᵢ,
//! ```
//!
//! `gᵢ` the coefficient of `sign(hᵢ)`. It is forward-mode symbolic differentiation of the
//! mode's body, as [`super::rate_derivative`], with the states and the time held and each
//! `sign(s)` moving at `__dsigns[i]`: a component no sign enters is `0.0`, and the others
//! keep only the terms a sign enters (a friction force's `−fs · dσ / m`), so the engine's
//! correction of the velocity for a new equivalent control costs far less than a field.
//!
//! The engine corrects the velocity by the derivative without evaluating the field at the new
//! signs, which is exact only where the field is affine in them; so a mode gets the
//! derivative only where the macro sees that it is: where no derivative it forms names a sign
//! or a `let` whose value changes with the signs (the coefficients `gᵢ` do not depend on the
//! signs). A mode with a product of signs, or one whose body the differentiator cannot follow
//! (a `let` pattern other than a name or a tuple of names; a term it cannot differentiate that
//! names a sign, a name it does not know, a closure or a macro), gives `None`: the engine
//! evaluates the field again there, and its tangency check sees a field that is not affine.

use super::rate_derivative::let_derivatives;
use crate::ast::{BodyItem, ModelDef};
use crate::check::{Checked, CheckedMode};
use crate::symbolic::rate::{derivative_of, Deriv, Names};
use proc_macro2::{TokenStream, TokenTree};
use quote::{format_ident, quote};
use syn::Ident;

/// The name bound to `dσ` of the switch whose sign `sign` stands for
/// ([`crate::switches::sign_ident`]), with its span.
fn dsign_of(sign: &Ident) -> Ident {
    let surface = sign.to_string();
    let surface = surface.trim_start_matches("__hybrid_sign_");
    Ident::new(&format!("__hybrid_dsign_{surface}"), sign.span())
}

/// Whether `tokens` name one of `names` (through groups).
fn names_any(tokens: &TokenStream, names: &[Ident]) -> bool {
    tokens.clone().into_iter().any(|t| match t {
        TokenTree::Ident(i) => names.contains(&i),
        TokenTree::Group(g) => names_any(&g.stream(), names),
        _ => false,
    })
}

/// The `match __mode` arm of `field_sign_derivative` for `mode`, or `None` where a `let`
/// pattern or a component is beyond the differentiator or the field is not affine in the
/// signs as far as it can tell (module docs).
fn mode_arm(enum_name: &Ident, def: &ModelDef, mode: &CheckedMode) -> Option<TokenStream> {
    let n = def.states.len();
    let states: Vec<&Ident> = def.states.iter().map(|s| &s.name).collect();
    let params: Vec<&Ident> = def.params.iter().map(|p| &p.name).collect();
    let dsign = |sign: &Ident| {
        let d = dsign_of(sign);
        quote! { #d }
    };
    let mut locals: Vec<(Ident, Option<Deriv>)> = Vec::new();
    // What changes with the signs: every switch's sign, and the `let`s that hold one.
    let mut moving: Vec<Ident> = def
        .switches
        .iter()
        .map(|&i| crate::switches::sign_ident(&def.surfaces[i].name))
        .collect();
    let mut stmts = Vec::new();
    let mut components: Vec<TokenStream> = vec![quote! { 0.0 }; n];
    let mut derivatives = mode.derivatives.iter();
    for (k, item) in mode.def.body.iter().enumerate() {
        let names = Names {
            states: &states,
            params: &params,
            along: None,
            time: None,
            signs: Some(&dsign),
            locals: &locals,
        };
        match item {
            BodyItem::Let(b) => {
                // The derivatives first: their tokens name what the right-hand side names,
                // before the binding shadows it.
                // (A `let` the differentiator cannot follow, `None`, fails every derivative
                // that names it.)
                let moves = |d: &Deriv| matches!(d, Deriv::Expr(e) if names_any(e, &moving));
                let bound = let_derivatives(b, ("__hybrid_gl", k), &names, &mut stmts, moves)?;
                for (name, d) in &bound {
                    // A shadowing `let` ends the old name's motion.
                    moving.retain(|m| m != name);
                    if matches!(d, Some(Deriv::Expr(_))) {
                        moving.push(name.clone());
                    }
                }
                locals.extend(bound);
            }
            BodyItem::Derivative { expr, .. } => {
                let i = *derivatives.next()?;
                if let Deriv::Expr(d) = derivative_of(expr, &names)? {
                    if names_any(&d, &moving) {
                        return None;
                    }
                    let g = format_ident!("__hybrid_g{}", i);
                    stmts.push(quote! { let #g: f64 = #d; });
                    components[i] = quote! { #g };
                }
            }
            BodyItem::Jump(_) | BodyItem::Zeno(_) => {}
        }
    }
    let name = &mode.def.name;
    Some(quote! {
        #enum_name::#name => {
            #(#stmts)*
            ::core::option::Option::Some(::__hybrid_root::State::<#n>::from([#(#components),*]))
        }
    })
}

/// The `field_sign_derivative` method of a model with switches (nothing without: the engine's
/// default serves).
pub fn sign_derivative_fn(checked: &Checked, enum_name: &Ident, bind: &TokenStream) -> TokenStream {
    let def = checked.def;
    if def.switches.is_empty() {
        return quote! {};
    }
    let (n, s_count) = (def.states.len(), def.surfaces.len());
    let arms: Vec<TokenStream> = checked
        .modes
        .iter()
        .filter_map(|m| mode_arm(enum_name, def, m))
        .collect();
    let mode_ty = super::mode_type(def);
    let signs = super::signs_prelude(def, |i| quote! { __signs[#i] });
    let dsigns = def.switches.iter().map(|&i| {
        let d = dsign_of(&crate::switches::sign_ident(&def.surfaces[i].name));
        quote! { let #d: f64 = __dsigns[#i]; }
    });
    quote! {
        /// `Σᵢ dσᵢ ∂f/∂σᵢ`, the field's derivative in the signs of the switches,
        /// differentiated by the macro (`None`, the field again, for modes beyond it).
        #[allow(unused_variables, unused_parens, unreachable_patterns, clippy::all)]
        fn field_sign_derivative(
            &self,
            __mode: #mode_ty,
            t: f64,
            __x: &::__hybrid_root::State<#n>,
            __signs: &[f64; #s_count],
            __dsigns: &[f64; #s_count],
        ) -> ::core::option::Option<::__hybrid_root::State<#n>> {
            #bind
            #signs
            #(#dsigns)*
            match __mode {
                #(#arms)*
                _ => ::core::option::Option::None,
            }
        }
    }
}
