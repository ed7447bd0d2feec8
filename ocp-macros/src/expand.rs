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
use crate::ir::{Dims, Model, ModelFn, Shape};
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
    rewrite::body(&mut func.block, scalar, &model.krate, &arguments, table);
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

fn expand(model: &Model, drift: &ModelFn, anchor: &ModelFn, dims: Dims) -> TokenStream {
    let Dims {
        dof: d,
        controls: m,
        constraints: k,
    } = dims;
    let n2 = 2 * d;
    let item = &model.item;
    let krate = &model.krate;
    let (impl_generics, _, where_clause) = item.generics.split_for_impl();
    let self_ty = &item.self_ty;
    let name = quote!(#self_ty).to_string().replace(' ', "");
    let p = quote!(#krate::__private);
    let f64_ = quote!(::core::primitive::f64);
    let usize_ = quote!(::core::primitive::usize);
    let vec_d = quote!(#p::SVector<#f64_, #d>);
    let mat_d = quote!(#p::SMatrix<#f64_, #d, #d>);
    let into_array = |x: TokenStream| quote!(::core::convert::Into::<[#f64_; #d]>::into(*#x));

    // The private trait of this block and the functions it holds.
    let fns = Ident::new("__OcpModelFunctions", Span::call_site());
    let call = |f: &ModelFn, scalar: TokenStream| {
        let ident = &f.ident;
        quote!(<#self_ty as #fns>::#ident::<#scalar>)
    };
    let table = functions(model);
    let mut declarations = Vec::new();
    let mut bodies = Vec::new();
    let mut forwarders = Vec::new();
    for f in model_functions(model) {
        let (sig, names) = plain_arguments(&f.item);
        let mut body = rewritten(&f.item, &f.scalar, model, &table);
        body.vis = syn::Visibility::Inherited;
        body.attrs.retain(|a| !is_interface_attribute(a));
        let attrs: Vec<&Attribute> = f
            .item
            .attrs
            .iter()
            .filter(|a| is_interface_attribute(a) || is_lint_level(a))
            .collect();
        let (vis, ident, scalar) = (&f.item.vis, &f.ident, &f.scalar);
        // At the user's function, where a duplicate definition is reported.
        forwarders.push(quote_spanned! {f.item.sig.span()=>
            #(#attrs)*
            #[allow(dead_code)]
            #[inline]
            #vis #sig {
                <Self as #fns>::#ident::<#scalar>(self, #(#names),*)
            }
        });
        declarations.push(quote!(#sig;));
        bodies.push(body);
    }
    let impl_attrs: Vec<&Attribute> = item
        .attrs
        .iter()
        .filter(|a| is_lint_level(a) || a.path().is_ident("expect"))
        .collect();
    let inherent_attrs = item.attrs.iter().filter(|a| !a.path().is_ident("expect"));
    let helpers = helper_items(model);
    let others = &model.others;
    let inherent = quote! {
        #(#inherent_attrs)*
        impl #impl_generics #self_ty #where_clause {
            #(#forwarders)*
            #(#helpers)*
            #(#others)*
        }
    };

    // Drift seeded in (q, q̇), or in q only when the body never reads q̇.
    let (jet_n, seed_v2, seed_v1) = if drift.reads_velocity {
        (
            n2,
            quote!(#p::seed_dual2::<#d, #n2>(v, #d)),
            quote!(#p::seed_dual::<#d, #n2>(v, #d)),
        )
    } else {
        (
            d,
            quote!(#p::constant_dual2::<#d, #d>(v)),
            quote!(#p::constant_dual::<#d, #d>(v)),
        )
    };

    let (q_array, v_array) = (into_array(quote!(q)), into_array(quote!(v)));
    let drift_f64 = call(drift, f64_.clone());
    let drift_dual2 = call(drift, quote!(#p::Dual2SVec64<#jet_n>));
    let drift_dual = call(drift, quote!(#p::DualSVec64<#jet_n>));
    let anchor_f64 = call(anchor, f64_.clone());
    let anchor_dual2 = call(anchor, quote!(#p::Dual2SVec64<#d>));

    let metric = match &model.metric {
        Some(f) => {
            let metric_f64 = call(f, f64_.clone());
            quote! {
                fn metric(&self, q: &#vec_d) -> #p::SMatrix<#f64_, #m, #m> {
                    let g = #metric_f64(self, #q_array);
                    #p::SMatrix::from_fn(|i, j| g[i][j])
                }
            }
        }
        None => quote! {
            fn metric(&self, _q: &#vec_d) -> #p::SMatrix<#f64_, #m, #m> {
                #p::SMatrix::identity()
            }
        },
    };
    let metric_dual = match &model.metric {
        // A constant metric carries no derivatives: evaluate it on f64.
        Some(f) if !f.reads_configuration => {
            let metric_f64 = call(f, f64_.clone());
            quote!(::core::option::Option::Some(&#p::constant_matrix_dual2::<#d, #m>(
                &#metric_f64(self, #q_array)
            )))
        }
        Some(f) => {
            let metric_dual2 = call(f, quote!(#p::Dual2SVec64<#d>));
            quote!(::core::option::Option::Some(&#metric_dual2(self, qd)))
        }
        None => quote!(::core::option::Option::None),
    };

    let terminal = match &model.terminal {
        Some(f) => {
            let terminal_dual2 = call(f, quote!(#p::Dual2SVec64<#n2>));
            quote! {
                fn terminal_jet(&self, q: &#vec_d, v: &#vec_d) -> #p::TerminalJet<#d> {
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
            fn terminal_jet(&self, _q: &#vec_d, _v: &#vec_d) -> #p::TerminalJet<#d> {
                #p::TerminalJet::zero()
            }
        },
    };

    let constraint = match &model.terminal_constraint {
        Some(f) => {
            let constraint_dual2 = call(f, quote!(#p::Dual2SVec64<#n2>));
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
        None => quote! {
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
        },
    };

    let symmetry_names: Vec<String> = model
        .symmetries
        .iter()
        .map(|s| s.ident.to_string())
        .collect();
    let symmetry_arms = model.symmetries.iter().enumerate().map(|(i, s)| {
        let generator = call(s, quote!(#p::DualSVec64<#d>));
        quote! {
            #i => {
                let xi = #generator(self, #p::seed_dual::<#d, #d>(q, 0));
                ::core::option::Option::Some(#p::generator_jet::<#d>(&xi))
            }
        }
    });
    let doc = format!(
        "The new Lagrangian of `{name}`: d = {d} degrees of freedom, m = {m} control{}, {} \
         symmetr{}{}.",
        if m == 1 { "" } else { "s" },
        model.symmetries.len(),
        if model.symmetries.len() == 1 {
            "y"
        } else {
            "ies"
        },
        if k > 0 {
            format!(", {k} terminal constraint{}", if k == 1 { "" } else { "s" })
        } else {
            String::new()
        }
    );
    // At the user's type, so that a second block for the same type is reported there.
    let at_type = |n: usize| {
        let mut lit = proc_macro2::Literal::usize_unsuffixed(n);
        lit.set_span(self_ty.span());
        lit
    };
    let (d_at_type, m_at_type) = (at_type(d), at_type(m));
    let mut doc = proc_macro2::Literal::string(&doc);
    doc.set_span(self_ty.span());
    let system_header = quote_spanned! {self_ty.span()=>
        #[doc = #doc]
        impl #impl_generics #krate::System<#d_at_type, #m_at_type> for #self_ty #where_clause
    };
    let marker = quote_spanned! {self_ty.span()=>
        impl #impl_generics #krate::__macro::OneOcpSystemBlockPerType for #self_ty #where_clause {}
    };

    // The braces at the user's type too: a conflicting implementation is reported at the
    // span of the whole item.
    let mut system_body = proc_macro2::Group::new(
        proc_macro2::Delimiter::Brace,
        quote! {
                const NAME: &'static ::core::primitive::str = #name;
                const SYMMETRIES: &'static [&'static ::core::primitive::str] =
                    &[#(#symmetry_names),*];
                const TERMINAL_CONSTRAINTS: #usize_ = #k;

                #[inline]
                fn drift(&self, q: &#vec_d, v: &#vec_d) -> #vec_d {
                    <#vec_d as ::core::convert::From<[#f64_; #d]>>::from(
                        #drift_f64(self, #q_array, #v_array)
                    )
                }

                #[inline]
                fn drift_jet(&self, q: &#vec_d, v: &#vec_d, lam: &#vec_d) -> #p::DriftJet<#d> {
                    let f = #drift_dual2(self, #p::seed_dual2::<#d, #jet_n>(q, 0), #seed_v2);
                    #p::drift_jet::<#d, #jet_n>(&f, lam)
                }

                #[inline]
                fn drift_costate_gradient(
                    &self,
                    q: &#vec_d,
                    v: &#vec_d,
                    lam: &#vec_d,
                ) -> (#vec_d, #vec_d) {
                    let f = #drift_dual(self, #p::seed_dual::<#d, #jet_n>(q, 0), #seed_v1);
                    #p::drift_costate_gradient::<#d, #jet_n>(&f, lam)
                }

                #[inline]
                fn anchor(&self, q: &#vec_d) -> #p::SMatrix<#f64_, #d, #m> {
                    let a = #anchor_f64(self, #q_array);
                    #p::SMatrix::from_fn(|i, j| a[i][j])
                }

                #metric

                #[inline]
                fn control_jet(
                    &self,
                    q: &#vec_d,
                    lam: &#vec_d,
                ) -> ::core::result::Result<#p::ControlJet<#d, #m>, #krate::ModelError> {
                    let qd = #p::seed_dual2::<#d, #d>(q, 0);
                    let a = #anchor_dual2(self, qd);
                    #p::control_jet::<#d, #m>(&a, #metric_dual, lam)
                }

                #terminal

                #constraint

                fn symmetry_generator(
                    &self,
                    index: #usize_,
                    q: &#vec_d,
                ) -> ::core::option::Option<(#vec_d, #mat_d)> {
                    match index {
                        #(#symmetry_arms)*
                        _ => {
                            let _ = q;
                            ::core::option::Option::None
                        }
                    }
                }
        },
    );
    system_body.set_span(self_ty.span());

    quote! {
        const _: () = {
            trait #fns {
                #(#declarations)*
            }

            #(#impl_attrs)*
            impl #impl_generics #fns for #self_ty #where_clause {
                #(#bodies)*
            }

            #inherent

            #system_header #system_body

            #marker
        };
    }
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
    fn the_default_crate_path_is_absolute() {
        let out = super::ocp_system(quote!(), model()).to_string();
        assert!(out.contains(":: ocp :: System <"), "{out}");
    }
}
