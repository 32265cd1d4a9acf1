//! Error and result reporting shared by the subcommands.

use std::error::Error;

/// The error type of the subcommands: anything with a message and a cause chain.
pub type CliError = Box<dyn Error + Send + Sync + 'static>;

/// Result of a subcommand.
pub type CliResult<T = ()> = Result<T, CliError>;

/// The error and its `source()` chain on one line: `outer: cause: root cause`.
pub fn chain(e: &(dyn Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cur = c.source();
    }
    s.replace('\n', " ")
}

/// Prints `value` as one JSON object on stdout.
pub fn print_json(value: &serde_json::Value) -> CliResult {
    println!("{}", serde_json::to_string(value)?);
    Ok(())
}
