//! `dfstab merge DIR`: the shards of a study (`dfstab study --shard K/N`) combined into the files
//! an unsharded run writes, byte for byte ([`super::study::merge`]).

pub use super::study::MergeArgs as Args;

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    super::study::merge(args)
}
