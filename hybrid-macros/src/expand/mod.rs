//! Code generation: a checked model → the parameter struct, the mode enum, named indices, and
//! the `hybrid::Model` implementation as straight-line code with `match` on the mode.
//!
//! Every path is absolute through the facade (`::hybrid::…`), so the generated code compiles
//! for a user who depends only on `hybrid`. User expressions are spliced with their own spans,
//! so a type error points at the user's expression.

use crate::ast::*;
use crate::check::{Checked, CheckedJump, CheckedMode, Dir, GENERATED_CONSTANTS};
use crate::rate::{along_f, derivative, Deriv, Names};
use crate::rate_derivative::rate_derivative_fn;
use crate::simplify;
use proc_macro2::TokenStream;
use quote::{format_ident, quote, quote_spanned, ToTokens};
use syn::spanned::Spanned;
use syn::{Ident, Type};

fn upper(name: &Ident) -> Ident {
    Ident::new(&name.to_string().to_uppercase(), name.span())
}

fn mode_enum(def: &ModelDef) -> Ident {
    format_ident!("{}Mode", def.name)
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
        let mut __hybrid_next: ::hybrid::State<#n> = #start;
        #(#writes)*
    }
}

/// The statements of a mode's body ending in the field value, `State::from([d0, d1, …])`.
fn field_body(n: usize, def: &ModelDef, mode: &CheckedMode) -> TokenStream {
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
        ::hybrid::State::<#n>::from([#(#components),*])
    }
}

fn field_arm(enum_name: &Ident, n: usize, def: &ModelDef, mode: &CheckedMode) -> TokenStream {
    let name = &mode.def.name;
    let body = field_body(n, def, mode);
    quote! {
        #enum_name::#name => { #body }
    }
}

/// Whether region modes `a` and `b` can meet across surface `s`: `s` bounds both, on opposite
/// sides, and no other surface bounds them on opposite sides.
fn neighbours(a: &CheckedMode, b: &CheckedMode, s: usize) -> bool {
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

/// A mode's `let` bindings and its derivative expressions by state index, when every binding
/// comes before the first derivative (so that all of them see all the bindings).
fn let_then_derivatives<'a>(
    n: usize,
    mode: &'a CheckedMode,
) -> Option<(Vec<&'a Binding>, Vec<&'a syn::Expr>)> {
    let mut lets = Vec::new();
    let mut exprs = vec![None; n];
    let mut deriv = mode.derivatives.iter();
    for item in &mode.def.body {
        match item {
            BodyItem::Let(b) if exprs.iter().all(Option::is_none) => lets.push(b),
            BodyItem::Let(_) => return None,
            BodyItem::Derivative { expr, .. } => exprs[*deriv.next()?] = Some(expr),
            BodyItem::Jump(_) | BodyItem::Zeno(_) => {}
        }
    }
    Some((lets, exprs.into_iter().collect::<Option<Vec<_>>>()?))
}

/// At most this many components of a sliding velocity are computed with a division each
/// (`(fα − fβ)_k fβn / (−dn)`) rather than by one reciprocal and a product each.
const MAX_VELOCITY_DIVISIONS: usize = 2;

