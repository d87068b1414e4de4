//! `aeroid completions bash|zsh|fish|elvish|powershell`: the shell completion script of the
//! command line (clap_complete), printed for the user to install.

/// The completion script of `cmd` (the binary's clap command) for `shell`.
pub fn run(shell: clap_complete::Shell, mut cmd: clap::Command) -> anyhow::Result<String> {
    let mut buf = Vec::new();
    clap_complete::generate(shell, &mut cmd, "aeroid", &mut buf);
    Ok(String::from_utf8(buf)?)
}
