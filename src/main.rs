fn main() {
    // Rust ignores SIGPIPE, so a write to a closed pipe (`airdrop status DIR | head -1`) is an
    // error that `println!` turns into a panic. Restore the Unix default: the process ends
    // quietly when its reader has gone, as `cat` and `grep` do.
    #[cfg(unix)]
    // SAFETY: called first in main, before any thread exists; SIG_DFL is always a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    std::process::exit(airdrop_mc::cli::main());
}
