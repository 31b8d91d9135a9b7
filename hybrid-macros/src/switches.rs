//! Independent switches: `sign(s)` of a declared surface `s` inside a mode.
//!
//! A mode whose field reads `sign(s)` is a family of regions, one per sign pattern of the
//! surfaces it reads that way: the generated mode type carries the side of every such surface
//! (a *switch*) as a bit, and a crossing of a switch flips its bit, so `2^k` sign patterns need
//! no `2^k` declared modes. [`rewrite`] replaces each `sign(s)` of a declared surface by the
//! name [`sign_ident`] of `s` (bound to `±1.0` from the mode's bits in every generated function
//! that evaluates a mode's expressions) and returns the switches; [`misplaced`] finds what
//! [`crate::check`] reports: `sign(..)` of anything else, and `sign(..)` in a surface.

use crate::ast::*;
use proc_macro2::Span;
use quote::format_ident;
use syn::spanned::Spanned;
use syn::visit::Visit;
use syn::visit_mut::VisitMut;
use syn::{Expr, ExprCall, Ident};

/// The name that stands for `sign(surface)` in the generated code.
pub fn sign_ident(surface: &Ident) -> Ident {
    format_ident!("__hybrid_sign_{}", surface)
}

/// Whether `name` is a [`sign_ident`] (for the differentiator: piecewise constant, so its rate
/// is zero).
pub fn is_sign_ident(name: &Ident) -> bool {
    name.to_string().starts_with("__hybrid_sign_")
}

/// The surface `sign(name)` reads, if `call` is `sign(name)` of a surface in `surfaces`: its
/// index, and `name` as written in the call.
fn switch_of<'a>(call: &'a ExprCall, surfaces: &[SurfaceDef]) -> Option<(usize, &'a Ident)> {
    let Expr::Path(f) = &*call.func else {
        return None;
    };
    if !f.path.is_ident("sign") || call.args.len() != 1 {
        return None;
    }
    let Expr::Path(arg) = &call.args[0] else {
        return None;
    };
    let name = arg.path.get_ident()?;
    let i = surfaces.iter().position(|s| s.name == *name)?;
    Some((i, name))
}

/// Replaces `sign(s)` by [`sign_ident`]`(s)` and records `s`.
struct Rewrite<'a> {
    surfaces: &'a [SurfaceDef],
    found: Vec<usize>,
}

impl VisitMut for Rewrite<'_> {
    fn visit_expr_mut(&mut self, e: &mut Expr) {
        if let Expr::Call(call) = e {
            if let Some((i, name)) = switch_of(call, self.surfaces) {
                // The span of the surface's name in the call, as the binding has that of its
                // declaration: both the user's tokens, so both resolve alike.
                let ident = sign_ident(name);
                self.found.push(i);
                *e = syn::parse_quote! { #ident };
                return;
            }
        }
        syn::visit_mut::visit_expr_mut(self, e);
    }
}

/// Every expression of a mode: its bindings, derivatives, guards, resets and impact blocks.
fn mode_exprs(mode: &mut ModeDef) -> Vec<&mut Expr> {
    let mut exprs = Vec::new();
    fn resets(items: &mut [ResetItem]) -> impl Iterator<Item = &mut Expr> {
        items.iter_mut().map(|r| match r {
            ResetItem::Let(b) => &mut b.expr,
            ResetItem::Assign { expr, .. } => expr,
        })
    }
    for item in &mut mode.body {
        match item {
            BodyItem::Let(b) => exprs.push(&mut b.expr),
            BodyItem::Derivative { expr, .. } => exprs.push(expr),
            BodyItem::Jump(j) => {
                if let Some(g) = &mut j.guard {
                    exprs.push(g);
                }
                exprs.extend(resets(&mut j.resets));
                if let Some(impact) = &mut j.impact {
                    exprs.extend(resets(&mut impact.items));
                }
            }
            BodyItem::Zeno(z) => exprs.extend(resets(&mut z.resets)),
        }
    }
    exprs
}

/// Rewrites every `sign(s)` of a declared surface in the modes (module docs) and returns the
/// switches' indices, in increasing order.
pub fn rewrite(def: &mut ModelDef) -> Vec<usize> {
    let mut visit = Rewrite {
        surfaces: &def.surfaces,
        found: Vec::new(),
    };
    for mode in &mut def.modes {
        for e in mode_exprs(mode) {
            visit.visit_expr_mut(e);
        }
    }
    let mut found = visit.found;
    found.sort_unstable();
    found.dedup();
    found
}

/// Every expression of a mode, as [`mode_exprs`], to read.
fn exprs_of(mode: &ModeDef) -> Vec<&Expr> {
    let mut exprs = Vec::new();
    fn resets(items: &[ResetItem]) -> impl Iterator<Item = &Expr> {
        items.iter().map(|r| match r {
            ResetItem::Let(b) => &b.expr,
            ResetItem::Assign { expr, .. } => expr,
        })
    }
    for item in &mode.body {
        match item {
            BodyItem::Let(b) => exprs.push(&b.expr),
            BodyItem::Derivative { expr, .. } => exprs.push(expr),
            BodyItem::Jump(j) => {
                exprs.extend(&j.guard);
                exprs.extend(resets(&j.resets));
                if let Some(impact) = &j.impact {
                    exprs.extend(resets(&impact.items));
                }
            }
            BodyItem::Zeno(z) => exprs.extend(resets(&z.resets)),
        }
    }
    exprs
}

/// Finds the calls `sign(..)` left after [`rewrite`].
struct Leftover {
    spans: Vec<Span>,
}

impl<'ast> Visit<'ast> for Leftover {
    fn visit_expr_call(&mut self, call: &'ast ExprCall) {
        if matches!(&*call.func, Expr::Path(f) if f.path.is_ident("sign")) {
            self.spans.push(call.span());
        }
        syn::visit::visit_expr_call(self, call);
    }
}

/// What `check` reports about `sign(..)`: `(span, in a surface)` of every call that is not
/// `sign(s)` of a declared surface inside a mode (run after [`rewrite`]).
pub fn misplaced(def: &ModelDef) -> Vec<(Span, bool)> {
    let mut out = Vec::new();
    for s in &def.surfaces {
        let mut v = Leftover { spans: Vec::new() };
        v.visit_expr(&s.expr);
        out.extend(v.spans.into_iter().map(|span| (span, true)));
    }
    for mode in &def.modes {
        let mut v = Leftover { spans: Vec::new() };
        for e in exprs_of(mode) {
            v.visit_expr(e);
        }
        out.extend(v.spans.into_iter().map(|span| (span, false)));
    }
    out
}
