//! Stage 1: the annotated item into the typed [`Model`].

use proc_macro2::TokenStream;
use quote::ToTokens;
use syn::parse::Parser;
use syn::{Expr, FnArg, GenericParam, ImplItem, ImplItemFn, Item, Lit, ReturnType, Type};

use crate::errors::Errors;
use crate::ir::{ControlSet, ControlSetKind, Model, ModelFn, Role, Shape, Spanned};
use crate::reads;

/// Parses the attribute arguments and the item. Returns `None` when the item is not an
/// inherent impl block at all (the error is recorded and the item is passed on untouched).
pub fn model(args: TokenStream, input: TokenStream, errors: &mut Errors) -> Option<Model> {
    let krate = arguments(args, errors);
    let item: Item = match syn::parse2(input) {
        Ok(item) => item,
        Err(e) => {
            errors.push(e);
            return None;
        }
    };
    let mut imp = match item {
        Item::Impl(imp) => imp,
        other => {
            errors.push(syn::Error::new(
                item_name_span(&other),
                "`#[ocp_system]` goes on the inherent `impl` block of a model type, \
                 e.g. `#[ocp_system] impl MyModel { fn drift<S: Scalar>(…) … }`",
            ));
            return None;
        }
    };
    if let Some((_, path, _)) = &imp.trait_ {
        errors.error(
            path,
            "`#[ocp_system]` goes on an inherent `impl` block (`impl MyModel { … }`), \
             not on a trait implementation",
        );
        return None;
    }

    let mut model = Model {
        krate,
        item: imp.clone(),
        drift: None,
        anchor: None,
        metric: None,
        terminal: None,
        running_cost: None,
        control_set: None,
        terminal_constraint: None,
        symmetries: Vec::new(),
        helpers: Vec::new(),
        others: Vec::new(),
        declared: Vec::new(),
    };
    for item in std::mem::take(&mut imp.items) {
        match item {
            ImplItem::Fn(f) => function(f, &mut model, errors),
            other => model.others.push(other),
        }
    }
    model.item = imp;
    Some(model)
}

/// The attribute's arguments: nothing, or `crate = path::to::ocp` (also `crate = "…"`, as
/// serde spells it) when the crate is a dependency under another name.
pub fn arguments(args: TokenStream, errors: &mut Errors) -> syn::Path {
    let mut krate: Option<syn::Path> = None;
    let parser = syn::meta::parser(|meta| {
        if !meta.path.is_ident("crate") {
            let name = meta.path.to_token_stream().to_string().replace(' ', "");
            return Err(meta.error(format!(
                "unknown argument `{name}`: `#[ocp_system]` takes no arguments, or \
                 `crate = path::to::ocp` when the crate is a dependency under another name"
            )));
        }
        let value = meta.value()?;
        let path = if value.peek(syn::LitStr) {
            value.parse::<syn::LitStr>()?.parse()?
        } else {
            value.call(syn::Path::parse_mod_style)?
        };
        if krate.is_some() {
            return Err(meta.error("`crate` is given twice"));
        }
        krate = Some(path);
        Ok(())
    });
    if let Err(e) = parser.parse2(args) {
        errors.push(e);
    }
    krate.unwrap_or_else(|| syn::parse_quote!(::ocp))
}

fn item_name_span(item: &Item) -> proc_macro2::Span {
    use syn::spanned::Spanned as _;
    match item {
        Item::Struct(s) => s.ident.span(),
        Item::Enum(e) => e.ident.span(),
        Item::Fn(f) => f.sig.ident.span(),
        Item::Trait(t) => t.ident.span(),
        Item::Mod(m) => m.ident.span(),
        Item::Union(u) => u.ident.span(),
        Item::Type(t) => t.ident.span(),
        Item::Const(c) => c.ident.span(),
        Item::Static(s) => s.ident.span(),
        other => other.span(),
    }
}

