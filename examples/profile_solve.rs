use ocp::models::OrbitTransfer;
fn main() {
    let tr = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let m = tr.polar_model();
    let s = tr.polar_problem(&m, 1000).solve().unwrap();
    println!("{}", s.cost());
}
