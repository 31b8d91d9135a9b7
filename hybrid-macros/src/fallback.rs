//! What is emitted beside the errors of a model that fails its checks (as thiserror's
//! `impl/src/fallback.rs`): the declarations and an implementation of the contract that is
//! never run, so that the user's code using the model reports no follow-on errors.

use crate::ast::ModelDef;
use crate::expand::{declarations, mode_type};
use proc_macro2::TokenStream;
use quote::quote;

/// What is emitted beside the errors of a model that fails its checks: the declarations and a
/// contract implementation that is never run (the build fails), so that the user's code using
/// the model reports no follow-on errors.
pub(crate) fn fallback(def: &ModelDef) -> TokenStream {
    let name = &def.name;
    let enum_name = mode_type(def);
    let n = def.states.len();
    let s_count = def.surfaces.len();
    if def.modes.is_empty() {
        // An enum without variants cannot stand in for the mode type: emit nothing.
        return quote! {};
    }
    let decls = declarations(def);
    quote! {
        #decls
        impl ::__hybrid_root::Model<#n, #s_count> for #name {
            type Mode = #enum_name;
            fn field(&self, _: #enum_name, _: f64, _: &::__hybrid_root::State<#n>) -> ::__hybrid_root::State<#n> {
                ::core::unimplemented!("the model has errors")
            }
            fn surface(&self, _: usize, _: f64, _: &::__hybrid_root::State<#n>) -> f64 {
                ::core::unimplemented!("the model has errors")
            }
            fn watch(&self, _: #enum_name, _: usize) -> ::__hybrid_root::Watch {
                ::core::unimplemented!("the model has errors")
            }
            fn transition(
                &self,
                _: #enum_name,
                _: usize,
                _: ::__hybrid_root::Direction,
                _: f64,
                _: &::__hybrid_root::State<#n>,
            ) -> ::__hybrid_root::Transition<#enum_name, #n> {
                ::core::unimplemented!("the model has errors")
            }
        }
    }
}