/// Removes the marker attribute `name` from `attrs`, returning it if present.
fn take_marker(attrs: &mut Vec<syn::Attribute>, name: &str) -> Option<syn::Attribute> {
    let pos = attrs.iter().position(|a| a.path().is_ident(name))?;
    Some(attrs.remove(pos))
}

/// Sorts one function of the block into the model: a `#[helper]`, a model function in its
/// role (its signature checked), or an error.
fn function(mut f: ImplItemFn, model: &mut Model, errors: &mut Errors) {
    let symmetry = take_marker(&mut f.attrs, "symmetry");
    let helper = take_marker(&mut f.attrs, "helper");
    for marker in symmetry.iter().chain(helper.iter()) {
        if !matches!(marker.meta, syn::Meta::Path(_)) {
            errors.error(&marker.meta, "this marker takes no arguments");
        }
    }
    let name = f.sig.ident.to_string();
    let named = Role::NAMED
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, r)| *r);

    if let (Some(s), Some(_)) = (&symmetry, &helper) {
        errors.error(
            s,
            "a function is either a `#[symmetry]` or a `#[helper]`, not both",
        );
        return;
    }
    if let Some(h) = helper {
        if named.is_some() {
            errors.error(
                &h,
                format!("`{name}` is a model function and cannot be a `#[helper]`"),
            );
            return;
        }
        let scalar = f.sig.generics.type_params().next().map(|p| p.ident.clone());
        model.helpers.push((f, scalar));
        return;
    }
    if symmetry.is_none() && CONTROL_SETS.iter().any(|(n, _)| *n == name) {
        control_set(f, model, errors);
        return;
    }
    let role = match (symmetry, named) {
        (Some(s), Some(role)) => {
            model.declared.push(role);
            errors.error(
                &s,
                format!(
                    "`{name}` is a model function; give the symmetry generator a name of its own"
                ),
            );
            return;
        }
        (Some(_), None) => Role::Symmetry,
        (None, Some(role)) => role,
        (None, None) => {
            let (message, closest) = unknown_function(&name);
            // A misspelt `drift` is one mistake, not also a missing `drift`.
            model.declared.extend(closest);
            errors.error(&f.sig.ident, message);
            return;
        }
    };
    model.declared.push(role);
    if let Some(cfg) = f.attrs.iter().find(|a| a.path().is_ident("cfg")) {
        errors.error(
            cfg,
            "model functions cannot be conditionally compiled; gate the whole impl block \
             (`#[cfg(…)]` next to `#[ocp_system]`), with another block for the other case",
        );
        return;
    }
    let Some(parsed) = signature(f, role, errors) else {
        return;
    };
    store(parsed, model, errors);
}

/// The functions that declare the admissible controls, with their signatures.
const CONTROL_SETS: [(&str, &str); 2] = [
    (
        "control_bounds",
        "fn control_bounds(&self) -> [[f64; 2]; m]",
    ),
    ("control_norm_bound", "fn control_norm_bound(&self) -> f64"),
];

/// A declaration of the admissible controls: a plain function of the parameters (no scalar
/// parameter, no arguments), kept as it is in the inherent impl. Literal bounds are checked
/// here: `lower < upper`, a positive norm bound.
fn control_set(f: ImplItemFn, model: &mut Model, errors: &mut Errors) {
    let name = f.sig.ident.to_string();
    let signature = CONTROL_SETS
        .iter()
        .find(|(n, _)| *n == name)
        .map_or("", |(_, s)| *s);
    let plain = f.sig.generics.params.is_empty()
        && f.sig.inputs.len() == 1
        && matches!(f.sig.inputs.first(), Some(FnArg::Receiver(r)) if r.reference.is_some() && r.mutability.is_none());
    if !plain {
        errors.error(
            &f.sig,
            format!("`{name}` is a plain function of the model's parameters: `{signature}`"),
        );
        return;
    }
    let kind = match (name.as_str(), &f.sig.output) {
        ("control_bounds", ReturnType::Type(_, ty)) => {
            bounds_rows(ty).map(|(rows, rows_span)| ControlSetKind::Box { rows, rows_span })
        }
        ("control_norm_bound", ReturnType::Type(_, ty)) if is_f64(ty) => Some(ControlSetKind::Ball),
        _ => None,
    };
    let Some(kind) = kind else {
        errors.error(&f.sig, format!("expected `{signature}`"));
        return;
    };
    literal_bounds(&f, &kind, errors);
    if let Some(other) = &model.control_set {
        errors.error(
            &f.sig.ident,
            format!(
                "the model already bounds its controls with `{}`: declare one admissible set \
                 (a box or a bound of |u|)",
                other.ident
            ),
        );
        return;
    }
    model.control_set = Some(ControlSet {
        ident: f.sig.ident.clone(),
        kind,
    });
    model.others.push(ImplItem::Fn(f));
}

