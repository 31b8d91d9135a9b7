//! Parsing: token stream → [`ModelDef`]. Grammar (every item may carry doc comments and other
//! outer attributes):
//!
//! ```text
//! model    := attrs vis "model" Ident "{" item* "}"
//! item     := "crate" "=" Path ";"
//!           | "param" Ident ":" Type "=" Expr ";"
//!           | "state" Ident ("," Ident)* ","? ";"
//!           | "surface" Ident "=" Expr ";"
//!           | "mode" Ident ("where" cond (("," | "&&") cond)*)? "{" body* "}"
//!           | "let" Pat "=" Expr ";"
//! cond     := Ident ("<" | ">") "0"
//! body     := "let" Pat "=" Expr ";"
//!           | "d" "(" Ident ")" "=" Expr ";"
//!           | "on" Ident Ident ("if" Expr)? "=>" Ident "{" reset* "}" ("impact" "{" reset* "}")?
//!           | "zeno" Ident "=>" Ident "{" reset* "}"
//! reset    := "let" Pat "=" Expr ";" | Ident "=" Expr ";"
//! ```
//!
//! A model-level `let` is shared by every mode: [`share_bindings`] puts the model's `let`s, in
//! their order, in front of every mode's body, every reset and impact block and every guard,
//! so that the checks and the code generation see them as the mode's own. Then every
//! `sign(s)` of a declared surface becomes a name of its own ([`crate::switches::rewrite`]).

use crate::ast::*;
use syn::parse::{Parse, ParseStream};
use syn::{braced, parenthesized, Attribute, Error, Ident, Lit, Pat, Result, Token};

mod kw {
    syn::custom_keyword!(model);
    syn::custom_keyword!(param);
    syn::custom_keyword!(state);
    syn::custom_keyword!(surface);
    syn::custom_keyword!(mode);
    syn::custom_keyword!(on);
    syn::custom_keyword!(zeno);
    syn::custom_keyword!(impact);
    syn::custom_keyword!(d);
}

impl Parse for ModelDef {
    fn parse(input: ParseStream) -> Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let vis = input.parse()?;
        input.parse::<kw::model>().map_err(|e| {
            Error::new(
                e.span(),
                "expected `model Name { ... }` (optionally `pub model`)",
            )
        })?;
        let name: Ident = input.parse()?;
        let content;
        braced!(content in input);
        let mut shared = Vec::new();
        let mut def = ModelDef {
            attrs,
            vis,
            name,
            params: Vec::new(),
            states: Vec::new(),
            surfaces: Vec::new(),
            modes: Vec::new(),
            krate: None,
            switches: Vec::new(),
        };
        while !content.is_empty() {
            parse_item(&content, &mut def, &mut shared)?;
        }
        if !input.is_empty() {
            return Err(input.error("a `model!` block holds exactly one model"));
        }
        share_bindings(&mut def, &shared);
        def.switches = crate::switches::rewrite(&mut def);
        Ok(def)
    }
}

