//! Prints the seeder's modelDescription.xml (generated from its variable table).
fn main() {
    print!("{}", fmu_seeder::definition().xml());
}
