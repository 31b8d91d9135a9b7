//! trybuild: every model mistake is a compile error with the message and span recorded in
//! `fail/*.stderr`; the `pass/` models compile. The snapshots are pinned to the compiler they
//! were written with (`TRYBUILD=overwrite cargo test -p hybrid-ui` rewrites them).

#[rustversion::attr(not(stable(1.95)), ignore = "ui snapshots are pinned to rustc 1.95")]
#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("fail/*.rs");
    t.pass("pass/*.rs");
}
