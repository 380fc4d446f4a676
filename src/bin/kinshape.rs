//! The `kinshape` binary: everything lives in the library; this only exits.

fn main() {
    std::process::exit(kinshape::cli::main());
}
