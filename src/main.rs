//! The `ricochet` binary: parse, run, print the error, exit with its code.

use clap::Parser;
use ricochet::cli::{commands, exit_code, Cli, Command};
use std::process::ExitCode;

fn run(cli: Cli) -> ricochet::Result<()> {
    match &cli.command {
        Command::Simulate(args) => commands::simulate(args),
        Command::Impacts(args) => commands::impacts(args),
        Command::Track(args) => commands::track(args),
        Command::Render(args) => commands::render(args),
        Command::Analyze(args) => commands::analyze(args),
        Command::Batch(args) => commands::batch(args),
        Command::Report(args) => commands::report(args),
    }
}

fn main() -> ExitCode {
    // FFmpeg's own log lines ("moov atom not found", "Invalid NAL unit size") come before our
    // messages, which say what was found and what to do; they are silenced unless the user asks
    // for them (OPENCV_FFMPEG_LOGLEVEL=16 shows FFmpeg's errors). Set before any thread starts.
    if std::env::var_os("OPENCV_FFMPEG_LOGLEVEL").is_none() {
        std::env::set_var("OPENCV_FFMPEG_LOGLEVEL", "-8");
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            // One line: what is wrong (clap's hint lines add nothing a user needs here).
            let text = e.render().to_string();
            let what: Vec<&str> = text
                .lines()
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect();
            eprintln!("{} (see ricochet --help)", what.join(" "));
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let mut msg = match &e {
                // Not an error: the outputs are written, and the summary said why.
                ricochet::Error::Doubtful(_) => format!("verdict: {e}"),
                _ => format!("error: {e}"),
            };
            let mut src = std::error::Error::source(&e);
            while let Some(s) = src {
                msg.push_str(&format!(": {s}"));
                src = s.source();
            }
            eprintln!("{msg}");
            ExitCode::from(exit_code(&e) as u8)
        }
    }
}