fn is_f64(ty: &Type) -> bool {
    matches!(ty, Type::Path(p) if p.qself.is_none() && p.path.is_ident("f64"))
}

/// `m` and its span from `[[f64; 2]; m]`.
fn bounds_rows(ty: &Type) -> Option<(usize, proc_macro2::Span)> {
    use syn::spanned::Spanned as _;
    let Type::Array(outer) = ty else { return None };
    let Type::Array(inner) = &*outer.elem else {
        return None;
    };
    let len = |e: &syn::Expr| match e {
        syn::Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Int(i),
            ..
        }) => i.base10_parse::<usize>().ok(),
        _ => None,
    };
    (is_f64(&inner.elem) && len(&inner.len) == Some(2))
        .then(|| len(&outer.len).map(|m| (m, outer.len.span())))
        .flatten()
}

/// The value of a literal number, with a leading minus (`None` for anything else).
fn literal_value(e: &syn::Expr) -> Option<f64> {
    match e {
        syn::Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Float(x),
            ..
        }) => x.base10_parse().ok(),
        syn::Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Int(x),
            ..
        }) => x.base10_parse().ok(),
        syn::Expr::Unary(syn::ExprUnary {
            op: syn::UnOp::Neg(_),
            expr,
            ..
        }) => literal_value(expr).map(|x: f64| -x),
        syn::Expr::Paren(p) => literal_value(&p.expr),
        _ => None,
    }
}

/// Checks the bounds a body gives as literals: every `[lower, upper]` with `lower < upper`, a
/// norm bound positive. Bounds read from fields are checked when a problem is solved.
fn literal_bounds(f: &ImplItemFn, kind: &ControlSetKind, errors: &mut Errors) {
    let Some(syn::Stmt::Expr(body, None)) = f.block.stmts.last() else {
        return;
    };
    match (kind, body) {
        // Literals are never NaN: `<=` and `>=` say "not positive", "not ordered".
        (ControlSetKind::Ball, value) if literal_value(value).is_some_and(|r| r <= 0.0) => {
            errors.error(value, "the bound of |u| must be positive");
        }
        (ControlSetKind::Box { .. }, syn::Expr::Array(rows)) => {
            for row in &rows.elems {
                let syn::Expr::Array(pair) = row else {
                    continue;
                };
                let values: Vec<Option<f64>> = pair.elems.iter().map(literal_value).collect();
                if let [Some(lower), Some(upper)] = values[..] {
                    if lower >= upper {
                        errors.error(
                            row,
                            "a control bound is `[lower, upper]` with lower < upper",
                        );
                    }
                }
            }
        }
        _ => {}
    }
}

