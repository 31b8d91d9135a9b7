//! The declarations beside the model: the parameter struct with its defaults and builders, the
//! mode enum with its `Display`, and the named indices of states and surfaces.

use super::{first_of, mode_enum, upper};
use crate::ast::*;
use crate::check::GENERATED_CONSTANTS;
use proc_macro2::TokenStream;
use quote::{format_ident, quote, quote_spanned};
use syn::spanned::Spanned;
use syn::Ident;

pub(crate) fn declarations(def: &ModelDef) -> TokenStream {
    let params = first_of(&def.params, |p| p.name.to_string());
    let modes = first_of(&def.modes, |m| m.name.to_string());
    let states_and_surfaces: Vec<(&Ident, &[syn::Attribute], String, usize)> = {
        let mut seen = std::collections::HashSet::new();
        let states = def.states.iter().enumerate().map(|(i, s)| {
            (
                &s.name,
                &s.attrs[..],
                format!("Index of state `{}` in the state vector.", s.name),
                i,
            )
        });
        let surfaces = def.surfaces.iter().enumerate().map(|(i, s)| {
            (
                &s.name,
                &s.attrs[..],
                format!("Index of surface `{}`.", s.name),
                i,
            )
        });
        states
            .chain(surfaces)
            .filter(|(name, ..)| {
                let c = upper(name).to_string();
                !GENERATED_CONSTANTS.contains(&c.as_str()) && seen.insert(c)
            })
            .collect()
    };
    let vis = &def.vis;
    let name = &def.name;
    let attrs = &def.attrs;
    let enum_name = mode_enum(def);
    let n = def.states.len();
    let fields = params.iter().map(|p| {
        let (attrs, pname, ty) = (&p.attrs, &p.name, &p.ty);
        quote! { #(#attrs)* pub #pname: #ty, }
    });
    let defaults = params.iter().map(|p| {
        let (pname, expr) = (&p.name, &p.default);
        quote_spanned! {expr.span()=> #pname: #expr, }
    });
    let builders = params.iter().map(|p| {
        let (pname, ty) = (&p.name, &p.ty);
        let with = format_ident!("with_{}", pname);
        let doc = format!("Returns the model with `{pname}` set to `value`.");
        quote! {
            #[doc = #doc]
            #[must_use]
            pub fn #with(mut self, value: #ty) -> Self {
                self.#pname = value;
                self
            }
        }
    });
    let variants = modes.iter().map(|m| {
        let (attrs, mname) = (&m.attrs, &m.name);
        quote! { #(#attrs)* #mname, }
    });
    let display = modes.iter().map(|m| {
        let mname = &m.name;
        let text = mname.to_string();
        quote! { #enum_name::#mname => #text, }
    });
    let index_consts = states_and_surfaces.iter().map(|(name, attrs, doc, i)| {
        let c = upper(name);
        quote! { #(#attrs)* #[doc = #doc] pub const #c: usize = #i; }
    });
    let state_names = def.states.iter().map(|s| s.name.to_string());
    let surface_names = def.surfaces.iter().map(|s| s.name.to_string());
    let mode_names = modes.iter().map(|m| &m.name);
    let s_count = def.surfaces.len();
    let m_count = modes.len();
    let args = def.states.iter().map(|s| &s.name);
    let args2 = args.clone();
    let enum_doc = format!("Modes of [`{name}`].");
    let switched = super::switched::switched(def);
    // Without parameters the model is a unit struct, usable as a value.
    let (body, value) = if def.params.is_empty() {
        (quote! { ; }, quote! { #name })
    } else {
        (
            quote! { { #(#fields)* } },
            quote! { #name { #(#defaults)* } },
        )
    };
    quote! {
        #(#attrs)*
        #[derive(Clone, Debug, PartialEq)]
        #vis struct #name #body

        impl ::core::default::Default for #name {
            fn default() -> Self {
                #value
            }
        }

        #[doc = #enum_doc]
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #vis enum #enum_name {
            #(#variants)*
        }

        impl ::core::fmt::Display for #enum_name {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                f.write_str(match self { #(#display)* })
            }
        }

        impl #name {
            #(#index_consts)*
            /// State names, in state-vector order.
            pub const STATE_NAMES: [&'static str; #n] = [#(#state_names),*];
            /// Surface names, in index order.
            pub const SURFACE_NAMES: [&'static str; #s_count] = [#(#surface_names),*];
            /// Every mode, in declaration order.
            pub const MODES: [#enum_name; #m_count] = [#(#enum_name::#mode_names),*];

            /// The state vector from its components, by name.
            #[allow(clippy::too_many_arguments)]
            pub fn state(#(#args: f64),*) -> ::__hybrid_root::State<#n> {
                ::__hybrid_root::State::<#n>::from([#(#args2),*])
            }

            #(#builders)*
        }

        #switched
    }
}
