//! `nyquist`, the command (`nyquist --help`).

fn main() {
    std::process::exit(nyquist_cli::cli::main());
}
