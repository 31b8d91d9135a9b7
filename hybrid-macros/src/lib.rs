//! The `model!` macro of the [`hybrid`](https://docs.rs/hybrid) crate: a declarative block of
//! parameters, states, switching surfaces and modes becomes a parameter struct, a mode enum and
//! a statically dispatched implementation of `hybrid::Model`. See the `hybrid` crate docs for
//! the language; use it through `hybrid::model!`.
//!
//! The pipeline is parse (`parse`) → check (`check`) → expand (`expand`), each in its own
//! module. The symbolic work of the expansion (the exact rates of the surfaces and their
//! derivatives, the symbolic difference of two fields and its polynomial form) is done on one
//! expression IR in `symbolic`; the `sign(s)` switches are found in `switches`, the fallback
//! of a model with errors is in `fallback`, and the crate's path in the generated code in
//! `paths`. `expand_model` runs the pipeline on a `proc_macro2::TokenStream`, so it is
//! testable outside the compiler.

mod ast;
mod check;
mod expand;
mod fallback;
mod parse;
mod paths;
mod switches;
mod symbolic;

use proc_macro2::TokenStream;

/// Runs the macro on `input`: the generated items, or the errors (every semantic error at
/// once) followed by a fallback of the declarations.
pub(crate) fn expand_model(input: TokenStream) -> TokenStream {
    let def: ast::ModelDef = match syn::parse2(input) {
        Ok(def) => def,
        Err(e) => return e.to_compile_error(),
    };
    let root = def.krate.as_ref();
    match check::check(&def) {
        Ok(checked) => paths::rebase(expand::expand(&checked), root),
        Err(e) => {
            let mut out = e.to_compile_error();
            out.extend(paths::rebase(fallback::fallback(&def), root));
            out
        }
    }
}

/// Declares a hybrid model; see the `hybrid` crate documentation for the language.
///
/// What a model becomes: the bouncing ball of the `hybrid::model!` docs expands to the
/// following (kept as a snapshot test, `snapshots/bouncing_ball.rs`):
///
#[doc = concat!("```rust,ignore\n", include_str!("../snapshots/bouncing_ball.rs"), "```")]
#[proc_macro]
pub fn model(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    expand_model(input.into()).into()
}

#[cfg(test)]
mod tests;
