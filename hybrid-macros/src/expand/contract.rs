//! The arms of the model contract, one per mode (and surface): the field, the transitions with
//! their guards and resets, the impact directions, the watch filters and the Zeno continuation.

use super::{after_jump, binding, continued};
use crate::ast::*;
use crate::check::{Checked, CheckedJump, CheckedMode, Dir};
use proc_macro2::TokenStream;
use quote::{format_ident, quote, quote_spanned};
use syn::spanned::Spanned;
use syn::Ident;

/// The statements of a reset block, ending with `__hybrid_next`, the state after the reset.
/// All right-hand sides see the values before the reset (assignments are simultaneous).
fn reset_block(n: usize, items: &[ResetItem], targets: &[Option<usize>]) -> TokenStream {
    assignments(n, items, targets, quote! { *__x })
}

/// The statements of a block of simultaneous assignments to the components of `start`,
/// ending with `__hybrid_next`, the vector after them.
fn assignments(
    n: usize,
    items: &[ResetItem],
    targets: &[Option<usize>],
    start: TokenStream,
) -> TokenStream {
    let mut stmts = Vec::new();
    let mut writes = Vec::new();
    for (k, (item, target)) in items.iter().zip(targets).enumerate() {
        match (item, target) {
            (ResetItem::Let(b), _) => stmts.push(binding(b)),
            (ResetItem::Assign { expr, .. }, Some(i)) => {
                let tmp = format_ident!("__hybrid_reset_{}", k);
                stmts.push(quote_spanned! {expr.span()=> let #tmp: f64 = #expr; });
                writes.push(quote! { __hybrid_next[#i] = #tmp; });
            }
            (ResetItem::Assign { .. }, None) => {}
        }
    }
    quote! {
        #(#stmts)*
        let mut __hybrid_next: ::__hybrid_root::State<#n> = #start;
        #(#writes)*
    }
}

/// The statements of a mode's body ending in the field value, `State::from([d0, d1, …])`.
pub(super) fn field_body(n: usize, def: &ModelDef, mode: &CheckedMode) -> TokenStream {
    let mut stmts = Vec::new();
    let mut deriv = mode.derivatives.iter();
    for item in &mode.def.body {
        match item {
            BodyItem::Let(b) => stmts.push(binding(b)),
            BodyItem::Derivative { expr, .. } => {
                // `check` resolved every derivative of a model that reaches expansion.
                if let Some(i) = deriv.next() {
                    let tmp = format_ident!("__hybrid_d{}", i);
                    stmts.push(quote_spanned! {expr.span()=> let #tmp: f64 = #expr; });
                }
            }
            BodyItem::Jump(_) | BodyItem::Zeno(_) => {}
        }
    }
    let components = (0..def.states.len()).map(|i| format_ident!("__hybrid_d{}", i));
    quote! {
        #(#stmts)*
        ::__hybrid_root::State::<#n>::from([#(#components),*])
    }
}

pub(super) fn field_arm(
    enum_name: &Ident,
    n: usize,
    def: &ModelDef,
    mode: &CheckedMode,
) -> TokenStream {
    let name = &mode.def.name;
    let body = field_body(n, def, mode);
    quote! {
        #enum_name::#name => { #body }
    }
}

fn direction_test(d: Dir) -> TokenStream {
    match d {
        Dir::Rising => quote! { __direction == ::__hybrid_root::Direction::Rising },
        Dir::Falling => quote! { __direction == ::__hybrid_root::Direction::Falling },
        Dir::Either => quote! { true },
    }
}

pub(super) fn transition_arm(
    enum_name: &Ident,
    n: usize,
    checked: &Checked,
    mode: &CheckedMode,
) -> TokenStream {
    let name = &mode.def.name;
    let mut arms = Vec::new();
    for s in 0..checked.def.surfaces.len() {
        let jumps: Vec<_> = mode.jumps.iter().filter(|j| j.surface == s).collect();
        if !jumps.is_empty() {
            let tries = jumps.iter().map(|j| {
                let dir = direction_test(j.direction);
                let guard = match &j.def.guard {
                    Some(g) => quote_spanned! {g.span()=> && { let __hybrid_guard: bool = #g; __hybrid_guard } },
                    None => quote! {},
                };
                let target = &checked.def.modes[j.target].name;
                let reset = reset_block(n, &j.def.resets, &j.resets);
                let mode = after_jump(
                    checked.def,
                    quote! { #enum_name::#target },
                    quote! { __hybrid_next },
                );
                quote! {
                    if #dir #guard {
                        #reset
                        return ::__hybrid_root::Transition::Jump {
                            mode: #mode,
                            state: __hybrid_next,
                        };
                    }
                }
            });
            arms.push(quote! { #s => { #(#tries)* ::__hybrid_root::Transition::None } });
        } else if mode.region.iter().any(|(r, _)| *r == s) {
            let next = continued(checked.def, quote! { next });
            arms.push(quote! {
                #s => match self.region_after(t, __x, __mode, #s, __direction) {
                    ::core::option::Option::Some(next) if next != __mode => {
                        ::__hybrid_root::Transition::Switch(#next)
                    }
                    _ => ::__hybrid_root::Transition::None,
                }
            });
        }
    }
    quote! {
        #enum_name::#name => match __surface {
            #(#arms)*
            _ => ::__hybrid_root::Transition::None,
        }
    }
}

/// The `impact_direction` arm of `mode`, over the guards of its jumps that declare an impact
/// direction (`None` when none does): the `impact { … }` block, or, without one, the unit
/// vector of the one state a reset assigns (its `DR − I` has no other row, so every column
/// lies along that state). The jump whose direction and guard hold at `(t, x)` gives it
/// (`None`, the engine's own choice from the reset, when that jump has none); where no guard
/// holds (a contact moves the state off the guard's condition), the first jump in that
/// direction that has one.
pub(super) fn impact_arm(
    enum_name: &Ident,
    n: usize,
    checked: &Checked,
    mode: &CheckedMode,
) -> Option<TokenStream> {
    let impact = |j: &CheckedJump| {
        let Some((impact, targets)) = j.def.impact.as_ref().zip(j.impact.as_ref()) else {
            // A reset of one state changes only that state: every column of `DR − I` lies
            // along it.
            let mut assigned = j.resets.iter().flatten();
            let (Some(k), None) = (assigned.next(), assigned.next()) else {
                return None;
            };
            return Some(quote! {
                let mut __hybrid_d = ::__hybrid_root::State::<#n>::zeros();
                __hybrid_d[#k] = 1.0;
                return ::core::option::Option::Some(__hybrid_d);
            });
        };
        let zeros = quote! { ::__hybrid_root::State::<#n>::zeros() };
        let block = assignments(n, &impact.items, targets, zeros);
        Some(quote! { #block return ::core::option::Option::Some(__hybrid_next); })
    };
    let arms: Vec<TokenStream> = (0..checked.def.surfaces.len())
        .filter_map(|s| {
            let jumps: Vec<_> = mode.jumps.iter().filter(|j| j.surface == s).collect();
            if jumps.iter().all(|j| impact(j).is_none()) {
                return None;
            }
            let tries = jumps.iter().map(|j| {
                let dir = direction_test(j.direction);
                let guard = match &j.def.guard {
                    Some(g) => quote_spanned! {g.span()=> && { let __hybrid_guard: bool = #g; __hybrid_guard } },
                    None => quote! {},
                };
                let body = impact(j).unwrap_or(quote! { return ::core::option::Option::None; });
                quote! { if #dir #guard { #body } }
            });
            let fallbacks = jumps.iter().filter_map(|j| {
                let dir = direction_test(j.direction);
                let body = impact(j)?;
                Some(quote! { if #dir { #body } })
            });
            Some(quote! { #s => { #(#tries)* #(#fallbacks)* ::core::option::Option::None } })
        })
        .collect();
    if arms.is_empty() {
        return None;
    }
    let name = &mode.def.name;
    Some(quote! {
        #enum_name::#name => match __surface {
            #(#arms)*
            _ => ::core::option::Option::None,
        }
    })
}

pub(super) fn watch_arm(enum_name: &Ident, checked: &Checked, mode: &CheckedMode) -> TokenStream {
    let name = &mode.def.name;
    let mut arms = Vec::new();
    for s in 0..checked.def.surfaces.len() {
        let mut rising = false;
        let mut falling = false;
        for j in mode.jumps.iter().filter(|j| j.surface == s) {
            rising |= j.direction != Dir::Falling;
            falling |= j.direction != Dir::Rising;
        }
        if mode.region.iter().any(|(r, _)| *r == s) {
            rising = true;
            falling = true;
        }
        let watch = match (rising, falling) {
            (true, true) => quote! { Either },
            (true, false) => quote! { Rising },
            (false, true) => quote! { Falling },
            (false, false) => continue,
        };
        arms.push(quote! { #s => ::__hybrid_root::Watch::#watch, });
    }
    quote! {
        #enum_name::#name => match __surface {
            #(#arms)*
            _ => ::__hybrid_root::Watch::Ignore,
        }
    }
}

pub(super) fn zeno_arm(
    enum_name: &Ident,
    n: usize,
    checked: &Checked,
    mode: &CheckedMode,
) -> Option<TokenStream> {
    if mode.zenos.is_empty() {
        return None;
    }
    let name = &mode.def.name;
    let arms = mode.zenos.iter().map(|z| {
        let s = z.surface;
        let target = &checked.def.modes[z.target].name;
        let reset = reset_block(n, &z.def.resets, &z.resets);
        let mode = after_jump(
            checked.def,
            quote! { #enum_name::#target },
            quote! { __hybrid_next },
        );
        quote! {
            #s => {
                #reset
                ::core::option::Option::Some((#mode, __hybrid_next))
            }
        }
    });
    Some(quote! {
        #enum_name::#name => match __surface {
            #(#arms)*
            _ => ::core::option::Option::None,
        }
    })
}
