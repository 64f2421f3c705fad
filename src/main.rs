fn main() {
    std::process::exit(airdrop_mc::cli::main());
}
