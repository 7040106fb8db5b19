//! Prints the hopper's modelDescription.xml (generated from its variable table).
fn main() {
    print!("{}", fmu_hopper::definition().xml());
}
