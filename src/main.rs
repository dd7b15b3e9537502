//! The `duet` command line.
fn main() {
    println!("duet {}", env!("CARGO_PKG_VERSION"));
}
