//! Prints the seed 001 paper model's modelDescription.xml (generated from its variable table).
fn main() {
    print!("{}", fmu_seed001::definition().xml());
}
