//! Semantic checks: resolves names to indices and collects every mistake as a `syn::Error`
//! spanned on the offending token, so one build reports all of them. The checks, in the order
//! [`check`] runs them, each with its reason on its function:
//!
//! | check | rejects |
//! |---|---|
//! | [`check_not_empty`] | a model without states or without modes |
//! | [`check_names`] | a name declared twice in any namespace; `t` and `__…` names |
//! | [`check_index_constants`] | states and surfaces whose `NAME` constants collide |
//! | [`check_surfaces_vary`] | a surface that reads neither a state nor `t` |
//! | [`check_mode`] | per mode: unknown surfaces in `where`, unknown, duplicate or missing derivatives; jumps on unknown surfaces, directions or modes, on the mode's own region surfaces, or unreachable behind an unguarded one; resets of unknown states or of one state twice; empty impact directions; `zeno` clauses on unknown surfaces or modes, or twice |
//! | [`check_regions_disjoint`] | two region modes whose sign patterns overlap |
//! | [`check_switches`] | `sign(..)` of anything but a declared surface, or in a surface; a switch that is also a region boundary or the surface of a jump or `zeno` clause |

use crate::ast::*;
use proc_macro2::Span;
use std::collections::HashMap;
use syn::{Error, Ident};

/// Crossing directions a jump reacts to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dir {
    Rising,
    Falling,
    Either,
}

impl Dir {
    fn overlaps(self, other: Dir) -> bool {
        self == Dir::Either || other == Dir::Either || self == other
    }
}

/// A checked model: the parsed definition plus resolved indices.
pub struct Checked<'a> {
    pub def: &'a ModelDef,
    pub modes: Vec<CheckedMode<'a>>,
}

/// A checked mode.
pub struct CheckedMode<'a> {
    pub def: &'a ModeDef,
    /// `(surface index, positive side)` of each region condition.
    pub region: Vec<(usize, bool)>,
    /// Index into the state list of every `d(state)` item, in body order.
    pub derivatives: Vec<usize>,
    pub jumps: Vec<CheckedJump<'a>>,
    pub zenos: Vec<CheckedZeno<'a>>,
}

/// A checked jump.
pub struct CheckedJump<'a> {
    pub def: &'a JumpDef,
    pub surface: usize,
    pub direction: Dir,
    pub target: usize,
    /// State index of every assignment of the reset, in order (`None` for `let`).
    pub resets: Vec<Option<usize>>,
    /// State index of every component of the impact block, likewise.
    pub impact: Option<Vec<Option<usize>>>,
}

/// A checked Zeno clause.
pub struct CheckedZeno<'a> {
    pub def: &'a ZenoDef,
    pub surface: usize,
    pub target: usize,
    pub resets: Vec<Option<usize>>,
}

/// Names the generated code uses for its own bindings.
const RESERVED: &[&str] = &["t"];

/// The associated constants the expansion generates beside the index constants of states and
/// surfaces, whose upper-case names no state or surface may take.
pub const GENERATED_CONSTANTS: &[&str] = &["STATE_NAMES", "SURFACE_NAMES", "MODES", "SWITCHES"];

struct Ctx {
    errors: Vec<Error>,
}

impl Ctx {
    fn error(&mut self, span: Span, message: impl std::fmt::Display) {
        self.errors.push(Error::new(span, message));
    }
}

/// Whether the tokens of `expr` name one of `states` or the time `t`.
fn mentions_any(expr: &syn::Expr, states: &[&Ident]) -> bool {
    fn walk(tokens: proc_macro2::TokenStream, states: &[&Ident]) -> bool {
        tokens.into_iter().any(|tree| match tree {
            proc_macro2::TokenTree::Ident(ident) => ident == "t" || states.contains(&&ident),
            proc_macro2::TokenTree::Group(group) => walk(group.stream(), states),
            _ => false,
        })
    }
    walk(quote::ToTokens::to_token_stream(expr), states)
}

fn index_of(names: &[&Ident], name: &Ident) -> Option<usize> {
    names.iter().position(|n| *n == name)
}

