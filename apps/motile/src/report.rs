//! Error and result reporting shared by the subcommands.

use std::error::Error;
use std::io::Write;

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

/// Standard output was closed by the reader (`motile … | head`): not a failure of the
/// command; `main` exits quietly with status 0.
#[derive(Debug)]
pub struct StdoutClosed;

impl std::fmt::Display for StdoutClosed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("standard output closed")
    }
}

impl Error for StdoutClosed {}

/// Writes one line on standard output; a closed pipe is [`StdoutClosed`], any other failure
/// an error naming standard output. Use through `outln!`.
pub fn write_line(args: std::fmt::Arguments<'_>) -> CliResult {
    let mut out = std::io::stdout().lock();
    match out.write_fmt(args).and_then(|()| out.write_all(b"\n")) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(StdoutClosed.into()),
        Err(e) => Err(format!("cannot write to standard output: {e}").into()),
    }
}

/// `println!` that returns a [`CliResult`] instead of panicking when standard output fails
/// (in scope in every module declared after `report` in `main.rs`).
macro_rules! outln {
    () => {
        $crate::report::write_line(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::report::write_line(format_args!($($arg)*))
    };
}

/// Writes one line on standard error, ignoring failure: standard error is where failures are
/// reported, so when writing to it fails (a full disk, a closed pipe) there is nowhere left to
/// say so, and `eprintln!` would panic. Use through `errln!`.
pub fn write_err_line(args: std::fmt::Arguments<'_>) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_fmt(args).and_then(|()| err.write_all(b"\n"));
}

/// `eprintln!` that does not panic when writing to standard error fails (in scope like `outln!`).
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::report::write_err_line(format_args!($($arg)*))
    };
}

/// Prints `value` as one JSON object on stdout.
pub fn print_json(value: &serde_json::Value) -> CliResult {
    outln!("{}", serde_json::to_string(value)?)
}

/// Numbers in tables and messages: scientific notation where `{}` would be long (see
/// [`motile::mesh::Num`]); width and alignment apply.
pub use motile::mesh::Num;

/// A time in seconds for a table: four decimals (`0.0047`), or, below 10⁻⁴ where those would
/// read `0.0000`, four significant digits in scientific notation (`3.215e-5`).
pub struct Secs(pub f64);

impl std::fmt::Display for Secs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let t = self.0;
        let s = if t != 0.0 && t.abs() < 1e-4 {
            format!("{t:.3e}")
        } else {
            format!("{t:.4}")
        };
        f.pad(&s)
    }
}

/// A number with `digits` decimals (`{:.6}`), in scientific notation (`{:.6e}`) from 10¹⁶ up,
/// where the fixed form would print every digit of the integer part.
pub struct Fixed(pub f64, pub usize);

impl std::fmt::Display for Fixed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let Self(x, digits) = *self;
        let s = if x.is_finite() && x.abs() >= 1e16 {
            format!("{x:.digits$e}")
        } else {
            format!("{x:.digits$}")
        };
        f.pad(&s)
    }
}

#[cfg(test)]
mod tests {
    use super::{Fixed, Secs};

    /// Fixed decimals below 10¹⁶, scientific notation from there on (where `{:.6}` would print
    /// every digit of the integer part); NaN and infinities as Rust prints them; width applies.
    #[test]
    fn fixed_switches_to_scientific_from_1e16() {
        assert_eq!(Fixed(1.5, 6).to_string(), "1.500000");
        assert_eq!(Fixed(-2.9, 4).to_string(), "-2.9000");
        assert_eq!(Fixed(9.9e15, 1).to_string(), "9900000000000000.0");
        assert_eq!(Fixed(1e16, 2).to_string(), "1.00e16");
        assert_eq!(Fixed(-3.25e20, 3).to_string(), "-3.250e20");
        assert_eq!(Fixed(f64::NAN, 6).to_string(), "NaN");
        assert_eq!(Fixed(f64::INFINITY, 6).to_string(), "inf");
        assert_eq!(format!("{:>10}", Fixed(0.5, 2)), "      0.50");
    }

    /// Times below 10⁻⁴ s keep four significant digits instead of reading `0.0000`.
    #[test]
    fn short_times_are_not_zero() {
        assert_eq!(Secs(3.2154e-5).to_string(), "3.215e-5");
        assert_eq!(Secs(0.00471).to_string(), "0.0047");
        assert_eq!(Secs(1e-4).to_string(), "0.0001");
        assert_eq!(Secs(12.5).to_string(), "12.5000");
        assert_eq!(Secs(0.0).to_string(), "0.0000");
        assert_eq!(format!("{:>10}", Secs(2e-6)), "  2.000e-6");
    }
}
