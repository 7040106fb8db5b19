//! Prints the hopper's modelDescription.xml (generated from its variable table).

#![forbid(unsafe_code)]
fn main() {
    print!("{}", fmu_hopper::definition().xml());
}
