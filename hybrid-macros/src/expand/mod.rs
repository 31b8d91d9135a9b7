//! Code generation: a checked model → the parameter struct, the mode enum, named indices, and
//! the `hybrid::Model` implementation as straight-line code with `match` on the mode.
//!
//! Every path is absolute through the facade, `::hybrid::…` (written `::__hybrid_root::…` here
//! and rebased by [`crate::paths`], which a `crate = path;` item redirects), so the generated
//! code compiles for a user who depends only on `hybrid`. User expressions are spliced with their own spans,
//! so a type error points at the user's expression.

mod contract;
mod declarations;
mod filippov;
mod rate_derivative;
mod regions;
mod sign_derivative;
mod switched;

use self::contract::{field_arm, impact_arm, transition_arm, watch_arm, zeno_arm};
pub(crate) use self::declarations::declarations;
use self::filippov::filippov_fn;
use self::rate_derivative::rate_derivative_fn;
use self::regions::region_fns;
use self::sign_derivative::sign_derivative_fn;
use crate::ast::*;
use crate::check::Checked;
use crate::symbolic::rate::{along_f, derivative_of, Deriv, Names};
use proc_macro2::TokenStream;
use quote::{format_ident, quote, quote_spanned};
use syn::spanned::Spanned;
use syn::{Ident, Type};

fn upper(name: &Ident) -> Ident {
    Ident::new(&name.to_string().to_uppercase(), name.span())
}

pub(crate) fn mode_enum(def: &ModelDef) -> Ident {
    format_ident!("{}Mode", def.name)
}

/// The model's `Model::Mode`: the mode enum, or, in a model with switches
/// ([`crate::switches`]), `NameSwitched`, a mode with the sides of the switches.
pub(crate) fn mode_type(def: &ModelDef) -> Ident {
    if def.switches.is_empty() {
        mode_enum(def)
    } else {
        format_ident!("{}Switched", def.name)
    }
}

