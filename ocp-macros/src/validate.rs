//! Stage 2: the checks that need the whole model. Every problem is recorded with the span of
//! the user's code; the dimensions found are returned even when something is wrong, so that
//! the fallback can emit a stub of the right size.

use crate::errors::Errors;
use crate::ir::{ControlSet, ControlSetKind, Dims, Model, ModelFn, Role, Shape, Spanned};

/// The largest number of degrees of freedom. A solve keeps fixed-size derivative blocks on the
/// stack (dual numbers with a Hessian in 2d variables, 4d × 4d Jacobians). Measured on a
/// decoupled double integrator with m = d and N = 10, unoptimised: at d = 10 the deepest
/// solver (single shooting) needs about 1.5 MiB with a two-point scheme and 1.8 MiB with an
/// order-8 one (gauss4, lobatto5), at d = 11 already 1.95 MiB (midpoint) of the 2 MiB of a
/// spawned thread; the full discretisation overflows a 2 MiB thread from d = 14 and the 8 MiB
/// main thread from d = 20 (optimised: d = 16 and d = 24).
pub const MAX_DOF: usize = 10;

/// Checks the model and establishes its dimensions.
pub fn model(model: &Model, errors: &mut Errors) -> Dims {
    required_functions(model, errors);
    let d = degrees_of_freedom(model, errors);
    if let Some(f) = &model.drift {
        drift(f, &d, errors);
    }
    let controls = model
        .anchor
        .as_ref()
        .map_or(1, |f| anchor_controls(f, &d, errors));
    let m = Dim {
        n: controls,
        what: "m",
        source: "the columns of `anchor`".to_string(),
    };
    if let Some(f) = &model.metric {
        metric(f, &d, &m, errors);
    }
    if let Some(f) = &model.terminal {
        scalar_cost(f, "the terminal cost φ(q, v)", &d, errors);
    }
    if let Some(f) = &model.running_cost {
        scalar_cost(f, "the running cost ℓ(q, v)", &d, errors);
    }
    if let Some(ControlSet {
        kind: ControlSetKind::Box { rows, rows_span },
        ..
    }) = &model.control_set
    {
        if *rows != controls {
            errors.push(syn::Error::new(
                *rows_span,
                format!(
                    "the control bounds have one `[lower, upper]` per control: expected \
                     `[[f64; 2]; {controls}]` (m = {controls} from {}), found {rows} rows",
                    m.source
                ),
            ));
        }
    }
    let constraints = model
        .terminal_constraint
        .as_ref()
        .map_or(0, |f| constraint_count(f, &d, errors));
    for f in &model.symmetries {
        symmetry(f, &d, errors);
    }
    for f in [
        &model.drift,
        &model.anchor,
        &model.metric,
        &model.running_cost,
    ]
    .into_iter()
    .flatten()
    {
        time(f, errors);
    }
    Dims {
        dof: d.n,
        controls,
        constraints,
    }
}

/// `drift` and `anchor` must be there (or have been declared, with a signature that failed
/// to parse and was reported already).
fn required_functions(model: &Model, errors: &mut Errors) {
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
}

/// d: from drift's q (else from any function with a q; 1 when there is none), at most
/// [`MAX_DOF`].
fn degrees_of_freedom(model: &Model, errors: &mut Errors) -> Dim {
    let reference = model
        .drift
        .iter()
        .chain(&model.anchor)
        .chain(&model.metric)
        .chain(&model.terminal)
        .chain(&model.running_cost)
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
    Dim {
        n: dof,
        what: "d",
        source: format!("`q` of `{source}`"),
    }
}

/// The drift f(q, v) returns one acceleration per degree of freedom.
fn drift(f: &ModelFn, d: &Dim, errors: &mut Errors) {
    vector_args(f, d, errors);
    expect(
        errors,
        &f.ret,
        Shape::Vector(d.n),
        d,
        "the drift returns `[S; d]`, one acceleration per degree of freedom",
    );
}

/// The anchor ρ(q) is a d × m matrix with m ≤ d; returns m (1 when the anchor is not a
/// matrix).
fn anchor_controls(f: &ModelFn, d: &Dim, errors: &mut Errors) -> usize {
    let dof = d.n;
    vector_args(f, d, errors);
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
            m
        }
        Shape::Vector(_) | Shape::Scalar => {
            errors.push(syn::Error::new(
                f.ret.span,
                format!(
                    "the anchor ρ(q) is a d × m matrix `[[S; m]; {dof}]` (column α is control \
                     field α); with one control write `[[S; 1]; {dof}]`"
                ),
            ));
            1
        }
    }
}

/// The metric g(q) is m × m.
fn metric(f: &ModelFn, d: &Dim, m: &Dim, errors: &mut Errors) {
    let controls = m.n;
    vector_args(f, d, errors);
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

/// A cost of the state, φ(q, v) or ℓ(q, v), is a scalar of two d-vectors.
fn scalar_cost(f: &ModelFn, what: &str, d: &Dim, errors: &mut Errors) {
    vector_args(f, d, errors);
    if f.ret.value != Shape::Scalar {
        errors.push(syn::Error::new(
            f.ret.span,
            format!(
                "{what} returns a scalar `{}`, found `{}`",
                f.scalar,
                f.ret.value.describe()
            ),
        ));
    }
}

/// The terminal constraints ψ(q, v) = 0 are a vector of at most 2d; returns their number k
/// (0 when they are malformed).
fn constraint_count(f: &ModelFn, d: &Dim, errors: &mut Errors) -> usize {
    let dof = d.n;
    vector_args(f, d, errors);
    match f.ret.value {
        Shape::Vector(k) if k <= 2 * dof => k,
        Shape::Vector(k) => {
            errors.push(syn::Error::new(
                f.ret.span,
                format!(
                    "at most 2d = {} terminal constraints on (q(T), q̇(T)), found {k}",
                    2 * dof
                ),
            ));
            0
        }
        other => {
            errors.push(syn::Error::new(
                f.ret.span,
                format!(
                    "terminal constraints ψ(q, v) = 0 return a vector `[S; k]`, found `{}`",
                    other.describe()
                ),
            ));
            0
        }
    }
}

/// A symmetry generator ξ(q) is a vector field on Q.
fn symmetry(f: &ModelFn, d: &Dim, errors: &mut Errors) {
    vector_args(f, d, errors);
    expect(
        errors,
        &f.ret,
        Shape::Vector(d.n),
        d,
        "a symmetry generator ξ(q) is a vector field on Q: it returns `[S; d]`",
    );
}

/// The time `t` of a drift, anchor or metric is a scalar `S`.
fn time(f: &ModelFn, errors: &mut Errors) {
    if let Some(t) = &f.time {
        if t.value != Shape::Scalar {
            errors.push(syn::Error::new(
                t.span,
                format!(
                    "the time is a scalar: expected `{}`, found `{}` (`{}`)",
                    f.scalar,
                    t.value.describe(),
                    f.role.timed_signature()
                ),
            ));
        }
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