/// Checks `def`; on failure returns every error combined into one.
pub fn check(def: &ModelDef) -> Result<Checked<'_>, Error> {
    let mut cx = Ctx { errors: Vec::new() };
    let states: Vec<&Ident> = def.states.iter().map(|s| &s.name).collect();
    let surfaces: Vec<&Ident> = def.surfaces.iter().map(|s| &s.name).collect();
    let modes: Vec<&Ident> = def.modes.iter().map(|m| &m.name).collect();

    check_not_empty(&mut cx, def);
    check_names(&mut cx, def);
    check_index_constants(&mut cx, def);
    check_surfaces_vary(&mut cx, def, &states);
    let checked_modes: Vec<CheckedMode<'_>> = def
        .modes
        .iter()
        .map(|mode| check_mode(&mut cx, mode, &states, &surfaces, &modes))
        .collect();
    check_regions_disjoint(&mut cx, &checked_modes);
    check_switches(&mut cx, def);

    match cx.errors.into_iter().reduce(|mut a, b| {
        a.combine(b);
        a
    }) {
        Some(e) => Err(e),
        None => Ok(Checked {
            def,
            modes: checked_modes,
        }),
    }
}

/// `sign(s)` makes `s` a switch of the modes that read it ([`crate::switches`]): only a
/// declared surface has sides the mode can carry, and a surface has no mode whose sides it
/// could read. A switch's crossings flip its side in every mode, so it cannot also select
/// region modes (`where`) or guard a jump: both would give its crossings a second meaning.
fn check_switches(cx: &mut Ctx, def: &ModelDef) {
    for (span, in_surface) in crate::switches::misplaced(def) {
        if in_surface {
            cx.error(
                span,
                "a surface cannot read `sign(..)`: `sign(s)` is a mode's switch on a declared \
                 surface `s`",
            );
        } else {
            cx.error(
                span,
                "`sign(..)` takes a declared surface: `sign(name)` with `surface name = ...;` \
                 (for the sign of a number, use `f64::signum`)",
            );
        }
    }
    let is_switch = |name: &Ident| {
        def.switches
            .iter()
            .any(|&i| def.surfaces.get(i).is_some_and(|s| s.name == *name))
    };
    for mode in &def.modes {
        for c in mode.region.iter().filter(|c| is_switch(&c.surface)) {
            cx.error(
                c.span,
                format!(
                    "surface `{}` is a switch (read by `sign({0})`) and cannot also bound a \
                     region mode",
                    c.surface
                ),
            );
        }
        for item in &mode.body {
            let surface = match item {
                BodyItem::Jump(j) => &j.surface,
                BodyItem::Zeno(z) => &z.surface,
                _ => continue,
            };
            if is_switch(surface) {
                cx.error(
                    surface.span(),
                    format!(
                        "surface `{surface}` is a switch (read by `sign({surface})`) and cannot \
                         also guard a jump or a `zeno` clause"
                    ),
                );
            }
        }
    }
}

/// A model needs a state to move and a mode to move it: without either there is nothing to
/// simulate (and no mode type to generate).
fn check_not_empty(cx: &mut Ctx, def: &ModelDef) {
    if def.states.is_empty() {
        cx.error(
            def.name.span(),
            format!(
                "model `{}` declares no state: add `state name, ...;`",
                def.name
            ),
        );
    }
    if def.modes.is_empty() {
        cx.error(
            def.name.span(),
            format!(
                "model `{}` declares no mode: add `mode Name {{ ... }}`",
                def.name
            ),
        );
    }
}

/// Names are shared by every namespace (parameters, states and surfaces are all `let`
/// bindings of the generated code, modes its variants): a duplicate would shadow another, and
/// `t` (the time, except as a mode) and names beginning `__` (the generated code's own, such
/// as the crate root `__hybrid_root` of [`crate::paths`]) are reserved.
fn check_names(cx: &mut Ctx, def: &ModelDef) {
    let mut seen: HashMap<String, &'static str> = HashMap::new();
    let all = def
        .params
        .iter()
        .map(|p| (&p.name, "parameter"))
        .chain(def.states.iter().map(|s| (&s.name, "state")))
        .chain(def.surfaces.iter().map(|s| (&s.name, "surface")))
        .chain(def.modes.iter().map(|m| (&m.name, "mode")));
    for (name, kind) in all {
        let text = name.to_string();
        if (kind != "mode" && RESERVED.contains(&text.as_str())) || text.starts_with("__") {
            cx.error(
                name.span(),
                format!("`{text}` is reserved (`t` is the time): choose another {kind} name"),
            );
        }
        if let Some(previous) = seen.get(&text) {
            cx.error(
                name.span(),
                format!("duplicate name `{text}`: already declared as a {previous}"),
            );
        } else {
            seen.insert(text, kind);
        }
    }
}

