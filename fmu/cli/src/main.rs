//! The `drake` command-line tool (see [`drake_cli`]).

#![forbid(unsafe_code)]

fn main() -> anyhow::Result<()> {
    drake_cli::main()
}
