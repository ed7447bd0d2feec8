use ocp::prelude::*;

pub struct Model;

#[ocp_system]
impl Clone for Model {
    fn clone(&self) -> Self {
        Model
    }
}
fn main() {}
