//! The `ricochet` binary: parse, run, print the error, exit with its code.

use clap::Parser;
use ricochet::cli::{exit_code, Cli, Command};
use ricochet::report::{ensure_dir, figures, tables};
use std::process::ExitCode;

fn run(cli: Cli) -> ricochet::Result<()> {
    match cli.command {
        Command::Simulate(args) => {
            let opts = args.to_options()?;
            let dir = args.out_dir();
            let sim = ricochet::simulate::run(&opts)?;
            ensure_dir(&dir)?;
            tables::write_timeseries(&sim, &dir.join("timeseries.csv"))?;
            tables::write_impacts(&sim, &dir.join("impacts.csv"))?;
            let figs = figures::write_figures(&sim, &dir)?;
            let mut err = std::io::stderr().lock();
            let _ = tables::write_summary(&sim, &mut err);
            use std::io::Write;
            let _ = writeln!(
                err,
                "wrote {}/timeseries.csv, {}/impacts.csv",
                dir.display(),
                dir.display()
            );
            for f in figs {
                let _ = writeln!(err, "wrote {}", f.display());
            }
            Ok(())
        }
    }
}

fn main() -> ExitCode {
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
            let mut msg = format!("error: {e}");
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
