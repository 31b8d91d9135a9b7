//! Exact rates of switching functions: the derivative of a surface's expression along the
//! flow, `dh/dt = ∂h/∂t + Σ ∂h/∂xᵢ fᵢ`, by symbolic differentiation of the expression.
//!
//! Supported: literals, states (`D xᵢ = fᵢ`), parameters (`D p = 0`), the time (`D t = 1`),
//! parentheses, unary minus, `+ − * /`, and the methods `sin cos tan exp ln sqrt abs`,
//! `powi(n)`, `powf(c)` (constant `c`) and `sin_cos().0 / .1`; and, so that rates can be
//! differentiated again, `signum` (`D = 0` where it is differentiable) and casts of constants.
//! Anything else (a call of a user function, a block, a `let`) makes the surface fall back to
//! the engine's central difference.

use super::{Kind, Node, Op};
use proc_macro2::TokenStream;
use quote::quote;
use syn::visit::Visit;
use syn::{Expr, Ident};

/// A derivative, with the common cases kept symbolic so the generated code stays small.
#[derive(Clone)]
pub enum Deriv {
    Zero,
    Expr(TokenStream),
}

/// What names mean inside an expression, and the direction the derivative is taken in.
pub struct Names<'a> {
    pub states: &'a [&'a Ident],
    pub params: &'a [&'a Ident],
    /// `D xᵢ`, the direction's component `i` (`__f[i]` for a rate along `__f`); `None` when
    /// the states are held (`D xᵢ = 0`).
    pub along: Option<&'a dyn Fn(usize) -> TokenStream>,
    /// `D t`: `Some(1.0)` for a rate `dh/dt` along the flow, `None` when the time is held
    /// (`D t = 0`, the gradient part `∇h · f` alone).
    pub time: Option<TokenStream>,
    /// `D sign(s)` of a switch, from the name that stands for `sign(s)`
    /// ([`crate::switches::sign_ident`]); `None` when the signs are held (constant inside a
    /// region: the rates of the flow).
    pub signs: Option<&'a dyn Fn(&Ident) -> TokenStream>,
    /// Names bound by `let` in scope, innermost last, each with its derivative (`None`: one
    /// the differentiator could not form, which makes every expression naming it opaque).
    pub locals: &'a [(Ident, Option<Deriv>)],
}

impl<'a> Names<'a> {
    /// The names of a surface expression (no locals), differentiated along `along` with the
    /// time advancing at rate `time` and the signs held.
    pub fn of_surface(
        states: &'a [&'a Ident],
        params: &'a [&'a Ident],
        along: &'a dyn Fn(usize) -> TokenStream,
        time: Option<TokenStream>,
    ) -> Self {
        Names {
            states,
            params,
            along: Some(along),
            time,
            signs: None,
            locals: &[],
        }
    }

    /// Whether `name`, bare, is constant in the direction: a parameter, a held state, time or
    /// sign, or a local whose derivative is zero (an unknown name is not).
    fn is_constant_name(&self, name: &Ident) -> bool {
        if let Some((_, d)) = self.locals.iter().rev().find(|(n, _)| n == name) {
            return matches!(d, Some(Deriv::Zero));
        }
        if self.states.contains(&name) {
            return self.along.is_none();
        }
        if crate::switches::is_sign_ident(name) {
            return self.signs.is_none();
        }
        if name == "t" {
            return self.time.is_none();
        }
        self.params.contains(&name)
    }
}

/// Finds a name in an expression that is not constant in the direction of [`Names`] (or a
/// macro, whose tokens are not read): see [`names_nothing_varying`].
struct Varying<'n, 'a> {
    names: &'n Names<'a>,
    found: bool,
}

impl<'ast> Visit<'ast> for Varying<'_, '_> {
    fn visit_expr(&mut self, e: &'ast Expr) {
        match e {
            Expr::Path(p) if p.qself.is_none() => {
                if let Some(name) = p.path.get_ident() {
                    self.found |= !self.names.is_constant_name(name);
                }
            }
            Expr::Call(call) => {
                // A function named by a path is an item, not a value of the model (its
                // arguments are), unless a `let` bound the name (a closure).
                match &*call.func {
                    Expr::Path(f) if f.qself.is_none() => {
                        if let Some(name) = f.path.get_ident() {
                            let local = self.names.locals.iter().any(|(n, _)| n == name);
                            self.found |= local && !self.names.is_constant_name(name);
                        }
                    }
                    func => self.visit_expr(func),
                }
                for arg in &call.args {
                    self.visit_expr(arg);
                }
            }
            _ => syn::visit::visit_expr(self, e),
        }
    }

