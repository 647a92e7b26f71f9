//! The macro turns model-file errors into compile errors that show the model file,
//! line, column and a caret. Expected outputs are the `.stderr` files beside the
//! inputs in `tests/fixtures/ui/` (`TRYBUILD=overwrite` rewrites them).

#[test]
fn bad_model_files_fail_to_compile_with_located_messages() {
    let t = trybuild::TestCases::new();
    t.compile_fail("fixtures/ui/*.rs");
}
