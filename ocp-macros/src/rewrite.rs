//! Mixed `f64`/scalar arithmetic in model bodies.
//!
//! num-dual's types accept an `f64` on the right of an operator (`x * 2.0`) but not on the
//! left (`2.0 * x`), and a generic `S` knows nothing of `f64` at all except through its
//! bounds. Users write formulas as on paper, so the operands of an arithmetic operator are
//! wrapped in `lift::<S, _>(…)`, which is the identity on `S` and `S::from` on plain numbers.
//!
//! Integer arithmetic must stay integer arithmetic (`j += 1`, `(i + 1) % 3`, `q[i + 1]`), so
//! the rewrite tracks, syntactically and per scope, what each expression is: an integer
//! (integer literals, `for` loop counters over ranges, `as usize` casts, `%`, `.len()`,
//! locals and parameters of integer type), a plain float, a scalar (the model arguments
//! and what is indexed or computed from them, `S::…` calls, the model's own functions called
//! through `self`), a parameter (a field `self.k`: the model type is not generic over a model
//! function's `S`, so a field is never the scalar), or unknown (other calls). The rule: a value
//! becomes a scalar exactly where a scalar is expected — as an operand next to a scalar, or in
//! what a model function returns — and arithmetic on plain numbers and parameters stays
//! plain. So `2 * v[1]` and `i * q[i]` are rewritten (an integer next to a scalar),
//! `let g = self.arm / self.inertia;` is an `f64` (and `S::from(g)` works), `[[self.k]]`
//! returned as `[[S; 1]; 1]` has its leaf lifted, an elementary function of parameters
//! (`(self.mu / self.r).sqrt()`) is taken on the scalar (`f64` has no `sqrt` without `std`),
//! `i + 1` or `n - 1` are left alone, and an
//! operand of unknown kind next to a float is lifted (it may be a scalar from a function of
//! the user's). Index expressions, casts, ranges, `%`, the exponents of `powi`/`powf` and the
//! base of `log` are never rewritten.
//!
//! Where exactly one operand is known to be a scalar, the operation becomes a method of the
//! other operand's `Operand` implementation (`2.0 * x` → `Operand::<S>::times(2.0, x)`): a
//! plain number then stays a constant, and the product scales the derivative parts instead of
//! multiplying by a dual number whose derivatives are all zero. The value is the same.

use std::collections::HashMap;

use proc_macro2::TokenStream;
use quote::quote;
use syn::visit::Visit;
use syn::visit_mut::{self, VisitMut};
use syn::{BinOp, Block, Expr, ExprBinary, Ident, Lit, Pat, Stmt, Type, UnOp};

/// What an expression is, as far as the rewrite can tell from the syntax.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    Unknown,
    /// An integer (`usize`, `i32`, …).
    Int,
    /// A plain `f64`/`f32`.
    Float,
    /// The scalar type parameter `S`.
    Scalar,
    /// A field of the model, `self.k`, or plain arithmetic on fields: a parameter, never the
    /// scalar (the model type is not generic over a model function's `S`).
    Parameter,
    /// `[T; n]`.
    Array(Box<Kind>),
    /// `(A, B, …)`.
    Tuple(Vec<Kind>),
}

impl Kind {
    fn element(&self) -> Kind {
        match self {
            Kind::Array(k) => (**k).clone(),
            _ => Kind::Unknown,
        }
    }

    fn array(self) -> Kind {
        Kind::Array(Box::new(self))
    }

    fn is_plain_number(&self) -> bool {
        matches!(self, Kind::Int | Kind::Float)
    }
}

/// Whether a value of kind `k` is a scalar or an array (of arrays …) of scalars.
fn holds_scalar(k: &Kind) -> bool {
    match k {
        Kind::Scalar => true,
        Kind::Array(element) => holds_scalar(element),
        _ => false,
    }
}

/// The kind of a value of type `ty`, for a function generic over `scalar`.
pub fn type_kind(ty: &Type, scalar: Option<&Ident>) -> Kind {
    match ty {
        Type::Path(p) if p.qself.is_none() => match p.path.get_ident() {
            Some(i) if scalar.is_some_and(|s| i == s) => Kind::Scalar,
            Some(i) if INTEGERS.contains(&i.to_string().as_str()) => Kind::Int,
            Some(i) if i == "f64" || i == "f32" => Kind::Float,
            _ => Kind::Unknown,
        },
        Type::Array(a) => type_kind(&a.elem, scalar).array(),
        Type::Tuple(t) => Kind::Tuple(t.elems.iter().map(|t| type_kind(t, scalar)).collect()),
        Type::Paren(p) => type_kind(&p.elem, scalar),
        Type::Group(g) => type_kind(&g.elem, scalar),
        _ => Kind::Unknown,
    }
}

const INTEGERS: [&str; 12] = [
    "usize", "isize", "u8", "u16", "u32", "u64", "u128", "i8", "i16", "i32", "i64", "i128",
];

/// Methods of `S` that return an `S` (those of `f64` too).
const SCALAR_METHODS: [&str; 37] = [
    "recip", "powi", "powf", "powd", "sqrt", "cbrt", "exp", "exp2", "exp_m1", "ln", "log", "log2",
    "log10", "ln_1p", "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh",
    "asinh", "acosh", "atanh", "sph_j0", "sph_j1", "sph_j2", "mul_add", "abs", "signum", "abs_sub",
    "inv", "clone", "neg",
];

/// Methods of integers that return an integer of the same type.
const INTEGER_METHODS: [&str; 16] = [
    "min",
    "max",
    "pow",
    "abs",
    "abs_diff",
    "rem_euclid",
    "div_euclid",
    "saturating_add",
    "saturating_sub",
    "saturating_mul",
    "wrapping_add",
    "wrapping_sub",
    "wrapping_mul",
    "isqrt",
    "clone",
    "signum",
];

