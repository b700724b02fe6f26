fn main() {
    std::process::exit(nyquist::cli::main());
}
