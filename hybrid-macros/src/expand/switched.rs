//! The mode type of a model with switches ([`crate::switches`]): `NameSwitched`, a declared
//! mode with the side of every switch as a bit, its `Debug` by surface name, and the
//! constructors from a state (`start`, and the mode after a jump).

use super::{mode_enum, mode_type};
use crate::ast::ModelDef;
use proc_macro2::TokenStream;
use quote::quote;

/// `NameSwitched` and its items, or nothing for a model without switches.
pub(crate) fn switched(def: &ModelDef) -> TokenStream {
    if def.switches.is_empty() {
        return quote! {};
    }
    let (name, vis) = (&def.name, &def.vis);
    let (ty, enum_name) = (mode_type(def), mode_enum(def));
    let n = def.states.len();
    let s_count = def.surfaces.len();
    let words = s_count.div_ceil(64);
    let switches = &def.switches;
    let k = switches.len();
    let doc = format!(
        "A mode of [`{name}`] with the side of each of its switches (the surfaces its modes \
         read by `sign(..)`, [`{name}::SWITCHES`]): the model's `Model::Mode`. A crossing of a \
         switch flips its side; `Debug` shows the sides by surface name, `Mode[s+ r-]`."
    );
    quote! {
        #[doc = #doc]
        #[derive(Clone, Copy, PartialEq, Eq, Hash)]
        #vis struct #ty {
            /// The declared mode.
            pub mode: #enum_name,
            /// Bit `i % 64` of word `i / 64` set: surface `i` on its positive side (switches
            /// only; the other bits are zero).
            sides: [u64; #words],
        }

        impl #ty {
            /// The side of surface `surface`, or `None` when it is not a switch.
            pub fn side(&self, surface: usize) -> ::core::option::Option<::__hybrid_root::Side> {
                if !#name::SWITCHES.contains(&surface) {
                    return ::core::option::Option::None;
                }
                ::core::option::Option::Some(if (self.sides[surface / 64] >> (surface % 64)) & 1 == 1 {
                    ::__hybrid_root::Side::Positive
                } else {
                    ::__hybrid_root::Side::Negative
                })
            }

            /// The mode with switch `surface` on `side` (the mode itself when `surface` is not
            /// a switch).
            #[must_use]
            pub fn with_side(mut self, surface: usize, side: ::__hybrid_root::Side) -> Self {
                if #name::SWITCHES.contains(&surface) {
                    let bit = 1u64 << (surface % 64);
                    match side {
                        ::__hybrid_root::Side::Positive => self.sides[surface / 64] |= bit,
                        ::__hybrid_root::Side::Negative => self.sides[surface / 64] &= !bit,
                    }
                }
                self
            }

            /// `sign(surface)` in this mode: `±1.0` by its side.
            #[doc(hidden)]
            #[inline]
            pub fn __hybrid_sign(&self, surface: usize) -> f64 {
                if (self.sides[surface / 64] >> (surface % 64)) & 1 == 1 { 1.0 } else { -1.0 }
            }
        }

        impl ::core::fmt::Debug for #ty {
            /// `Mode[s+ r-]`: the declared mode and the side of each switch.
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                ::core::write!(f, "{:?}[", self.mode)?;
                for (k, &s) in #name::SWITCHES.iter().enumerate() {
                    let sign = if self.__hybrid_sign(s) > 0.0 { '+' } else { '-' };
                    let gap = if k == 0 { "" } else { " " };
                    ::core::write!(f, "{gap}{}{sign}", #name::SURFACE_NAMES[s])?;
                }
                f.write_str("]")
            }
        }

        impl ::core::fmt::Display for #ty {
            /// As `Debug`: `Mode[s+ r-]`.
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                ::core::fmt::Debug::fmt(self, f)
            }
        }

        impl #name {
            /// The switches: the surfaces the modes read by `sign(..)`, by index.
            pub const SWITCHES: [usize; #k] = [#(#switches),*];

            /// `mode` with each switch on the side of its surface's sign at `(t, x)` (a surface
            /// at exactly zero counts as positive; where the state starts on a switch the
            /// engine decides at once whether it crosses or slides): the mode to start a run
            /// in.
            pub fn start(&self, mode: #enum_name, t: f64, x: &::__hybrid_root::State<#n>) -> #ty {
                let mut m = #ty { mode, sides: [0; #words] };
                for &s in &#name::SWITCHES {
                    let h = <Self as ::__hybrid_root::Model<#n, #s_count>>::surface(self, s, t, x);
                    if h >= 0.0 {
                        m.sides[s / 64] |= 1u64 << (s % 64);
                    }
                }
                m
            }

            /// `mode` entered by a jump from `before` to the state `x`: each switch on the side
            /// of its surface's sign there, or on its side before where the surface is zero.
            #[doc(hidden)]
            pub fn __hybrid_after_jump(
                &self,
                mode: #enum_name,
                before: #ty,
                t: f64,
                x: &::__hybrid_root::State<#n>,
            ) -> #ty {
                let mut m = #ty { mode, ..before };
                for &s in &#name::SWITCHES {
                    let h = <Self as ::__hybrid_root::Model<#n, #s_count>>::surface(self, s, t, x);
                    if h > 0.0 {
                        m.sides[s / 64] |= 1u64 << (s % 64);
                    } else if h < 0.0 {
                        m.sides[s / 64] &= !(1u64 << (s % 64));
                    }
                }
                m
            }
        }
    }
}