/// Methods whose arguments are plain numbers, never scalars.
fn plain_arguments(method: &str) -> bool {
    matches!(method, "powi" | "powf" | "log")
}

/// The return kinds of the functions of the impl block, by name (for `self.f(…)` and
/// `Self::f(…)` in a body).
pub type Functions = HashMap<String, Kind>;

/// Rewrites the arithmetic in `block` for the scalar type parameter `scalar`, with the
/// function's typed arguments (`(pattern, type)`) in scope.
pub fn body(
    block: &mut Block,
    (scalar, krate): (&Ident, &syn::Path),
    arguments: &[(&Pat, &Type)],
    (functions, returns): (&Functions, &Kind),
) {
    let mut lift = Lift {
        scalar,
        krate,
        functions,
        scopes: vec![Vec::new()],
        plain: 0,
    };
    for (pat, ty) in arguments {
        lift.bind(pat, type_kind(ty, Some(scalar)));
    }
    lift.block(block);
    if holds_scalar(returns) {
        if let Some(Stmt::Expr(tail, None)) = block.stmts.last_mut() {
            lift.returned(tail, returns);
        }
    }
}

struct Lift<'a> {
    scalar: &'a Ident,
    krate: &'a syn::Path,
    functions: &'a Functions,
    /// The kinds of the bindings in scope, innermost scope last.
    scopes: Vec<Vec<(String, Kind)>>,
    /// Inside an expression that must stay as written (an index, a cast, …): nothing lifted.
    plain: usize,
}

