//! Shell completions and man pages, generated from the clap definitions of [`crate::Cli`]
//! (issue #17: `fbaview completions SHELL`, `fbaview man`). Part of the binary, not the library:
//! the command line lives in `main.rs`.

use std::io::Write;
use std::path::Path;

use clap::CommandFactory;

/// Writes the completion script for `shell` to `out`.
pub fn completions(shell: clap_complete::Shell, out: &mut dyn Write) {
    let mut cmd = crate::Cli::command();
    clap_complete::generate(shell, &mut cmd, "fbaview", out);
}

/// Writes the man page of `fbaview` (section 1) to `out`.
pub fn man_page(out: &mut dyn Write) -> std::io::Result<()> {
    clap_mangen::Man::new(crate::Cli::command()).render(out)
}

/// Writes `fbaview.1` and one `fbaview-COMMAND.1` per subcommand (as `git` does) into `dir`,
/// each through a temporary file renamed into place. Returns the pages written.
pub fn man_pages(dir: &Path) -> std::io::Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut cmd = crate::Cli::command();
    cmd.build();
    let mut written = Vec::new();
    let mut write = |name: String, page: clap::Command| -> std::io::Result<()> {
        let mut bytes = Vec::new();
        clap_mangen::Man::new(page).render(&mut bytes)?;
        let path = dir.join(format!("{name}.1"));
        let tmp = dir.join(format!(".{name}.1.tmp"));
        std::fs::write(&tmp, &bytes)?;
        std::fs::rename(&tmp, &path)?;
        written.push(path);
        Ok(())
    };
    for sub in cmd.get_subcommands().filter(|s| s.get_name() != "help") {
        // After `build`, a subcommand's display name is the full `fbaview-view`, which the
        // page uses as its title and NAME.
        let name = sub
            .get_display_name()
            .map_or_else(|| format!("fbaview-{}", sub.get_name()), str::to_owned);
        // A subcommand has no version of its own: the page's footer shows the program's.
        write(name, sub.clone().version(env!("CARGO_PKG_VERSION")))?;
    }
    write("fbaview".into(), cmd)?;
    Ok(written)
}
