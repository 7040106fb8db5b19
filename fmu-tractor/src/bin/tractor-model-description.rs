//! Prints the tractor's modelDescription.xml (generated from its variable table).
fn main() {
    print!("{}", fmu_tractor::definition().xml());
}
