//! What a model function's body reads of its array arguments, component by component.
//!
//! The derivatives are taken on dual numbers with one variable per component that the function
//! reads: a cyclic coordinate (the angle of a central-force problem, the position of a cart on
//! its rail) that a function never looks at costs nothing. The analysis is syntactic and
//! conservative: a component counts as read unless the argument is only ever used as
//!
//! - `q[0]`, `q[1]`, … (integer literal indices), or
//! - `let [a, _b, _] = q;` at the top of the body (identifiers or `_`), where a component is
//!   read when its binding is mentioned anywhere else in the body,
//!
//! or destructured in the signature (`[r, _phi]: [S; 2]`). Anything else (`q` passed to a
//! helper, iterated, indexed by a variable, shadowed, inside a macro other than as `q[k]`) reads
//! every component.

use std::collections::BTreeSet;

use proc_macro2::{Delimiter, TokenStream, TokenTree};
use quote::ToTokens;
use syn::{Expr, Lit, Pat, Stmt};

use crate::ir::Reads;

/// What `body` reads of the argument `arg` (a missing argument counts as read in full).
pub fn reads(body: &syn::Block, arg: Option<&syn::PatType>) -> Reads {
    let Some(arg) = arg else {
        return Reads::All;
    };
    match &*arg.pat {
        Pat::Wild(_) => Reads::Components(BTreeSet::new()),
        Pat::Ident(p) if p.subpat.is_none() => by_name(body, &p.ident.to_string()),
        Pat::Slice(s) => match element_names(&s.elems) {
            Some(names) => {
                let tokens = body.to_token_stream();
                let read = names.iter().enumerate().filter(|(_, n)| {
                    n.as_ref()
                        .is_some_and(|n| count_mentions(tokens.clone(), n) > 0)
                });
                Reads::Components(read.map(|(i, _)| i).collect())
            }
            None => Reads::All,
        },
        _ => Reads::All,
    }
}

/// The reads of an argument bound to `name`: literal indices anywhere in the body, and the
/// bindings of top-level `let [..] = name;` statements that the body mentions.
fn by_name(body: &syn::Block, name: &str) -> Reads {
    let mut read = BTreeSet::new();
    let whole = body.to_token_stream();
    let mut rest = TokenStream::new();
    for stmt in &body.stmts {
        match destructuring(stmt, name) {
            Some(names) => {
                for (i, n) in names.iter().enumerate() {
                    // One mention is the pattern itself.
                    if n.as_ref()
                        .is_some_and(|n| count_mentions(whole.clone(), n) > 1)
                    {
                        read.insert(i);
                    }
                }
            }
            None => stmt.to_tokens(&mut rest),
        }
    }
    if literal_indices(rest, name, &mut read) {
        Reads::Components(read)
    } else {
        Reads::All
    }
}

/// The element names of `let [a, _, c] = name;` (`None` for `_`), when `stmt` is one.
fn destructuring(stmt: &Stmt, name: &str) -> Option<Vec<Option<String>>> {
    let Stmt::Local(local) = stmt else {
        return None;
    };
    let init = local.init.as_ref()?;
    if init.diverge.is_some() || !is_path_to(&init.expr, name) {
        return None;
    }
    let pat = match &local.pat {
        Pat::Type(t) => &*t.pat,
        p => p,
    };
    match pat {
        Pat::Slice(s) => element_names(&s.elems),
        _ => None,
    }
}

fn is_path_to(expr: &Expr, name: &str) -> bool {
    matches!(expr, Expr::Path(p) if p.qself.is_none() && p.path.is_ident(name))
}

/// `Some(name)` per identifier element and `None` per `_`; `None` overall for any other
/// element (a rest pattern, a nested pattern, `ref`, a subpattern).
fn element_names<'a>(elems: impl IntoIterator<Item = &'a Pat>) -> Option<Vec<Option<String>>> {
    elems
        .into_iter()
        .map(|p| match p {
            Pat::Ident(i) if i.subpat.is_none() && i.by_ref.is_none() => {
                Some(Some(i.ident.to_string()))
            }
            Pat::Wild(_) => Some(None),
            _ => None,
        })
        .collect()
}

