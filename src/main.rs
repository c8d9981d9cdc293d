fn main() -> std::process::ExitCode {
    brittle::cli::main()
}
