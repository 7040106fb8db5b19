//! The committed modelDescription/tractor.xml is the one the variable table generates.
#[test]
fn committed_model_description_is_generated() {
    element::testing::assert_model_description_committed(
        "tractor",
        &fmu_tractor::definition().xml(),
    );
}
