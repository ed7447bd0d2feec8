//! The `#[ocp_system]` model compiler.
//!
//! A small compiler in three stages, one module each:
//!
//! 1. `parse.rs`: the annotated `impl` block into the typed model of `ir.rs` (which function
//!    plays which role, the shape of every argument and result, and which components of
//!    its arguments a function reads: `reads.rs`);
//! 2. `validate.rs`: the checks that need the whole model (required functions, dimensions
//!    that agree, `m ≤ d`, …), every problem a `syn::Error` at the user's span, all reported
//!    at once;
//! 3. `expand.rs`: the implementation of `ocp::System` for the model, plus the user's functions
//!    with mixed `f64`/scalar arithmetic made to type-check (`rewrite.rs`), all in one
//!    anonymous `const` block that calls the model functions through a private trait.
//!
//! After an error, `fallback.rs` emits the errors with a stub implementation so that the user
//! sees one message per mistake, not a cascade.

mod errors;
mod expand;
mod fallback;
mod ir;
mod parse;
mod reads;
mod rewrite;
mod validate;

use proc_macro::TokenStream;

/// Compiles a control system model into an implementation of `ocp::System`.
///
/// Put it on the inherent `impl` block of the model type. Recognised functions (each
/// generic over one scalar type parameter `S: Scalar`, taking `&self`):
///
/// | function | signature | meaning |
/// |---|---|---|
/// | `drift` (required) | `([t: S,] q: [S; d], v: [S; d]) -> [S; d]` | `f(t, q, q̇)` |
/// | `anchor` (required) | `([t: S,] q: [S; d]) -> [[S; m]; d]` | `ρ(t, q)`, column α = control field α |
/// | `metric` | `([t: S,] q: [S; d]) -> [[S; m]; m]` | `g(t, q)` (default: identity) |
/// | `terminal` | `(q: [S; d], v: [S; d]) -> S` | `φ(q(T), q̇(T))` (default: 0) |
/// | `terminal_constraint` | `(q: [S; d], v: [S; d]) -> [S; k]` | `ψ(q(T), q̇(T)) = 0` |
/// | `#[symmetry] fn any_name` | `(q: [S; d]) -> [S; d]` | generator `ξ(q)` of a symmetry |
/// | `#[helper] fn any_name` | anything | a helper the model functions call |
///
/// The time `t: S` is optional and comes first: a model whose drift, anchor or metric takes
/// it is non-autonomous (`System::TIME_DEPENDENT`), and the generated `System` methods
/// `drift_at`, `anchor_at`, `metric_at`, … receive the time; without it the model is
/// autonomous and the generated code does not mention time.
///
/// Inside these bodies an `f64` (literal, parameter or local) may stand on either side of
/// `+ - * /` next to a scalar: the macro rewrites arithmetic operators so that a plain number
/// next to a scalar stays a constant and other operands are lifted into `S`.
/// Integer arithmetic (loop counters, `(i + 1) % 3`, `j += 1`, indices, casts) is left as
/// written.
///
/// `#[ocp_system(crate = path::to::ocp)]` (or `crate = "…"`) names the `ocp` crate when it is
/// a dependency under another name; the generated code's paths start there.
#[proc_macro_attribute]
pub fn ocp_system(args: TokenStream, input: TokenStream) -> TokenStream {
    let args = proc_macro2::TokenStream::from(args);
    let input = proc_macro2::TokenStream::from(input);
    expand::ocp_system(args, input).into()
}
