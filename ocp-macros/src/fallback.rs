//! What is emitted after an error: the errors, the items that did not fail, and a stub
//! implementation of `ocp::System` of the dimensions that could be read, so that uses of the
//! model elsewhere do not add a cascade of secondary errors.

use proc_macro2::TokenStream;
use quote::quote;

use crate::errors::Errors;
use crate::expand::helper_items;
use crate::ir::{Dims, Model};

pub fn model(model: &Model, dims: Dims, errors: &Errors) -> TokenStream {
    let errors = errors.to_compile_errors();
    let mut item = model.item.clone();
    item.items.extend(helper_items(model));
    item.items.extend(model.others.iter().cloned());
    let (impl_generics, _, where_clause) = item.generics.split_for_impl();
    let self_ty = &item.self_ty;
    let (d, m) = (dims.dof, dims.controls);
    let krate = &model.krate;
    let p = quote!(#krate::__private);
    let f64_ = quote!(::core::primitive::f64);
    let vec_d = quote!(#p::SVector<#f64_, #d>);
    let mat_d = quote!(#p::SMatrix<#f64_, #d, #d>);
    quote! {
        #errors
        #item
        impl #impl_generics #krate::System<#d, #m> for #self_ty #where_clause {
            const NAME: &'static ::core::primitive::str = "";
            const SYMMETRIES: &'static [&'static ::core::primitive::str] = &[];
            const TERMINAL_CONSTRAINTS: ::core::primitive::usize = 0;
            fn drift(&self, _: &#vec_d, _: &#vec_d) -> #vec_d { ::core::unreachable!() }
            fn drift_jet(&self, _: &#vec_d, _: &#vec_d, _: &#vec_d) -> #p::DriftJet<#d> {
                ::core::unreachable!()
            }
            fn drift_costate_gradient(&self, _: &#vec_d, _: &#vec_d, _: &#vec_d) -> (#vec_d, #vec_d) {
                ::core::unreachable!()
            }
            fn anchor(&self, _: &#vec_d) -> #p::SMatrix<#f64_, #d, #m> { ::core::unreachable!() }
            fn metric(&self, _: &#vec_d) -> #p::SMatrix<#f64_, #m, #m> { ::core::unreachable!() }
            fn control_jet_within(
                &self,
                _: &#vec_d,
                _: &#vec_d,
                _: &#krate::Controls<#m>,
            ) -> ::core::result::Result<#p::ControlJet<#d, #m>, #krate::ModelError> {
                ::core::unreachable!()
            }
            fn terminal_jet(&self, _: &#vec_d, _: &#vec_d) -> #p::CostJet<#d> {
                ::core::unreachable!()
            }
            fn terminal_constraint_jet(
                &self,
                _: &#vec_d,
                _: &#vec_d,
                _: &[#f64_],
                _: &mut [#f64_],
                _: &mut [[#vec_d; 2]],
            ) -> [[#mat_d; 2]; 2] {
                ::core::unreachable!()
            }
            fn symmetry_generator(
                &self,
                _: ::core::primitive::usize,
                _: &#vec_d,
            ) -> ::core::option::Option<(#vec_d, #mat_d)> {
                ::core::unreachable!()
            }
        }
    }
}
