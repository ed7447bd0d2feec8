use ocp::prelude::*;

pub struct Model;

#[ocp_system]
pub struct Other {
    pub mu: f64,
}
fn main() {}