impl Lift<'_> {
    fn lift(&self, e: &mut Expr) {
        if self.plain > 0 {
            return;
        }
        let inner = without_parentheses(e);
        let (s, krate) = (self.scalar, self.krate);
        let tokens: TokenStream = quote!(#krate::__private::lift::<#s, _>(#inner));
        *e = Expr::Verbatim(tokens);
    }

    fn lookup(&self, name: &str) -> Kind {
        self.scopes
            .iter()
            .rev()
            .flat_map(|s| s.iter().rev())
            .find(|(n, _)| n == name)
            .map(|(_, k)| k.clone())
            .unwrap_or(Kind::Unknown)
    }

    fn insert(&mut self, name: &Ident, kind: Kind) {
        if let Some(scope) = self.scopes.last_mut() {
            scope.push((name.to_string(), kind));
        }
    }

    fn scoped<R>(&mut self, f: impl FnOnce(&mut Self) -> R) -> R {
        self.scopes.push(Vec::new());
        let r = f(self);
        self.scopes.pop();
        r
    }

    /// Visits `e` without rewriting anything in it (its kind is still worked out).
    fn plain(&mut self, e: &mut Expr) -> Kind {
        self.plain += 1;
        let k = self.expr(e);
        self.plain -= 1;
        k
    }

    /// Binds the names of `pat` to the parts of a value of kind `kind`.
    fn bind(&mut self, pat: &Pat, kind: Kind) {
        match pat {
            Pat::Ident(p) => {
                if let Some((_, sub)) = &p.subpat {
                    self.bind(sub, kind.clone());
                }
                self.insert(&p.ident, kind);
            }
            Pat::Type(t) => self.bind(&t.pat, type_kind(&t.ty, Some(self.scalar))),
            Pat::Paren(p) => self.bind(&p.pat, kind),
            Pat::Slice(s) => {
                let element = kind.element();
                for p in &s.elems {
                    match p {
                        // `rest @ ..` is a sub-array.
                        Pat::Ident(i)
                            if i.subpat
                                .as_ref()
                                .is_some_and(|(_, p)| matches!(**p, Pat::Rest(_))) =>
                        {
                            self.insert(&i.ident, Kind::Unknown)
                        }
                        p => self.bind(p, element.clone()),
                    }
                }
            }
            Pat::Tuple(t) => {
                let parts = match kind {
                    Kind::Tuple(k) if !t.elems.iter().any(|p| matches!(p, Pat::Rest(_))) => k,
                    _ => Vec::new(),
                };
                for (i, p) in t.elems.iter().enumerate() {
                    self.bind(p, parts.get(i).cloned().unwrap_or(Kind::Unknown));
                }
            }
            Pat::Wild(_) | Pat::Rest(_) | Pat::Lit(_) | Pat::Range(_) | Pat::Path(_) => {}
            other => {
                let mut names = Names(Vec::new());
                names.visit_pat(other);
                for n in names.0 {
                    self.insert(&n, Kind::Unknown);
                }
            }
        }
    }

    /// Rewrites a block in a scope of its own; returns the kind of its value.
    fn block(&mut self, block: &mut Block) -> Kind {
        let plain = plain_locals(&block.stmts);
        self.scoped(|this| {
            let mut kind = Kind::Unknown;
            let n = block.stmts.len();
            for i in 0..n {
                match &mut block.stmts[i] {
                    Stmt::Local(local) => this.local(local, plain[i]),
                    Stmt::Expr(e, semi) => {
                        let k = this.expr(e);
                        if semi.is_none() && i + 1 == n {
                            kind = k;
                        }
                    }
                    // Nested items are not in the scope of `S`; macros are token soup.
                    Stmt::Item(_) | Stmt::Macro(_) => {}
                }
            }
            kind
        })
    }

    /// `let` bindings. A local that the block uses as a plain number (`plain_use`, see
    /// [`plain_locals`]) keeps its initialiser as written; one initialised with a float
    /// literal otherwise becomes a scalar, so that `let mut acc = 0.0; acc += x * y;`
    /// type-checks.
    fn local(&mut self, local: &mut syn::Local, plain_use: bool) {
        let (pat, ty) = match &local.pat {
            Pat::Type(t) => (&*t.pat, Some(&*t.ty)),
            p => (p, None),
        };
        let declared = ty.map(|t| type_kind(t, Some(self.scalar)));
        let mut kind = Kind::Unknown;
        if let Some(init) = &mut local.init {
            kind = if declared.as_ref().is_some_and(Kind::is_plain_number) || plain_use {
                self.plain(&mut init.expr)
            } else {
                let k = self.expr(&mut init.expr);
                let literal = declared.is_none() && init.diverge.is_none() && self.plain == 0;
                match literal.then(|| float_literal_shape(&init.expr)).flatten() {
                    Some(shape) => {
                        self.lift_leaves(&mut init.expr);
                        shape
                    }
                    None => k,
                }
            };
            if let Some((_, diverge)) = &mut init.diverge {
                self.expr(diverge);
            }
        }
        let kind = declared.unwrap_or(kind);
        let pat = pat.clone();
        self.bind(&pat, kind);
    }

    /// The value a function returns, where it returns scalars (`[S; d]`, `[[S; m]; d]`, `S`):
    /// the leaves of its array literals (through blocks, `if` and `match` arms) are lifted,
    /// so that `[[self.k]]` or `[self.a / self.b]` are arrays of scalars. Lifting a leaf that
    /// is already a scalar is the identity.
    fn returned(&mut self, e: &mut Expr, expected: &Kind) {
        match (e, expected) {
            (Expr::Array(a), Kind::Array(inner)) => {
                a.elems.iter_mut().for_each(|e| self.returned(e, inner))
            }
            (Expr::Repeat(r), Kind::Array(inner)) => self.returned(&mut r.expr, inner),
            (Expr::Paren(p), k) => self.returned(&mut p.expr, k),
            (Expr::Block(b), k) => self.returned_by(&mut b.block, k),
            (Expr::If(i), k) => {
                self.returned_by(&mut i.then_branch, k);
                if let Some((_, other)) = &mut i.else_branch {
                    self.returned(other, k);
                }
            }
            (Expr::Match(m), k) => m
                .arms
                .iter_mut()
                .for_each(|a| self.returned(&mut a.body, k)),
            (Expr::Array(_) | Expr::Repeat(_), _) => {}
            (e, Kind::Scalar) => self.lift(e),
            _ => {}
        }
    }

    fn returned_by(&mut self, block: &mut Block, expected: &Kind) {
        if let Some(Stmt::Expr(tail, None)) = block.stmts.last_mut() {
            self.returned(tail, expected);
        }
    }

    /// Lifts the float literals of a literal, or of an array of them (`[0.0; 3]`).
    fn lift_leaves(&mut self, e: &mut Expr) {
        match e {
            Expr::Repeat(r) => self.lift_leaves(&mut r.expr),
            Expr::Array(a) => a.elems.iter_mut().for_each(|e| self.lift_leaves(e)),
            e => self.lift(e),
        }
    }

    /// The kind of the items that `for … in e` iterates over.
    fn iteration(&mut self, e: &mut Expr) -> Kind {
        match e {
            Expr::Range(_) => {
                self.plain(e);
                Kind::Int
            }
            Expr::Paren(p) => self.iteration(&mut p.expr),
            Expr::Group(g) => self.iteration(&mut g.expr),
            Expr::MethodCall(m) => {
                let name = m.method.to_string();
                match name.as_str() {
                    "rev" | "skip" | "take" | "step_by" | "into_iter" => {
                        m.args.iter_mut().for_each(|a| {
                            self.plain(a);
                        });
                        self.iteration(&mut m.receiver)
                    }
                    "enumerate" => Kind::Tuple(vec![Kind::Int, self.iteration(&mut m.receiver)]),
                    "zip" => {
                        let left = self.iteration(&mut m.receiver);
                        let right = match m.args.first_mut() {
                            Some(a) => self.iteration(a),
                            None => Kind::Unknown,
                        };
                        Kind::Tuple(vec![left, right])
                    }
                    // `a.iter().copied()`
                    "copied" | "cloned" => match &mut *m.receiver {
                        Expr::MethodCall(inner) if inner.method == "iter" => {
                            self.expr(&mut inner.receiver).element()
                        }
                        other => {
                            self.expr(other);
                            Kind::Unknown
                        }
                    },
                    _ => {
                        self.expr(e);
                        Kind::Unknown
                    }
                }
            }
            e => self.expr(e).element(),
        }
    }

    /// Rewrites `e`; returns its kind.
    fn expr(&mut self, e: &mut Expr) -> Kind {
        match e {
            Expr::Lit(l) => literal_kind(&l.lit),
            Expr::Path(p) => match p.path.get_ident() {
                Some(i) if p.qself.is_none() => self.lookup(&i.to_string()),
                _ => Kind::Unknown,
            },
            Expr::Paren(p) => self.expr(&mut p.expr),
            Expr::Group(g) => self.expr(&mut g.expr),
            Expr::Unary(u) => self.unary(u),
            Expr::Binary(b) => {
                let (kind, replacement) = self.binary(b);
                if let Some(replacement) = replacement {
                    *e = replacement;
                }
                kind
            }
            Expr::Assign(a) => self.assign(a),
            // Integer contexts: leave alone.
            Expr::Index(ix) => {
                let k = self.expr(&mut ix.expr);
                self.plain(&mut ix.index);
                k.element()
            }
            Expr::Cast(c) => {
                self.plain(&mut c.expr);
                type_kind(&c.ty, None)
            }
            Expr::Range(r) => {
                for bound in [&mut r.start, &mut r.end].into_iter().flatten() {
                    self.plain(bound);
                }
                Kind::Unknown
            }
            Expr::Macro(_) => Kind::Unknown,
            Expr::Repeat(r) => self.expr(&mut r.expr).array(),
            Expr::Array(a) => self.array(a),
            Expr::Tuple(t) => Kind::Tuple(t.elems.iter_mut().map(|e| self.expr(e)).collect()),
            Expr::Field(f) => self.field(f),
            Expr::MethodCall(m) => self.method_call(m),
            Expr::Call(c) => self.call(c),
            Expr::Block(b) => self.block(&mut b.block),
            Expr::Unsafe(b) => self.block(&mut b.block),
            Expr::If(i) => self.if_else(i),
            Expr::Let(l) => self.let_condition(l),
            Expr::While(w) => self.while_loop(w),
            Expr::ForLoop(f) => self.for_loop(f),
            Expr::Match(m) => self.match_arms(m),
            Expr::Closure(c) => self.closure(c),
            e => {
                visit_mut::visit_expr_mut(self, e);
                Kind::Unknown
            }
        }
    }

    /// `-x` and `!x` have the kind of `x`; a dereference is unknown.
    fn unary(&mut self, u: &mut syn::ExprUnary) -> Kind {
        let k = self.expr(&mut u.expr);
        match u.op {
            UnOp::Neg(_) | UnOp::Not(_) => k,
            _ => Kind::Unknown,
        }
    }

    /// Binary operators, by what they do to their operands: arithmetic lifts them, `%`, bit
    /// operations and shifts keep them as written, compound assignments lift the right-hand
    /// side into a scalar target, and comparisons and `&&`, `||` only visit them.
    /// The kind of `b`, and the expression that replaces it if it is rewritten as a whole.
    fn binary(&mut self, b: &mut ExprBinary) -> (Kind, Option<Expr>) {
        if is_arithmetic(&b.op) {
            return self.arithmetic(b);
        }
        (self.other_binary(b), None)
    }

    fn other_binary(&mut self, b: &mut ExprBinary) -> Kind {
        let op = &b.op;
        if is_plain_operator(op) {
            self.plain_operation(b)
        } else if is_compound(op) {
            self.compound_assignment(b)
        } else if is_plain_compound(op) {
            self.expr(&mut b.left);
            self.plain(&mut b.right);
            Kind::Unknown
        } else {
            // Comparisons and `&&`, `||`.
            self.expr(&mut b.left);
            self.expr(&mut b.right);
            Kind::Unknown
        }
    }

    /// `%`, bit operations and shifts: integers (or plain floats), as written.
    fn plain_operation(&mut self, b: &mut ExprBinary) -> Kind {
        let (l, r) = (self.plain(&mut b.left), self.plain(&mut b.right));
        if l == Kind::Int || r == Kind::Int {
            Kind::Int
        } else if l == Kind::Float || r == Kind::Float {
            Kind::Float
        } else {
            Kind::Unknown
        }
    }

    /// `+=`, `-=`, `*=`, `/=`: the right-hand side is lifted unless the target is a plain
    /// number or the operation is integer arithmetic.
    fn compound_assignment(&mut self, b: &mut ExprBinary) -> Kind {
        let target = self.expr(&mut b.left);
        if target.is_plain_number() {
            self.plain(&mut b.right);
        } else {
            let value = self.expr(&mut b.right);
            // `count += 1` on something unknown is integer arithmetic.
            if !(target == Kind::Unknown && value == Kind::Int) {
                self.lift(&mut b.right);
            }
        }
        Kind::Unknown
    }

    /// `a = b`: the value is lifted when a scalar is assigned something else.
    fn assign(&mut self, a: &mut syn::ExprAssign) -> Kind {
        let target = self.expr(&mut a.left);
        if target.is_plain_number() {
            self.plain(&mut a.right);
        } else {
            let value = self.expr(&mut a.right);
            // `acc = 0.0;` on a scalar accumulator.
            if target == Kind::Scalar && value != Kind::Scalar {
                self.lift(&mut a.right);
            }
        }
        Kind::Unknown
    }

    /// `[a, b, …]`: an array of the elements' kind when they all agree.
    fn array(&mut self, a: &mut syn::ExprArray) -> Kind {
        let kinds: Vec<Kind> = a.elems.iter_mut().map(|e| self.expr(e)).collect();
        // An array with a scalar element (or an array of them) is an array of scalars: the
        // other elements, plain numbers or fields such as `self.d`, are lifted to match, and
        // so are the leaves of sibling array literals (`[[self.d, c], [c, 2.0]]`).
        let target = kinds.iter().find(|k| holds_scalar(k)).cloned();
        if let Some(target) = target.filter(|_| self.plain == 0) {
            for (e, k) in a.elems.iter_mut().zip(&kinds) {
                match e {
                    _ if *k == target => {}
                    Expr::Array(_) | Expr::Repeat(_) => self.lift_leaves(e),
                    e if target == Kind::Scalar => self.lift(e),
                    _ => {}
                }
            }
            return target.array();
        }
        match kinds.split_first() {
            Some((first, others)) if others.iter().all(|k| k == first) => first.clone().array(),
            _ => Kind::Unknown,
        }
    }

    /// `t.0` of a tuple of known kinds, and `self.k` a parameter; any other field is unknown.
    fn field(&mut self, f: &mut syn::ExprField) -> Kind {
        let on_self = matches!(&*f.base, Expr::Path(p) if p.path.is_ident("self"));
        let base = self.expr(&mut f.base);
        match (&f.member, base) {
            (syn::Member::Named(_), _) if on_self => Kind::Parameter,
            (syn::Member::Unnamed(i), Kind::Tuple(parts)) => parts
                .get(i.index as usize)
                .cloned()
                .unwrap_or(Kind::Unknown),
            _ => Kind::Unknown,
        }
    }

    /// `receiver.method(args)`: the arguments of `powi`/`powf`/`log` stay plain, the others
    /// are rewritten; the kind follows from the method and its receiver.
    fn method_call(&mut self, m: &mut syn::ExprMethodCall) -> Kind {
        let name = m.method.to_string();
        let receiver = self.expr(&mut m.receiver);
        for a in m.args.iter_mut() {
            if plain_arguments(&name) {
                self.plain(a);
            } else {
                self.expr(a);
            }
        }
        // An elementary function of parameters is taken on the scalar: `f64` has no `sqrt`
        // without `std`, and the value is a scalar wherever it is used.
        let elementary = SCALAR_METHODS.contains(&name.as_str()) || name == "sin_cos";
        if receiver == Kind::Parameter && elementary && self.plain == 0 {
            self.lift(&mut m.receiver);
            return self.method_kind(&name, Kind::Scalar, false, false);
        }
        let on_self = matches!(&*m.receiver, Expr::Path(p) if p.path.is_ident("self"));
        // `….sum::<S>()`, `….product::<S>()`
        let of_scalars = m.turbofish.as_ref().is_some_and(|t| {
            t.args.len() == 1
                && matches!(t.args.first(), Some(syn::GenericArgument::Type(Type::Path(p)))
                    if p.path.is_ident(self.scalar))
        });
        self.method_kind(&name, receiver, on_self, of_scalars)
    }

    /// The kind of the result of the method `name` on a receiver of kind `receiver`.
    fn method_kind(&self, name: &str, receiver: Kind, on_self: bool, of_scalars: bool) -> Kind {
        match receiver {
            _ if name == "len" || name == "count" => Kind::Int,
            _ if of_scalars && (name == "sum" || name == "product") => Kind::Scalar,
            _ if on_self => self.functions.get(name).cloned().unwrap_or(Kind::Unknown),
            Kind::Scalar if name == "re" => Kind::Float,
            Kind::Scalar if name == "sin_cos" => Kind::Tuple(vec![Kind::Scalar, Kind::Scalar]),
            Kind::Scalar if SCALAR_METHODS.contains(&name) => Kind::Scalar,
            Kind::Float if name == "sin_cos" => Kind::Tuple(vec![Kind::Float, Kind::Float]),
            Kind::Float if SCALAR_METHODS.contains(&name) || name == "min" || name == "max" => {
                Kind::Float
            }
            Kind::Int if INTEGER_METHODS.contains(&name) => Kind::Int,
            _ => Kind::Unknown,
        }
    }

    /// `if c { … } else …`, the condition in the scope of the `then` block (for `if let`):
    /// the kind of both branches when they agree.
    fn if_else(&mut self, i: &mut syn::ExprIf) -> Kind {
        let then = self.scoped(|this| {
            this.expr(&mut i.cond);
            this.block(&mut i.then_branch)
        });
        match &mut i.else_branch {
            Some((_, e)) => {
                let other = self.expr(e);
                if other == then { then } else { Kind::Unknown }
            }
            None => Kind::Unknown,
        }
    }

    /// `let pat = e` in a condition: binds the names of `pat` in the enclosing scope.
    fn let_condition(&mut self, l: &mut syn::ExprLet) -> Kind {
        self.expr(&mut l.expr);
        let pat = (*l.pat).clone();
        self.bind_unknown(&pat);
        Kind::Unknown
    }

    /// `while c { … }`, the condition in the scope of the body (for `while let`).
    fn while_loop(&mut self, w: &mut syn::ExprWhile) -> Kind {
        self.scoped(|this| {
            this.expr(&mut w.cond);
            this.block(&mut w.body);
        });
        Kind::Unknown
    }

    /// `for pat in e { … }`: `pat` binds the kind of the items of `e`.
    fn for_loop(&mut self, f: &mut syn::ExprForLoop) -> Kind {
        let item = self.iteration(&mut f.expr);
        self.scoped(|this| {
            this.bind(&f.pat, item);
            this.block(&mut f.body);
        });
        Kind::Unknown
    }

    /// `match e { … }`, each arm in a scope of its own.
    fn match_arms(&mut self, m: &mut syn::ExprMatch) -> Kind {
        self.expr(&mut m.expr);
        for arm in &mut m.arms {
            self.scoped(|this| {
                this.bind_unknown(&arm.pat);
                if let Some((_, guard)) = &mut arm.guard {
                    this.expr(guard);
                }
                this.expr(&mut arm.body);
            });
        }
        Kind::Unknown
    }

    /// `|args| body`, the parameters in a scope of their own.
    fn closure(&mut self, c: &mut syn::ExprClosure) -> Kind {
        self.scoped(|this| {
            for p in &c.inputs {
                this.bind_unknown(p);
            }
            this.expr(&mut c.body);
        });
        Kind::Unknown
    }

    /// Binds the names of a pattern whose value the rewrite knows nothing about (match arms,
    /// closure parameters), except where the pattern spells out a type.
    fn bind_unknown(&mut self, pat: &Pat) {
        self.bind(pat, Kind::Unknown);
    }

    fn arithmetic(&mut self, b: &mut ExprBinary) -> (Kind, Option<Expr>) {
        let l = self.expr(&mut b.left);
        let r = self.expr(&mut b.right);
        if is_constant(&b.left) && is_constant(&b.right) {
            let both_int = l == Kind::Int && r == Kind::Int;
            return (if both_int { Kind::Int } else { Kind::Float }, None);
        }
        let scalar = l == Kind::Scalar || r == Kind::Scalar;
        let loose = |k: &Kind| matches!(k, Kind::Unknown | Kind::Parameter);
        let integer =
            (l == Kind::Int && (r == Kind::Int || loose(&r))) || (r == Kind::Int && loose(&l));
        if !scalar && integer {
            return (Kind::Int, None);
        }
        // Arithmetic on parameters (and plain numbers) is plain arithmetic: `self.a / self.b`
        // stays an `f64`, lifted later only where it meets a scalar or where the function
        // returns one.
        let plain = |k: &Kind| matches!(k, Kind::Parameter | Kind::Float);
        if plain(&l) && plain(&r) && (l == Kind::Parameter || r == Kind::Parameter) {
            return (Kind::Parameter, None);
        }
        if self.plain > 0 {
            let kind = if scalar {
                Kind::Scalar
            } else if l == Kind::Float || r == Kind::Float {
                Kind::Float
            } else {
                Kind::Unknown
            };
            return (kind, None);
        }
        if (l == Kind::Scalar) != (r == Kind::Scalar) {
            return (Kind::Scalar, Some(self.mixed(b, l == Kind::Scalar)));
        }
        self.lift(&mut b.left);
        self.lift(&mut b.right);
        (Kind::Scalar, None)
    }

    /// `a ∘ s` or `s ∘ a` with `s` a scalar and `a` anything else, as the [`Operand`] method
    /// of `a` (`ocp::__private::Operand`): a plain number stays a constant instead of becoming
    /// a dual number with zero derivatives.
    fn mixed(&self, b: &ExprBinary, scalar_left: bool) -> Expr {
        let (s, krate) = (self.scalar, self.krate);
        let (operand, scalar) = if scalar_left {
            (&*b.right, &*b.left)
        } else {
            (&*b.left, &*b.right)
        };
        let (operand, scalar) = (without_parentheses(operand), without_parentheses(scalar));
        let method = match (&b.op, scalar_left) {
            (BinOp::Mul(_), _) => "times",
            (BinOp::Add(_), _) => "plus",
            (BinOp::Sub(_), false) => "minus",
            (BinOp::Sub(_), true) => "subtracted_from",
            (BinOp::Div(_), false) => "over",
            _ => "divides",
        };
        let method = Ident::new(method, proc_macro2::Span::call_site());
        // Evaluating a literal, a path or a field first changes nothing.
        let inert = is_constant(operand) || matches!(operand, Expr::Path(_) | Expr::Field(_));
        if !scalar_left || inert {
            return Expr::Verbatim(quote!(
                #krate::__private::Operand::<#s>::#method(#operand, #scalar)
            ));
        }
        // The operands are evaluated left to right, as written.
        let (first, second) = (
            Ident::new("scalar", proc_macro2::Span::mixed_site()),
            Ident::new("operand", proc_macro2::Span::mixed_site()),
        );
        Expr::Verbatim(quote!(
            match (#scalar, #operand) {
                (#first, #second) => #krate::__private::Operand::<#s>::#method(#second, #first),
            }
        ))
    }

    fn call(&mut self, c: &mut syn::ExprCall) -> Kind {
        let path = match &*c.func {
            Expr::Path(p) if p.qself.is_none() => Some(&p.path),
            _ => None,
        };
        let segments: Vec<String> = path
            .map(|p| p.segments.iter().map(|s| s.ident.to_string()).collect())
            .unwrap_or_default();
        let first = segments.first().map(String::as_str);
        let last = segments.last().map(String::as_str).unwrap_or("");
        let kind = match (first, segments.len()) {
            // `S::from(x)`, `S::zero()`, …
            (Some(s), 2) if *s == *self.scalar.to_string() => {
                if matches!(last, "zero" | "one" | "from") {
                    Kind::Scalar
                } else {
                    Kind::Unknown
                }
            }
            (Some("Self"), 2) => self.functions.get(last).cloned().unwrap_or(Kind::Unknown),
            (Some("f64" | "f32"), 2) => Kind::Float,
            (Some(t), 2) if INTEGERS.contains(&t) => Kind::Int,
            _ => Kind::Unknown,
        };
        // Arguments of `S::from`, `f64::…` and `usize::…` are plain numbers.
        let plain = kind.is_plain_number() || (kind == Kind::Scalar && last == "from");
        for a in c.args.iter_mut() {
            if plain {
                self.plain(a);
            } else {
                self.expr(a);
            }
        }
        kind
    }
}

impl VisitMut for Lift<'_> {
    fn visit_expr_mut(&mut self, e: &mut Expr) {
        self.expr(e);
    }

    fn visit_block_mut(&mut self, b: &mut Block) {
        self.block(b);
    }

    // Nested items are not in the scope of `S`.
    fn visit_item_mut(&mut self, _: &mut syn::Item) {}

    // Types (array lengths) are not arithmetic on scalars.
    fn visit_type_mut(&mut self, _: &mut Type) {}

    fn visit_macro_mut(&mut self, _: &mut syn::Macro) {}
}