/// Puts a parsed model function in its slot of the model, unless the slot is taken (or a
/// symmetry of that name exists).
fn store(parsed: ModelFn, model: &mut Model, errors: &mut Errors) {
    let name = parsed.ident.to_string();
    let slot = match parsed.role {
        Role::Drift => &mut model.drift,
        Role::Anchor => &mut model.anchor,
        Role::Metric => &mut model.metric,
        Role::Terminal => &mut model.terminal,
        Role::RunningCost => &mut model.running_cost,
        Role::TerminalConstraint => &mut model.terminal_constraint,
        Role::Symmetry => {
            if model.symmetries.iter().any(|s| s.ident == parsed.ident) {
                errors.error(&parsed.ident, format!("duplicate symmetry `{name}`"));
            } else {
                model.symmetries.push(parsed);
            }
            return;
        }
    };
    if slot.is_some() {
        errors.error(&parsed.ident, format!("duplicate model function `{name}`"));
    } else {
        *slot = Some(parsed);
    }
}

fn unknown_function(name: &str) -> (String, Option<Role>) {
    let closest = Role::NAMED
        .iter()
        .map(|(n, r)| (*n, *r, edit_distance(name, n)))
        .min_by_key(|(_, _, d)| *d)
        .filter(|(n, _, d)| *d <= (n.len() / 3).max(2));
    let known = "`drift`, `anchor`, `metric`, `terminal`, `running_cost`, `terminal_constraint`, \
                 `control_bounds`, `control_norm_bound`";
    match closest {
        Some((n, role, _)) => (
            format!("unknown model function `{name}`; did you mean `{n}`?"),
            Some(role),
        ),
        None => (
            format!(
                "unknown model function `{name}`; expected one of {known}, a `#[symmetry]` \
                 generator, or a function marked `#[helper]`"
            ),
            None,
        ),
    }
}

/// Levenshtein distance.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// Checks the signature of the model function `f` in the role `role` and reads the shapes of
/// its arguments and result. Every problem is recorded, in the order of the signature;
/// `None` when there was one.
fn signature(f: ImplItemFn, role: Role, errors: &mut Errors) -> Option<ModelFn> {
    let sig = &f.sig;
    let name = sig.ident.to_string();
    let mut errs = Errors::default();
    qualifiers(&f, &name, role, &mut errs);
    receiver(sig, &name, role, &mut errs);
    let scalar = scalar_parameter(sig, &name, role, &mut errs);
    let typed = typed_arguments(sig);
    let expected = role.arguments();
    let (time_arg, typed, reported) = split_time(&typed, scalar.as_ref(), &name, role, &mut errs);
    if !reported {
        arity(sig, (&typed, time_arg.is_some()), &name, role, &mut errs);
    }
    let (args, ret) = match &scalar {
        Some(s) => shapes(sig, &typed, s, &name, role, &mut errs),
        None => (Vec::new(), None),
    };
    let time = match (&scalar, time_arg) {
        (Some(s), Some(t)) => time_shape(t, s, &mut errs),
        _ => None,
    };
    let reads = (0..expected.len())
        .map(|i| reads::reads(&f.block, typed.get(i).copied()))
        .collect();

    let ok = errs.is_empty();
    if let Err(e) = errs.finish() {
        errors.push(e);
    }
    if !ok || args.len() != expected.len() {
        return None;
    }
    Some(ModelFn {
        role,
        ident: sig.ident.clone(),
        scalar: scalar?,
        args,
        time,
        ret: ret?,
        reads,
        item: f,
    })
}

/// Qualifiers: the generated code calls model functions as plain functions, so they are not
/// `const`, `async`, `unsafe`, `extern`, `default` or variadic.
fn qualifiers(f: &ImplItemFn, name: &str, role: Role, errs: &mut Errors) {
    let sig = &f.sig;
    if let Some(c) = &sig.constness {
        errs.error(
            c,
            format!("`{name}` cannot be a `const fn`: `{}`", role.signature()),
        );
    }
    if let Some(a) = &sig.asyncness {
        errs.error(
            a,
            format!(
                "`{name}` cannot be `async`: the generated derivative code calls model \
                 functions synchronously, on `f64` and on dual numbers"
            ),
        );
    }
    if let Some(u) = &sig.unsafety {
        errs.error(
            u,
            format!(
                "`{name}` cannot be an `unsafe fn`: the generated code calls it from safe code; \
                 put an `unsafe` block inside the body instead"
            ),
        );
    }
    if let Some(abi) = &sig.abi {
        errs.error(abi, format!("`{name}` uses the Rust ABI: remove `extern`"));
    }
    if let Some(d) = &f.defaultness {
        errs.error(d, format!("`{name}` cannot be a `default fn`"));
    }
    if let Some(v) = &sig.variadic {
        errs.error(v, format!("`{name}` cannot be variadic"));
    }
}

