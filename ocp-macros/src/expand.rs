//! Stage 3: the implementation of `ocp::System` for a validated model.

use proc_macro2::TokenStream;
use quote::quote;
use syn::{ImplItem, ItemImpl};

use crate::errors::Errors;
use crate::ir::{Dims, Model, ModelFn};
use crate::{fallback, parse, rewrite, validate};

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

/// The model functions, with the marker attributes removed and the arithmetic rewritten.
pub fn user_items(model: &Model) -> ItemImpl {
    let mut item = model.item.clone();
    let fns = [
        &model.drift,
        &model.anchor,
        &model.metric,
        &model.terminal,
        &model.terminal_constraint,
    ];
    for f in fns.into_iter().flatten().chain(&model.symmetries) {
        let mut func = f.item.clone();
        rewrite::body(&mut func.block, &f.scalar);
        item.items.push(ImplItem::Fn(func));
    }
    item.items.extend(helper_items(model));
    item.items.extend(model.others.iter().cloned());
    item
}

/// The `#[helper]` functions, rewritten where they are generic over a scalar.
pub fn helper_items(model: &Model) -> Vec<ImplItem> {
    model
        .helpers
        .iter()
        .map(|(f, scalar)| {
            let mut func = f.clone();
            if let Some(s) = scalar {
                rewrite::body(&mut func.block, s);
            }
            ImplItem::Fn(func)
        })
        .collect()
}

fn expand(model: &Model, drift: &ModelFn, anchor: &ModelFn, dims: Dims) -> TokenStream {
    let user = user_items(model);
    let Dims {
        dof: d,
        controls: m,
        constraints: k,
    } = dims;
    let n2 = 2 * d;
    let item = &model.item;
    let (impl_generics, _, where_clause) = item.generics.split_for_impl();
    let self_ty = &item.self_ty;
    let name = quote!(#self_ty).to_string().replace(' ', "");
    let p = quote!(::ocp::__private);
    let vec_d = quote!(#p::SVector<f64, #d>);
    let mat_d = quote!(#p::SMatrix<f64, #d, #d>);

    let drift_ident = &drift.ident;
    let anchor_ident = &anchor.ident;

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

    let metric = match &model.metric {
        Some(f) => {
            let ident = &f.ident;
            quote! {
                fn metric(&self, q: &#vec_d) -> #p::SMatrix<f64, #m, #m> {
                    let g = <#self_ty>::#ident::<f64>(self, (*q).into());
                    #p::SMatrix::from_fn(|i, j| g[i][j])
                }
            }
        }
        None => quote! {
            fn metric(&self, _q: &#vec_d) -> #p::SMatrix<f64, #m, #m> {
                #p::SMatrix::identity()
            }
        },
    };
    let metric_dual = match &model.metric {
        // A constant metric carries no derivatives: evaluate it on f64.
        Some(f) if !f.reads_configuration => {
            let ident = &f.ident;
            quote!(::core::option::Option::Some(&#p::constant_matrix_dual2::<#d, #m>(
                &<#self_ty>::#ident::<f64>(self, (*q).into())
            )))
        }
        Some(f) => {
            let ident = &f.ident;
            quote!(::core::option::Option::Some(&<#self_ty>::#ident::<#p::Dual2SVec64<#d>>(self, qd)))
        }
        None => quote!(::core::option::Option::None),
    };

    let terminal = match &model.terminal {
        Some(f) => {
            let ident = &f.ident;
            quote! {
                fn terminal_jet(&self, q: &#vec_d, v: &#vec_d) -> #p::TerminalJet<#d> {
                    let phi = <#self_ty>::#ident::<#p::Dual2SVec64<#n2>>(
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
            let ident = &f.ident;
            quote! {
                fn terminal_constraint_jet(
                    &self,
                    q: &#vec_d,
                    v: &#vec_d,
                    nu: &[f64],
                    value: &mut [f64],
                    grad: &mut [[#vec_d; 2]],
                ) -> [[#mat_d; 2]; 2] {
                    let psi = <#self_ty>::#ident::<#p::Dual2SVec64<#n2>>(
                        self,
                        #p::seed_dual2::<#d, #n2>(q, 0),
                        #p::seed_dual2::<#d, #n2>(v, #d),
                    );
                    // Full-length buffers, copied out as far as the caller's slices reach
                    // (a missing multiplier counts as 0): short slices never panic.
                    let nu: [f64; #k] = ::core::array::from_fn(|j| match nu.get(j) {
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
                _nu: &[f64],
                _value: &mut [f64],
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
    let symmetry_arms = model
        .symmetries
        .iter()
        .enumerate()
        .map(|(i, s): (usize, &ModelFn)| {
            let ident = &s.ident;
            quote! {
                #i => {
                    let xi = <#self_ty>::#ident::<#p::DualSVec64<#d>>(
                        self,
                        #p::seed_dual::<#d, #d>(q, 0),
                    );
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

    quote! {
        #user

        #[doc = #doc]
        impl #impl_generics ::ocp::System<#d, #m> for #self_ty #where_clause {
            const NAME: &'static str = #name;
            const SYMMETRIES: &'static [&'static str] = &[#(#symmetry_names),*];
            const TERMINAL_CONSTRAINTS: usize = #k;

            #[inline]
            fn drift(&self, q: &#vec_d, v: &#vec_d) -> #vec_d {
                #p::SVector::from(<#self_ty>::#drift_ident::<f64>(self, (*q).into(), (*v).into()))
            }

            #[inline]
            fn drift_jet(&self, q: &#vec_d, v: &#vec_d, lam: &#vec_d) -> #p::DriftJet<#d> {
                let f = <#self_ty>::#drift_ident::<#p::Dual2SVec64<#jet_n>>(
                    self,
                    #p::seed_dual2::<#d, #jet_n>(q, 0),
                    #seed_v2,
                );
                #p::drift_jet::<#d, #jet_n>(&f, lam)
            }

            #[inline]
            fn drift_costate_gradient(&self, q: &#vec_d, v: &#vec_d, lam: &#vec_d) -> (#vec_d, #vec_d) {
                let f = <#self_ty>::#drift_ident::<#p::DualSVec64<#jet_n>>(
                    self,
                    #p::seed_dual::<#d, #jet_n>(q, 0),
                    #seed_v1,
                );
                #p::drift_costate_gradient::<#d, #jet_n>(&f, lam)
            }

            #[inline]
            fn anchor(&self, q: &#vec_d) -> #p::SMatrix<f64, #d, #m> {
                let a = <#self_ty>::#anchor_ident::<f64>(self, (*q).into());
                #p::SMatrix::from_fn(|i, j| a[i][j])
            }

            #metric

            #[inline]
            fn control_jet(
                &self,
                q: &#vec_d,
                lam: &#vec_d,
            ) -> ::core::result::Result<#p::ControlJet<#d, #m>, ::ocp::ModelError> {
                let qd = #p::seed_dual2::<#d, #d>(q, 0);
                let a = <#self_ty>::#anchor_ident::<#p::Dual2SVec64<#d>>(self, qd);
                #p::control_jet::<#d, #m>(&a, #metric_dual, lam)
            }

            #terminal

            #constraint

            fn symmetry_generator(
                &self,
                index: usize,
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
        }
    }
}