/// The identifiers a pattern binds.
struct Names(Vec<Ident>);

impl<'ast> Visit<'ast> for Names {
    fn visit_pat_ident(&mut self, p: &'ast syn::PatIdent) {
        self.0.push(p.ident.clone());
        syn::visit::visit_pat_ident(self, p);
    }
}

/// For each statement of a block: whether it is a `let` of a local that the block uses as a
/// plain number. That is a local used, directly or in arithmetic, as the operand of a cast,
/// in an index or a range bound, as the argument of `powi`/`powf`/`log` or as an operand of
/// `%`; and, in turn, a local in the initialiser of such a local (`let h = 0.5; let n = h *
/// 4.0; … n as usize` keeps both `h` and `n` plain `f64`s).
fn plain_locals(stmts: &[Stmt]) -> Vec<bool> {
    let names: Vec<Option<&Ident>> = stmts
        .iter()
        .map(|s| match s {
            Stmt::Local(syn::Local {
                pat: Pat::Ident(p), ..
            }) => Some(&p.ident),
            _ => None,
        })
        .collect();
    let mut plain: Vec<bool> = names
        .iter()
        .enumerate()
        .map(|(i, n)| n.is_some_and(|n| used_as_plain_number(n, &stmts[i + 1..])))
        .collect();
    loop {
        let mut changed = false;
        for i in 0..stmts.len() {
            let Stmt::Local(syn::Local {
                init: Some(init), ..
            }) = &stmts[i]
            else {
                continue;
            };
            if !plain[i] {
                continue;
            }
            for j in 0..i {
                if let Some(n) = names[j] {
                    if !plain[j] && plain_mention(&init.expr, n) {
                        plain[j] = true;
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            return plain;
        }
    }
}

/// Whether `e` is `name`, or arithmetic in which `name` is an operand (`n`, `(n + 1.0)`,
/// `2.0 * n`), as opposed to, say, a method call on it (`x.re()`).
fn plain_mention(e: &Expr, name: &Ident) -> bool {
    match e {
        Expr::Path(p) => p.path.is_ident(name),
        Expr::Paren(p) => plain_mention(&p.expr, name),
        Expr::Group(g) => plain_mention(&g.expr, name),
        Expr::Unary(u) => plain_mention(&u.expr, name),
        Expr::Binary(b) => plain_mention(&b.left, name) || plain_mention(&b.right, name),
        _ => false,
    }
}

/// Whether the statements use `name` as a plain number (see [`plain_locals`]).
fn used_as_plain_number(name: &Ident, rest: &[Stmt]) -> bool {
    struct Uses<'a> {
        name: &'a Ident,
        found: bool,
    }
    impl Uses<'_> {
        fn check(&mut self, e: &Expr) {
            self.found |= plain_mention(e, self.name);
        }
    }
    impl<'ast> Visit<'ast> for Uses<'_> {
        fn visit_expr(&mut self, e: &'ast Expr) {
            match e {
                Expr::Cast(c) => self.check(&c.expr),
                Expr::Index(ix) => self.check(&ix.index),
                Expr::Range(r) => {
                    for bound in [&r.start, &r.end].into_iter().flatten() {
                        self.check(bound);
                    }
                }
                Expr::MethodCall(m) if plain_arguments(&m.method.to_string()) => {
                    m.args.iter().for_each(|a| self.check(a));
                }
                Expr::Binary(b) if matches!(b.op, BinOp::Rem(_) | BinOp::RemAssign(_)) => {
                    self.check(&b.left);
                    self.check(&b.right);
                }
                _ => {}
            }
            syn::visit::visit_expr(self, e);
        }
        fn visit_item(&mut self, _: &'ast syn::Item) {}
    }
    let mut uses = Uses { name, found: false };
    for s in rest {
        uses.visit_stmt(s);
    }
    uses.found
}

fn literal_kind(lit: &Lit) -> Kind {
    match lit {
        Lit::Int(i) if matches!(i.suffix(), "f64" | "f32") => Kind::Float,
        Lit::Int(_) => Kind::Int,
        Lit::Float(_) => Kind::Float,
        _ => Kind::Unknown,
    }
}

/// `e` without its outer parentheses (as a function argument they would draw a warning).
fn without_parentheses(mut e: &Expr) -> &Expr {
    while let Expr::Paren(p) = e {
        e = &p.expr;
    }
    e
}

fn is_arithmetic(op: &BinOp) -> bool {
    matches!(
        op,
        BinOp::Add(_) | BinOp::Sub(_) | BinOp::Mul(_) | BinOp::Div(_)
    )
}

fn is_plain_operator(op: &BinOp) -> bool {
    matches!(
        op,
        BinOp::Rem(_)
            | BinOp::BitAnd(_)
            | BinOp::BitOr(_)
            | BinOp::BitXor(_)
            | BinOp::Shl(_)
            | BinOp::Shr(_)
    )
}

fn is_compound(op: &BinOp) -> bool {
    matches!(
        op,
        BinOp::AddAssign(_) | BinOp::SubAssign(_) | BinOp::MulAssign(_) | BinOp::DivAssign(_)
    )
}

fn is_plain_compound(op: &BinOp) -> bool {
    matches!(
        op,
        BinOp::RemAssign(_)
            | BinOp::BitAndAssign(_)
            | BinOp::BitOrAssign(_)
            | BinOp::BitXorAssign(_)
            | BinOp::ShlAssign(_)
            | BinOp::ShrAssign(_)
    )
}

/// A numeric literal, possibly negated, parenthesised, or combined with other literals.
fn is_constant(e: &Expr) -> bool {
    match e {
        Expr::Lit(l) => matches!(l.lit, Lit::Int(_) | Lit::Float(_)),
        Expr::Unary(u) => matches!(u.op, UnOp::Neg(_)) && is_constant(&u.expr),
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
            Expr::Lit(l) => literal_kind(&l.lit) == Kind::Float,
            Expr::Unary(u) => has_float(&u.expr),
            Expr::Paren(p) => has_float(&p.expr),
            Expr::Group(g) => has_float(&g.expr),
            Expr::Binary(b) => has_float(&b.left) || has_float(&b.right),
            _ => false,
        }
    }
    is_constant(e) && has_float(e)
}

