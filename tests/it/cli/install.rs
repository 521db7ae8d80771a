//! Installing fbaview as a desktop tool (issue #17): shell completions and man pages generated
//! from the command-line definitions, and the Debian package built by `scripts/package`,
//! unpacked into a scratch root with `dpkg -x` and used from there: the binary runs, the MIME
//! database names the FBA types (by extension and by the `.fba` start code), and the desktop
//! file opens a `.fba` in the viewer (under Xvfb, through `xdg-open`).
//!
//! The tools come from Debian (dpkg, xdg-utils, shared-mime-info, desktop-file-utils,
//! libfile-mimeinfo-perl, bash, fish, zsh, Xvfb, xdotool) and crates.io (cargo-deb);
//! `scripts/test` installs them when missing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_fbaview")
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `cmd`, failing the test with its output unless it exits 0; returns stdout.
fn ok(cmd: &mut Command) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e} (scripts/test installs it)"));
    check(cmd, &out);
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn check(cmd: &Command, out: &Output) {
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The subcommands as `fbaview --help` lists them (without `help`).
fn subcommands() -> Vec<String> {
    let help = ok(Command::new(bin()).arg("--help"));
    let list: Vec<String> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_owned)
        .collect();
    // A sanity floor: the commands the README documents.
    for c in ["view", "info", "dump", "convert", "render", "sheet", "pose"] {
        assert!(
            list.iter().any(|l| l == c),
            "{c} missing from --help: {help}"
        );
    }
    list
}

