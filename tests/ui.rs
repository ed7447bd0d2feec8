//! Compile-time checking of models: every malformed model is a compile error at the user's
//! code (one message per mistake), and well-formed ones compile.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/fail/*.rs");
    t.pass("tests/ui/pass/*.rs");
}
