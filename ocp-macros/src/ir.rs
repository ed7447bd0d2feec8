//! The typed model the parser builds and the expander consumes.

use proc_macro2::Span;
use syn::{Ident, ImplItem, ImplItemFn, ItemImpl};

/// The shape of an argument or result of a model function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// `S`.
    Scalar,
    /// `[S; n]`.
    Vector(usize),
    /// `[[S; cols]; rows]`.
    Matrix(usize, usize),
}

impl Shape {
    /// How the shape is written, with `S` for the scalar.
    pub fn describe(self) -> String {
        match self {
            Shape::Scalar => "S".to_string(),
            Shape::Vector(n) => format!("[S; {n}]"),
            Shape::Matrix(r, c) => format!("[[S; {c}]; {r}]"),
        }
    }
}

/// A shape with the span of the type it was read from.
#[derive(Clone, Copy, Debug)]
pub struct Spanned<T> {
    pub value: T,
    pub span: Span,
    /// The span of the outermost array length (the type's span for a scalar).
    pub len_span: Span,
}

/// The role a function of the impl block plays in the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Drift,
    Anchor,
    Metric,
    Terminal,
    RunningCost,
    TerminalConstraint,
    Symmetry,
}

impl Role {
    /// The recognised function names, with their roles.
    pub const NAMED: [(&'static str, Role); 6] = [
        ("drift", Role::Drift),
        ("anchor", Role::Anchor),
        ("metric", Role::Metric),
        ("terminal", Role::Terminal),
        ("running_cost", Role::RunningCost),
        ("terminal_constraint", Role::TerminalConstraint),
    ];

    /// Whether the role may take the time `t: S` as an extra first argument.
    pub fn may_take_time(self) -> bool {
        matches!(
            self,
            Role::Drift | Role::Anchor | Role::Metric | Role::RunningCost
        )
    }

    /// How the role's signature with the time is written, for messages.
    pub fn timed_signature(self) -> &'static str {
        match self {
            Role::Drift => "fn drift<S: Scalar>(&self, t: S, q: [S; d], v: [S; d]) -> [S; d]",
            Role::Anchor => "fn anchor<S: Scalar>(&self, t: S, q: [S; d]) -> [[S; m]; d]",
            Role::RunningCost => {
                "fn running_cost<S: Scalar>(&self, t: S, q: [S; d], v: [S; d]) -> S"
            }
            _ => "fn metric<S: Scalar>(&self, t: S, q: [S; d]) -> [[S; m]; m]",
        }
    }

    /// Argument names the role expects besides the time (for messages).
    pub fn arguments(self) -> &'static [&'static str] {
        match self {
            Role::Drift | Role::Terminal | Role::RunningCost | Role::TerminalConstraint => {
                &["q", "v"]
            }
            Role::Anchor | Role::Metric | Role::Symmetry => &["q"],
        }
    }

    /// How the role's signature is written, for messages.
    pub fn signature(self) -> &'static str {
        match self {
            Role::Drift => "fn drift<S: Scalar>(&self, q: [S; d], v: [S; d]) -> [S; d]",
            Role::Anchor => "fn anchor<S: Scalar>(&self, q: [S; d]) -> [[S; m]; d]",
            Role::Metric => "fn metric<S: Scalar>(&self, q: [S; d]) -> [[S; m]; m]",
            Role::Terminal => "fn terminal<S: Scalar>(&self, q: [S; d], v: [S; d]) -> S",
            Role::RunningCost => "fn running_cost<S: Scalar>(&self, q: [S; d], v: [S; d]) -> S",
            Role::TerminalConstraint => {
                "fn terminal_constraint<S: Scalar>(&self, q: [S; d], v: [S; d]) -> [S; k]"
            }
            Role::Symmetry => "#[symmetry] fn name<S: Scalar>(&self, q: [S; d]) -> [S; d]",
        }
    }
}

/// A model function with its parsed signature.
pub struct ModelFn {
    pub role: Role,
    pub ident: Ident,
    /// The scalar type parameter (`S`).
    pub scalar: Ident,
    /// The arguments besides the time.
    pub args: Vec<Spanned<Shape>>,
    /// The time `t`, when the function takes it first (drift, anchor, metric, running cost).
    pub time: Option<Spanned<Shape>>,
    pub ret: Spanned<Shape>,
    /// What the body reads of each argument besides the time (a `metric` that reads nothing
    /// of `q` is constant and is evaluated on `f64` only).
    pub reads: Vec<Reads>,
    pub item: ImplItemFn,
}

/// The components of an array argument that a model function reads (see `reads.rs`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Reads {
    /// Every component (also when the analysis cannot tell).
    All,
    /// Only these.
    Components(std::collections::BTreeSet<usize>),
}

impl Reads {
    /// Whether component `i` is read.
    pub fn component(&self, i: usize) -> bool {
        match self {
            Reads::All => true,
            Reads::Components(c) => c.contains(&i),
        }
    }

    /// Whether anything is read.
    pub fn any(&self) -> bool {
        match self {
            Reads::All => true,
            Reads::Components(c) => !c.is_empty(),
        }
    }
}

/// How the model bounds its controls: a plain function of the parameters, kept as an
/// inherent method, that the `System` implementation reads.
pub struct ControlSet {
    pub ident: Ident,
    pub kind: ControlSetKind,
}

/// The kind of bound, with what the validator checks.
pub enum ControlSetKind {
    /// `fn control_bounds(&self) -> [[f64; 2]; m]`: `[lower, upper]` per control; the span of
    /// `m` as written.
    Box { rows: usize, rows_span: Span },
    /// `fn control_norm_bound(&self) -> f64`: `|u| ≤` its value.
    Ball,
}

/// The parsed model.
pub struct Model {
    /// The path of the `ocp` crate in generated code (`::ocp` unless the attribute says
    /// `crate = …`).
    pub krate: syn::Path,
    /// The impl block with the model attributes stripped (bodies not yet rewritten).
    pub item: ItemImpl,
    pub drift: Option<ModelFn>,
    pub anchor: Option<ModelFn>,
    pub metric: Option<ModelFn>,
    pub terminal: Option<ModelFn>,
    /// The running state cost ℓ(t, q, q̇).
    pub running_cost: Option<ModelFn>,
    /// The admissible controls the model declares (`control_bounds` or
    /// `control_norm_bound`), if any.
    pub control_set: Option<ControlSet>,
    pub terminal_constraint: Option<ModelFn>,
    pub symmetries: Vec<ModelFn>,
    /// `#[helper]` functions (generic over a scalar parameter, if named here).
    pub helpers: Vec<(ImplItemFn, Option<Ident>)>,
    /// Everything else of the impl block (constants, types), passed through.
    pub others: Vec<ImplItem>,
    /// The roles declared, including those whose signature failed to parse (so that a
    /// malformed `drift` is not also reported as missing).
    pub declared: Vec<Role>,
}

/// The dimensions the validator established.
#[derive(Clone, Copy, Debug)]
pub struct Dims {
    /// Degrees of freedom `d`.
    pub dof: usize,
    /// Controls `m`.
    pub controls: usize,
    /// Terminal constraints `k` (0: none).
    pub constraints: usize,
}
