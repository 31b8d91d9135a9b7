//! The syntax tree of a `model!` block, as parsed (names unresolved).

use proc_macro2::Span;
use syn::{Attribute, Expr, Ident, Pat, Type, Visibility};

/// `pub model Name { items }`.
pub struct ModelDef {
    pub attrs: Vec<Attribute>,
    pub vis: Visibility,
    pub name: Ident,
    pub params: Vec<Param>,
    pub states: Vec<StateDecl>,
    pub surfaces: Vec<SurfaceDef>,
    pub modes: Vec<ModeDef>,
    /// The path of the `hybrid` crate from a `crate = path;` item (`::hybrid` without one).
    pub krate: Option<syn::Path>,
    /// The switches: indices of the surfaces the modes read by `sign(..)`, increasing
    /// ([`crate::switches`]).
    pub switches: Vec<usize>,
}

/// `param name: Type = default;`
pub struct Param {
    pub attrs: Vec<Attribute>,
    pub name: Ident,
    pub ty: Type,
    pub default: Expr,
}

/// One name of `state a, b, c;`.
pub struct StateDecl {
    pub attrs: Vec<Attribute>,
    pub name: Ident,
}

/// `surface name = expr;`
pub struct SurfaceDef {
    pub attrs: Vec<Attribute>,
    pub name: Ident,
    pub expr: Expr,
}

/// `mode Name [where cond, ...] { body }`
pub struct ModeDef {
    pub attrs: Vec<Attribute>,
    pub name: Ident,
    pub region: Vec<Condition>,
    pub body: Vec<BodyItem>,
}

/// `surface < 0` or `surface > 0` in a `where` clause.
pub struct Condition {
    pub surface: Ident,
    pub positive: bool,
    pub span: Span,
}

/// An item of a mode's body.
pub enum BodyItem {
    /// `let pat = expr;`
    Let(Binding),
    /// `d(state) = expr;`
    Derivative { state: Ident, expr: Expr },
    /// `on surface direction [if guard] => Target { resets }`
    Jump(JumpDef),
    /// `zeno surface => Target { resets }`
    Zeno(ZenoDef),
}

/// `let pat = expr;`
#[derive(Clone)]
pub struct Binding {
    pub pat: Pat,
    pub expr: Expr,
}

/// A guarded jump.
pub struct JumpDef {
    pub surface: Ident,
    pub direction: Ident,
    pub guard: Option<Expr>,
    pub target: Ident,
    pub resets: Vec<ResetItem>,
    /// `impact { state = expr; … }`: the direction in which the jump changes the state.
    pub impact: Option<Impact>,
}

/// `impact { state = expr; … }` after a jump's resets: the impact direction's components
/// (the others are zero), for the contact that follows an inelastic impact.
pub struct Impact {
    pub keyword: Span,
    pub items: Vec<ResetItem>,
}

/// What happens at a Zeno point of a surface.
pub struct ZenoDef {
    pub surface: Ident,
    pub target: Ident,
    pub resets: Vec<ResetItem>,
}

/// An item of a reset block: `let pat = expr;` or `state = expr;`.
pub enum ResetItem {
    Let(Binding),
    Assign { state: Ident, expr: Expr },
}
