//! Controller micro-benchmarks.
fn main() {}
