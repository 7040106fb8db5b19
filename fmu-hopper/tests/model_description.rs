//! The committed modelDescription/hopper.xml is the one the variable table generates.
#[test]
fn committed_model_description_is_generated() {
    element::testing::assert_model_description_committed("hopper", &fmu_hopper::definition().xml());
}