/// Adds to `read` the index of every `name[k]` (integer literal `k`) in `tokens`; `false` if
/// `name` occurs in any other form.
fn literal_indices(tokens: TokenStream, name: &str, read: &mut BTreeSet<usize>) -> bool {
    let tokens: Vec<TokenTree> = tokens.into_iter().collect();
    for (i, t) in tokens.iter().enumerate() {
        match t {
            TokenTree::Ident(id) if id == name => match tokens.get(i + 1).and_then(index_of) {
                Some(k) => {
                    read.insert(k);
                }
                None => return false,
            },
            TokenTree::Group(g) if !literal_indices(g.stream(), name, read) => return false,
            _ => {}
        }
    }
    true
}

/// `k` when `t` is `[k]` with an integer literal `k`.
fn index_of(t: &TokenTree) -> Option<usize> {
    let TokenTree::Group(g) = t else {
        return None;
    };
    if g.delimiter() != Delimiter::Bracket {
        return None;
    }
    match syn::parse2::<Lit>(g.stream()).ok()? {
        Lit::Int(k) => k.base10_parse().ok(),
        _ => None,
    }
}

/// How often `name` occurs as an identifier in `tokens`.
fn count_mentions(tokens: TokenStream, name: &str) -> usize {
    tokens
        .into_iter()
        .map(|t| match t {
            TokenTree::Ident(i) => usize::from(i == name),
            TokenTree::Group(g) => count_mentions(g.stream(), name),
            _ => 0,
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reads_of(sig_arg: &str, body: &str) -> Reads {
        let f: syn::ItemFn = syn::parse_str(&format!("fn f({sig_arg}) {body}")).unwrap();
        let syn::FnArg::Typed(arg) = &f.sig.inputs[0] else {
            panic!()
        };
        reads(&f.block, Some(arg))
    }

    fn components(r: &[usize]) -> Reads {
        Reads::Components(r.iter().copied().collect())
    }

    #[test]
    fn destructured_and_indexed_components() {
        let polar = "{ let [r, _phi] = q; r * r }";
        assert_eq!(reads_of("q: [S; 2]", polar), components(&[0]));
        let used_underscore = "{ let [r, _phi] = q; r * _phi }";
        assert_eq!(reads_of("q: [S; 2]", used_underscore), components(&[0, 1]));
        assert_eq!(
            reads_of("q: [S; 3]", "{ q[2].sin() + q[0] }"),
            components(&[0, 2])
        );
        assert_eq!(reads_of("[a, _b]: [S; 2]", "{ a }"), components(&[0]));
        assert_eq!(reads_of("_: [S; 2]", "{ 1.0 }"), components(&[]));
        assert_eq!(reads_of("v: [S; 2]", "{ S::zero() }"), components(&[]));
    }

    #[test]
    fn anything_else_reads_everything() {
        for body in [
            "{ helper(q) }",
            "{ q[i] }",
            "{ q.iter().sum() }",
            "{ let [a, ..] = q; a }",
            "{ let q = [q[1], q[0]]; q[0] }",
            "{ let x = { let [a, _] = q; a }; x }",
            "{ foo!(q) }",
        ] {
            assert_eq!(reads_of("q: [S; 2]", body), Reads::All, "{body}");
        }
        assert_eq!(reads_of("mut q: [S; 2]", "{ q[0] }"), components(&[0]));
        // A field of the same name only adds a component: still a superset.
        assert_eq!(
            reads_of("q: [S; 2]", "{ self.q[0] + q[1] }"),
            components(&[0, 1])
        );
        assert_eq!(reads_of("q @ [a, _]: [S; 2]", "{ a }"), Reads::All);
    }
}