fn parse_item(input: ParseStream, def: &mut ModelDef, shared: &mut Vec<Binding>) -> Result<()> {
    let attrs = input.call(Attribute::parse_outer)?;
    let look = input.lookahead1();
    if look.peek(Token![let]) {
        if let Some(attr) = attrs.iter().find(|a| !a.path().is_ident("doc")) {
            return Err(Error::new_spanned(
                attr,
                "a model-level `let` takes only doc comments",
            ));
        }
        shared.push(parse_binding(input)?);
    } else if look.peek(Token![crate]) {
        let keyword = input.parse::<Token![crate]>()?;
        input.parse::<Token![=]>()?;
        let path = input.call(syn::Path::parse_mod_style)?;
        input.parse::<Token![;]>()?;
        if def.krate.is_some() {
            return Err(Error::new(
                keyword.span,
                "the path of the `hybrid` crate is given twice: keep one `crate = path;`",
            ));
        }
        if let Some(attr) = attrs.first() {
            return Err(Error::new_spanned(
                attr,
                "`crate = path;` takes no attributes",
            ));
        }
        def.krate = Some(path);
    } else if look.peek(kw::param) {
        input.parse::<kw::param>()?;
        let name = input.parse()?;
        input.parse::<Token![:]>()?;
        let ty = input.parse()?;
        input.parse::<Token![=]>().map_err(|e| {
            Error::new(
                e.span(),
                "every parameter needs a default: `param name: f64 = value;`",
            )
        })?;
        let default = input.parse()?;
        input.parse::<Token![;]>()?;
        def.params.push(Param {
            attrs,
            name,
            ty,
            default,
        });
    } else if look.peek(kw::state) {
        input.parse::<kw::state>()?;
        loop {
            let name: Ident = input.parse()?;
            def.states.push(StateDecl {
                attrs: attrs.clone(),
                name,
            });
            if input.peek(Token![;]) {
                break;
            }
            input.parse::<Token![,]>()?;
            if input.peek(Token![;]) {
                break;
            }
        }
        input.parse::<Token![;]>()?;
    } else if look.peek(kw::surface) {
        input.parse::<kw::surface>()?;
        let name = input.parse()?;
        input.parse::<Token![=]>()?;
        let expr = input.parse()?;
        input.parse::<Token![;]>()?;
        def.surfaces.push(SurfaceDef { attrs, name, expr });
    } else if look.peek(kw::mode) {
        input.parse::<kw::mode>()?;
        let name = input.parse()?;
        let mut region = Vec::new();
        if input.peek(Token![where]) {
            input.parse::<Token![where]>()?;
            loop {
                region.push(parse_condition(input)?);
                if input.peek(Token![,]) {
                    input.parse::<Token![,]>()?;
                } else if input.peek(Token![&&]) {
                    input.parse::<Token![&&]>()?;
                } else {
                    break;
                }
            }
        }
        let content;
        braced!(content in input);
        let mut body = Vec::new();
        while !content.is_empty() {
            body.push(parse_body_item(&content)?);
        }
        def.modes.push(ModeDef {
            attrs,
            name,
            region,
            body,
        });
    } else {
        return Err(look.error());
    }
    Ok(())
}

