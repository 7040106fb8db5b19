//! The committed modelDescription/seed001.xml is the one the variable table generates.
#[test]
fn committed_model_description_is_generated() {
    element::testing::assert_model_description_committed(
        "seed001",
        &fmu_seed001::definition().xml(),
    );
}
