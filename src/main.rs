//! rubscope: parse the command line and dispatch; no logic here.

mod cli;
mod tui;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                // Help and version are the output asked for: they must arrive.
                let stdout_open = if e.use_stderr() {
                    Ok(())
                } else {
                    cli::check_stdout_open()
                };
                return match stdout_open.map(|()| e.print()) {
                    Ok(Ok(())) => ExitCode::SUCCESS,
                    Ok(Err(io)) => {
                        cli::say(&format!("rubscope: cannot write to stdout: {io}"));
                        ExitCode::FAILURE
                    }
                    Err(closed) => {
                        cli::say(&format!("rubscope: {}", closed.message));
                        ExitCode::FAILURE
                    }
                };
            }
            cli::say(&format!(
                "rubscope: {} (see rubscope --help)",
                cli::one_line_clap_error(&e.render().to_string())
            ));
            return ExitCode::from(2);
        }
    };
    if cli.command.is_some() {
        cli::remove_temporary_files_on_signals();
    }
    match cli::run_cli(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            cli::say(&format!("rubscope: {}", e.message));
            ExitCode::from(e.code)
        }
    }
}