/// The receiver: `&self`, first.
fn receiver(sig: &syn::Signature, name: &str, role: Role, errs: &mut Errors) {
    match sig.inputs.first() {
        Some(FnArg::Receiver(r)) if r.reference.is_some() && r.mutability.is_none() => {}
        Some(FnArg::Receiver(r)) => errs.error(r, format!("`{name}` takes `&self`")),
        _ => errs.error(
            &sig.ident,
            format!("`{name}` takes `&self` first: `{}`", role.signature()),
        ),
    }
}

/// The scalar type parameter: exactly one type parameter, with a bound, and no const
/// parameters.
fn scalar_parameter(
    sig: &syn::Signature,
    name: &str,
    role: Role,
    errs: &mut Errors,
) -> Option<syn::Ident> {
    let type_params: Vec<_> = sig.generics.type_params().collect();
    for p in &sig.generics.params {
        if let GenericParam::Const(c) = p {
            errs.error(
                c,
                "model functions take no const parameters; write array lengths as literals",
            );
        }
    }
    match type_params.as_slice() {
        [] => {
            no_scalar_parameter(sig, name, role, errs);
            None
        }
        [p] => {
            if p.bounds.is_empty() && sig.generics.where_clause.is_none() {
                errs.error(
                    p,
                    format!(
                        "the scalar parameter needs the `Scalar` bound: `<{}: Scalar>`",
                        p.ident
                    ),
                );
            }
            Some(p.ident.clone())
        }
        [_, second, ..] => {
            errs.error(
                second,
                "model functions take exactly one type parameter, the scalar",
            );
            None
        }
    }
}

/// The error for a model function without a type parameter: at the first `f64`/`f32` of the
/// signature when there is one (the function was written for `f64`), else at its name.
fn no_scalar_parameter(sig: &syn::Signature, name: &str, role: Role, errs: &mut Errors) {
    let plain = sig
        .inputs
        .iter()
        .filter_map(|a| match a {
            FnArg::Typed(t) => Some(&*t.ty),
            FnArg::Receiver(_) => None,
        })
        .chain(match &sig.output {
            ReturnType::Type(_, t) => Some(&**t),
            ReturnType::Default => None,
        })
        .find_map(find_float);
    match plain {
        Some(ty) => errs.error(
            ty,
            format!(
                "model functions are generic over the scalar: write \
                 `fn {name}<S: Scalar>(…)` and use `S` instead of `{}` (the model is \
                 evaluated on dual numbers for its derivatives)",
                ty.to_token_stream()
            ),
        ),
        None => errs.error(
            &sig.ident,
            format!(
                "`{name}` must be generic over the scalar: `{}`",
                role.signature()
            ),
        ),
    }
}

/// The arguments besides the receiver.
fn typed_arguments(sig: &syn::Signature) -> Vec<&syn::PatType> {
    sig.inputs
        .iter()
        .filter_map(|a| match a {
            FnArg::Typed(t) => Some(t),
            FnArg::Receiver(_) => None,
        })
        .collect()
}

