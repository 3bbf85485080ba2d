//! The `mlsm` command line. All work happens in [`mlsm::cli`].

fn main() {
    std::process::exit(mlsm::cli::main());
}