/// The model-level `let`s `shared`, in front of every mode's body, reset, impact block and
/// guard: each sees them as its own first bindings (after the parameters and states, before
/// its own `let`s, which may shadow them).
fn share_bindings(def: &mut ModelDef, shared: &[Binding]) {
    if shared.is_empty() {
        return;
    }
    let resets = || shared.iter().cloned().map(ResetItem::Let);
    for mode in &mut def.modes {
        let own = std::mem::take(&mut mode.body);
        mode.body = shared
            .iter()
            .cloned()
            .map(BodyItem::Let)
            .chain(own)
            .collect();
        for item in &mut mode.body {
            match item {
                BodyItem::Jump(jump) => {
                    jump.resets = resets().chain(jump.resets.drain(..)).collect();
                    if let Some(impact) = &mut jump.impact {
                        impact.items = resets().chain(impact.items.drain(..)).collect();
                    }
                    if let Some(guard) = &mut jump.guard {
                        let lets = shared.iter().map(|b| {
                            let (pat, expr) = (&b.pat, &b.expr);
                            quote::quote! { let #pat = #expr; }
                        });
                        *guard = syn::parse_quote! {{ #(#lets)* #guard }};
                    }
                }
                BodyItem::Zeno(zeno) => {
                    zeno.resets = resets().chain(zeno.resets.drain(..)).collect();
                }
                BodyItem::Let(_) | BodyItem::Derivative { .. } => {}
            }
        }
    }
}

fn parse_condition(input: ParseStream) -> Result<Condition> {
    let surface: Ident = input.parse()?;
    let start = surface.span();
    let positive = if input.peek(Token![<]) {
        input.parse::<Token![<]>()?;
        false
    } else if input.peek(Token![>]) {
        input.parse::<Token![>]>()?;
        true
    } else {
        return Err(input.error("expected `<` or `>`: a region is `surface < 0` or `surface > 0`"));
    };
    let lit: Lit = input.parse()?;
    let zero = match &lit {
        Lit::Int(i) => i.base10_digits() == "0",
        Lit::Float(f) => f.base10_parse::<f64>().is_ok_and(|v| v == 0.0),
        _ => false,
    };
    if !zero {
        return Err(Error::new(
            lit.span(),
            "a region compares a surface with 0: write `surface < 0` or `surface > 0` \
             (put any threshold into the surface's expression)",
        ));
    }
    Ok(Condition {
        surface,
        positive,
        span: start.join(lit.span()).unwrap_or(start),
    })
}

fn parse_binding(input: ParseStream) -> Result<Binding> {
    input.parse::<Token![let]>()?;
    let pat = Pat::parse_single(input)?;
    let pat = if input.peek(Token![:]) {
        let colon = input.parse::<Token![:]>()?;
        let ty: syn::Type = input.parse()?;
        Pat::Type(syn::PatType {
            attrs: Vec::new(),
            pat: Box::new(pat),
            colon_token: colon,
            ty: Box::new(ty),
        })
    } else {
        pat
    };
    input.parse::<Token![=]>()?;
    let expr = input.parse()?;
    input.parse::<Token![;]>()?;
    Ok(Binding { pat, expr })
}

fn parse_body_item(input: ParseStream) -> Result<BodyItem> {
    if input.peek(Token![let]) {
        return Ok(BodyItem::Let(parse_binding(input)?));
    }
    if input.peek(kw::d) && input.peek2(syn::token::Paren) {
        input.parse::<kw::d>()?;
        let inner;
        parenthesized!(inner in input);
        let state: Ident = inner.parse()?;
        if !inner.is_empty() {
            return Err(inner.error("expected one state name: `d(state) = expr;`"));
        }
        input.parse::<Token![=]>()?;
        let expr = input.parse()?;
        input.parse::<Token![;]>()?;
        return Ok(BodyItem::Derivative { state, expr });
    }
    if input.peek(kw::on) {
        input.parse::<kw::on>()?;
        let surface = input.parse()?;
        let direction = input.parse().map_err(|e: Error| {
            Error::new(
                e.span(),
                "expected a direction: `rising`, `falling` or `either`",
            )
        })?;
        let guard = if input.peek(Token![if]) {
            input.parse::<Token![if]>()?;
            Some(input.parse()?)
        } else {
            None
        };
        input.parse::<Token![=>]>()?;
        let target = input.parse()?;
        let resets = parse_resets(input)?;
        let impact = if input.peek(kw::impact) {
            let keyword = input.parse::<kw::impact>()?.span;
            Some(Impact {
                keyword,
                items: parse_resets(input)?,
            })
        } else {
            None
        };
        return Ok(BodyItem::Jump(JumpDef {
            surface,
            direction,
            guard,
            target,
            resets,
            impact,
        }));
    }
    if input.peek(kw::zeno) {
        input.parse::<kw::zeno>()?;
        let surface = input.parse()?;
        input.parse::<Token![=>]>()?;
        let target = input.parse()?;
        let resets = parse_resets(input)?;
        return Ok(BodyItem::Zeno(ZenoDef {
            surface,
            target,
            resets,
        }));
    }
    Err(input.error(
        "expected `d(state) = expr;`, `let`, `on surface direction => Mode { ... }` \
         or `zeno surface => Mode { ... }`",
    ))
}

fn parse_resets(input: ParseStream) -> Result<Vec<ResetItem>> {
    let content;
    braced!(content in input);
    let mut items = Vec::new();
    while !content.is_empty() {
        if content.peek(Token![let]) {
            items.push(ResetItem::Let(parse_binding(&content)?));
        } else {
            let state: Ident = content.parse()?;
            content.parse::<Token![=]>()?;
            let expr = content.parse()?;
            content.parse::<Token![;]>()?;
            items.push(ResetItem::Assign { state, expr });
        }
    }
    Ok(items)
}