/// The statements that open a generated function over `__mode` (a `Model::Mode`) at time `t`:
/// in a model with switches, `__mode` becomes the declared mode, `__hybrid_switched` keeps the
/// sides, `__hybrid_t` the time (which a reset's `let t = …;` cannot shadow) and every
/// switch's `sign(s)` is bound to `±1.0`.
pub(crate) fn switch_prelude(def: &ModelDef) -> TokenStream {
    signs_prelude(def, |i| quote! { __hybrid_switched.__hybrid_sign(#i) })
}

/// [`switch_prelude`] with switch `i`'s `sign(s)` bound to `sign(i)` instead of its side.
fn signs_prelude(def: &ModelDef, sign: impl Fn(usize) -> TokenStream) -> TokenStream {
    if def.switches.is_empty() {
        return quote! {};
    }
    let (ty, enum_name) = (mode_type(def), mode_enum(def));
    let signs = def.switches.iter().map(|&i| {
        let name = crate::switches::sign_ident(&def.surfaces[i].name);
        let value = sign(i);
        quote! { let #name: f64 = #value; }
    });
    quote! {
        let __hybrid_switched: #ty = __mode;
        let __mode: #enum_name = __hybrid_switched.mode;
        let __hybrid_t: f64 = t;
        #(#signs)*
    }
}

/// The `Model::Mode` of declared mode `kind` entered with the state continuous (a region
/// switch): with switches, the sides of the mode before (`__hybrid_switched`).
fn continued(def: &ModelDef, kind: TokenStream) -> TokenStream {
    if def.switches.is_empty() {
        return kind;
    }
    let ty = mode_type(def);
    quote! { #ty { mode: #kind, ..__hybrid_switched } }
}

/// The `Model::Mode` of declared mode `kind` entered by a jump to the state `state`: with
/// switches, their sides at the new state.
fn after_jump(def: &ModelDef, kind: TokenStream, state: TokenStream) -> TokenStream {
    if def.switches.is_empty() {
        return kind;
    }
    quote! { self.__hybrid_after_jump(#kind, __hybrid_switched, __hybrid_t, &#state) }
}

fn is_f64(ty: &Type) -> bool {
    matches!(ty, Type::Path(p) if p.qself.is_none() && p.path.is_ident("f64"))
}

/// `let name: Ty = self.name;` for every parameter and `let state: f64 = x[i];` for every
/// state, shared by every generated function that evaluates user expressions.
fn bindings(def: &ModelDef) -> TokenStream {
    let params = def.params.iter().map(|p| {
        let (name, ty) = (&p.name, &p.ty);
        quote_spanned! {name.span()=> let #name: #ty = self.#name; }
    });
    let states = def.states.iter().enumerate().map(|(i, s)| {
        let name = &s.name;
        quote! { let #name: f64 = __x[#i]; }
    });
    quote! { #(#params)* #(#states)* }
}

pub(crate) fn binding(b: &Binding) -> TokenStream {
    let (pat, expr) = (&b.pat, &b.expr);
    quote_spanned! {expr.span()=> let #pat = #expr; }
}

/// The parameter struct, the mode enum and their inherent items; shared by the full expansion
/// and the fallback emitted beside errors.
/// Keeps the first of the items with the same name (a model with duplicate names only reaches
/// this in the fallback, next to the error that reports the duplicate).
fn first_of<T>(items: &[T], name: impl Fn(&T) -> String) -> Vec<&T> {
    let mut seen = std::collections::HashSet::new();
    items.iter().filter(|i| seen.insert(name(i))).collect()
}

/// The full expansion of a checked model.
pub fn expand(checked: &Checked) -> TokenStream {
    let def = checked.def;
    let name = &def.name;
    let enum_name = mode_enum(def);
    let mode_ty = mode_type(def);
    let n = def.states.len();
    let s_count = def.surfaces.len();
    let bind = bindings(def);
    let prelude = switch_prelude(def);
    let field_arms: Vec<TokenStream> = checked
        .modes
        .iter()
        .map(|m| field_arm(&enum_name, n, def, m))
        .collect();
    let switch_fns = if def.switches.is_empty() {
        quote! {}
    } else {
        let signs = signs_prelude(def, |i| quote! { __signs[#i] });
        quote! {
            #[inline]
            fn switch_side(
                &self,
                __mode: #mode_ty,
                __surface: usize,
            ) -> ::core::option::Option<::__hybrid_root::Side> {
                __mode.side(__surface)
            }

            #[inline]
            #[allow(unused_variables, clippy::let_and_return)]
            fn field_with_signs(
                &self,
                __mode: #mode_ty,
                t: f64,
                __x: &::__hybrid_root::State<#n>,
                __signs: &[f64; #s_count],
            ) -> ::core::option::Option<::__hybrid_root::State<#n>> {
                #bind
                #signs
                ::core::option::Option::Some(match __mode {
                    #(#field_arms)*
                })
            }
        }
    };
    let surface_arms = def.surfaces.iter().enumerate().map(|(i, s)| {
        let expr = &s.expr;
        quote_spanned! {expr.span()=> #i => { let __hybrid_h: f64 = #expr; __hybrid_h } }
    });
    let states: Vec<&Ident> = def.states.iter().map(|s| &s.name).collect();
    let params: Vec<&Ident> = def.params.iter().map(|p| &p.name).collect();
    let names = Names::of_surface(&states, &params, &along_f, Some(quote! { 1.0 }));
    let rates: Vec<Option<TokenStream>> = def
        .surfaces
        .iter()
        .map(|s| {
            derivative_of(&s.expr, &names).map(|d| match d {
                Deriv::Zero => quote! { 0.0 },
                Deriv::Expr(d) => d,
            })
        })
        .collect();
    let rate_arms: Vec<TokenStream> = rates
        .iter()
        .enumerate()
        .filter_map(|(i, d)| d.as_ref().map(|d| quote! { #i => #d, }))
        .collect();
    // The fused sliding velocities pair declared modes; with switches the engine's default
    // (both fields) serves.
    let filippov = if def.switches.is_empty() {
        filippov_fn(checked, n, &rates, &names)
    } else {
        None
    };
    // Surfaces the macro cannot differentiate use the central difference; when it can
    // differentiate them all, the engine asks for nothing else (`surface < S`).
    let fallback = if rate_arms.len() == def.surfaces.len() {
        quote! { _ => f64::NAN, }
    } else {
        quote! {
            _ => ::__hybrid_root::rate_by_difference::<Self, #n, #s_count>(self, __surface, t, __x, __f),
        }
    };
    let surface_rate = if rate_arms.is_empty() {
        quote! {}
    } else {
        quote! {
            /// Exact rates `dh/dt = ∂h/∂t + ∇h·f`, differentiated by the macro; the central
            /// difference for surfaces it cannot differentiate.
            #[inline]
            #[allow(unused_variables, unused_parens, clippy::all)]
            fn surface_rate(
                &self,
                __surface: usize,
                t: f64,
                __x: &::__hybrid_root::State<#n>,
                __f: &::__hybrid_root::State<#n>,
            ) -> f64 {
                #bind
                match __surface {
                    #(#rate_arms)*
                    #fallback
                }
            }
        }
    };
    let rate_derivative = rate_derivative_fn(checked, &enum_name, &bind);
    let sign_derivative = sign_derivative_fn(checked, &enum_name, &bind);
    let switch_watch = def.switches.iter().map(|s| quote! { #s });
    let switch_watch = quote! {
        match __surface {
            #(#switch_watch)|* => return ::__hybrid_root::Watch::Either,
            _ => {}
        }
    };
    // A crossing moves the switch to the side it crosses to; towards the side it is on
    // already it is no switch (`None`, as across a region surface towards the own region).
    let switch_flip = def.switches.iter().map(|s| {
        quote! {
            #s => {
                let __hybrid_next = __hybrid_switched
                    .with_side(#s, ::__hybrid_root::Side::after(__direction));
                return if __hybrid_next != __hybrid_switched {
                    ::__hybrid_root::Transition::Switch(__hybrid_next)
                } else {
                    ::__hybrid_root::Transition::None
                };
            }
        }
    });
    let switch_flip = quote! {
        match __surface {
            #(#switch_flip)*
            _ => {}
        }
    };
    let (switch_watch, switch_flip) = if def.switches.is_empty() {
        (quote! {}, quote! {})
    } else {
        (
            quote! { #switch_watch let __mode: #enum_name = __mode.mode; },
            switch_flip,
        )
    };
    let watch_arms = checked
        .modes
        .iter()
        .map(|m| watch_arm(&enum_name, checked, m));
    let transition_arms = checked
        .modes
        .iter()
        .map(|m| transition_arm(&enum_name, n, checked, m));
    let zeno_arms: Vec<_> = checked
        .modes
        .iter()
        .filter_map(|m| zeno_arm(&enum_name, n, checked, m))
        .collect();
    let at_zeno = if zeno_arms.is_empty() {
        quote! {}
    } else {
        quote! {
            #[allow(unused_variables, unreachable_patterns)]
            fn at_zeno(
                &self,
                __mode: #mode_ty,
                __surface: usize,
                t: f64,
                __x: &::__hybrid_root::State<#n>,
            ) -> ::core::option::Option<(#mode_ty, ::__hybrid_root::State<#n>)> {
                #bind
                #prelude
                match __mode {
                    #(#zeno_arms)*
                    _ => ::core::option::Option::None,
                }
            }
        }
    };
    let impact_arms: Vec<_> = checked
        .modes
        .iter()
        .filter_map(|m| impact_arm(&enum_name, n, checked, m))
        .collect();
    let impact_direction = if impact_arms.is_empty() {
        quote! {}
    } else {
        quote! {
            #[allow(unused_variables, unused_mut, unreachable_code, unreachable_patterns)]
            fn impact_direction(
                &self,
                __mode: #mode_ty,
                __surface: usize,
                __direction: ::__hybrid_root::Direction,
                t: f64,
                __x: &::__hybrid_root::State<#n>,
            ) -> ::core::option::Option<::__hybrid_root::State<#n>> {
                #bind
                #prelude
                match __mode {
                    #(#impact_arms)*
                    _ => ::core::option::Option::None,
                }
            }
        }
    };
    let visits = def.params.iter().filter(|p| is_f64(&p.ty)).map(|p| {
        let pname = &p.name;
        let text = pname.to_string();
        quote! { visit(#text, self.#pname); }
    });
    let has_regions = checked.modes.iter().any(|m| !m.region.is_empty());
    let regions = if has_regions {
        let fns = region_fns(checked, n);
        quote! { impl #name { #fns } }
    } else {
        quote! {}
    };
    let decls = declarations(def);
    quote! {
        #decls
        #regions

        #[automatically_derived]
        impl ::__hybrid_root::Model<#n, #s_count> for #name {
            type Mode = #mode_ty;

            #[inline]
            #[allow(unused_variables, clippy::let_and_return)]
            fn field(&self, __mode: #mode_ty, t: f64, __x: &::__hybrid_root::State<#n>) -> ::__hybrid_root::State<#n> {
                #bind
                #prelude
                match __mode {
                    #(#field_arms)*
                }
            }

            #[inline]
            #[allow(unused_variables, clippy::let_and_return)]
            fn surface(&self, __surface: usize, t: f64, __x: &::__hybrid_root::State<#n>) -> f64 {
                #bind
                match __surface {
                    #(#surface_arms)*
                    // The engine asks only for `surface < S`.
                    _ => f64::NAN,
                }
            }

            #switch_fns

            #surface_rate

            #rate_derivative

            #sign_derivative

            #filippov

            #[inline]
            fn watch(&self, __mode: #mode_ty, __surface: usize) -> ::__hybrid_root::Watch {
                #switch_watch
                match __mode {
                    #(#watch_arms)*
                }
            }

            #[allow(unused_variables, unused_mut, unreachable_code)]
            fn transition(
                &self,
                __mode: #mode_ty,
                __surface: usize,
                __direction: ::__hybrid_root::Direction,
                t: f64,
                __x: &::__hybrid_root::State<#n>,
            ) -> ::__hybrid_root::Transition<#mode_ty, #n> {
                #bind
                #prelude
                #switch_flip
                match __mode {
                    #(#transition_arms)*
                }
            }

            #impact_direction

            #at_zeno

            fn visit_parameters(&self, visit: &mut dyn FnMut(&'static str, f64)) {
                #(#visits)*
                let _ = visit;
            }

            fn surface_name(&self, i: usize) -> ::core::option::Option<&'static str> {
                Self::SURFACE_NAMES.get(i).copied()
            }
        }
    }
}