/// The `filippov_velocity` arm for surface `s` between `a` (α) and `b` (β), when the two
/// fields can be subtracted symbolically: both modes bind the same `let`s (token for token)
/// before their derivatives, so every name means the same in both, and the macro has the
/// surface's exact rate `rate` (in `__f`). Then `fα − fβ` is the difference of the terms
/// ([`crate::simplify`]) and α's field is never evaluated:
///
/// `v = fβ + (fα − fβ) · q · fβn`, `q = 1/(−dn)`, `dn = fαn − fβn = ∇h · (fα − fβ)`
///
/// (Filippov's `r = fβn/(fβn − fαn)` is `q fβn`). `dn` is the difference's own normal
/// component — symbolic when `∇h` is a unit vector, and then `q` of a single quotient is the
/// inverted quotient — so `q` does not wait for `fβn`. Where `fβn` is cheap, a component is
/// `fβ_k + (fα − fβ)_k fβn / (−dn)` instead, one division that waits for nothing the reduced
/// field would not (see the body), and where `v_k (−dn)` expands to one product
/// ([`simplify::cross`]) the component is that product over `−dn`. Along a unit normal `±e_k`
/// the component `v_k` is `∓∂h/∂t` exactly.
fn velocity_arm(
    def: &ModelDef,
    n: usize,
    s: usize,
    (a, b): (&CheckedMode, &CheckedMode),
    rate: &TokenStream,
    names: &Names,
) -> Option<TokenStream> {
    let (lets_a, exprs_a) = let_then_derivatives(n, a)?;
    let (lets_b, exprs_b) = let_then_derivatives(n, b)?;
    let text =
        |l: &[&Binding]| -> Vec<String> { l.iter().map(|b| binding(b).to_string()).collect() };
    if text(&lets_a) != text(&lets_b) {
        return None;
    }
    let diffs: Vec<_> = exprs_a
        .iter()
        .zip(&exprs_b)
        .map(|(ea, eb)| {
            simplify::fold_literals(simplify::difference(
                simplify::terms(ea),
                simplify::terms(eb),
            ))
        })
        .collect();
    let lets = lets_b.iter().map(|l| binding(l));
    let fb: Vec<Ident> = (0..n).map(|k| format_ident!("__hybrid_d{}", k)).collect();
    let fb_stmts = exprs_b
        .iter()
        .zip(&fb)
        .map(|(e, d)| quote_spanned! {e.span()=> let #d: f64 = #e; });
    let dv: Vec<Ident> = (0..n).map(|k| format_ident!("__hybrid_e{}", k)).collect();
    let dv_exprs = diffs.iter().map(|d| simplify::sum(d));
    let fixed_time = Names::of_surface(names.states, names.params, &along_f, None);
    let h = &def.surfaces[s].expr;
    let normal = simplify::unit_normal(h, &fixed_time);
    // How `(fα − fβ)_k fβn / (−dn)` is computed, for the latency of the stage (every stage
    // waits for it): with `1/(−dn) = num/den` ([`simplify::negated_quotient`]), one division
    // per component, `(fα − fβ)_k fβn num / den`, when `fβn` holds no division of its own (so
    // the numerator is ready about when `den` is) and few components need it (divisions
    // pipeline poorly); otherwise `q = num/den` once, beside `fβn`, and `(fα − fβ)_k q fβn` in
    // the order that leaves the operand likely to come last for last: `q` is a division by the
    // state unless the difference is constant, `fβn` comes late when it holds a division.
    let constant = diffs
        .iter()
        .flatten()
        .all(|t| matches!(derivative(t.source, &fixed_time), Some(Deriv::Zero)));
    let nb_divides = match normal {
        Some((k, _)) => exprs_b[k]
            .to_token_stream()
            .into_iter()
            .any(|t| matches!(t, proc_macro2::TokenTree::Punct(p) if p.as_char() == '/')),
        None => true,
    };
    let scaled_components = diffs
        .iter()
        .enumerate()
        .filter(|&(k, d)| !d.is_empty() && normal.is_none_or(|(j, _)| j != k))
        .count();
    let divide = !nb_divides && scaled_components <= MAX_VELOCITY_DIVISIONS;
    let q_last = !constant && !nb_divides;
    // `dn`, and `num`, `den` of `1/(−dn)`: these are computed with the fields (they may need the
    // `let`s), the rates outside their scope (a `let` may shadow a state or parameter).
    let (dn, num, den) = match normal {
        Some((k, positive)) => {
            let (num, den) =
                simplify::negated_quotient(simplify::signed(diffs[k].clone(), !positive));
            let dn = if positive {
                quote! { __hybrid_diff[#k] }
            } else {
                quote! { (-__hybrid_diff[#k]) }
            };
            (dn, num, den)
        }
        None => {
            let d = match derivative(h, &fixed_time)? {
                Deriv::Zero => quote! { 0.0 },
                Deriv::Expr(d) => d,
            };
            (
                quote! { { let __f: &::hybrid::State<#n> = &__hybrid_diff; #d } },
                None,
                quote! { f64::NAN },
            )
        }
    };
    // Where the denominator is a plain sum and `h` does not move with time, components whose
    // numerator collapses to one product are that product over `−dn` ([`cross_numerator`]).
    let steady = simplify::unit_normal(h, names).is_some();
    let cross: Vec<Option<TokenStream>> = (0..n)
        .map(|k| match normal {
            Some((j, positive))
                if j != k
                    && steady
                    && num.is_none()
                    && !diffs[k].is_empty()
                    && scaled_components <= MAX_VELOCITY_DIVISIONS =>
            {
                cross_numerator(&exprs_b, &diffs, k, (j, positive))
            }
            _ => None,
        })
        .collect();
    let cross_names: Vec<Ident> = (0..n)
        .filter(|&k| cross[k].is_some())
        .map(|k| format_ident!("__hybrid_c{}", k))
        .collect();
    let cross_exprs = cross.iter().flatten();
    let unit_numerator = num.is_none();
    let num = num.unwrap_or_else(|| quote! { 1.0 });
    let den_outside = match normal {
        Some(_) => quote! { __hybrid_den },
        None => quote! { (-__hybrid_dn) },
    };
    let scaled = |k: usize| {
        if divide && unit_numerator {
            quote! { __hybrid_diff[#k] * __hybrid_nb / __hybrid_den }
        } else if divide {
            quote! { __hybrid_diff[#k] * __hybrid_nb * __hybrid_num / __hybrid_den }
        } else if q_last {
            quote! { __hybrid_diff[#k] * __hybrid_nb * __hybrid_q }
        } else {
            quote! { __hybrid_diff[#k] * __hybrid_q * __hybrid_nb }
        }
    };
    // `v_k = fβ_k + r (fα − fβ)_k`, without the sum where a part is zero; along a unit normal
    // `±e_k` the motion keeps `h` constant exactly: `v_k = ∓∂h/∂t` (the rate of `h` along a zero
    // field), so the sliding state does not drift off a flat surface by rounding.
    let velocity = diffs.iter().enumerate().map(|(k, d)| match normal {
        Some((j, positive)) if j == k => {
            let dt =
                quote! {{ let __f: &::hybrid::State<#n> = &::hybrid::State::<#n>::zeros(); #rate }};
            if positive {
                quote! { 0.0 - #dt }
            } else {
                quote! { #dt }
            }
        }
        _ if d.is_empty() => quote! { __hybrid_fb[#k] },
        _ if cross[k].is_some() => {
            let c = format_ident!("__hybrid_c{}", k);
            quote! { #c / __hybrid_den }
        }
        _ if simplify::is_zero_literal(exprs_b[k]) => scaled(k),
        _ => {
            let scaled = scaled(k);
            quote! { __hybrid_fb[#k] + #scaled }
        }
    });
    let reciprocal =
        (!divide).then(|| quote! { let __hybrid_q: f64 = __hybrid_num / __hybrid_den; });
    let enum_name = mode_enum(def);
    let (an, bn) = (&a.def.name, &b.def.name);
    Some(quote! {
        (#s, #enum_name::#an, #enum_name::#bn) => {
            let (__hybrid_fb, __hybrid_diff, __hybrid_num, __hybrid_den, (#(#cross_names,)*)) = {
                #(#lets)*
                #(#fb_stmts)*
                #(let #dv: f64 = #dv_exprs;)*
                (
                    ::hybrid::State::<#n>::from([#(#fb),*]),
                    ::hybrid::State::<#n>::from([#(#dv),*]),
                    #num,
                    #den,
                    (#(#cross_exprs,)*),
                )
            };
            let __hybrid_nb: f64 = { let __f: &::hybrid::State<#n> = &__hybrid_fb; #rate };
            let __hybrid_dn: f64 = #dn;
            let __hybrid_den: f64 = #den_outside;
            #reciprocal
            ::hybrid::FilippovVelocity {
                velocity: ::hybrid::State::<#n>::from([#(#velocity),*]),
                diff: __hybrid_diff,
                na: __hybrid_nb + __hybrid_dn,
                nb: __hybrid_nb,
            }
        }
    })
}

/// The numerator of component `k` of the sliding velocity along the unit normal `±e_j`
/// (`(j, positive)`) of a surface that does not move with time, when it is one product:
/// `fβ_k (−dn) + (fα − fβ)_k fβn` (Filippov's `v_k` times `−dn`, the determinant
/// `fα_k fβn − fβ_k fαn`) expanded as a polynomial ([`simplify::cross`]), with `fβn = ±fβ_j` and
/// `−dn = ∓(fα − fβ)_j`. Then `v_k` is one division, as in a hand-reduced field (for constant
/// fields, `2/(2 − x₁)`); `0.0` when the numerator cancels altogether; `None` otherwise.
fn cross_numerator(
    exprs_b: &[&syn::Expr],
    diffs: &[Vec<simplify::Term>],
    k: usize,
    (j, positive): (usize, bool),
) -> Option<TokenStream> {
    let fb_k = simplify::polynomial(&simplify::terms(exprs_b[k]))?;
    let minus_dn = simplify::polynomial(&simplify::signed(diffs[j].clone(), positive))?;
    let d_k = simplify::polynomial(&diffs[k])?;
    let nb = simplify::polynomial(&simplify::signed(simplify::terms(exprs_b[j]), !positive))?;
    match simplify::cross(&fb_k, &minus_dn, &d_k, &nb).as_slice() {
        [] => Some(quote! { 0.0 }),
        [m] => simplify::monomial_tokens(m),
        _ => None,
    }
}

/// `Model::filippov_point`: one arm per surface and ordered pair of neighbouring region modes,
/// with both fields and both rates in straight-line code so that what the fields share is
/// computed once; other arguments take the generic path. `None` without region surfaces.
fn filippov_fn(
    checked: &Checked,
    n: usize,
    rates: &[Option<TokenStream>],
    names: &Names,
) -> Option<TokenStream> {
    let def = checked.def;
    let enum_name = mode_enum(def);
    let s_count = def.surfaces.len();
    let mut arms = Vec::new();
    let mut velocity_arms = Vec::new();
    for (s, rate) in rates.iter().enumerate() {
        let rate_of = |f: &Ident| match rate {
            Some(d) => quote! { { let __f: &::hybrid::State<#n> = &#f; #d } },
            None => quote! {
                <Self as ::hybrid::Model<#n, #s_count>>::surface_rate(self, #s, t, __x, &#f)
            },
        };
        for a in &checked.modes {
            for b in &checked.modes {
                if !neighbours(a, b, s) {
                    continue;
                }
                let (an, bn) = (&a.def.name, &b.def.name);
                let (fa, fb) = (format_ident!("__hybrid_fa"), format_ident!("__hybrid_fb"));
                let (body_a, body_b) = (field_body(n, def, a), field_body(n, def, b));
                let (na, nb) = (rate_of(&fa), rate_of(&fb));
                if let Some(rate) = rate {
                    velocity_arms.extend(velocity_arm(def, n, s, (a, b), rate, names));
                }
                arms.push(quote! {
                    (#s, #enum_name::#an, #enum_name::#bn) => {
                        let #fa: ::hybrid::State<#n> = { #body_a };
                        let #fb: ::hybrid::State<#n> = { #body_b };
                        ::hybrid::FilippovPoint { na: #na, nb: #nb, fa: #fa, fb: #fb }
                    }
                });
            }
        }
    }
    if arms.is_empty() {
        return None;
    }
    let bind = bindings(def);
    let velocity = (!velocity_arms.is_empty()).then(|| {
        quote! {
            /// Filippov's sliding velocity from the symbolic difference of the fields, per pair
            /// of neighbouring modes whose fields the macro can subtract.
            #[inline(always)]
            #[allow(unused_variables, unused_parens, clippy::all)]
            fn filippov_velocity(
                &self,
                __surface: usize,
                __alpha: #enum_name,
                __beta: #enum_name,
                t: f64,
                __x: &::hybrid::State<#n>,
            ) -> ::hybrid::FilippovVelocity<#n> {
                #bind
                match (__surface, __alpha, __beta) {
                    #(#velocity_arms)*
                    _ => <Self as ::hybrid::Model<#n, #s_count>>::filippov_point(
                        self, __surface, __alpha, __beta, t, __x,
                    )
                    .into(),
                }
            }
        }
    });
    Some(quote! {
        #velocity
        /// Both fields and rates of Filippov sliding, fused per pair of neighbouring modes.
        #[inline(always)]
        #[allow(unused_variables, unused_parens, clippy::all)]
        fn filippov_point(
            &self,
            __surface: usize,
            __alpha: #enum_name,
            __beta: #enum_name,
            t: f64,
            __x: &::hybrid::State<#n>,
        ) -> ::hybrid::FilippovPoint<#n> {
            #bind
            match (__surface, __alpha, __beta) {
                #(#arms)*
                _ => {
                    let fa = <Self as ::hybrid::Model<#n, #s_count>>::field(self, __alpha, t, __x);
                    let fb = <Self as ::hybrid::Model<#n, #s_count>>::field(self, __beta, t, __x);
                    ::hybrid::FilippovPoint {
                        na: <Self as ::hybrid::Model<#n, #s_count>>::surface_rate(
                            self, __surface, t, __x, &fa,
                        ),
                        nb: <Self as ::hybrid::Model<#n, #s_count>>::surface_rate(
                            self, __surface, t, __x, &fb,
                        ),
                        fa,
                        fb,
                    }
                }
            }
        }
    })
}

fn direction_test(d: Dir) -> TokenStream {
    match d {
        Dir::Rising => quote! { __direction == ::hybrid::Direction::Rising },
        Dir::Falling => quote! { __direction == ::hybrid::Direction::Falling },
        Dir::Either => quote! { true },
    }
}

fn transition_arm(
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
                quote! {
                    if #dir #guard {
                        #reset
                        return ::hybrid::Transition::Jump {
                            mode: #enum_name::#target,
                            state: __hybrid_next,
                        };
                    }
                }
            });
            arms.push(quote! { #s => { #(#tries)* ::hybrid::Transition::None } });
        } else if mode.region.iter().any(|(r, _)| *r == s) {
            arms.push(quote! {
                #s => match self.region_after(t, __x, __mode, #s, __direction) {
                    ::core::option::Option::Some(next) if next != __mode => {
                        ::hybrid::Transition::Switch(next)
                    }
                    _ => ::hybrid::Transition::None,
                }
            });
        }
    }
    quote! {
        #enum_name::#name => match __surface {
            #(#arms)*
            _ => ::hybrid::Transition::None,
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
fn impact_arm(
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
                let mut __hybrid_d = ::hybrid::State::<#n>::zeros();
                __hybrid_d[#k] = 1.0;
                return ::core::option::Option::Some(__hybrid_d);
            });
        };
        let zeros = quote! { ::hybrid::State::<#n>::zeros() };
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

fn watch_arm(enum_name: &Ident, checked: &Checked, mode: &CheckedMode) -> TokenStream {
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
        arms.push(quote! { #s => ::hybrid::Watch::#watch, });
    }
    quote! {
        #enum_name::#name => match __surface {
            #(#arms)*
            _ => ::hybrid::Watch::Ignore,
        }
    }
}

fn zeno_arm(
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
        quote! {
            #s => {
                #reset
                ::core::option::Option::Some((#enum_name::#target, __hybrid_next))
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

/// Region lookup: the mode whose `where` clause holds when surface `flipped` is on the side
/// `direction` leads to and every other region surface has its sign at `(t, x)`.
fn region_fns(checked: &Checked, n: usize) -> TokenStream {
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
        pub fn mode_at(&self, t: f64, x: &::hybrid::State<#n>) -> ::core::option::Option<#enum_name> {
            self.region_with(t, x, ::core::option::Option::None)
        }

        /// The region mode entered from `mode` when surface `flipped` is crossed in `direction`
        /// at `(t, x)`: the surfaces that bound `mode`'s region keep the sides `mode` gives
        /// them (the state may sit exactly on one of them, sliding along it), the others their
        /// signs at `(t, x)`.
        fn region_after(
            &self,
            t: f64,
            x: &::hybrid::State<#n>,
            mode: #enum_name,
            flipped: usize,
            direction: ::hybrid::Direction,
        ) -> ::core::option::Option<#enum_name> {
            self.region_with(t, x, ::core::option::Option::Some((mode, flipped, direction)))
        }

        #[allow(unused_mut, unused_variables, unreachable_patterns)]
        fn region_with(
            &self,
            t: f64,
            x: &::hybrid::State<#n>,
            from: ::core::option::Option<(#enum_name, usize, ::hybrid::Direction)>,
        ) -> ::core::option::Option<#enum_name> {
            let mut positive = [false; #s_count];
            #(
                positive[#region_surfaces] =
                    <Self as ::hybrid::Model<#n, #s_count>>::surface(self, #region_surfaces, t, x) >= 0.0;
            )*
            if let ::core::option::Option::Some((mode, s, d)) = from {
                match mode {
                    #(#own_sides)*
                    _ => {}
                }
                positive[s] = d == ::hybrid::Direction::Rising;
            }
            #(#tests)*
            ::core::option::Option::None
        }
    }
}

/// The parameter struct, the mode enum and their inherent items; shared by the full expansion
/// and the fallback emitted beside errors.
/// Keeps the first of the items with the same name (a model with duplicate names only reaches
/// this in the fallback, next to the error that reports the duplicate).
fn first_of<T>(items: &[T], name: impl Fn(&T) -> String) -> Vec<&T> {
    let mut seen = std::collections::HashSet::new();
    items.iter().filter(|i| seen.insert(name(i))).collect()
}

fn declarations(def: &ModelDef) -> TokenStream {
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
            pub fn state(#(#args: f64),*) -> ::hybrid::State<#n> {
                ::hybrid::State::<#n>::from([#(#args2),*])
            }

            #(#builders)*
        }
    }
}

/// The full expansion of a checked model.
pub fn expand(checked: &Checked) -> TokenStream {
    let def = checked.def;
    let name = &def.name;
    let enum_name = mode_enum(def);
    let n = def.states.len();
    let s_count = def.surfaces.len();
    let bind = bindings(def);
    let field_arms = checked
        .modes
        .iter()
        .map(|m| field_arm(&enum_name, n, def, m));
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
            derivative(&s.expr, &names).map(|d| match d {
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
    let filippov = filippov_fn(checked, n, &rates, &names);
    // Surfaces the macro cannot differentiate use the central difference; when it can
    // differentiate them all, the engine asks for nothing else (`surface < S`).
    let fallback = if rate_arms.len() == def.surfaces.len() {
        quote! { _ => f64::NAN, }
    } else {
        quote! {
            _ => ::hybrid::rate_by_difference::<Self, #n, #s_count>(self, __surface, t, __x, __f),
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
                __x: &::hybrid::State<#n>,
                __f: &::hybrid::State<#n>,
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
                __mode: #enum_name,
                __surface: usize,
                t: f64,
                __x: &::hybrid::State<#n>,
            ) -> ::core::option::Option<(#enum_name, ::hybrid::State<#n>)> {
                #bind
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
                __mode: #enum_name,
                __surface: usize,
                __direction: ::hybrid::Direction,
                t: f64,
                __x: &::hybrid::State<#n>,
            ) -> ::core::option::Option<::hybrid::State<#n>> {
                #bind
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
        impl ::hybrid::Model<#n, #s_count> for #name {
            type Mode = #enum_name;

            #[inline]
            #[allow(unused_variables, clippy::let_and_return)]
            fn field(&self, __mode: #enum_name, t: f64, __x: &::hybrid::State<#n>) -> ::hybrid::State<#n> {
                #bind
                match __mode {
                    #(#field_arms)*
                }
            }

            #[inline]
            #[allow(unused_variables, clippy::let_and_return)]
            fn surface(&self, __surface: usize, t: f64, __x: &::hybrid::State<#n>) -> f64 {
                #bind
                match __surface {
                    #(#surface_arms)*
                    // The engine asks only for `surface < S`.
                    _ => f64::NAN,
                }
            }

            #surface_rate

            #rate_derivative

            #filippov

            #[inline]
            fn watch(&self, __mode: #enum_name, __surface: usize) -> ::hybrid::Watch {
                match __mode {
                    #(#watch_arms)*
                }
            }

            #[allow(unused_variables, unused_mut, unreachable_code)]
            fn transition(
                &self,
                __mode: #enum_name,
                __surface: usize,
                __direction: ::hybrid::Direction,
                t: f64,
                __x: &::hybrid::State<#n>,
            ) -> ::hybrid::Transition<#enum_name, #n> {
                #bind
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

/// What is emitted beside the errors of a model that fails its checks: the declarations and a
/// contract implementation that is never run (the build fails), so that the user's code using
/// the model reports no follow-on errors.
pub fn fallback(def: &ModelDef) -> TokenStream {
    let name = &def.name;
    let enum_name = mode_enum(def);
    let n = def.states.len();
    let s_count = def.surfaces.len();
    if def.modes.is_empty() {
        // An enum without variants cannot stand in for the mode type: emit nothing.
        return quote! {};
    }
    let decls = declarations(def);
    quote! {
        #decls
        impl ::hybrid::Model<#n, #s_count> for #name {
            type Mode = #enum_name;
            fn field(&self, _: #enum_name, _: f64, _: &::hybrid::State<#n>) -> ::hybrid::State<#n> {
                ::core::unimplemented!("the model has errors")
            }
            fn surface(&self, _: usize, _: f64, _: &::hybrid::State<#n>) -> f64 {
                ::core::unimplemented!("the model has errors")
            }
            fn watch(&self, _: #enum_name, _: usize) -> ::hybrid::Watch {
                ::core::unimplemented!("the model has errors")
            }
            fn transition(
                &self,
                _: #enum_name,
                _: usize,
                _: ::hybrid::Direction,
                _: f64,
                _: &::hybrid::State<#n>,
            ) -> ::hybrid::Transition<#enum_name, #n> {
                ::core::unimplemented!("the model has errors")
            }
        }
    }
}