/// The index constants (`NAME` for `name`) of states and surfaces must not collide with each
/// other or with the generated `STATE_NAMES`, `SURFACE_NAMES` and `MODES`.
fn check_index_constants(cx: &mut Ctx, def: &ModelDef) {
    let mut constants: HashMap<String, &Ident> = HashMap::new();
    for name in def
        .states
        .iter()
        .map(|s| &s.name)
        .chain(def.surfaces.iter().map(|s| &s.name))
    {
        let constant = name.to_string().to_uppercase();
        if GENERATED_CONSTANTS.contains(&constant.as_str()) {
            cx.error(
                name.span(),
                format!("`{name}` would shadow the generated constant `{constant}`: rename it"),
            );
        } else if let Some(other) = constants.get(&constant) {
            if *other != name {
                cx.error(
                    name.span(),
                    format!("`{name}` and `{other}` both give the index constant `{constant}`"),
                );
            }
        } else {
            constants.insert(constant, name);
        }
    }
}

/// A surface whose expression reads neither a state nor `t` is constant during a run: it never
/// changes sign, and a surface identically zero separates nothing.
fn check_surfaces_vary(cx: &mut Ctx, def: &ModelDef, states: &[&Ident]) {
    for surface in &def.surfaces {
        if !mentions_any(&surface.expr, states) {
            cx.error(
                syn::spanned::Spanned::span(&surface.expr),
                format!(
                    "surface `{}` depends on neither a state nor `t`: it is constant during a \
                     run, so it never changes sign and switches nothing",
                    surface.name
                ),
            );
        }
    }
}

