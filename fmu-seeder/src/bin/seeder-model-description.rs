//! Prints the seeder's modelDescription.xml (generated from its variable table).

#![forbid(unsafe_code)]
fn main() {
    print!("{}", fmu_seeder::definition().xml());
}
