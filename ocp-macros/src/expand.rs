//! Stage 3: the implementation of `ocp::System` for a validated model.
//!
//! Everything is emitted inside one anonymous `const _: () = { … };` block:
//!
//! - a private trait holding the model functions (their bodies, with the arithmetic
//!   rewritten), implemented for the model type;
//! - the model type's inherent impl block: the user's functions as thin forwarders to that
//!   trait (so they stay callable, `model.drift::<f64>(…)`), the helpers and constants;
//! - `impl ocp::System<d, m>`, which calls the model functions through the private trait;
//! - a marker trait implementation.
//!
//! The generated code names the model functions only through the private trait of its own
//! block, so that a second `#[ocp_system]` block for the same type cannot make those calls
//! ambiguous: the mistake shows as one conflicting implementation of the marker trait at the
//! second block (plus the user's own duplicate function names), not as a cascade of errors
//! inside generated code. Every path in generated code is absolute (`::core::…`, the `ocp`
//! crate's path), so that user imports cannot shadow it.

use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote, quote_spanned};
use syn::spanned::Spanned as _;
use syn::{Attribute, FnArg, Ident, ImplItem, ImplItemFn, Pat, PatIdent, Type};

use crate::errors::Errors;
use crate::ir::{ControlSetKind, Dims, Model, ModelFn, Reads, Shape};
use crate::rewrite::{self, Functions, Kind};
use crate::{fallback, parse, validate};

/// Runs the three stages.
pub fn ocp_system(args: TokenStream, input: TokenStream) -> TokenStream {
    let mut errors = Errors::default();
    let Some(model) = parse::model(args, input.clone(), &mut errors) else {
        // Not an impl block: pass the item on so that nothing else breaks.
        let e = errors.to_compile_errors();
        return quote!(#e #input);
    };
    let dims = validate::model(&model, &mut errors);
    match (&model.drift, &model.anchor) {
        (Some(drift), Some(anchor)) if errors.is_empty() => expand(&model, drift, anchor, dims),
        _ => fallback::model(&model, dims, &errors),
    }
}

/// The model functions in a fixed order.
fn model_functions(model: &Model) -> Vec<&ModelFn> {
    [
        &model.drift,
        &model.anchor,
        &model.metric,
        &model.terminal,
        &model.running_cost,
        &model.terminal_constraint,
    ]
    .into_iter()
    .flatten()
    .chain(&model.symmetries)
    .collect()
}

/// What the functions of the block return, for the arithmetic rewrite.
fn functions(model: &Model) -> Functions {
    let mut table = Functions::new();
    for f in model_functions(model) {
        let kind = match f.ret.value {
            Shape::Scalar => Kind::Scalar,
            Shape::Vector(_) => Kind::Array(Box::new(Kind::Scalar)),
            Shape::Matrix(..) => Kind::Array(Box::new(Kind::Array(Box::new(Kind::Scalar)))),
        };
        table.insert(f.ident.to_string(), kind);
    }
    for (f, scalar) in &model.helpers {
        if let syn::ReturnType::Type(_, ty) = &f.sig.output {
            table.insert(
                f.sig.ident.to_string(),
                rewrite::type_kind(ty, scalar.as_ref()),
            );
        }
    }
    table
}

/// A function with its body's arithmetic rewritten for the scalar `scalar`.
fn rewritten(f: &ImplItemFn, scalar: &Ident, model: &Model, table: &Functions) -> ImplItemFn {
    let mut func = f.clone();
    let arguments: Vec<(&Pat, &Type)> = f
        .sig
        .inputs
        .iter()
        .filter_map(|a| match a {
            FnArg::Typed(t) => Some((&*t.pat, &*t.ty)),
            FnArg::Receiver(_) => None,
        })
        .collect();
    let returns = match &f.sig.output {
        syn::ReturnType::Type(_, ty) => rewrite::type_kind(ty, Some(scalar)),
        syn::ReturnType::Default => rewrite::Kind::Unknown,
    };
    rewrite::body(
        &mut func.block,
        (scalar, &model.krate),
        &arguments,
        (table, &returns),
    );
    func
}

/// The `#[helper]` functions, rewritten where they are generic over a scalar.
pub fn helper_items(model: &Model) -> Vec<ImplItem> {
    let table = functions(model);
    model
        .helpers
        .iter()
        .map(|(f, scalar)| match scalar {
            Some(s) => ImplItem::Fn(rewritten(f, s, model, &table)),
            None => ImplItem::Fn(f.clone()),
        })
        .collect()
}

/// Attributes that describe the function to its callers (they go on the forwarder).
fn is_interface_attribute(a: &Attribute) -> bool {
    ["doc", "must_use", "deprecated"]
        .iter()
        .any(|n| a.path().is_ident(n))
}

/// Lint levels other than `expect` (they go on both copies).
fn is_lint_level(a: &Attribute) -> bool {
    ["allow", "warn", "deny", "forbid"]
        .iter()
        .any(|n| a.path().is_ident(n))
}

/// The arguments of `f` with simple names: the user's name where it is a plain identifier,
/// `argN` otherwise.
fn plain_arguments(f: &ImplItemFn) -> (syn::Signature, Vec<Ident>) {
    let mut sig = f.sig.clone();
    let mut names = Vec::new();
    for (i, arg) in sig.inputs.iter_mut().enumerate() {
        if let FnArg::Typed(t) = arg {
            let name = match &*t.pat {
                Pat::Ident(p) if p.subpat.is_none() => p.ident.clone(),
                _ => format_ident!("arg{}", i),
            };
            t.attrs.clear();
            *t.pat = Pat::Ident(PatIdent {
                attrs: Vec::new(),
                by_ref: None,
                mutability: None,
                ident: name.clone(),
                subpat: None,
            });
            names.push(name);
        }
    }
    (sig, names)
}

/// The whole expansion for a valid model: the private trait of the block with its
/// implementation, the inherent impl block, `impl ocp::System` and the marker implementation,
/// in one anonymous `const` block.
fn expand(model: &Model, drift: &ModelFn, anchor: &ModelFn, dims: Dims) -> TokenStream {
    let expander = Expander::new(model, dims);
    let private_trait = expander.private_trait();
    let inherent = expander.inherent_impl();
    let system = expander.system_impl(drift, anchor);
    let marker = expander.marker_impl();
    quote! {
        const _: () = {
            #private_trait

            #inherent

            #system

            #marker
        };
    }
}

/// What the generated items share: the model, its dimensions, and the paths and types they
/// all spell out.
struct Expander<'a> {
    model: &'a Model,
    self_ty: &'a Type,
    krate: &'a syn::Path,
    impl_generics: syn::ImplGenerics<'a>,
    where_clause: Option<&'a syn::WhereClause>,
    /// Degrees of freedom.
    d: usize,
    /// Controls.
    m: usize,
    /// Terminal constraints.
    k: usize,
    /// The phase-space dimension 2d, the number of dual variables seeded in (q, q̇).
    n2: usize,
    /// `krate::__private`.
    p: TokenStream,
    f64_: TokenStream,
    usize_: TokenStream,
    /// `SVector<f64, d>`.
    vec_d: TokenStream,
    /// `SMatrix<f64, d, d>`.
    mat_d: TokenStream,
    /// The private trait of this block, which holds the model functions.
    fns: Ident,
}

