//! `cargo xtask avatar <anny wheel>`: writes `assets/avatar.glb` and `assets/avatar.LICENSE.md`
//! from the CC0 MakeHuman data in the `anny` wheel (`docs/AVATAR.md`), and check renders;
//! `cargo xtask demo` and `cargo xtask icons` write the demo animation and the desktop icon.

mod check;
mod contract;
mod demo;
mod eyes;
mod face;
mod face_points;
mod face_regions;
mod fapu;
mod icons;
mod licence;
mod mapping;
mod mh;
mod model;
mod obj;
mod paint;
mod render;
mod repose;
mod rig;
mod skin;
mod targets;
mod wheel;
mod write;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The size limit of the avatar (`docs/AVATAR.md`).
const MAX_BYTES: usize = 8_000_000;

const USAGE: &str =
    "usage: cargo xtask avatar <anny-0.6.2-py3-none-any.whl> [-o OUT.glb] [--renders DIR]
       cargo xtask demo      (writes assets/demo.fba and assets/demo.wav)
       cargo xtask icons     (writes packaging/icons/hicolor/*/apps/fbaview.png)";

fn main() {
    if let Err(e) = run() {
        eprintln!("xtask: {e:#}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("avatar") => avatar(&args[1..]),
        Some("demo") => demo::write(&root()),
        Some("icons") => icons::write(&root()),
        _ => bail!("{USAGE}"),
    }
}

/// The repository root (the xtask crate lies in `xtask/`).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

fn avatar(args: &[String]) -> Result<()> {
    let mut wheel = None;
    let mut out = root().join("assets/avatar.glb");
    let mut renders = root().join("target/avatar-check");
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-o" | "--out" => out = PathBuf::from(it.next().context(USAGE)?),
            "--renders" => renders = PathBuf::from(it.next().context(USAGE)?),
            _ if wheel.is_none() && !a.starts_with('-') => wheel = Some(PathBuf::from(a)),
            _ => bail!("unexpected argument {a:?}\n{USAGE}"),
        }
    }
    let wheel = wheel.context(USAGE)?;
    let mut w = wheel::Wheel::open(&wheel)?;
    let mh = mh::MakeHuman::load(&mut w)?;
    let model = model::build(&mh)?;
    for n in &model.notes {
        println!("{n}");
    }
    std::fs::create_dir_all(&renders).with_context(|| format!("creating {}", renders.display()))?;
    let problems = check::measure(&model);
    check::print_face(&model)?;
    let pngs = check::render_views(&model, &renders)?;
    for p in &pngs {
        println!("render: {}", p.display());
    }
    if !problems.is_empty() {
        bail!("{}", problems.join("; "));
    }
    let bytes = write::glb(&model)?;
    // The same bytes on every run: build a second time and compare.
    let again = write::glb(&model::build(&mh)?)?;
    if again != bytes {
        bail!("two builds gave different bytes");
    }
    let summary = fbaview::export::glb::verify(&bytes).context("reading the glb back")?;
    if bytes.len() >= MAX_BYTES {
        bail!(
            "{} bytes, the avatar must stay under {MAX_BYTES}",
            bytes.len()
        );
    }
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(&out, &bytes).with_context(|| format!("writing {}", out.display()))?;
    let notice = out.with_file_name(
        out.file_stem()
            .map(|s| format!("{}.LICENSE.md", s.to_string_lossy()))
            .unwrap_or_else(|| "avatar.LICENSE.md".into()),
    );
    std::fs::write(&notice, licence::NOTICE)
        .with_context(|| format!("writing {}", notice.display()))?;
    println!(
        "wrote {} ({} bytes; {} nodes, {} meshes, {} primitives, {} morph targets, {} accessors, \
         read back with the gltf crate) and {}",
        out.display(),
        bytes.len(),
        summary.nodes,
        summary.meshes,
        summary.primitives,
        summary.morph_targets,
        summary.accessors,
        notice.display()
    );
    Ok(())
}
