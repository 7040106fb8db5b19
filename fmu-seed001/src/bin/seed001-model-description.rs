//! Prints the seed 001 paper model's modelDescription.xml (generated from its variable table).

#![forbid(unsafe_code)]
fn main() {
    print!("{}", fmu_seed001::definition().xml());
}