/// Two region modes whose sign patterns can hold at once would claim the same region, and the
/// mode at a point would be ambiguous.
fn check_regions_disjoint(cx: &mut Ctx, checked_modes: &[CheckedMode<'_>]) {
    for (j, b) in checked_modes.iter().enumerate() {
        if b.region.is_empty() {
            continue;
        }
        for a in &checked_modes[..j] {
            if a.region.is_empty() {
                continue;
            }
            let disjoint = a
                .region
                .iter()
                .any(|(s, pos)| b.region.iter().any(|(s2, pos2)| s == s2 && pos != pos2));
            if !disjoint {
                cx.error(
                    b.def.name.span(),
                    format!(
                        "modes `{}` and `{}` claim the same sign pattern: some state satisfies \
                         both `where` clauses",
                        a.def.name, b.def.name
                    ),
                );
            }
        }
    }
}

/// The block a list of assignments comes from, for its messages.
#[derive(Clone, Copy)]
enum Block {
    Reset,
    Impact,
}

fn check_resets(cx: &mut Ctx, resets: &[ResetItem], states: &[&Ident]) -> Vec<Option<usize>> {
    check_assignments(cx, resets, states, Block::Reset)
}

/// The state index of every assignment of a reset or impact block (`None` for `let`), with an
/// error for every unknown or repeated state.
fn check_assignments(
    cx: &mut Ctx,
    resets: &[ResetItem],
    states: &[&Ident],
    block: Block,
) -> Vec<Option<usize>> {
    let mut assigned: Vec<&Ident> = Vec::new();
    let mut out = Vec::new();
    for item in resets {
        match item {
            ResetItem::Let(_) => out.push(None),
            ResetItem::Assign { state, .. } => {
                let idx = index_of(states, state);
                if idx.is_none() {
                    let message = match block {
                        Block::Reset => format!("reset of unknown state `{state}`"),
                        Block::Impact => {
                            format!("the impact direction names unknown state `{state}`")
                        }
                    };
                    cx.error(state.span(), message);
                }
                if assigned.contains(&state) {
                    let message = match block {
                        Block::Reset => format!("state `{state}` is reset twice"),
                        Block::Impact => {
                            format!("component `{state}` of the impact direction is given twice")
                        }
                    };
                    cx.error(state.span(), message);
                }
                assigned.push(state);
                out.push(idx);
            }
        }
    }
    out
}

/// The checks of one mode (the module's table), resolving its region, derivatives, jumps and
/// `zeno` clauses to indices.
fn check_mode<'a>(
    cx: &mut Ctx,
    mode: &'a ModeDef,
    states: &[&Ident],
    surfaces: &[&Ident],
    modes: &[&Ident],
) -> CheckedMode<'a> {
    let mut region = Vec::new();
    for cond in &mode.region {
        match index_of(surfaces, &cond.surface) {
            None => cx.error(
                cond.surface.span(),
                format!("`{}` in a `where` clause is not a surface", cond.surface),
            ),
            Some(s) => {
                if region.iter().any(|(r, _)| *r == s) {
                    cx.error(
                        cond.span,
                        format!(
                            "surface `{}` appears twice in this `where` clause",
                            cond.surface
                        ),
                    );
                } else {
                    region.push((s, cond.positive));
                }
            }
        }
    }

    let mut derivatives = Vec::new();
    let mut given: Vec<Option<&Ident>> = vec![None; states.len()];
    let mut jumps: Vec<CheckedJump<'a>> = Vec::new();
    let mut zenos: Vec<CheckedZeno<'a>> = Vec::new();
    for item in &mode.body {
        match item {
            BodyItem::Let(_) => {}
            BodyItem::Derivative { state, .. } => match index_of(states, state) {
                None => cx.error(
                    state.span(),
                    format!("derivative of unknown state `{state}`"),
                ),
                Some(i) => {
                    if given[i].is_some() {
                        cx.error(
                            state.span(),
                            format!(
                                "mode `{}` gives the derivative of `{state}` twice",
                                mode.name
                            ),
                        );
                    }
                    given[i] = Some(state);
                    derivatives.push(i);
                }
            },
            BodyItem::Jump(jump) => {
                let surface = index_of(surfaces, &jump.surface);
                if surface.is_none() {
                    cx.error(
                        jump.surface.span(),
                        format!("jump on unknown surface `{}`", jump.surface),
                    );
                }
                let direction = match jump.direction.to_string().as_str() {
                    "rising" => Some(Dir::Rising),
                    "falling" => Some(Dir::Falling),
                    "either" => Some(Dir::Either),
                    other => {
                        cx.error(
                            jump.direction.span(),
                            format!(
                                "unknown direction `{other}`: expected `rising`, `falling` or \
                                 `either`"
                            ),
                        );
                        None
                    }
                };
                let target = index_of(modes, &jump.target);
                if target.is_none() {
                    cx.error(
                        jump.target.span(),
                        format!("jump to unknown mode `{}`", jump.target),
                    );
                }
                let resets = check_resets(cx, &jump.resets, states);
                let impact = jump.impact.as_ref().map(|impact| {
                    let components = check_assignments(cx, &impact.items, states, Block::Impact);
                    if components.iter().all(Option::is_none) {
                        cx.error(
                            impact.keyword,
                            "an impact direction gives at least one component: \
                             `impact { velocity = 1.0; }`",
                        );
                    }
                    components
                });
                if let (Some(s), Some(d), Some(target)) = (surface, direction, target) {
                    if region.iter().any(|(r, _)| *r == s) {
                        cx.error(
                            jump.surface.span(),
                            format!(
                                "surface `{}` bounds the region of mode `{}` and cannot also \
                                 be one of its guards",
                                jump.surface, mode.name
                            ),
                        );
                    }
                    if let Some(earlier) = jumps.iter().find(|j| {
                        j.surface == s && j.def.guard.is_none() && j.direction.overlaps(d)
                    }) {
                        cx.error(
                            jump.surface.span(),
                            format!(
                                "unreachable jump: the earlier unguarded jump on `{}` ({}) \
                                 always fires first",
                                jump.surface, earlier.def.direction
                            ),
                        );
                    }
                    jumps.push(CheckedJump {
                        def: jump,
                        surface: s,
                        direction: d,
                        target,
                        resets,
                        impact,
                    });
                }
            }
            BodyItem::Zeno(zeno) => {
                let surface = index_of(surfaces, &zeno.surface);
                if surface.is_none() {
                    cx.error(
                        zeno.surface.span(),
                        format!("`zeno` on unknown surface `{}`", zeno.surface),
                    );
                }
                let target = index_of(modes, &zeno.target);
                if target.is_none() {
                    cx.error(
                        zeno.target.span(),
                        format!("`zeno` continues in unknown mode `{}`", zeno.target),
                    );
                }
                let resets = check_resets(cx, &zeno.resets, states);
                if let (Some(s), Some(target)) = (surface, target) {
                    if zenos.iter().any(|z| z.surface == s) {
                        cx.error(
                            zeno.surface.span(),
                            format!("a second `zeno` clause for surface `{}`", zeno.surface),
                        );
                    }
                    zenos.push(CheckedZeno {
                        def: zeno,
                        surface: s,
                        target,
                        resets,
                    });
                }
            }
        }
    }
    let missing: Vec<String> = states
        .iter()
        .zip(&given)
        .filter(|(_, g)| g.is_none())
        .map(|(s, _)| format!("`{s}`"))
        .collect();
    if !missing.is_empty() {
        cx.error(
            mode.name.span(),
            format!(
                "mode `{}` lacks the derivative of {}: add `d(state) = ...;`",
                mode.name,
                missing.join(", ")
            ),
        );
    }
    CheckedMode {
        def: mode,
        region,
        derivatives,
        jumps,
        zenos,
    }
}
