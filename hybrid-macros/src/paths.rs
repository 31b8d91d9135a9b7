//! The path of the `hybrid` crate in the generated code. Generated code names the crate as
//! `::__hybrid_root` (a name no model can declare: names beginning `__` are reserved), and
//! [`rebase`] replaces that root with `::hybrid`, or with the path a `crate = path;` item
//! gives, for a user who depends on the crate under another name or re-exports it.

use proc_macro2::{Group, Spacing, TokenStream, TokenTree};
use quote::ToTokens;

/// The placeholder root of every path into the crate in generated code.
const PLACEHOLDER: &str = "__hybrid_root";

/// `tokens` with every `::__hybrid_root` replaced by `root` (`::hybrid` when `None`), in
/// groups too.
pub(crate) fn rebase(tokens: TokenStream, root: Option<&syn::Path>) -> TokenStream {
    let root = match root {
        Some(path) => path.to_token_stream(),
        None => quote::quote!(::hybrid),
    };
    replace(tokens, &root)
}

fn replace(tokens: TokenStream, root: &TokenStream) -> TokenStream {
    let trees: Vec<TokenTree> = tokens.into_iter().collect();
    let mut out = Vec::with_capacity(trees.len());
    let mut i = 0;
    while i < trees.len() {
        if let [TokenTree::Punct(a), TokenTree::Punct(b), TokenTree::Ident(id), ..] = &trees[i..] {
            if a.as_char() == ':'
                && a.spacing() == Spacing::Joint
                && b.as_char() == ':'
                && id == PLACEHOLDER
            {
                out.extend(root.clone());
                i += 3;
                continue;
            }
        }
        out.push(match &trees[i] {
            TokenTree::Group(g) => {
                let mut group = Group::new(g.delimiter(), replace(g.stream(), root));
                group.set_span(g.span());
                TokenTree::Group(group)
            }
            other => other.clone(),
        });
        i += 1;
    }
    out.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_placeholder_root_becomes_the_given_path_inside_groups_too() {
        let generated = quote::quote!(impl ::__hybrid_root::Model<2, 1> for X {
            fn f(x: &::__hybrid_root::State<2>) {}
        });
        let path: syn::Path = syn::parse_quote!(::sim::hybrid);
        let text = rebase(generated.clone(), Some(&path)).to_string();
        assert!(text.contains("impl :: sim :: hybrid :: Model"), "{text}");
        assert!(text.contains("x : & :: sim :: hybrid :: State"), "{text}");
        let default = rebase(generated, None).to_string();
        assert!(default.contains("impl :: hybrid :: Model"), "{default}");
    }
}
