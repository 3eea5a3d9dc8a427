//! The `cdpr` binary: parses the command line and hands over to the library.
use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = cdpr::cli::Cli::parse();
    match cdpr::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        // A reader that closed stdout (`cdpr export … | head`) is a normal end.
        Err(e) if cdpr::cli::is_broken_pipe(&e) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", cdpr::cli::error_text(&e));
            std::process::ExitCode::from(2)
        }
    }
}
