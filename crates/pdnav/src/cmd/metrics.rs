//! `pdnav metrics`.

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`pdnav metrics` is not built yet")
}
