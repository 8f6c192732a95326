//! The `drake` command-line tool (see [`drake_cli`]).

fn main() -> anyhow::Result<()> {
    drake_cli::main()
}