/// For a float constant, or an array of them (`[0.0; 3]`, `[0.0, 1.0]`): the kind it has
/// once lifted.
fn float_literal_shape(e: &Expr) -> Option<Kind> {
    match e {
        Expr::Repeat(r) => Some(float_literal_shape(&r.expr)?.array()),
        Expr::Array(a) => {
            let mut shapes = a.elems.iter().map(float_literal_shape);
            let first = shapes.next()??;
            shapes
                .all(|s| s.as_ref() == Some(&first))
                .then(|| first.array())
        }
        e if is_float_constant(e) => Some(Kind::Scalar),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::ToTokens;

    fn rewritten(body: &str) -> String {
        rewritten_with(body, &[])
    }

    /// Rewrites `body` as the body of a function with the arguments `args` (`"q: [S; 3]"`).
    fn rewritten_with(body: &str, args: &[&str]) -> String {
        let mut block: Block = syn::parse_str(body).unwrap();
        let s: Ident = syn::parse_str("S").unwrap();
        let krate: syn::Path = syn::parse_str("::ocp").unwrap();
        let args: Vec<syn::PatType> = args
            .iter()
            .map(|a| match syn::parse_str::<syn::FnArg>(a).unwrap() {
                syn::FnArg::Typed(t) => t,
                syn::FnArg::Receiver(_) => unreachable!(),
            })
            .collect();
        let args: Vec<(&Pat, &Type)> = args.iter().map(|a| (&*a.pat, &*a.ty)).collect();
        let mut functions = Functions::new();
        functions.insert("spring".to_string(), Kind::Scalar);
        super::body(
            &mut block,
            (&s, &krate),
            &args,
            (&functions, &Kind::Unknown),
        );
        block
            .to_token_stream()
            .to_string()
            .replace(":: ocp :: __private :: lift :: < S , _ >", "L")
            .replace(":: ocp :: __private :: Operand :: < S > :: ", "O::")
    }

    #[test]
    fn operands_of_arithmetic_are_lifted() {
        assert_eq!(rewritten("{ 2.0 * x }"), "{ L (2.0) * L (x) }");
        assert_eq!(
            rewritten("{ -self.mu / (r * r) }"),
            "{ O::over (- self . mu , L (r) * L (r)) }"
        );
        // An integer literal next to a scalar.
        assert_eq!(
            rewritten_with("{ 2 * v[1] }", &["v: [S; 2]"]),
            "{ O::times (2 , v [1]) }"
        );
        assert_eq!(
            rewritten("{ 2 * self.spring(q) }"),
            "{ O::times (2 , self . spring (q)) }"
        );
    }

    #[test]
    fn operands_are_evaluated_in_the_order_written() {
        assert_eq!(
            rewritten_with("{ v[0] * self.helper() }", &["v: [S; 2]"]),
            "{ match (v [0] , self . helper ()) { (scalar , operand) => \
             O::times (operand , scalar) , } }"
        );
    }

    #[test]
    fn a_plain_operand_beside_a_scalar_stays_a_constant() {
        let args = ["v: [S; 2]"];
        assert_eq!(
            rewritten_with("{ v[0] * 3.0 }", &args),
            "{ O::times (3.0 , v [0]) }"
        );
        assert_eq!(
            rewritten_with("{ 1.0 + v[0] }", &args),
            "{ O::plus (1.0 , v [0]) }"
        );
        assert_eq!(
            rewritten_with("{ 1.0 - v[0] }", &args),
            "{ O::minus (1.0 , v [0]) }"
        );
        assert_eq!(
            rewritten_with("{ v[0] - self.k }", &args),
            "{ O::subtracted_from (self . k , v [0]) }"
        );
        assert_eq!(
            rewritten_with("{ 2.0 / v[0] }", &args),
            "{ O::over (2.0 , v [0]) }"
        );
        assert_eq!(
            rewritten_with("{ v[0] / 2.0 }", &args),
            "{ O::divides (2.0 , v [0]) }"
        );
        // Two scalars are both lifted (the identity).
        assert_eq!(
            rewritten_with("{ v[0] * (v[1] - 1.0) }", &args),
            "{ L (v [0]) * L (O::subtracted_from (1.0 , v [1])) }"
        );
    }

    #[test]
    fn integer_contexts_and_constants_are_left_alone() {
        // Index expressions, `powi` exponents, casts and constant folds stay as written.
        assert_eq!(rewritten("{ q[i + 1] }"), "{ q [i + 1] }");
        assert_eq!(rewritten("{ x.powi(n - 1) }"), "{ x . powi (n - 1) }");
        assert_eq!(
            rewritten("{ x.powf(self.k - 1.0) }"),
            "{ x . powf (self . k - 1.0) }"
        );
        assert_eq!(rewritten("{ (n + 1) as f64 }"), "{ (n + 1) as f64 }");
        assert_eq!(
            rewritten("{ x.powf(1.0 / 3.0) }"),
            "{ x . powf (1.0 / 3.0) }"
        );
    }

    #[test]
    fn integer_arithmetic_stays_integer() {
        assert_eq!(
            rewritten_with(
                "{ let mut acc = 0.0; for i in 0..3 { let j = (i + 1) % 3; acc += q[j] * 2.0; } }",
                &["q: [S; 3]"]
            ),
            "{ let mut acc = L (0.0) ; for i in 0 .. 3 { let j = (i + 1) % 3 ; \
             acc += L (O::times (2.0 , q [j])) ; } }"
        );
        assert_eq!(
            rewritten("{ let mut j = 0; while j < 3 { j += 1; } let k = j + 1; }"),
            "{ let mut j = 0 ; while j < 3 { j += 1 ; } let k = j + 1 ; }"
        );
        // A counter next to a scalar is lifted.
        assert_eq!(
            rewritten_with(
                "{ for (i, x) in q.into_iter().enumerate() { i * x; } }",
                &["q: [S; 3]"]
            ),
            "{ for (i , x) in q . into_iter () . enumerate () { O::times (i , x) ; } }"
        );
        // Integer parameters of helpers and typed locals.
        assert_eq!(
            rewritten_with("{ let m: usize = n * self.k; n - 1 }", &["n: usize"]),
            "{ let m : usize = n * self . k ; n - 1 }"
        );
    }

    #[test]
    fn locals_used_as_plain_numbers_stay_plain() {
        assert_eq!(
            rewritten("{ let n = 3.0; let m = n as usize; }"),
            "{ let n = 3.0 ; let m = n as usize ; }"
        );
        assert_eq!(
            rewritten("{ let n = 2.0 * self.k; q[n as usize] }"),
            "{ let n = 2.0 * self . k ; q [n as usize] }"
        );
    }

    #[test]
    fn float_accumulators_become_scalars() {
        assert_eq!(
            rewritten("{ let mut acc = 0.0; acc += x * y; }"),
            "{ let mut acc = L (0.0) ; acc += L (L (x) * L (y)) ; }"
        );
        assert_eq!(
            rewritten("{ let mut out = [0.0; 3]; out[0] += x; }"),
            "{ let mut out = [L (0.0) ; 3] ; out [0] += L (x) ; }"
        );
        // An explicitly typed local keeps its type.
        assert_eq!(
            rewritten("{ let k: f64 = 0.5 * self.a; }"),
            "{ let k : f64 = 0.5 * self . a ; }"
        );
    }
}
