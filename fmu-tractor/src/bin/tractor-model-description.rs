//! Prints the tractor's modelDescription.xml (generated from its variable table).

#![forbid(unsafe_code)]
fn main() {
    print!("{}", fmu_tractor::definition().xml());
}
