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
    let cli = Cli::parse();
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