    /// A macro's tokens are not read (an expression's `m!(..)` and a block's `m! { .. }`).
    fn visit_macro(&mut self, _: &'ast syn::Macro) {
        self.found = true;
    }
}

/// Whether `e` names nothing that varies in the direction of `names` (no moving state, time
/// or sign, no local of nonzero or unknown derivative, no unknown name, no macro): then it is
/// constant whatever it calls, since a model's expressions are functions of their values.
fn names_nothing_varying(e: &Expr, names: &Names) -> bool {
    let mut v = Varying {
        names,
        found: false,
    };
    v.visit_expr(e);
    !v.found
}

/// The direction `__f`, the field value of a rate `dh/dt|f`.
pub fn along_f(i: usize) -> TokenStream {
    quote! { __f[#i] }
}

fn tokens(d: Deriv) -> TokenStream {
    match d {
        Deriv::Zero => quote! { 0.0 },
        Deriv::Expr(t) => t,
    }
}

fn is_constant(e: &Node, names: &Names) -> bool {
    matches!(derivative(e, names), Some(Deriv::Zero))
}

/// `D e` of an expression ([`derivative`] of its [`Node`]).
pub fn derivative_of(e: &Expr, names: &Names) -> Option<Deriv> {
    derivative(&Node::new(e), names)
}

/// `D e`, or `None` when `e` is outside the supported forms.
pub fn derivative(e: &Node, names: &Names) -> Option<Deriv> {
    Some(match &e.kind {
        Kind::Float(_) | Kind::Int(_) => Deriv::Zero,
        Kind::Name(ident) => {
            let ident = *ident;
            if let Some((_, d)) = names.locals.iter().rev().find(|(name, _)| name == ident) {
                d.clone()?
            } else if let Some(i) = names.states.iter().position(|s| *s == ident) {
                match names.along {
                    Some(along) => Deriv::Expr(along(i)),
                    None => Deriv::Zero,
                }
            } else if crate::switches::is_sign_ident(ident) {
                // A switch's sign: constant inside its region, unless the signs move.
                match names.signs {
                    Some(d) => Deriv::Expr(d(ident)),
                    None => Deriv::Zero,
                }
            } else if names.params.contains(&ident) {
                Deriv::Zero
            } else if ident == "t" {
                match &names.time {
                    Some(d) => Deriv::Expr(d.clone()),
                    None => Deriv::Zero,
                }
            } else {
                return None;
            }
        }
        Kind::Paren(inner) | Kind::Group(inner) => derivative(inner, names)?,
        Kind::Neg(inner) => match derivative(inner, names)? {
            Deriv::Zero => Deriv::Zero,
            Deriv::Expr(d) => Deriv::Expr(quote! { (-(#d)) }),
        },
        Kind::Binary(op, l, r) => binary(*op, l, r, names)?,
        // `(n) as f64` of a constant (the factor of `powi`'s derivative).
        Kind::Cast(inner) if is_constant(inner, names) => Deriv::Zero,
        Kind::Method {
            method,
            receiver,
            args,
            part,
        } => self::method(method, receiver, args, *part, names)?,
        // Beyond the supported forms, an expression naming nothing that varies is constant.
        Kind::Cast(_) | Kind::Opaque if names_nothing_varying(e.source, names) => Deriv::Zero,
        Kind::Cast(_) | Kind::Opaque => return None,
    })
}

fn binary(op: Op, l: &Node, r: &Node, names: &Names) -> Option<Deriv> {
    let (dl, dr) = (derivative(l, names)?, derivative(r, names)?);
    let (l, r) = (l.source, r.source);
    Some(match op {
        Op::Add | Op::Sub => {
            let minus = op == Op::Sub;
            match (dl, dr) {
                (Deriv::Zero, Deriv::Zero) => Deriv::Zero,
                (d, Deriv::Zero) => d,
                (Deriv::Zero, Deriv::Expr(d)) if minus => Deriv::Expr(quote! { (-(#d)) }),
                (Deriv::Zero, d) => d,
                (Deriv::Expr(a), Deriv::Expr(c)) if minus => Deriv::Expr(quote! { (#a - #c) }),
                (Deriv::Expr(a), Deriv::Expr(c)) => Deriv::Expr(quote! { (#a + #c) }),
            }
        }
        Op::Mul => match (dl, dr) {
            (Deriv::Zero, Deriv::Zero) => Deriv::Zero,
            (Deriv::Expr(a), Deriv::Zero) => Deriv::Expr(quote! { (#a * (#r)) }),
            (Deriv::Zero, Deriv::Expr(c)) => Deriv::Expr(quote! { ((#l) * #c) }),
            (Deriv::Expr(a), Deriv::Expr(c)) => Deriv::Expr(quote! { (#a * (#r) + (#l) * #c) }),
        },
        Op::Div => match (dl, dr) {
            (Deriv::Zero, Deriv::Zero) => Deriv::Zero,
            (Deriv::Expr(a), Deriv::Zero) => Deriv::Expr(quote! { (#a / (#r)) }),
            (dl, Deriv::Expr(c)) => {
                let a = tokens(dl);
                Deriv::Expr(quote! { ((#a * (#r) - (#l) * #c) / ((#r) * (#r))) })
            }
        },
    })
}

/// `D receiver.method(args)`; `part` selects `.0`/`.1` of `sin_cos`.
fn method(
    method: &Ident,
    receiver: &Node,
    args: &[Node],
    part: Option<u32>,
    names: &Names,
) -> Option<Deriv> {
    let a = receiver.source;
    let da = match derivative(receiver, names)? {
        Deriv::Zero => {
            // A constant receiver: constant result if the arguments are constant too.
            return args
                .iter()
                .all(|x| is_constant(x, names))
                .then_some(Deriv::Zero);
        }
        Deriv::Expr(d) => d,
    };
    let name = method.to_string();
    if name == "signum" && args.is_empty() && part.is_none() {
        // Piecewise constant: zero wherever it is differentiable along the flow (`abs`'s
        // derivative). In the signs it is a step of what it reads, not affine: none.
        return names.signs.is_none().then_some(Deriv::Zero);
    }
    let outer = match (name.as_str(), args.len(), part) {
        ("sin", 0, None) => quote! { (#a).cos() },
        ("cos", 0, None) => quote! { (-(#a).sin()) },
        ("tan", 0, None) => quote! { (1.0 / ((#a).cos() * (#a).cos())) },
        ("exp", 0, None) => quote! { (#a).exp() },
        ("ln", 0, None) => quote! { (1.0 / (#a)) },
        ("sqrt", 0, None) => quote! { (0.5 / (#a).sqrt()) },
        ("abs", 0, None) => quote! { (#a).signum() },
        ("sin_cos", 0, Some(0)) => quote! { (#a).sin_cos().1 },
        ("sin_cos", 0, Some(1)) => quote! { (-(#a).sin_cos().0) },
        ("powi", 1, None) => {
            if !is_constant(&args[0], names) {
                return None;
            }
            let n = args[0].source;
            quote! { (((#n) as f64) * (#a).powi((#n) - 1)) }
        }
        ("powf", 1, None) => {
            if !is_constant(&args[0], names) {
                return None;
            }
            let c = args[0].source;
            quote! { ((#c) * (#a).powf((#c) - 1.0)) }
        }
        _ => return None,
    };
    Some(Deriv::Expr(quote! { (#outer * #da) }))
}

#[cfg(test)]
mod tests {
    //! The derivative is checked by value: a small evaluator of the supported forms (written
    //! here, independent of the generated code) evaluates both `h` and the emitted `D h` at a
    //! point, and `D h` must match the central difference of `h` along the direction.
    use super::*;
    use std::collections::HashMap;
    use syn::{parse_quote, BinOp, Lit, Member};

    /// The value of `e` with the names bound in `env` (`__f[i]` as `__f{i}`).
    fn eval(e: &Expr, env: &HashMap<String, f64>) -> f64 {
        match e {
            Expr::Lit(l) => match &l.lit {
                Lit::Float(f) => f.base10_parse().unwrap(),
                Lit::Int(i) => i.base10_parse::<i64>().unwrap() as f64,
                _ => panic!("literal"),
            },
            Expr::Path(p) => env[&p.path.get_ident().unwrap().to_string()],
            Expr::Paren(p) => eval(&p.expr, env),
            Expr::Group(g) => eval(&g.expr, env),
            Expr::Unary(u) => -eval(&u.expr, env),
            Expr::Cast(c) => eval(&c.expr, env),
            Expr::Index(i) => {
                let Expr::Lit(syn::ExprLit {
                    lit: Lit::Int(k), ..
                }) = &*i.index
                else {
                    panic!("index")
                };
                env[&format!("__f{}", k.base10_parse::<usize>().unwrap())]
            }
            Expr::Binary(b) => {
                let (l, r) = (eval(&b.left, env), eval(&b.right, env));
                match b.op {
                    BinOp::Add(_) => l + r,
                    BinOp::Sub(_) => l - r,
                    BinOp::Mul(_) => l * r,
                    BinOp::Div(_) => l / r,
                    _ => panic!("operator"),
                }
            }
            Expr::Field(f) => {
                let Expr::MethodCall(m) = &*f.base else {
                    panic!("field")
                };
                let (s, c) = eval(&m.receiver, env).sin_cos();
                match &f.member {
                    Member::Unnamed(i) if i.index == 0 => s,
                    _ => c,
                }
            }
            Expr::MethodCall(m) => {
                let a = eval(&m.receiver, env);
                let arg = |k: usize| eval(&m.args[k], env);
                match m.method.to_string().as_str() {
                    "sin" => a.sin(),
                    "cos" => a.cos(),
                    "tan" => a.tan(),
                    "exp" => a.exp(),
                    "ln" => a.ln(),
                    "sqrt" => a.sqrt(),
                    "abs" => a.abs(),
                    "signum" => a.signum(),
                    "powi" => a.powi(arg(0) as i32),
                    "powf" => a.powf(arg(0)),
                    other => panic!("method {other}"),
                }
            }
            other => panic!("unsupported {}", quote!(#other)),
        }
    }

    /// `D h` along `f = (0.7, −1.3)` with `D t = 1`, by the differentiator and by the central
    /// difference of `h` (step `10⁻⁵`, truncation `~10⁻¹⁰` for these smooth `h`), at
    /// `x = 0.8, y = 1.9, t = 0.4, p = 2.5`.
    fn check(h: Expr) {
        let (x, y): (Ident, Ident) = (parse_quote!(x), parse_quote!(y));
        let p: Ident = parse_quote!(p);
        let states = [&x, &y];
        let params = [&p];
        let along = along_f;
        let names = Names::of_surface(&states, &params, &along, Some(quote!(1.0)));
        let d = match derivative_of(&h, &names).expect("supported") {
            Deriv::Zero => quote!(0.0),
            Deriv::Expr(t) => t,
        };
        let d: Expr = syn::parse2(d).expect("the derivative parses");
        let f = [0.7, -1.3];
        let at = |s: f64| {
            HashMap::from([
                ("x".to_string(), 0.8 + s * f[0]),
                ("y".to_string(), 1.9 + s * f[1]),
                ("t".to_string(), 0.4 + s),
                ("p".to_string(), 2.5),
                ("__f0".to_string(), f[0]),
                ("__f1".to_string(), f[1]),
            ])
        };
        let eps = 1e-5;
        let difference = (eval(&h, &at(eps)) - eval(&h, &at(-eps))) / (2.0 * eps);
        let exact = eval(&d, &at(0.0));
        assert!(
            (exact - difference).abs() <= 1e-8 * (1.0 + difference.abs()),
            "{}: {exact} against {difference}",
            quote!(#h)
        );
    }

    #[test]
    fn rates_of_the_supported_forms_match_the_difference_of_the_value() {
        check(parse_quote!(x * y - p));
        check(parse_quote!(-x + t * p));
        check(parse_quote!(x / (1.0 + y * y)));
        check(parse_quote!(p / x - y / p));
        check(parse_quote!((x * t).sin() + y.cos() * x.tan()));
        check(parse_quote!(x.exp() * y.ln()));
        check(parse_quote!((x * x + y * y).sqrt() - 1.0));
        check(parse_quote!(x.powi(3) - y.powf(2.5)));
        check(parse_quote!((x - y).abs() * y));
        check(parse_quote!(x.sin_cos().0 * (y * t).sin_cos().1));
        check(parse_quote!(y.signum() * x + ((2) as f64) * t));
    }

    #[test]
    fn constants_have_no_rate_and_unknown_forms_none() {
        let x: Ident = parse_quote!(x);
        let p: Ident = parse_quote!(p);
        let (states, params) = ([&x], [&p]);
        let along = along_f;
        let flow = Names::of_surface(&states, &params, &along, Some(quote!(1.0)));
        let frozen = Names::of_surface(&states, &params, &along, None);
        let is_zero = |e: Expr, n: &Names| matches!(derivative_of(&e, n), Some(Deriv::Zero));
        assert!(is_zero(parse_quote!(p * 2.0 + p.sin()), &flow));
        // With the time held, `t` is a constant.
        assert!(is_zero(parse_quote!(t * p), &frozen));
        assert!(!is_zero(parse_quote!(t * p), &flow));
        // A user function, an unknown name, a non-constant exponent: no symbolic rate.
        assert!(derivative_of(&parse_quote!(f(x)), &flow).is_none());
        assert!(derivative_of(&parse_quote!(x + q), &flow).is_none());
        assert!(derivative_of(&parse_quote!(x.powi(x as i32)), &flow).is_none());
        // A call that names nothing varying is constant; a macro is never read.
        assert!(is_zero(parse_quote!(f(p, t)), &frozen));
        assert!(is_zero(parse_quote!(p * g(p.sin())), &flow));
        assert!(derivative_of(&parse_quote!(f(p, t)), &flow).is_none());
        assert!(derivative_of(&parse_quote!(m!(p)), &frozen).is_none());
        assert!(derivative_of(
            &parse_quote!({
                m! { p }
            }),
            &frozen
        )
        .is_none());
        // A closure bound by `let` is a local, not an item: its derivative decides.
        let varying = [(parse_quote!(g), None)];
        let with_closure = Names {
            locals: &varying,
            ..Names::of_surface(&states, &params, &along, None)
        };
        assert!(derivative_of(&parse_quote!(g(p)), &with_closure).is_none());
        let constant = [(parse_quote!(g), Some(Deriv::Zero))];
        let with_constant = Names {
            locals: &constant,
            ..Names::of_surface(&states, &params, &along, None)
        };
        assert!(is_zero(parse_quote!(g(p)), &with_constant));
    }

    #[test]
    fn in_the_signs_only_the_terms_a_sign_enters_are_differentiated() {
        let x: Ident = parse_quote!(x);
        let p: Ident = parse_quote!(p);
        let (states, params) = ([&x], [&p]);
        let dsign = |_: &Ident| quote!(__ds);
        let signs = Names {
            states: &states,
            params: &params,
            along: None,
            time: None,
            signs: Some(&dsign),
            locals: &[],
        };
        let d = |e: Expr| match derivative_of(&e, &signs) {
            Some(Deriv::Expr(d)) => d.to_string(),
            Some(Deriv::Zero) => "0".to_string(),
            None => "none".to_string(),
        };
        // States, time and calls of them are held; a sign moves.
        assert_eq!(d(parse_quote!(x * t + f(x).sin())), "0");
        // (As text: rustfmt would drop the parentheses of a `quote!` here.)
        assert_eq!(
            d(parse_quote!(f(x) - p * __hybrid_sign_s)),
            "(- (((p) * __ds)))"
        );
        // A function of a sign is beyond the differentiator, and so is a step of one.
        assert_eq!(d(parse_quote!(f(__hybrid_sign_s))), "none");
        assert_eq!(
            d(parse_quote!((x + 0.5 * __hybrid_sign_s).signum())),
            "none"
        );
        assert_eq!(
            d(parse_quote!(x.signum() * __hybrid_sign_s)),
            "((x . signum ()) * __ds)"
        );
    }
}