impl<'a> Expander<'a> {
    fn new(model: &'a Model, dims: Dims) -> Self {
        let Dims {
            dof: d,
            controls: m,
            constraints: k,
        } = dims;
        let krate = &model.krate;
        let (impl_generics, _, where_clause) = model.item.generics.split_for_impl();
        let p = quote!(#krate::__private);
        let f64_ = quote!(::core::primitive::f64);
        let vec_d = quote!(#p::SVector<#f64_, #d>);
        let mat_d = quote!(#p::SMatrix<#f64_, #d, #d>);
        Expander {
            model,
            self_ty: &model.item.self_ty,
            krate,
            impl_generics,
            where_clause,
            d,
            m,
            k,
            n2: 2 * d,
            p,
            f64_,
            usize_: quote!(::core::primitive::usize),
            vec_d,
            mat_d,
            fns: Ident::new("__OcpModelFunctions", Span::call_site()),
        }
    }

    /// The model function `f` instantiated on `scalar`, called through the private trait:
    /// `<Model as __OcpModelFunctions>::drift::<scalar>`.
    fn call(&self, f: &ModelFn, scalar: TokenStream) -> TokenStream {
        let Self { self_ty, fns, .. } = self;
        let ident = &f.ident;
        quote!(<#self_ty as #fns>::#ident::<#scalar>)
    }

    /// The argument `x: &SVector<f64, d>` as the `[f64; d]` that model functions take.
    fn array_of(&self, x: TokenStream) -> TokenStream {
        let Self { f64_, d, .. } = self;
        quote!(::core::convert::Into::<[#f64_; #d]>::into(*#x))
    }

    /// The model type as written, without spaces (`System::NAME`).
    fn type_name(&self) -> String {
        let self_ty = self.self_ty;
        quote!(#self_ty).to_string().replace(' ', "")
    }

    /// `n` as a literal at the user's type, so that a second block for the same type is
    /// reported there.
    fn at_type(&self, n: usize) -> proc_macro2::Literal {
        let mut lit = proc_macro2::Literal::usize_unsuffixed(n);
        lit.set_span(self.self_ty.span());
        lit
    }

    /// The private trait of the block, `trait __OcpModelFunctions { fn drift<S: Scalar>(…);
    /// … }`, and its implementation for the model type: the model functions with their
    /// arithmetic rewritten. The block's lint levels (and `expect`) apply to these bodies.
    fn private_trait(&self) -> TokenStream {
        let Self {
            model,
            self_ty,
            impl_generics,
            where_clause,
            fns,
            ..
        } = self;
        let table = functions(model);
        let model_fns = model_functions(model);
        let declarations = model_fns.iter().map(|f| {
            let (sig, _) = plain_arguments(&f.item);
            quote!(#sig;)
        });
        let bodies = model_fns.iter().map(|f| private_body(f, model, &table));
        let impl_attrs = model
            .item
            .attrs
            .iter()
            .filter(|a| is_lint_level(a) || a.path().is_ident("expect"));
        quote! {
            trait #fns {
                #(#declarations)*
            }

            #(#impl_attrs)*
            impl #impl_generics #fns for #self_ty #where_clause {
                #(#bodies)*
            }
        }
    }

    /// The model type's inherent impl block: the model functions as forwarders to the
    /// private trait, the helpers, and the other items of the user's block.
    fn inherent_impl(&self) -> TokenStream {
        let Self {
            model,
            self_ty,
            impl_generics,
            where_clause,
            ..
        } = self;
        let inherent_attrs = model
            .item
            .attrs
            .iter()
            .filter(|a| !a.path().is_ident("expect"));
        let forwarders = model_functions(model)
            .into_iter()
            .map(|f| self.forwarder(f));
        let helpers = helper_items(model);
        let others = &model.others;
        quote! {
            #(#inherent_attrs)*
            impl #impl_generics #self_ty #where_clause {
                #(#forwarders)*
                #(#helpers)*
                #(#others)*
            }
        }
    }

    /// The user's function `f` as a thin forwarder to the private trait, so that it stays
    /// callable (`model.drift::<f64>(…)`), with the attributes that describe it to callers.
    /// It is spanned at the user's function, where a duplicate definition is reported.
    fn forwarder(&self, f: &ModelFn) -> TokenStream {
        let (sig, names) = plain_arguments(&f.item);
        let attrs = f
            .item
            .attrs
            .iter()
            .filter(|a| is_interface_attribute(a) || is_lint_level(a));
        let (vis, ident, scalar, fns) = (&f.item.vis, &f.ident, &f.scalar, &self.fns);
        quote_spanned! {f.item.sig.span()=>
            #(#attrs)*
            #[allow(dead_code)]
            #[inline]
            #vis #sig {
                <Self as #fns>::#ident::<#scalar>(self, #(#names),*)
            }
        }
    }

    /// `impl ocp::System<d, m> for Model { … }`, documented with the model's dimensions.
    /// The header and the braces are spanned at the user's type: a second block for the same
    /// type is reported there, and a conflicting implementation at the span of the whole item.
    fn system_impl(&self, drift: &ModelFn, anchor: &ModelFn) -> TokenStream {
        let Self {
            self_ty,
            krate,
            impl_generics,
            where_clause,
            ..
        } = self;
        let (d_at_type, m_at_type) = (self.at_type(self.d), self.at_type(self.m));
        let mut doc = proc_macro2::Literal::string(&self.system_doc());
        doc.set_span(self_ty.span());
        let header = quote_spanned! {self_ty.span()=>
            #[doc = #doc]
            impl #impl_generics #krate::System<#d_at_type, #m_at_type> for #self_ty #where_clause
        };
        let items = [
            self.constants(),
            self.drift_methods(drift),
            self.anchor_method(anchor),
            self.metric_method(),
            self.control_jet(anchor),
            self.terminal_jet(),
            self.running_cost_jet(),
            self.admissible_controls(),
            self.terminal_constraint_jet(),
            self.symmetry_generator(),
        ];
        let mut body = proc_macro2::Group::new(proc_macro2::Delimiter::Brace, quote!(#(#items)*));
        body.set_span(self_ty.span());
        quote!(#header #body)
    }

    /// The doc comment of the `System` implementation: the model's dimensions in words.
    fn system_doc(&self) -> String {
        let (d, m, k) = (self.d, self.m, self.k);
        let symmetries = self.model.symmetries.len();
        format!(
            "The new Lagrangian of `{}`: d = {d} degrees of freedom, m = {m} control{}, {} \
             symmetr{}{}.",
            self.type_name(),
            if m == 1 { "" } else { "s" },
            symmetries,
            if symmetries == 1 { "y" } else { "ies" },
            if k > 0 {
                format!(", {k} terminal constraint{}", if k == 1 { "" } else { "s" })
            } else {
                String::new()
            }
        )
    }

    /// `NAME`, `SYMMETRIES` (the generators' names, in index order) and
    /// `TERMINAL_CONSTRAINTS`.
    fn constants(&self) -> TokenStream {
        let Self { usize_, k, .. } = self;
        let name = self.type_name();
        let symmetry_names = self.model.symmetries.iter().map(|s| s.ident.to_string());
        // Emitted only for a time-dependent model: an autonomous one keeps the default.
        let time_dependent = self.time_dependent().then(|| {
            quote!(
                const TIME_DEPENDENT: ::core::primitive::bool = true;
            )
        });
        let running_cost = self.model.running_cost.is_some().then(|| {
            quote!(
                const RUNNING_COST: ::core::primitive::bool = true;
            )
        });
        quote! {
            const NAME: &'static ::core::primitive::str = #name;
            const SYMMETRIES: &'static [&'static ::core::primitive::str] =
                &[#(#symmetry_names),*];
            const TERMINAL_CONSTRAINTS: #usize_ = #k;
            #time_dependent
            #running_cost
        }
    }

    /// Whether a drift, anchor, metric or running cost takes the time.
    fn time_dependent(&self) -> bool {
        let m = self.model;
        [&m.drift, &m.anchor, &m.metric, &m.running_cost]
            .into_iter()
            .flatten()
            .any(|f| f.time.is_some())
    }

    /// The time argument of a call of `f` on `scalar`: `lift::<scalar>(t),` (the time is a
    /// constant of the dual numbers), or nothing when `f` does not take it.
    fn time_arg(&self, f: &ModelFn, scalar: &TokenStream) -> TokenStream {
        let Self { p, f64_, .. } = self;
        match f.time {
            Some(_) => quote!(#p::lift::<#scalar, #f64_>(t),),
            None => TokenStream::new(),
        }
    }

    /// The name of a `System` method and its time parameter: `name_at` with `t: f64` when the
    /// method depends on time, else `name` as it is.
    fn timed(&self, name: &str, timed: bool) -> (Ident, TokenStream) {
        let f64_ = &self.f64_;
        if timed {
            (format_ident!("{name}_at"), quote!(t: #f64_,))
        } else {
            (format_ident!("{name}"), TokenStream::new())
        }
    }

    /// For a time-dependent method: the autonomous `name(params) -> ret`, the model at
    /// `t = 0` (`<Self as System>::name_at(self, 0.0, args)`); nothing otherwise.
    fn at_time_zero(
        &self,
        (name, timed): (&str, bool),
        params: TokenStream,
        args: TokenStream,
        ret: TokenStream,
    ) -> TokenStream {
        if !timed {
            return TokenStream::new();
        }
        let Self { krate, d, m, .. } = self;
        let (name, at) = (format_ident!("{name}"), format_ident!("{name}_at"));
        quote! {
            #[inline]
            fn #name(&self, #params) -> #ret {
                <Self as #krate::System<#d, #m>>::#at(self, 0.0, #args)
            }
        }
    }

    /// The dual variables of the components that `reads` marks read, numbered from `first`
    /// (`Some(j)` or `None` per component), and the next free number.
    fn variables(&self, reads: &[&Reads], first: usize) -> (Vec<Option<usize>>, usize) {
        let mut next = first;
        let vars = (0..self.d)
            .map(|i| {
                reads.iter().any(|r| r.component(i)).then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect();
        (vars, next)
    }

    /// `Seeds { q, v }` for the given variables, and the number of dual variables (at least
    /// one: a function that reads nothing still gets a dual type).
    fn seeds(
        &self,
        q: &[Option<usize>],
        v: &[Option<usize>],
        count: usize,
    ) -> (TokenStream, usize) {
        let p = &self.p;
        let option = |x: &Option<usize>| match x {
            Some(j) => quote!(::core::option::Option::Some(#j)),
            None => quote!(::core::option::Option::None),
        };
        let (q, v) = (q.iter().map(option), v.iter().map(option));
        (
            quote!(#p::Seeds { q: [#(#q),*], v: [#(#v),*] }),
            count.max(1),
        )
    }

    /// The seeds of the drift: the components of `q` it reads, then those of `q̇`.
    fn drift_seeds(&self, drift: &ModelFn) -> (TokenStream, usize) {
        let (q, next) = self.variables(&[&drift.reads[0]], 0);
        let (v, count) = self.variables(&[&drift.reads[1]], next);
        self.seeds(&q, &v, count)
    }

    /// `drift` on `f64`, `drift_jet` on second-order duals (the drift's contribution to the
    /// Hamiltonian and its derivatives), and `drift_costate_gradient` on first-order duals
    /// (`drift_at`, … with the time when the drift takes it).
    fn drift_methods(&self, drift: &ModelFn) -> TokenStream {
        let Self {
            p, f64_, vec_d, d, ..
        } = self;
        let (seeds, jet_n) = self.drift_seeds(drift);
        let (q_array, v_array) = (self.array_of(quote!(q)), self.array_of(quote!(v)));
        let (dual2, dual) = (
            quote!(#p::Dual2SVec64<#jet_n>),
            quote!(#p::DualSVec64<#jet_n>),
        );
        let drift_f64 = self.call(drift, f64_.clone());
        let drift_dual2 = self.call(drift, dual2.clone());
        let drift_dual = self.call(drift, dual.clone());
        let (t_f64, t_dual2, t_dual) = (
            self.time_arg(drift, f64_),
            self.time_arg(drift, &dual2),
            self.time_arg(drift, &dual),
        );
        let timed = drift.time.is_some();
        let (name, t) = self.timed("drift", timed);
        let (name_jet, _) = self.timed("drift_jet", timed);
        let (name_gradient, _) = self.timed("drift_costate_gradient", timed);
        let autonomous = self.drift_at_time_zero(timed);
        quote! {
            #[inline]
            fn #name(&self, #t q: &#vec_d, v: &#vec_d) -> #vec_d {
                <#vec_d as ::core::convert::From<[#f64_; #d]>>::from(
                    #drift_f64(self, #t_f64 #q_array, #v_array)
                )
            }

            #[inline]
            fn #name_jet(&self, #t q: &#vec_d, v: &#vec_d, lam: &#vec_d) -> #p::DriftJet<#d> {
                const SEEDS: #p::Seeds<#d> = #seeds;
                let f = #drift_dual2(
                    self,
                    #t_dual2
                    #p::seed_dual2_with::<#d, #jet_n>(q, &SEEDS.q),
                    #p::seed_dual2_with::<#d, #jet_n>(v, &SEEDS.v),
                );
                #p::drift_jet::<#d, #jet_n>(&f, lam, &SEEDS)
            }

            #[inline]
            fn #name_gradient(
                &self,
                #t
                q: &#vec_d,
                v: &#vec_d,
                lam: &#vec_d,
            ) -> (#vec_d, #vec_d) {
                const SEEDS: #p::Seeds<#d> = #seeds;
                let f = #drift_dual(
                    self,
                    #t_dual
                    #p::seed_dual_with::<#d, #jet_n>(q, &SEEDS.q),
                    #p::seed_dual_with::<#d, #jet_n>(v, &SEEDS.v),
                );
                #p::drift_costate_gradient::<#d, #jet_n>(&f, lam, &SEEDS)
            }

            #autonomous
        }
    }

    /// For a time-dependent drift: `drift`, `drift_jet` and `drift_costate_gradient`, the
    /// drift at `t = 0`.
    fn drift_at_time_zero(&self, timed: bool) -> TokenStream {
        let Self { p, vec_d, d, .. } = self;
        let methods = [
            self.at_time_zero(
                ("drift", timed),
                quote!(q: &#vec_d, v: &#vec_d),
                quote!(q, v),
                vec_d.clone(),
            ),
            self.at_time_zero(
                ("drift_jet", timed),
                quote!(q: &#vec_d, v: &#vec_d, lam: &#vec_d),
                quote!(q, v, lam),
                quote!(#p::DriftJet<#d>),
            ),
            self.at_time_zero(
                ("drift_costate_gradient", timed),
                quote!(q: &#vec_d, v: &#vec_d, lam: &#vec_d),
                quote!(q, v, lam),
                quote!((#vec_d, #vec_d)),
            ),
        ];
        quote!(#(#methods)*)
    }

    /// `anchor`: ρ(q) on `f64`, as a d × m matrix (`anchor_at`: ρ(t, q)).
    fn anchor_method(&self, anchor: &ModelFn) -> TokenStream {
        let Self {
            p,
            f64_,
            vec_d,
            d,
            m,
            ..
        } = self;
        let anchor_f64 = self.call(anchor, f64_.clone());
        let q_array = self.array_of(quote!(q));
        let t_f64 = self.time_arg(anchor, f64_);
        let timed = anchor.time.is_some();
        let (name, t) = self.timed("anchor", timed);
        let ret = quote!(#p::SMatrix<#f64_, #d, #m>);
        let autonomous = self.at_time_zero(("anchor", timed), quote!(q: &#vec_d), quote!(q), ret);
        quote! {
            #[inline]
            fn #name(&self, #t q: &#vec_d) -> #p::SMatrix<#f64_, #d, #m> {
                let a = #anchor_f64(self, #t_f64 #q_array);
                #p::SMatrix::from_fn(|i, j| a[i][j])
            }

            #autonomous
        }
    }

    /// `metric`: g(q) on `f64`, or the identity when the model has no metric.
    fn metric_method(&self) -> TokenStream {
        let Self {
            p, f64_, vec_d, m, ..
        } = self;
        match &self.model.metric {
            Some(f) => {
                let metric_f64 = self.call(f, f64_.clone());
                let q_array = self.array_of(quote!(q));
                let t_f64 = self.time_arg(f, f64_);
                let timed = f.time.is_some();
                let (name, t) = self.timed("metric", timed);
                let ret = quote!(#p::SMatrix<#f64_, #m, #m>);
                let autonomous =
                    self.at_time_zero(("metric", timed), quote!(q: &#vec_d), quote!(q), ret);
                quote! {
                    fn #name(&self, #t q: &#vec_d) -> #p::SMatrix<#f64_, #m, #m> {
                        let g = #metric_f64(self, #t_f64 #q_array);
                        #p::SMatrix::from_fn(|i, j| g[i][j])
                    }

                    #autonomous
                }
            }
            None => quote! {
                fn metric(&self, _q: &#vec_d) -> #p::SMatrix<#f64_, #m, #m> {
                    #p::SMatrix::identity()
                }
            },
        }
    }

    /// The metric argument of `control_jet`: g(q) on second-order duals seeded in q (`qd`),
    /// `None` for the identity.
    fn metric_dual(&self, n: usize) -> TokenStream {
        let Self { p, f64_, m, .. } = self;
        match &self.model.metric {
            // A constant metric carries no derivatives: evaluate it on f64.
            Some(f) if !f.reads[0].any() => {
                let metric_f64 = self.call(f, f64_.clone());
                let q_array = self.array_of(quote!(q));
                let t_f64 = self.time_arg(f, f64_);
                quote!(::core::option::Option::Some(&#p::constant_matrix_dual2::<#n, #m>(
                    &#metric_f64(self, #t_f64 #q_array)
                )))
            }
            Some(f) => {
                let dual2 = quote!(#p::Dual2SVec64<#n>);
                let metric_dual2 = self.call(f, dual2.clone());
                let t_dual2 = self.time_arg(f, &dual2);
                quote!(::core::option::Option::Some(&#metric_dual2(self, #t_dual2 qd)))
            }
            None => quote!(::core::option::Option::None),
        }
    }

    /// `control_jet`: the optimal control and its derivatives, from the anchor (and the
    /// metric) on second-order duals seeded in q.
    fn control_jet(&self, anchor: &ModelFn) -> TokenStream {
        let Self {
            krate,
            p,
            vec_d,
            d,
            m,
            ..
        } = self;
        // The anchor and the metric are evaluated on the same duals: the components of q
        // that either reads.
        let mut reads = vec![&anchor.reads[0]];
        reads.extend(self.model.metric.iter().map(|g| &g.reads[0]));
        let (q_vars, count) = self.variables(&reads, 0);
        let (seeds, n) = self.seeds(&q_vars, &vec![None; *d], count);
        let dual2 = quote!(#p::Dual2SVec64<#n>);
        let anchor_dual2 = self.call(anchor, dual2.clone());
        let t_dual2 = self.time_arg(anchor, &dual2);
        let metric_dual = self.metric_dual(n);
        let timed = anchor.time.is_some() || self.model.metric.iter().any(|g| g.time.is_some());
        let (name, t) = self.timed("control_jet_within", timed);
        let ret = quote!(::core::result::Result<#p::ControlJet<#d, #m>, #krate::ModelError>);
        let controls_ty = quote!(#krate::Controls<#m>);
        let autonomous = self.at_time_zero(
            ("control_jet_within", timed),
            quote!(q: &#vec_d, lam: &#vec_d, controls: &#controls_ty),
            quote!(q, lam, controls),
            ret,
        );
        quote! {
            #[inline]
            fn #name(
                &self,
                #t
                q: &#vec_d,
                lam: &#vec_d,
                controls: &#controls_ty,
            ) -> ::core::result::Result<#p::ControlJet<#d, #m>, #krate::ModelError> {
                const SEEDS: #p::Seeds<#d> = #seeds;
                let qd = #p::seed_dual2_with::<#d, #n>(q, &SEEDS.q);
                let a = #anchor_dual2(self, #t_dual2 qd);
                #p::control_jet::<#d, #m, #n>(&a, #metric_dual, lam, &SEEDS.q, controls)
            }

            #autonomous
        }
    }

    /// `terminal_jet`: φ(q, v) on second-order duals seeded in (q, v), or zero when the
    /// model has no terminal cost.
    fn terminal_jet(&self) -> TokenStream {
        let Self {
            p, vec_d, d, n2, ..
        } = self;
        match &self.model.terminal {
            Some(f) => {
                let terminal_dual2 = self.call(f, quote!(#p::Dual2SVec64<#n2>));
                quote! {
                    fn terminal_jet(&self, q: &#vec_d, v: &#vec_d) -> #p::CostJet<#d> {
                        let phi = #terminal_dual2(
                            self,
                            #p::seed_dual2::<#d, #n2>(q, 0),
                            #p::seed_dual2::<#d, #n2>(v, #d),
                        );
                        #p::terminal_jet::<#d, #n2>(&phi)
                    }
                }
            }
            None => quote! {
                fn terminal_jet(&self, _q: &#vec_d, _v: &#vec_d) -> #p::CostJet<#d> {
                    #p::CostJet::zero()
                }
            },
        }
    }

    /// `running_cost_jet` (`running_cost_jet_at` when ℓ takes the time): ℓ(t, q, v) on
    /// second-order duals seeded in the components of q and v it reads; nothing (the trait's
    /// zero) when the model has no running cost.
    fn running_cost_jet(&self) -> TokenStream {
        let Some(f) = &self.model.running_cost else {
            return TokenStream::new();
        };
        let Self { p, vec_d, d, .. } = self;
        let (q, next) = self.variables(&[&f.reads[0]], 0);
        let (v, count) = self.variables(&[&f.reads[1]], next);
        let (seeds, n) = self.seeds(&q, &v, count);
        let dual2 = quote!(#p::Dual2SVec64<#n>);
        let cost_dual2 = self.call(f, dual2.clone());
        let t_dual2 = self.time_arg(f, &dual2);
        let timed = f.time.is_some();
        let (name, t) = self.timed("running_cost_jet", timed);
        let ret = quote!(#p::CostJet<#d>);
        let autonomous = self.at_time_zero(
            ("running_cost_jet", timed),
            quote!(q: &#vec_d, v: &#vec_d),
            quote!(q, v),
            ret.clone(),
        );
        quote! {
            #[inline]
            fn #name(&self, #t q: &#vec_d, v: &#vec_d) -> #ret {
                const SEEDS: #p::Seeds<#d> = #seeds;
                let ell = #cost_dual2(
                    self,
                    #t_dual2
                    #p::seed_dual2_with::<#d, #n>(q, &SEEDS.q),
                    #p::seed_dual2_with::<#d, #n>(v, &SEEDS.v),
                );
                #p::cost_jet_with::<#d, #n>(&ell, &SEEDS)
            }

            #autonomous
        }
    }

    /// `admissible_controls` from the model's `control_bounds` (a box) or
    /// `control_norm_bound` (a ball); nothing (the trait's unbounded set) without either.
    fn admissible_controls(&self) -> TokenStream {
        let Some(set) = &self.model.control_set else {
            return TokenStream::new();
        };
        let Self { krate, m, f64_, .. } = self;
        let ident = &set.ident;
        let body = match set.kind {
            ControlSetKind::Box { .. } => quote! {
                let bounds: [[#f64_; 2]; #m] = Self::#ident(self);
                #krate::Controls::Box {
                    lower: ::core::array::from_fn(|a| bounds[a][0]),
                    upper: ::core::array::from_fn(|a| bounds[a][1]),
                }
            },
            ControlSetKind::Ball => quote! {
                #krate::Controls::Ball { radius: Self::#ident(self) }
            },
        };
        quote! {
            #[inline]
            fn admissible_controls(&self) -> #krate::Controls<#m> {
                #body
            }
        }
    }

    /// `terminal_constraint_jet`: ψ(q, v) with its gradients and the Hessian of ν·ψ, or
    /// nothing (a zero Hessian) when the model has no terminal constraints.
    fn terminal_constraint_jet(&self) -> TokenStream {
        match &self.model.terminal_constraint {
            Some(f) => self.constraint_jet(f),
            None => self.no_constraint_jet(),
        }
    }

    /// `terminal_constraint_jet` for the constraints `f`, on second-order duals seeded in
    /// (q, v).
    fn constraint_jet(&self, f: &ModelFn) -> TokenStream {
        let Self {
            p,
            f64_,
            vec_d,
            mat_d,
            d,
            k,
            n2,
            ..
        } = self;
        let constraint_dual2 = self.call(f, quote!(#p::Dual2SVec64<#n2>));
        quote! {
            fn terminal_constraint_jet(
                &self,
                q: &#vec_d,
                v: &#vec_d,
                nu: &[#f64_],
                value: &mut [#f64_],
                grad: &mut [[#vec_d; 2]],
            ) -> [[#mat_d; 2]; 2] {
                let psi = #constraint_dual2(
                    self,
                    #p::seed_dual2::<#d, #n2>(q, 0),
                    #p::seed_dual2::<#d, #n2>(v, #d),
                );
                // Full-length buffers, copied out as far as the caller's slices reach
                // (a missing multiplier counts as 0): short slices never panic.
                let nu: [#f64_; #k] = ::core::array::from_fn(|j| match nu.get(j) {
                    ::core::option::Option::Some(x) => *x,
                    ::core::option::Option::None => 0.0,
                });
                let mut values = [0.0; #k];
                let mut grads = [[#p::SVector::zeros(); 2]; #k];
                let hessian =
                    #p::constraint_jet::<#d, #n2, #k>(&psi, &nu, &mut values, &mut grads);
                for j in 0..::core::cmp::min(#k, value.len()) {
                    value[j] = values[j];
                }
                for j in 0..::core::cmp::min(#k, grad.len()) {
                    grad[j] = grads[j];
                }
                hessian
            }
        }
    }

    /// `terminal_constraint_jet` for a model without terminal constraints.
    fn no_constraint_jet(&self) -> TokenStream {
        let Self {
            p,
            f64_,
            vec_d,
            mat_d,
            ..
        } = self;
        quote! {
            fn terminal_constraint_jet(
                &self,
                _q: &#vec_d,
                _v: &#vec_d,
                _nu: &[#f64_],
                _value: &mut [#f64_],
                _grad: &mut [[#vec_d; 2]],
            ) -> [[#mat_d; 2]; 2] {
                [[#p::SMatrix::zeros(); 2]; 2]
            }
        }
    }

    /// `symmetry_generator`: the generator ξ(q) of symmetry `index` and its Jacobian, on
    /// first-order duals seeded in q (`None` past the last symmetry).
    fn symmetry_generator(&self) -> TokenStream {
        let Self {
            p,
            usize_,
            vec_d,
            mat_d,
            d,
            ..
        } = self;
        let arms = self.model.symmetries.iter().enumerate().map(|(i, s)| {
            let generator = self.call(s, quote!(#p::DualSVec64<#d>));
            quote! {
                #i => {
                    let xi = #generator(self, #p::seed_dual::<#d, #d>(q, 0));
                    ::core::option::Option::Some(#p::generator_jet::<#d>(&xi))
                }
            }
        });
        quote! {
            fn symmetry_generator(
                &self,
                index: #usize_,
                q: &#vec_d,
            ) -> ::core::option::Option<(#vec_d, #mat_d)> {
                match index {
                    #(#arms)*
                    _ => {
                        let _ = q;
                        ::core::option::Option::None
                    }
                }
            }
        }
    }

    /// `impl OneOcpSystemBlockPerType for Model {}`, spanned at the user's type: a second
    /// `#[ocp_system]` block for the same type shows as one conflicting implementation.
    fn marker_impl(&self) -> TokenStream {
        let Self {
            self_ty,
            krate,
            impl_generics,
            where_clause,
            ..
        } = self;
        quote_spanned! {self_ty.span()=>
            impl #impl_generics #krate::__macro::OneOcpSystemBlockPerType for #self_ty #where_clause {}
        }
    }
}

/// The body of the model function `f` in the private trait's implementation: its arithmetic
/// rewritten, private, and without the attributes that went to the forwarder.
fn private_body(f: &ModelFn, model: &Model, table: &Functions) -> ImplItemFn {
    let mut body = rewritten(&f.item, &f.scalar, model, table);
    body.vis = syn::Visibility::Inherited;
    body.attrs.retain(|a| !is_interface_attribute(a));
    // The model functions are instantiated in the user's crate, on dual numbers, and called
    // once per quadrature node: `#[inline]` lets them be inlined there across codegen units
    // (cargo's default release profile has 16), unless the user said otherwise.
    if !body.attrs.iter().any(|a| a.path().is_ident("inline")) {
        body.attrs.push(syn::parse_quote!(#[inline]));
    }
    body
}

#[cfg(test)]
mod tests {
    use quote::quote;

    fn model() -> proc_macro2::TokenStream {
        quote! {
            impl Model {
                fn drift<S: Scalar>(&self, q: [S; 1], v: [S; 1]) -> [S; 1] {
                    [2.0 * q[0] + v[0]]
                }
                fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
                    [[S::one()]]
                }
                fn metric<S: Scalar>(&self, q: [S; 1]) -> [[S; 1]; 1] {
                    [[1.0 + q[0] * q[0]]]
                }
                fn terminal<S: Scalar>(&self, q: [S; 1], v: [S; 1]) -> S {
                    q[0] * v[0]
                }
                fn terminal_constraint<S: Scalar>(&self, q: [S; 1], v: [S; 1]) -> [S; 1] {
                    [q[0] - v[0]]
                }
                #[symmetry]
                fn nothing<S: Scalar>(&self, _q: [S; 1]) -> [S; 1] {
                    [S::zero()]
                }
                #[helper]
                fn twice<S: Scalar>(&self, x: S) -> S {
                    2.0 * x
                }
            }
        }
    }

    #[test]
    fn every_generated_path_starts_at_the_named_crate() {
        for args in [quote!(crate = ocp_renamed), quote!(crate = "ocp_renamed")] {
            let out = super::ocp_system(args, model()).to_string();
            assert!(out.contains("ocp_renamed :: __private :: lift"), "{out}");
            assert!(out.contains("ocp_renamed :: System <"), "{out}");
            assert!(!out.contains(":: ocp ::"), "{out}");
        }
        // Also the stub emitted after an error.
        let broken = quote! {
            impl Model {
                fn drift<S: Scalar>(&self, q: [S; 1], v: [S; 2]) -> [S; 1] { [q[0]] }
                fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] { [[S::one()]] }
            }
        };
        let out = super::ocp_system(quote!(crate = ocp_renamed), broken).to_string();
        assert!(out.contains("compile_error"), "{out}");
        assert!(out.contains("ocp_renamed :: System <"), "{out}");
        assert!(!out.contains(":: ocp ::"), "{out}");
    }

    #[test]
    fn only_a_model_with_a_time_argument_mentions_time() {
        let out = super::ocp_system(quote!(), model()).to_string();
        for timed in ["_at", "TIME_DEPENDENT", "(t)"] {
            assert!(!out.contains(timed), "{timed}: {out}");
        }
        let timed = quote! {
            impl Model {
                fn drift<S: Scalar>(&self, t: S, q: [S; 1], v: [S; 1]) -> [S; 1] {
                    [t * q[0] + v[0]]
                }
                fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
                    [[S::one()]]
                }
            }
        };
        let out = super::ocp_system(quote!(), timed).to_string();
        for timed in ["fn drift_at", "fn drift_jet_at", "TIME_DEPENDENT"] {
            assert!(out.contains(timed), "{timed}: {out}");
        }
        // The anchor and the (identity) metric stay autonomous.
        assert!(
            !out.contains("anchor_at") && !out.contains("control_jet_at"),
            "{out}"
        );
    }

    #[test]
    fn the_default_crate_path_is_absolute() {
        let out = super::ocp_system(quote!(), model()).to_string();
        assert!(out.contains(":: ocp :: System <"), "{out}");
    }
}
