//! `aeroid man [--out DIR]`: the manual page (roff, clap_mangen) of the command line; with
//! `--out`, `aeroid.1` and one `aeroid-SUBCOMMAND.1` per subcommand written into DIR.

use crate::fsio::{create_dir_all, write_atomic};
use std::path::Path;

fn render(cmd: clap::Command, title: &str) -> anyhow::Result<Vec<u8>> {
    let mut buf = Vec::new();
    clap_mangen::Man::new(cmd).title(title).render(&mut buf)?;
    Ok(buf)
}

/// The page of `cmd` (the binary's clap command) as text, or, with `out`, every page written
/// there atomically (the returned text lists them).
pub fn run(cmd: clap::Command, out: Option<&Path>) -> anyhow::Result<String> {
    let Some(dir) = out else {
        return Ok(String::from_utf8(render(cmd, "aeroid")?)?);
    };
    create_dir_all(dir)?;
    let mut written = Vec::new();
    let main = dir.join("aeroid.1");
    write_atomic(&main, &render(cmd.clone(), "aeroid")?)?;
    written.push(main);
    for sub in cmd.get_subcommands() {
        let name = format!("aeroid-{}", sub.get_name());
        let path = dir.join(format!("{name}.1"));
        write_atomic(&path, &render(sub.clone().bin_name(name.clone()), &name)?)?;
        written.push(path);
    }
    Ok(written
        .iter()
        .map(|p| format!("wrote {}\n", p.display()))
        .collect())
}