/// Separates the time `t` from the other arguments: the first of one argument more than the
/// role's (drift, anchor, metric and running cost only). Returns the time, the other arguments, and whether
/// an error about the time was recorded (a time argument last, or on another role).
fn split_time<'s>(
    typed: &[&'s syn::PatType],
    scalar: Option<&syn::Ident>,
    name: &str,
    role: Role,
    errs: &mut Errors,
) -> (Option<&'s syn::PatType>, Vec<&'s syn::PatType>, bool) {
    let (Some(first), Some(last)) = (typed.first(), typed.last()) else {
        return (None, typed.to_vec(), false);
    };
    if typed.len() != role.arguments().len() + 1 {
        return (None, typed.to_vec(), false);
    }
    let (first_scalar, last_scalar) = (
        scalar_like(&first.ty, scalar),
        scalar_like(&last.ty, scalar),
    );
    if !role.may_take_time() && first_scalar {
        errs.error(
            first,
            format!(
                "`{name}` cannot depend on time: only `drift`, `anchor`, `metric` and \
                 `running_cost` take the time `t: S` as their first argument: `{}`",
                role.signature()
            ),
        );
        return (None, typed[1..].to_vec(), true);
    }
    if !role.may_take_time() {
        return (None, typed.to_vec(), false);
    }
    if !first_scalar && last_scalar {
        errs.error(
            last,
            format!("the time comes first: `{}`", role.timed_signature()),
        );
        return (None, typed[..typed.len() - 1].to_vec(), true);
    }
    (Some(*first), typed[1..].to_vec(), false)
}

/// Whether `ty` is written as a scalar: the scalar parameter, `f64` or `f32`.
fn scalar_like(ty: &Type, scalar: Option<&syn::Ident>) -> bool {
    match ty {
        Type::Paren(p) => scalar_like(&p.elem, scalar),
        Type::Group(g) => scalar_like(&g.elem, scalar),
        Type::Path(p) if p.qself.is_none() => {
            ["f64", "f32"].iter().any(|n| p.path.is_ident(n))
                || scalar.is_some_and(|s| p.path.is_ident(s))
        }
        _ => false,
    }
}

/// The shape of the time argument (checked to be `S` by the validator); `f64` is an error
/// of its own, since a plain time is what one would naturally write.
fn time_shape(
    arg: &syn::PatType,
    scalar: &syn::Ident,
    errs: &mut Errors,
) -> Option<Spanned<Shape>> {
    if let Type::Path(p) = &*arg.ty {
        if p.path.is_ident("f64") || p.path.is_ident("f32") {
            errs.error(
                &arg.ty,
                format!(
                    "the time is a scalar like the other arguments: write `{}: {scalar}` \
                     (the model is evaluated on dual numbers; `t` is a constant of them)",
                    arg.pat.to_token_stream()
                ),
            );
            return None;
        }
    }
    shape(&arg.ty, scalar, errs)
}

/// The number of arguments besides `&self` (and the time) that the role takes.
fn arity(
    sig: &syn::Signature,
    (typed, timed): (&[&syn::PatType], bool),
    name: &str,
    role: Role,
    errs: &mut Errors,
) {
    let expected = role.arguments();
    let found = typed.len() + usize::from(timed);
    if role.may_take_time() && found > expected.len() + 1 {
        errs.error(
            sig.inputs.to_token_stream(),
            format!(
                "`{name}` takes {} argument{} ({}) besides `&self`, or the time first and \
                 then these (t, {}), found {found}: `{}`",
                expected.len(),
                if expected.len() == 1 { "" } else { "s" },
                expected.join(", "),
                expected.join(", "),
                role.timed_signature()
            ),
        );
        return;
    }
    if typed.len() != expected.len() {
        let what = if typed.is_empty() {
            sig.ident.to_token_stream()
        } else {
            sig.inputs.to_token_stream()
        };
        errs.error(
            what,
            format!(
                "`{name}` takes {} argument{} ({}) besides `&self`, found {}: `{}`",
                expected.len(),
                if expected.len() == 1 { "" } else { "s" },
                expected.join(", "),
                typed.len(),
                role.signature()
            ),
        );
    }
}

