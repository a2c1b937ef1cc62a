//! `cqhb`: the command-line tool.
//!
//! A thin layer over the library crates, in three steps (as ripgrep does):
//! [`args`] mirrors the flags (clap derive), each command module validates
//! them into what the libraries take, and the libraries do the work.
//!
//! Exit codes: 0 success, 2 bad input or usage (a malformed file, a missing
//! file, an invalid parameter), 1 internal failure. Errors print as one line
//! naming the file and position, followed by their causes, never a backtrace.
#![allow(clippy::print_stdout, clippy::print_stderr)]

/// `println!` that ends the process quietly (exit 0) when stdout is closed
/// (`cqhb info a.off | head -1`), where `println!` would panic. Defined
/// before the modules so that every one of them sees it.
macro_rules! outln {
    () => { $crate::stdout_line(format_args!("")) };
    ($($t:tt)*) => { $crate::stdout_line(format_args!($($t)*)) };
}

mod args;
mod basis_cache;
mod cmd_couple;
mod convert;
mod demo;
mod edit;
mod eigs;
mod eval;
mod generate;
mod geometry;
mod info;
mod journal;
mod laplacian;
mod matching;
mod outputs;
mod pose;
mod render;
mod similarity;
mod similarity_shard;
mod staging;

use std::process::ExitCode;

use clap::Parser;

/// An error of the user's making (bad input or usage): exit code 2.
#[derive(Debug)]
pub(crate) struct InputError(pub String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Builds an [`InputError`] wrapped in `anyhow`.
macro_rules! input_error {
    ($($t:tt)*) => { anyhow::Error::new($crate::InputError(format!($($t)*))) };
}
pub(crate) use input_error;

/// Writes one line to stdout (see [`outln`]); a closed pipe ends the
/// process with exit 0, any other write error with exit 1.
pub(crate) fn stdout_line(line: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    let written = out
        .write_fmt(line)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush());
    match written {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => {
            eprintln!("cqhb: error: cannot write to stdout: {e}");
            std::process::exit(1)
        }
    }
}

/// The text of an input file: a regular file
/// ([`cqhb_mesh::io::read_regular_file`], never a FIFO or device) of UTF-8.
pub(crate) fn read_text(path: &std::path::Path) -> anyhow::Result<String> {
    let bytes = cqhb_mesh::io::read_regular_file(path)?;
    String::from_utf8(bytes).map_err(|e| {
        anyhow::anyhow!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

fn run(cli: args::Cli) -> anyhow::Result<()> {
    outputs::check(&cli.command)?;
    match cli.command {
        args::Command::Info(a) => info::run(a),
        args::Command::Convert(a) => convert::run(a),
        args::Command::Generate(a) => generate::run(a),
        args::Command::Laplacian(a) => laplacian::run(a),
        args::Command::Eigs(a) => eigs::run(a),
        args::Command::Couple(a) => cmd_couple::run(a),
        args::Command::Demo(a) => demo::run(a),
        args::Command::Match(a) => matching::run(a),
        args::Command::Eval(a) => eval::run(a),
        args::Command::PoseTransfer(a) => pose::run(a),
        args::Command::Edit(a) => edit::run(a),
        args::Command::Similarity(a) => similarity::run(a),
        args::Command::Render(a) => render::run(a),
    }
}

/// Whether an eigensolver error is the user's (k > n, bad parameters, a
/// pencil that is not definite, a shift on an eigenvalue).
fn is_input_eigen_error(e: &cqhb_lanczos::EigenError) -> bool {
    use cqhb_lanczos::EigenError as E;
    matches!(
        e,
        E::TooManyEigenpairs { .. }
            | E::InvalidParameter { .. }
            | E::InvalidPencil(_)
            | E::SingularShift { .. }
    )
}

/// Whether a joint-diagonalization error is the user's (inconsistent
/// inputs, or parameters so large that the objective overflows at the
/// start) rather than a failure of the optimization.
fn is_input_joint_error(e: &cqhb_joint::JointError) -> bool {
    use cqhb_joint::JointError as J;
    use cqhb_joint::optimize::OptimizeError as O;
    match e {
        J::Optimize(O::NonFiniteStart { .. }) => true,
        J::NotConverged { .. } | J::SvdFailed { .. } | J::Optimize(_) => false,
        _ => true,
    }
}

/// Whether an error is the user's (exit 2) rather than ours (exit 1).
fn is_input_error(e: &anyhow::Error) -> bool {
    use cqhb_apps::AppsError as A;
    e.chain().any(|c| {
        c.is::<InputError>()
            || c.is::<cqhb_mesh::Error>()
            || c.is::<cqhb_mesh::ParseError>()
            || c.is::<cqhb_mesh::MeshError>()
            || c.is::<cqhb_mesh::synthetic::SyntheticError>()
            || c.is::<cqhb_laplacian::LaplacianError>()
            || c.is::<cqhb_io::Error>()
            || c.is::<cqhb_render::RenderError>()
            || c.downcast_ref::<cqhb_lanczos::EigenError>()
                .is_some_and(is_input_eigen_error)
            || c.downcast_ref::<cqhb_joint::JointError>()
                .is_some_and(is_input_joint_error)
            || c.downcast_ref::<A>().is_some_and(|a| match a {
                A::Eigen { source, .. } => is_input_eigen_error(source),
                A::Joint(j) => is_input_joint_error(j),
                _ => true,
            })
    })
}

/// `e` and its causes on one line, joined by ": ", without the repeats
/// [`causes`] drops.
pub(crate) fn chain_text(e: &anyhow::Error) -> String {
    std::iter::once(e.to_string())
        .chain(causes(e))
        .collect::<Vec<_>>()
        .join(": ")
}

/// The causes of `e` worth a line: those whose text the line before does
/// not already end with (an error that prints its source, such as
/// "a.off: No such file or directory", would otherwise repeat it).
fn causes(e: &anyhow::Error) -> Vec<String> {
    let mut previous = e.to_string();
    let mut out = Vec::new();
    for cause in e.chain().skip(1) {
        let text = cause.to_string();
        if !previous.ends_with(&text) {
            out.push(text.clone());
        }
        previous = text;
    }
    out
}

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    // A panic is a bug: report it in one line and exit 1, without a backtrace.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("cqhb: internal error (please report): {info}");
    }));
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("cqhb: error: {e}");
            for cause in causes(&e) {
                eprintln!("  caused by: {cause}");
            }
            if is_input_error(&e) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
        Err(_) => ExitCode::from(1),
    }
}
