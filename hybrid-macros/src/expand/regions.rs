//! The region lookup: `mode_at` (the mode whose region holds a point), `region_mode` (the
//! mode a crossing enters) and the neighbours across each surface.

use super::mode_enum;
use crate::check::{Checked, CheckedMode};
use proc_macro2::TokenStream;
use quote::quote;

/// Region lookup: the mode whose `where` clause holds when surface `flipped` is on the side
/// `direction` leads to and every other region surface has its sign at `(t, x)`.
pub(super) fn region_fns(checked: &Checked, n: usize) -> TokenStream {
    let def = checked.def;
    let enum_name = mode_enum(def);
    let s_count = def.surfaces.len();
    let tests = checked
        .modes
        .iter()
        .filter(|m| !m.region.is_empty())
        .map(|m| {
            let name = &m.def.name;
            let conds = m.region.iter().map(|(s, pos)| {
                if *pos {
                    quote! { positive[#s] }
                } else {
                    quote! { !positive[#s] }
                }
            });
            quote! {
                if #(#conds)&&* {
                    return ::core::option::Option::Some(#enum_name::#name);
                }
            }
        });
    let tests: Vec<_> = tests.collect();
    let own_sides = checked
        .modes
        .iter()
        .filter(|m| !m.region.is_empty())
        .map(|m| {
            let name = &m.def.name;
            let sets = m
                .region
                .iter()
                .map(|(s, pos)| quote! { positive[#s] = #pos; });
            quote! { #enum_name::#name => { #(#sets)* } }
        });
    let region_surfaces: Vec<usize> = (0..s_count)
        .filter(|s| {
            checked
                .modes
                .iter()
                .any(|m| m.region.iter().any(|(r, _)| r == s))
        })
        .collect();
    quote! {
        /// The region mode whose `where` clause holds at `(t, x)` (a surface at exactly zero
        /// counts as positive), or `None` where no region mode is declared.
        pub fn mode_at(&self, t: f64, x: &::__hybrid_root::State<#n>) -> ::core::option::Option<#enum_name> {
            self.region_with(t, x, ::core::option::Option::None)
        }

        /// The region mode entered from `mode` when surface `flipped` is crossed in `direction`
        /// at `(t, x)`: the surfaces that bound `mode`'s region keep the sides `mode` gives
        /// them (the state may sit exactly on one of them, sliding along it), the others their
        /// signs at `(t, x)`.
        fn region_after(
            &self,
            t: f64,
            x: &::__hybrid_root::State<#n>,
            mode: #enum_name,
            flipped: usize,
            direction: ::__hybrid_root::Direction,
        ) -> ::core::option::Option<#enum_name> {
            self.region_with(t, x, ::core::option::Option::Some((mode, flipped, direction)))
        }

        #[allow(unused_mut, unused_variables, unreachable_patterns)]
        fn region_with(
            &self,
            t: f64,
            x: &::__hybrid_root::State<#n>,
            from: ::core::option::Option<(#enum_name, usize, ::__hybrid_root::Direction)>,
        ) -> ::core::option::Option<#enum_name> {
            let mut positive = [false; #s_count];
            #(
                positive[#region_surfaces] =
                    <Self as ::__hybrid_root::Model<#n, #s_count>>::surface(self, #region_surfaces, t, x) >= 0.0;
            )*
            if let ::core::option::Option::Some((mode, s, d)) = from {
                match mode {
                    #(#own_sides)*
                    _ => {}
                }
                positive[s] = d == ::__hybrid_root::Direction::Rising;
            }
            #(#tests)*
            ::core::option::Option::None
        }
    }
}

/// Whether region modes `a` and `b` can meet across surface `s`: `s` bounds both, on opposite
/// sides, and no other surface bounds them on opposite sides.
pub(super) fn neighbours(a: &CheckedMode, b: &CheckedMode, s: usize) -> bool {
    let side = |m: &CheckedMode, surface: usize| {
        m.region
            .iter()
            .find(|(r, _)| *r == surface)
            .map(|(_, pos)| *pos)
    };
    match (side(a, s), side(b, s)) {
        (Some(pa), Some(pb)) if pa != pb => a
            .region
            .iter()
            .all(|(r, pos)| *r == s || side(b, *r).is_none_or(|pb| pb == *pos)),
        _ => false,
    }
}
