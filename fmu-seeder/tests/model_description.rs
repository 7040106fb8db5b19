//! The committed modelDescription/seeder.xml is the one the variable table generates.
#[test]
fn committed_model_description_is_generated() {
    element::testing::assert_model_description_committed("seeder", &fmu_seeder::definition().xml());
}