fn completion_script(shell: &str, dir: &Path) -> PathBuf {
    let text = ok(Command::new(bin()).args(["completions", shell]));
    let path = dir.join(format!("fbaview.{shell}"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn completions_offer_every_subcommand_in_bash_fish_and_zsh() {
    let subs = subcommands();
    let dir = tempfile::tempdir().unwrap();

    // bash: run the completion function as bash would for `fbaview <TAB>` and for a value.
    let bash = completion_script("bash", dir.path());
    let complete = |words: &str, cword: usize| {
        ok(Command::new("bash").arg("-c").arg(format!(
            "source '{}'; COMP_WORDS=({words}); COMP_CWORD={cword}; \
             _fbaview fbaview \"${{COMP_WORDS[$COMP_CWORD]}}\" \"${{COMP_WORDS[$COMP_CWORD-1]}}\"; \
             printf '%s\\n' \"${{COMPREPLY[@]}}\"",
            bash.display()
        )))
    };
    let first: Vec<String> = complete("fbaview ''", 1)
        .lines()
        .map(str::to_owned)
        .collect();
    for s in &subs {
        assert!(first.contains(s), "bash does not complete {s}: {first:?}");
    }
    let cameras = complete("fbaview view --camera ''", 3);
    assert!(
        cameras.lines().any(|l| l == "three-quarter"),
        "bash: --camera values: {cameras}"
    );

    // fish: ask fish itself what it completes.
    let fish = completion_script("fish", dir.path());
    let fish_complete = |line: &str| {
        ok(Command::new("fish")
            .arg("--no-config")
            .arg("-c")
            .arg(format!("source '{}'; complete -C '{line}'", fish.display()))
            .current_dir(dir.path()))
    };
    let first = fish_complete("fbaview ");
    for s in &subs {
        assert!(
            first.lines().any(|l| l.split('\t').next() == Some(s)),
            "fish does not complete {s}: {first}"
        );
    }
    let cameras = fish_complete("fbaview view --camera ");
    assert!(
        cameras.lines().any(|l| l.starts_with("three-quarter\t")),
        "fish: --camera values: {cameras}"
    );
    let conventions = fish_complete("fbaview info --convention ");
    assert!(
        conventions.lines().any(|l| l.starts_with("vreng")),
        "fish: --convention values: {conventions}"
    );

    // zsh: the script parses, and its command list names every subcommand with its summary.
    let zsh = completion_script("zsh", dir.path());
    ok(Command::new("zsh").arg("-n").arg(&zsh));
    let text = std::fs::read_to_string(&zsh).unwrap();
    assert!(text.starts_with("#compdef fbaview"), "{}", &text[..80]);
    for s in &subs {
        assert!(
            text.contains(&format!("'{s}:")),
            "zsh's command list lacks {s}"
        );
    }
}

#[test]
fn the_man_pages_describe_every_subcommand() {
    let subs = subcommands();
    let page = ok(Command::new(bin()).arg("man"));
    assert!(page.contains(".TH fbaview 1"), "{page}");
    let dir = tempfile::tempdir().unwrap();
    ok(Command::new(bin()).args(["man", "--dir"]).arg(dir.path()));
    for s in &subs {
        // The main page's SUBCOMMANDS section points to each command's own page…
        let reference = format!("fbaview\\-{}(1)", s.replace('-', "\\-"));
        assert!(page.contains(&reference), "fbaview.1 lacks {reference}");
        // …which exists and documents that command's options.
        let own = std::fs::read_to_string(dir.path().join(format!("fbaview-{s}.1")))
            .unwrap_or_else(|e| panic!("fbaview-{s}.1: {e}"));
        assert!(
            own.contains(&format!(".TH fbaview-{s} 1")),
            "fbaview-{s}.1: {}",
            &own[..200.min(own.len())]
        );
        assert!(own.contains("\\-\\-help"), "fbaview-{s}.1 lacks --help");
    }
    let view = std::fs::read_to_string(dir.path().join("fbaview-view.1")).unwrap();
    for option in ["\\-\\-camera", "\\-\\-convention", "\\-\\-antialiasing"] {
        assert!(view.contains(option), "fbaview-view.1 lacks {option}");
    }
    // The page is valid roff as man renders it (man-db, when the machine has it).
    if Command::new("man").arg("--version").output().is_ok() {
        let shown = ok(Command::new("man")
            .arg("-l")
            .arg(dir.path().join("fbaview.1"))
            .env("MANWIDTH", "100"));
        // Without a terminal man overstrikes bold text (`S\x08S`): keep the last of each pair.
        let mut plain = String::new();
        for c in shown.chars() {
            if c == '\u{8}' {
                plain.pop();
            } else {
                plain.push(c);
            }
        }
        assert!(plain.contains("SUBCOMMANDS"), "{plain}");
        assert!(plain.contains("fbaview-view(1)"), "{plain}");
    }
}

/// The scratch root the package is unpacked into, with what the test found out on the way.
struct Unpacked {
    dir: tempfile::TempDir,
    deb: PathBuf,
}

impl Unpacked {
    fn root(&self) -> PathBuf {
        self.dir.path().join("root")
    }
    fn share(&self) -> PathBuf {
        self.root().join("usr/share")
    }
    /// The environment of a desktop session that has only the scratch root and the system's
    /// own data: no desktop environment (xdg-utils' generic mode), an empty user data dir.
    fn desktop_env(&self, cmd: &mut Command) {
        let home = self.dir.path().join("home");
        std::fs::create_dir_all(home.join(".local/share")).unwrap();
        let path = format!(
            "{}:{}",
            self.root().join("usr/bin").display(),
            std::env::var("PATH").unwrap_or_default()
        );
        cmd.env(
            "XDG_DATA_DIRS",
            format!("{}:/usr/share", self.share().display()),
        )
        .env("XDG_DATA_HOME", home.join(".local/share"))
        .env("XDG_CONFIG_HOME", home.join(".config"))
        .env("HOME", &home)
        .env("PATH", path)
        .env_remove("XDG_CURRENT_DESKTOP")
        .env_remove("DESKTOP_SESSION")
        .env_remove("KDE_FULL_SESSION")
        .env_remove("GNOME_DESKTOP_SESSION_ID");
    }
}

/// Builds the package from the test's own binary (`scripts/package --profile dev --no-build`)
/// and unpacks it.
fn build_and_unpack() -> Unpacked {
    ok(Command::new(root().join("scripts/package")).args([
        "--profile",
        "dev",
        "--no-build",
        "--fast",
    ]));
    let version = env!("CARGO_PKG_VERSION");
    let deb = std::fs::read_dir(root().join("target/debian"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| {
            p.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
                n.starts_with(&format!("fbaview_{version}-")) && n.ends_with(".deb")
            })
        })
        .expect("scripts/package wrote target/debian/fbaview_VERSION-REV_ARCH.deb");
    let dir = tempfile::tempdir().unwrap();
    let u = Unpacked { dir, deb };
    ok(Command::new("dpkg-deb").arg("-x").arg(&u.deb).arg(u.root()));
    u
}

#[test]
fn the_debian_package_installs_a_desktop_tool() {
    let u = build_and_unpack();

    // The control fields.
    let field = |f: &str| {
        ok(Command::new("dpkg-deb").arg("-f").arg(&u.deb).arg(f))
            .trim()
            .to_owned()
    };
    assert_eq!(field("Package"), "fbaview");
    assert_eq!(field("Version"), format!("{}-1", env!("CARGO_PKG_VERSION")));
    assert_eq!(field("Section"), "graphics");
    assert!(field("Depends").contains("libc6"), "{}", field("Depends"));
    assert!(field("Recommends").contains("mesa-vulkan-drivers"));

    // The contents: the binary, the desktop integration, every icon size, a man page per
    // command, the three completions and the licences.
    let listing = ok(Command::new("dpkg-deb").arg("-c").arg(&u.deb));
    let mut wanted: Vec<String> = [
        "usr/bin/fbaview",
        "usr/share/applications/fbaview.desktop",
        "usr/share/mime/packages/fbaview.xml",
        "usr/share/man/man1/fbaview.1.gz",
        "usr/share/bash-completion/completions/fbaview",
        "usr/share/zsh/vendor-completions/_fbaview",
        "usr/share/fish/vendor_completions.d/fbaview.fish",
        "usr/share/doc/fbaview/copyright",
        "usr/share/doc/fbaview/LICENSE-APACHE",
        "usr/share/doc/fbaview/avatar.LICENSE.md",
    ]
    .map(str::to_owned)
    .to_vec();
    for size in [16, 24, 32, 48, 64, 128, 256, 512] {
        wanted.push(format!(
            "usr/share/icons/hicolor/{size}x{size}/apps/fbaview.png"
        ));
    }
    for s in subcommands() {
        wanted.push(format!("usr/share/man/man1/fbaview-{s}.1.gz"));
    }
    for w in &wanted {
        assert!(
            listing.lines().any(|l| l.ends_with(&format!("./{w}"))),
            "the package lacks {w}:\n{listing}"
        );
    }
    // Each icon is the size its directory says, with a transparent corner.
    for size in [16u32, 48, 512] {
        let icon = image::open(
            u.share()
                .join(format!("icons/hicolor/{size}x{size}/apps/fbaview.png")),
        )
        .unwrap()
        .to_rgba8();
        assert_eq!(icon.dimensions(), (size, size));
        assert_eq!(
            icon.get_pixel(0, 0).0[3],
            0,
            "{size}: corner not transparent"
        );
        assert_eq!(icon.get_pixel(size / 2, size / 2).0[3], 255);
    }

    // The installed binary runs from the scratch root (avatar and demo are inside it).
    let fbaview = u.root().join("usr/bin/fbaview");
    let version = ok(Command::new(&fbaview).arg("--version"));
    assert_eq!(
        version.trim(),
        format!("fbaview {}", env!("CARGO_PKG_VERSION"))
    );
    let sample = root().join("../shared/samples/hi.bap");
    let info = ok(Command::new(&fbaview).arg("info").arg(&sample));
    assert!(
        info.contains("convention  vreng (version 3.2 with 186-entry masks"),
        "{info}"
    );
    let demo = ok(Command::new(&fbaview)
        .arg("info")
        .arg(root().join("assets/demo.fba")));
    assert!(demo.contains("250 planes (1 I)"), "{demo}");

    // The triggers dpkg runs on install (shared-mime-info, desktop-file-utils), on the scratch root.
    ok(Command::new("update-mime-database").arg(u.share().join("mime")));
    ok(Command::new("update-desktop-database").arg(u.share().join("applications")));
    let desktop = u.share().join("applications/fbaview.desktop");
    ok(Command::new("desktop-file-validate").arg(&desktop));

    let files = u.dir.path().join("files");
    std::fs::create_dir_all(&files).unwrap();
    let greeting = files.join("greeting.fba");
    std::fs::copy(root().join("assets/demo.fba"), &greeting).unwrap();
    // No extension: only the start code (and the intra bit of the first plane) names it.
    std::fs::copy(root().join("assets/demo.fba"), files.join("nameless")).unwrap();
    // An MPEG-2 program stream starts with the same 0x000001BA: it must stay video/mpeg.
    std::fs::write(
        files.join("program-stream"),
        [0, 0, 1, 0xBA, 0x44, 0, 4, 0, 4, 1, 1, 0x89, 0xC3, 0xF8],
    )
    .unwrap();
    std::fs::copy(
        root().join("../shared/samples/xface_anger.fap"),
        files.join("anger.fap"),
    )
    .unwrap();
    std::fs::copy(&sample, files.join("hello.bap")).unwrap();
    std::fs::copy(
        root().join("fuzz/seeds/epf/seed_full.epf"),
        files.join("params.epf"),
    )
    .unwrap();
    let filetype = |name: &str| {
        let mut cmd = Command::new("xdg-mime");
        cmd.args(["query", "filetype"]).arg(files.join(name));
        u.desktop_env(&mut cmd);
        ok(&mut cmd).trim().to_owned()
    };
    assert_eq!(filetype("greeting.fba"), "application/x-mpeg4-fba");
    assert_eq!(filetype("nameless"), "application/x-mpeg4-fba");
    assert_eq!(filetype("program-stream"), "video/mpeg");
    assert_eq!(filetype("anger.fap"), "text/x-mpeg4-fap");
    assert_eq!(filetype("hello.bap"), "text/x-mpeg4-bap");
    assert_eq!(filetype("params.epf"), "text/x-mpeg4-epf");
    for mime in [
        "application/x-mpeg4-fba",
        "text/x-mpeg4-fap",
        "text/x-mpeg4-bap",
    ] {
        let mut cmd = Command::new("xdg-mime");
        cmd.args(["query", "default", mime]);
        u.desktop_env(&mut cmd);
        assert_eq!(ok(&mut cmd).trim(), "fbaview.desktop", "{mime}");
    }

    // Double-click: `xdg-open greeting.fba` runs the desktop file's Exec line, and a viewer
    // window titled after the file appears.
    opens_in_the_viewer(&u, &greeting, "fbaview — greeting");
}

/// Starts Xvfb, runs `xdg-open file` in the scratch desktop and waits for a window named
/// `title`; then closes everything.
fn opens_in_the_viewer(u: &Unpacked, file: &Path, title: &str) {
    let xvfb = crate::common::xvfb::start().expect("Xvfb and xdotool (scripts/test installs them)");
    let display = xvfb.display.clone();
    let log = u.dir.path().join("viewer.log");
    let mut cmd = Command::new("xdg-open");
    cmd.arg(file)
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(std::fs::File::create(&log).unwrap())
        .stderr(std::fs::File::create(u.dir.path().join("viewer.err")).unwrap());
    u.desktop_env(&mut cmd);
    {
        use std::os::unix::process::CommandExt;
        cmd.process_group(0);
    }
    let mut viewer = cmd
        .spawn()
        .expect("xdg-open (scripts/test installs xdg-utils)");
    let group = viewer.id();
    let file_stem = file
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or_default();
    let found = (|| {
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(120) {
            // xdotool's pattern is a POSIX regex without a UTF-8 locale, so search for the
            // file's name and compare the whole title (with its em dash) as a string.
            let out = Command::new("xdotool")
                .args(["search", "--name", file_stem, "getwindowname", "%@"])
                .env("DISPLAY", &display)
                .output()
                .expect("xdotool (scripts/test installs it)");
            if String::from_utf8_lossy(&out.stdout)
                .lines()
                .any(|l| l == title)
            {
                return true;
            }
            if let Ok(Some(status)) = viewer.try_wait() {
                let err =
                    std::fs::read_to_string(u.dir.path().join("viewer.err")).unwrap_or_default();
                panic!("xdg-open exited ({status}) before a window titled {title:?}:\n{err}");
            }
            std::thread::sleep(Duration::from_millis(250));
        }
        false
    })();
    let _ = Command::new("kill")
        .arg("--")
        .arg(format!("-{group}"))
        .status();
    let _ = viewer.wait();
    let err = std::fs::read_to_string(u.dir.path().join("viewer.err")).unwrap_or_default();
    assert!(found, "no window titled {title:?} within 120 s:\n{err}");
    assert!(err.contains("first frame presented"), "{err}");
}