/// The shapes of the arguments that could be read, and of the result (which must exist).
fn shapes(
    sig: &syn::Signature,
    typed: &[&syn::PatType],
    scalar: &syn::Ident,
    name: &str,
    role: Role,
    errs: &mut Errors,
) -> (Vec<Spanned<Shape>>, Option<Spanned<Shape>>) {
    let args = typed
        .iter()
        .filter_map(|arg| shape(&arg.ty, scalar, errs))
        .collect();
    let ret = match &sig.output {
        ReturnType::Default => {
            errs.error(
                &sig.ident,
                format!("`{name}` must return a value: `{}`", role.signature()),
            );
            None
        }
        ReturnType::Type(_, ty) => shape(ty, scalar, errs),
    };
    (args, ret)
}

/// The first `f64`/`f32` in a type, if any.
fn find_float(ty: &Type) -> Option<&Type> {
    match ty {
        Type::Path(p) if p.path.is_ident("f64") || p.path.is_ident("f32") => Some(ty),
        Type::Array(a) => find_float(&a.elem),
        Type::Reference(r) => find_float(&r.elem),
        Type::Paren(p) => find_float(&p.elem),
        Type::Group(g) => find_float(&g.elem),
        Type::Slice(s) => find_float(&s.elem),
        _ => None,
    }
}

/// Reads `S`, `[S; n]` or `[[S; c]; r]`.
fn shape(ty: &Type, scalar: &syn::Ident, errors: &mut Errors) -> Option<Spanned<Shape>> {
    use syn::spanned::Spanned as _;
    let span = ty.span();
    match ty {
        Type::Paren(p) => shape(&p.elem, scalar, errors),
        Type::Group(g) => shape(&g.elem, scalar, errors),
        Type::Path(p) if p.qself.is_none() && p.path.is_ident(scalar) => Some(Spanned {
            value: Shape::Scalar,
            span,
            len_span: span,
        }),
        Type::Path(p) if p.path.is_ident("f64") || p.path.is_ident("f32") => {
            errors.error(
                ty,
                format!(
                    "use the scalar parameter `{scalar}` instead of `{}`: model functions are \
                     evaluated on dual numbers for their derivatives",
                    p.path.to_token_stream()
                ),
            );
            None
        }
        Type::Array(a) => {
            let inner = shape(&a.elem, scalar, errors)?;
            let n = array_len(&a.len, errors)?;
            let len_span = a.len.span();
            match inner.value {
                Shape::Scalar => Some(Spanned {
                    value: Shape::Vector(n),
                    span,
                    len_span,
                }),
                Shape::Vector(c) => Some(Spanned {
                    value: Shape::Matrix(n, c),
                    span,
                    len_span,
                }),
                Shape::Matrix(..) => {
                    errors.error(ty, "model functions take scalars, vectors `[S; n]` and matrices `[[S; m]; n]`, not deeper arrays");
                    None
                }
            }
        }
        Type::Reference(r) => {
            errors.error(
                ty,
                format!("take arrays by value: `{}`", r.elem.to_token_stream()),
            );
            None
        }
        _ => {
            errors.error(
                ty,
                format!("expected `{scalar}`, `[{scalar}; n]` or `[[{scalar}; m]; n]`"),
            );
            None
        }
    }
}

fn array_len(len: &Expr, errors: &mut Errors) -> Option<usize> {
    if let Expr::Lit(syn::ExprLit {
        lit: Lit::Int(i), ..
    }) = len
    {
        if let Ok(n) = i.base10_parse::<usize>() {
            if n == 0 {
                errors.error(len, "dimensions must be at least 1");
                return None;
            }
            return Some(n);
        }
    }
    errors.error(
        len,
        "array lengths in model signatures must be integer literals (the macro reads the \
         dimensions from them)",
    );
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions_come_from_the_closest_name() {
        assert_eq!(edit_distance("drfit", "drift"), 2);
        assert_eq!(edit_distance("metrc", "metric"), 1);
        assert_eq!(unknown_function("metrc").1, Some(Role::Metric));
        assert_eq!(
            unknown_function("terminal_constraints").1,
            Some(Role::TerminalConstraint)
        );
        assert_eq!(unknown_function("energy").1, None);
    }
}
