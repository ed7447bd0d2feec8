//! Stage 2: the checks that need the whole model. Every problem is recorded with the span of
//! the user's code; the dimensions found are returned even when something is wrong, so that
//! the fallback can emit a stub of the right size.

use crate::errors::Errors;
use crate::ir::{Dims, Model, ModelFn, Role, Shape, Spanned};

/// The largest number of degrees of freedom. A solve keeps fixed-size derivative blocks on the
/// stack (dual numbers with a Hessian in 2d variables, 4d × 4d Jacobians). Measured on a
/// decoupled double integrator with m = d and N = 10, unoptimised: at d = 10 the deepest
/// solver (single shooting) needs about 1.5 MiB, at d = 11 already 1.95 MiB of the 2 MiB of a
/// spawned thread; the full discretisation overflows a 2 MiB thread from d = 14 and the 8 MiB
/// main thread from d = 20 (optimised: d = 16 and d = 24).
pub const MAX_DOF: usize = 10;

/// Checks the model and establishes its dimensions.
pub fn model(model: &Model, errors: &mut Errors) -> Dims {
    let self_ty = &model.item.self_ty;
    for (role, present) in [(Role::Drift, &model.drift), (Role::Anchor, &model.anchor)] {
        if present.is_none() && !model.declared.contains(&role) {
            let name = if role == Role::Drift {
                "drift"
            } else {
                "anchor"
            };
            errors.error(
                self_ty,
                format!(
                    "the model has no `{name}`: add `{}` to this impl block",
                    role.signature()
                ),
            );
        }
    }

    // d: from drift's q (else from any function with a q).
    let reference = model
        .drift
        .iter()
        .chain(&model.anchor)
        .chain(&model.metric)
        .chain(&model.terminal)
        .chain(&model.terminal_constraint)
        .chain(&model.symmetries)
        .find_map(|f| {
            let q = f.args.first()?;
            match q.value {
                Shape::Vector(n) => Some((n, f.ident.to_string(), q.len_span)),
                _ => None,
            }
        });
    let (dof, source) = match reference {
        Some((n, source, span)) => {
            if n > MAX_DOF {
                errors.push(syn::Error::new(
                    span,
                    format!(
                        "ocp supports d ≤ {MAX_DOF} degrees of freedom; this model has d = {n} \
                         (the derivative code keeps second-order dual numbers in 2d variables \
                         and 4d × 4d Jacobian blocks on the stack, which would overflow a \
                         thread's stack)"
                    ),
                ));
            }
            (n, source)
        }
        None => (1, String::new()),
    };
    let d = Dim {
        n: dof,
        what: "d",
        source: format!("`q` of `{source}`"),
    };

    let mut controls = 1;
    if let Some(f) = &model.drift {
        vector_args(f, &d, errors);
        expect(
            errors,
            &f.ret,
            Shape::Vector(dof),
            &d,
            "the drift returns `[S; d]`, one acceleration per degree of freedom",
        );
    }
    if let Some(f) = &model.anchor {
        vector_args(f, &d, errors);
        match f.ret.value {
            Shape::Matrix(rows, m) => {
                if rows != dof {
                    errors.push(syn::Error::new(
                        f.ret.span,
                        format!(
                            "the anchor ρ(q) has one row per degree of freedom: expected \
                             `[[S; m]; {dof}]` (d = {dof} from {}), found {rows} rows",
                            d.source
                        ),
                    ));
                }
                if m > dof {
                    errors.push(syn::Error::new(
                        f.ret.span,
                        format!(
                            "more controls than degrees of freedom: the anchor has m = {m} \
                             columns but d = {dof}; the method needs m ≤ d"
                        ),
                    ));
                }
                controls = m;
            }
            Shape::Vector(_) | Shape::Scalar => errors.push(syn::Error::new(
                f.ret.span,
                format!(
                    "the anchor ρ(q) is a d × m matrix `[[S; m]; {dof}]` (column α is control \
                     field α); with one control write `[[S; 1]; {dof}]`"
                ),
            )),
        }
    }
    let m = Dim {
        n: controls,
        what: "m",
        source: "the columns of `anchor`".to_string(),
    };
    if let Some(f) = &model.metric {
        vector_args(f, &d, errors);
        if f.ret.value != Shape::Matrix(controls, controls) {
            errors.push(syn::Error::new(
                f.ret.span,
                format!(
                    "the metric g(q) is m × m: expected `[[S; {controls}]; {controls}]` (m = \
                     {controls} from {}), found `{}`",
                    m.source,
                    f.ret.value.describe()
                ),
            ));
        }
    }
    if let Some(f) = &model.terminal {
        vector_args(f, &d, errors);
        if f.ret.value != Shape::Scalar {
            errors.push(syn::Error::new(
                f.ret.span,
                format!(
                    "the terminal cost φ(q, v) returns a scalar `{}`, found `{}`",
                    f.scalar,
                    f.ret.value.describe()
                ),
            ));
        }
    }
    let mut constraints = 0;
    if let Some(f) = &model.terminal_constraint {
        vector_args(f, &d, errors);
        match f.ret.value {
            Shape::Vector(k) if k <= 2 * dof => constraints = k,
            Shape::Vector(k) => errors.push(syn::Error::new(
                f.ret.span,
                format!(
                    "at most 2d = {} terminal constraints on (q(T), q̇(T)), found {k}",
                    2 * dof
                ),
            )),
            other => errors.push(syn::Error::new(
                f.ret.span,
                format!(
                    "terminal constraints ψ(q, v) = 0 return a vector `[S; k]`, found `{}`",
                    other.describe()
                ),
            )),
        }
    }
    for f in &model.symmetries {
        vector_args(f, &d, errors);
        expect(
            errors,
            &f.ret,
            Shape::Vector(dof),
            &d,
            "a symmetry generator ξ(q) is a vector field on Q: it returns `[S; d]`",
        );
    }
    Dims {
        dof,
        controls,
        constraints,
    }
}

struct Dim {
    n: usize,
    what: &'static str,
    source: String,
}

/// Every argument of `f` must be `[S; d]`.
fn vector_args(f: &ModelFn, d: &Dim, errors: &mut Errors) {
    let names = f.role.arguments();
    for (arg, name) in f.args.iter().zip(names) {
        expect(
            errors,
            arg,
            Shape::Vector(d.n),
            d,
            &format!("`{name}` is a point of R^d"),
        );
    }
}

fn expect(errors: &mut Errors, found: &Spanned<Shape>, want: Shape, d: &Dim, why: &str) {
    if found.value != want {
        errors.push(syn::Error::new(
            found.span,
            format!(
                "dimension mismatch: expected `{}`, found `{}` ({why}; {} = {} from {})",
                want.describe(),
                found.value.describe(),
                d.what,
                d.n,
                d.source
            ),
        ));
    }
}
