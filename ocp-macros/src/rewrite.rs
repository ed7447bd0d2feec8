//! Mixed `f64`/scalar arithmetic in model bodies.
//!
//! num-dual's types accept an `f64` on the right of an operator (`x * 2.0`) but not on the
//! left (`2.0 * x`), and a generic `S` knows nothing of `f64` at all except through its
//! bounds. Users write formulas as on paper, so every arithmetic operator whose operands are
//! not both literals has its operands wrapped in `lift::<S, _>(…)`, which is the identity on
//! `S` and `S::from` on plain numbers. Index expressions, casts, ranges and `powi` exponents
//! are left alone (they are integers, not scalars).

use proc_macro2::TokenStream;
use quote::quote;
use syn::visit_mut::{self, VisitMut};
use syn::{BinOp, Block, Expr, ExprBinary, Ident, Type};

/// Rewrites the arithmetic in `block` for the scalar type parameter `scalar`; `krate` is the
/// path of the `ocp` crate.
pub fn body(block: &mut Block, scalar: &Ident, krate: &syn::Path) {
    Lift { scalar, krate }.visit_block_mut(block);
}

struct Lift<'a> {
    scalar: &'a Ident,
    krate: &'a syn::Path,
}

impl Lift<'_> {
    fn lift(&self, mut e: &Expr) -> Expr {
        // `lift((a + b))` would warn about the parentheses.
        while let Expr::Paren(p) = e {
            e = &p.expr;
        }
        let (s, krate) = (self.scalar, self.krate);
        let tokens: TokenStream = quote!(#krate::__private::lift::<#s, _>(#e));
        Expr::Verbatim(tokens)
    }
}

fn is_arithmetic(op: &BinOp) -> bool {
    matches!(
        op,
        BinOp::Add(_) | BinOp::Sub(_) | BinOp::Mul(_) | BinOp::Div(_)
    )
}

fn is_compound(op: &BinOp) -> bool {
    matches!(
        op,
        BinOp::AddAssign(_) | BinOp::SubAssign(_) | BinOp::MulAssign(_) | BinOp::DivAssign(_)
    )
}

/// A numeric literal, possibly negated, parenthesised, or combined with other literals.
fn is_constant(e: &Expr) -> bool {
    match e {
        Expr::Lit(l) => matches!(l.lit, syn::Lit::Int(_) | syn::Lit::Float(_)),
        Expr::Unary(u) => matches!(u.op, syn::UnOp::Neg(_)) && is_constant(&u.expr),
        Expr::Paren(p) => is_constant(&p.expr),
        Expr::Group(g) => is_constant(&g.expr),
        Expr::Binary(b) => is_arithmetic(&b.op) && is_constant(&b.left) && is_constant(&b.right),
        _ => false,
    }
}

/// A constant with a floating-point literal in it.
fn is_float_constant(e: &Expr) -> bool {
    fn has_float(e: &Expr) -> bool {
        match e {
            Expr::Lit(l) => matches!(l.lit, syn::Lit::Float(_)),
            Expr::Unary(u) => has_float(&u.expr),
            Expr::Paren(p) => has_float(&p.expr),
            Expr::Group(g) => has_float(&g.expr),
            Expr::Binary(b) => has_float(&b.left) || has_float(&b.right),
            _ => false,
        }
    }
    is_constant(e) && has_float(e)
}

impl VisitMut for Lift<'_> {
    fn visit_expr_mut(&mut self, e: &mut Expr) {
        match e {
            // Integer contexts: leave alone.
            Expr::Index(ix) => {
                self.visit_expr_mut(&mut ix.expr);
            }
            Expr::Cast(_) | Expr::Range(_) | Expr::Repeat(_) | Expr::Macro(_) => {}
            Expr::MethodCall(m) if m.method == "powi" => {
                self.visit_expr_mut(&mut m.receiver);
            }
            Expr::Binary(ExprBinary {
                left, op, right, ..
            }) if is_arithmetic(op) => {
                self.visit_expr_mut(left);
                self.visit_expr_mut(right);
                if !(is_constant(left) && is_constant(right)) {
                    **left = self.lift(left);
                    **right = self.lift(right);
                }
            }
            Expr::Binary(ExprBinary {
                op, right, left, ..
            }) if is_compound(op) => {
                self.visit_expr_mut(left);
                self.visit_expr_mut(right);
                **right = self.lift(right);
            }
            _ => visit_mut::visit_expr_mut(self, e),
        }
    }

    /// `let mut acc = 0.0;` makes `acc` a scalar, so that `acc += x * y` type-checks.
    fn visit_local_mut(&mut self, local: &mut syn::Local) {
        visit_mut::visit_local_mut(self, local);
        let untyped = !matches!(local.pat, syn::Pat::Type(_));
        if let Some(init) = &mut local.init {
            if untyped && init.diverge.is_none() && is_float_constant(&init.expr) {
                *init.expr = self.lift(&init.expr);
            }
        }
    }

    // Types (array lengths) are not arithmetic on scalars.
    fn visit_type_mut(&mut self, _: &mut Type) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::ToTokens;

    fn rewritten(body: &str) -> String {
        let mut block: Block = syn::parse_str(body).unwrap();
        let s: Ident = syn::parse_str("S").unwrap();
        let krate: syn::Path = syn::parse_str("::ocp").unwrap();
        super::body(&mut block, &s, &krate);
        block
            .to_token_stream()
            .to_string()
            .replace(":: ocp :: __private :: lift :: < S , _ >", "L")
    }

    #[test]
    fn operands_of_arithmetic_are_lifted() {
        assert_eq!(rewritten("{ 2.0 * x }"), "{ L (2.0) * L (x) }");
        assert_eq!(
            rewritten("{ -self.mu / (r * r) }"),
            "{ L (- self . mu) / L (L (r) * L (r)) }"
        );
    }

    #[test]
    fn integer_contexts_and_constants_are_left_alone() {
        // Index expressions, `powi` exponents, casts and constant folds stay as written.
        assert_eq!(rewritten("{ q[i + 1] }"), "{ q [i + 1] }");
        assert_eq!(rewritten("{ x.powi(n - 1) }"), "{ x . powi (n - 1) }");
        assert_eq!(rewritten("{ (n + 1) as f64 }"), "{ (n + 1) as f64 }");
        assert_eq!(
            rewritten("{ x.powf(1.0 / 3.0) }"),
            "{ x . powf (1.0 / 3.0) }"
        );
    }

    #[test]
    fn float_accumulators_become_scalars() {
        assert_eq!(
            rewritten("{ let mut acc = 0.0; acc += x * y; }"),
            "{ let mut acc = L (0.0) ; acc += L (L (x) * L (y)) ; }"
        );
        // An explicitly typed local keeps its type.
        assert_eq!(
            rewritten("{ let k: f64 = 0.5; }"),
            "{ let k : f64 = 0.5 ; }"
        );
    }
}
