//! The `fbaview` command line: parse arguments, call the library, map errors to exit codes
//! (0 success, 2 bad input, 1 internal failure).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli_docs;
mod cli_live;

use fbaview::anim::{Animation, BapAngleUnit};
use fbaview::avatar::Avatar;
use fbaview::blame::BadInput;
use fbaview::body::{PoseOptions, PoseRig, SignPreset, Skeleton};
use fbaview::character::{Character, FaceMode};
use fbaview::codec::{self, BapSteps, EncodeOptions};
use fbaview::convention::{self, ConventionId, Reading};
use fbaview::formats::{self, TextFormat};
use fbaview::load::{self, FileType, LoadError, LoadOptions, LoadedFile};
use fbaview::report::{self, FrameRange};

/// A viewer and toolkit for MPEG-4 Face and Body Animation (.fap, .bap, .epf, .fba).
#[derive(Parser, Debug)]
#[command(
    name = "fbaview",
    version,
    about,
    args_conflicts_with_subcommands = true,
    after_long_help = "Exit status: 0 on success, 2 when the input is at fault (the message names \
file:line:column, or the frame and bit offset of a bitstream), 1 on any other failure.\n\n\
Files: the viewer remembers its window, panels, camera and recent files in \
$FBAVIEW_CONFIG_DIR/settings.json, else $XDG_CONFIG_HOME/fbaview/settings.json, else \
~/.config/fbaview/settings.json; `fbaview view --no-settings` starts clean."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Animation files to open in the viewer (as `fbaview view FILES...`); with no files and no
    /// command, the viewer plays the bundled demo.
    files: Vec<PathBuf>,
    /// Start the viewer clean: as `fbaview view --no-settings`.
    #[arg(long)]
    no_settings: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Open the viewer: the avatar playing the files (same-named .fap + .bap, .fba; .wav and
    /// .epf beside them are listed), or the bundled demo with no file. Keys: Space play/pause,
    /// ←/→ one frame, ↑/↓ ten, Home/End, L loop, I/O play range, 1/2/3/F camera presets, R reset,
    /// C follow, F3 frame times, F12 screenshot.
    View(ViewArgs),
    /// Summarise files: format, version, name, fps, frames, parameters ever set, value ranges,
    /// notes and warnings.
    Info {
        /// Files to describe (.fap, .bap, .fba, .epf; .glb/.gltf models).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Producer convention to read the files with: mpeg4, greta, vreng or xface (default:
        /// the one each file's header points to).
        #[arg(long)]
        convention: Option<ConventionId>,
        /// Unit of rotational BAP values (default: the convention's): 1e-5rad, pi-1e-5rad,
        /// deg/1745 or deg/555.
        #[arg(long)]
        bap_angle_unit: Option<BapAngleUnit>,
        /// BAP step table for .fba streams: experiment (the reference codec's) or standard.
        #[arg(long, default_value = "experiment")]
        bap_steps: BapSteps,
    },
    /// Print the values in effect per frame (after mask semantics), only parameters ever set.
    Dump {
        /// Animation files: one .fap and/or one .bap, or one .fba.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// BAP step table for .fba streams: experiment (the reference codec's) or standard.
        #[arg(long, default_value = "experiment")]
        bap_steps: BapSteps,
        /// Frames to print, both ends included: A..B, A.., ..B or N.
        #[arg(long)]
        frames: Option<FrameRange>,
        /// Print JSON: {"fps":..,"frames":[{"frame":n,"fap":{..},"bap":{..},..}]}.
        #[arg(long)]
        json: bool,
        /// Producer convention (default: detected from each file); JSON output names it.
        #[arg(long)]
        convention: Option<ConventionId>,
    },
    /// Convert between formats: .fap/.bap/.fba in; .fap, .bap, .fba, .epf, .bvh (the body
    /// posed on the Annex 5 skeleton) or .glb (the animation baked onto the avatar) out.
    Convert {
        /// Input files: one .fap and/or one .bap, or one .fba (or one .epf to normalise it).
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output file; its extension picks the format.
        #[arg(short, long)]
        output: PathBuf,
        /// fap_quant for .fba output, 0-31 (0: no quantisation).
        #[arg(long, default_value_t = 1)]
        fap_quant: u8,
        /// bap_quant for .fba output, 0-31 (an index into bap_pred_scale; 0: none).
        #[arg(long, default_value_t = 1)]
        bap_quant: u8,
        /// An I-plane at least every N planes in .fba output (0: only where needed).
        #[arg(long, default_value_t = 0)]
        intra_period: u32,
        /// BAP step table for .fba input and output: experiment or standard.
        #[arg(long, default_value = "experiment")]
        bap_steps: BapSteps,
        /// Encoder parameter file for .fba output: its planes, masks, quantisers and ranges.
        #[arg(long)]
        epf: Option<PathBuf>,
        #[command(flatten)]
        conventions: ConventionArgs,
        /// The avatar for .glb output (default: the embedded one).
        #[arg(long)]
        model: Option<PathBuf>,
        /// How .glb output writes the face: targets (the model's named face targets, ARKit
        /// names on the embedded avatar, weights per frame from the blendshape fit, LINEAR) or
        /// frames (one morph target per distinct face frame, STEP).
        #[arg(long, value_enum, default_value = "targets")]
        face_export: fbaview::export::gltf::FaceExport,
        /// With --face-export frames: the face posed by its feature points (fp, the default)
        /// or by its named targets (blendshapes).
        #[arg(long, value_enum)]
        face: Option<FaceMode>,
    },
    /// Render frames of the animated avatar offscreen to a PNG, a PNG sequence or a video.
    /// With no file, the neutral avatar.
    Render(RenderArgs),
    /// Write a contact sheet of the face presets: the neutral face, the six Annex 3
    /// expressions at full intensity and the fourteen Annex 2 visemes, each labelled (the
    /// README's docs/expressions.png: `fbaview sheet -o docs/expressions.png`).
    Sheet {
        /// The PNG to write.
        #[arg(short, long)]
        output: PathBuf,
        /// Tile size in pixels (square).
        #[arg(long, default_value_t = 240)]
        tile: u32,
        /// The avatar (default: the embedded one).
        #[arg(long)]
        model: Option<PathBuf>,
    },
    /// Print the posed skeleton of one frame: world position (metres) and rotation (quaternion)
    /// of every joint. With no file, the neutral pose.
    Pose {
        /// Animation files: one .fap and/or one .bap, or one .fba; none for the neutral pose.
        files: Vec<PathBuf>,
        /// Frame of the animation's frame grid.
        #[arg(long, default_value_t = 0)]
        frame: u64,
        /// H-Anim level of articulation: 1 (18 joints), 2 (71) or 3 (all 87 BAP joints).
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=3))]
        loa: u8,
        #[command(flatten)]
        reading: BapReading,
        /// The model whose feature points are reported (default: the embedded avatar).
        #[arg(long)]
        model: Option<PathBuf>,
        /// Print JSON: {"frame":n,"joints":{"l_elbow":{"p":[x,y,z],"q":[x,y,z,w]},..},
        /// "feature_points":{"2.1":[x,y,z],..}}.
        #[arg(long)]
        json: bool,
    },
    /// Receive a live stream (udp://, tcp://, vreng://, greta://) until the take ends: the
    /// viewer shows it as it grows, or headless a status line (frames, late, lost, bad) comes
    /// once a second; --record writes what arrived. A take keeps at most 360 000 frames (4 hours
    /// at 25 fps; 64 MiB of an .fba): frames beyond are counted, not kept.
    Listen(cli_live::ListenArgs),
    /// Stream a .fap or .bap file to a listener at its frame rate (udp:// as VREng's vaps
    /// server sends, tcp:// as the file's text).
    Send(cli_live::SendArgs),
    /// Answer VREng clients as VREng's vaps server does (--vreng [PORT]), playing the .bap/.fap
    /// files of a folder to them.
    Serve(cli_live::ServeArgs),
    /// Serve the web viewer (the dist/ folder scripts/web builds) on http://127.0.0.1:PORT/;
    /// open that address in a browser. ?src=FILE opens a file served beside it.
    Web {
        /// The port (0: a free one, printed).
        #[arg(long, default_value_t = 8080)]
        port: u16,
        /// The folder to serve.
        #[arg(long, default_value = "dist")]
        dir: PathBuf,
    },
    /// Print a shell completion script: `fbaview completions bash > /etc/bash_completion.d/fbaview`
    /// (zsh: a `_fbaview` file on $fpath; fish: ~/.config/fish/completions/fbaview.fish).
    Completions {
        /// The shell: bash, zsh, fish, elvish or powershell.
        shell: clap_complete::Shell,
    },
    /// Print the man page (roff), or with --dir write fbaview.1 and one fbaview-COMMAND.1 per
    /// command there.
    Man {
        /// Directory to write every page into.
        #[arg(long)]
        dir: Option<PathBuf>,
    },
}

/// `fbaview web`: serves `dir` until interrupted.
fn web(port: u16, dir: &Path) -> Result<(), Failure> {
    let addr = std::net::SocketAddr::from(([127, 0, 0, 1], port));
    let server = fbaview::web_server::WebServer::start(dir, addr)?;
    println!(
        "fbaview: serving {} on http://{}/ (Ctrl+C to stop)",
        dir.display(),
        server.addr()
    );
    loop {
        std::thread::park();
    }
}

/// `fbaview view` options.
#[derive(clap::Args, Debug, Default)]
struct ViewArgs {
    /// Animation files (.fap, .bap, .fba; companions with the same base name are added).
    files: Vec<PathBuf>,
    /// Start playing.
    #[arg(long)]
    play: bool,
    /// Start at this frame.
    #[arg(long)]
    frame: Option<u64>,
    /// Play every frame once, one per drawn frame (the transport's Every-frame mode), instead
    /// of following the clock.
    #[arg(long)]
    every_frame: bool,
    /// Overlays: any of skeleton,joints,feature-points,grid,wireframe (or none).
    #[arg(long)]
    overlays: Option<String>,
    /// Show the frame-time overlay (F3).
    #[arg(long)]
    stats: bool,
    /// Producer convention for every file: mpeg4, greta, vreng or xface (default: the one
    /// each file points to; the inspector shows it and switches it per track).
    #[arg(long)]
    convention: Option<ConventionId>,
    /// Camera preset to start with: upper (hips up, the default), front (the whole figure),
    /// side, three-quarter, face or follow.
    #[arg(long, value_enum)]
    camera: Option<fbaview::stage::CameraPreset>,
    /// Show the FAP displacement vectors (feature points from neutral to moved).
    #[arg(long)]
    fap_vectors: bool,
    /// How the face plays: fp (the FAPs move the feature points and the skin around them) or
    /// blendshapes (the FAPs drive the avatar's ARKit-named face targets through the
    /// blendshape fit).
    #[arg(long, value_enum, default_value = "fp")]
    face: FaceMode,
    /// Window size WxH (logical pixels).
    #[arg(long)]
    size: Option<Size>,
    /// Close after this many frames and print frame-time statistics (benchmarks, smoke tests).
    #[arg(long)]
    exit_after_frames: Option<u64>,
    /// With --exit-after-frames: save a screenshot of the last frame here.
    #[arg(long, requires = "exit_after_frames")]
    screenshot: Option<PathBuf>,
    /// Anti-aliasing of the 3D view: always (4× MSAA), still (4× only while the view stands
    /// still) or off (default: still on a CPU rasteriser, always on a GPU).
    #[arg(long, value_enum)]
    antialiasing: Option<fbaview::ui::Antialiasing>,
    /// Start clean: neither read nor write the remembered settings (window size and position,
    /// panel layout, camera preset, overlays, anti-aliasing, recent files). They live in
    /// $FBAVIEW_CONFIG_DIR/settings.json, else $XDG_CONFIG_HOME/fbaview/settings.json, else
    /// ~/.config/fbaview/settings.json, and are saved when the viewer closes; the options above
    /// win over them. An unreadable file is ignored with a warning and kept as
    /// settings.json.corrupt.
    #[arg(long)]
    no_settings: bool,
    /// Play a live .fap/.bap stream as it arrives (udp://HOST:PORT or tcp://HOST:PORT, as
    /// `fbaview listen` takes them): the timeline grows, "Live" keeps the playhead on the newest
    /// frame.
    #[arg(long, value_name = "URL")]
    listen: Option<String>,
    /// With --listen: the jitter buffer, as `fbaview listen --delay` takes it (frames, `2`, or
    /// a time, `80ms`).
    #[arg(long, value_name = "DELAY", default_value = "2", requires = "listen")]
    delay: fbaview::live::playout::Delay,
}

/// A failure and whether the input is to blame.
struct Failure {
    bad_input: bool,
    error: anyhow::Error,
}

/// The one conversion of the library's errors: exit 2 when the input is at fault.
impl<E> From<E> for Failure
where
    E: BadInput + std::error::Error + Send + Sync + 'static,
{
    fn from(e: E) -> Self {
        Failure {
            bad_input: e.is_bad_input(),
            error: e.into(),
        }
    }
}

fn bad_input(msg: String) -> Failure {
    Failure {
        bad_input: true,
        error: anyhow::anyhow!(msg),
    }
}

/// `--epf` names the encoder's parameters: an error unless the output is a bitstream.
fn only_fba_takes_epf(epf: Option<&Path>, output_is_fba: bool) -> Result<(), Failure> {
    if epf.is_some() && !output_is_fba {
        return Err(bad_input("--epf applies only to .fba output".into()));
    }
    Ok(())
}

fn internal(e: anyhow::Error) -> Failure {
    Failure {
        bad_input: false,
        error: e,
    }
}

fn main() -> ExitCode {
    ensure_runtime_dir();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            // A closed pipe (`fbaview dump … | head`) is not an error worth reporting.
            if f.error
                .downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
            {
                return ExitCode::SUCCESS;
            }
            eprintln!("fbaview: error: {}", error_text(&f.error));
            ExitCode::from(if f.bad_input { 2 } else { 1 })
        }
    }
}

/// The error and its causes, `: `-joined as anyhow's `{:#}` does, less each cause that the
/// message before it already ends with (the library's errors put their `#[source]` into their
/// own text: `x.fap: No such file or directory (os error 2)`).
fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if text.ends_with(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

/// Mesa's Vulkan driver probes Wayland through `XDG_RUNTIME_DIR` and prints two `error:` lines
/// when it is unset (`docs/GRAPHICS.md` §0.2), which reads as if fbaview failed. When it is unset
/// or not a directory, point it at a private directory of our own.
fn ensure_runtime_dir() {
    let ok = std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| Path::new(&d).is_dir());
    if ok {
        return;
    }
    let user = std::env::var("USER").unwrap_or_default();
    let dir = std::env::temp_dir().join(format!("fbaview-runtime-{user}"));
    let made = {
        use std::os::unix::fs::DirBuilderExt;
        std::fs::DirBuilder::new().mode(0o700).create(&dir).is_ok() || dir.is_dir()
    };
    if made {
        // SAFETY: called first thing in `main`, before any thread exists, so no other thread can
        // read or write the environment concurrently.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    }
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        None if cli.files.is_empty() && !display_available() => describe_demo(),
        None => view(ViewArgs {
            files: cli.files,
            no_settings: cli.no_settings,
            ..ViewArgs::default()
        }),
        Some(Command::View(args)) => view(args),
        Some(Command::Listen(args)) => cli_live::listen(args),
        Some(Command::Send(args)) => cli_live::send(args),
        Some(Command::Serve(args)) => cli_live::serve(args),
        Some(Command::Web { port, dir }) => web(port, &dir),
        Some(Command::Completions { shell }) => completions(shell),
        Some(Command::Man { dir }) => man(dir.as_deref()),
        Some(Command::Info {
            files,
            json,
            convention,
            bap_angle_unit,
            bap_steps,
        }) => info(
            &files,
            json,
            convention,
            bap_angle_unit,
            &LoadOptions { bap_steps },
        ),
        Some(Command::Dump {
            files,
            frames,
            json,
            bap_steps,
            convention,
        }) => dump(&files, frames, json, convention, &LoadOptions { bap_steps }),
        Some(Command::Convert {
            inputs,
            output,
            fap_quant,
            bap_quant,
            intra_period,
            bap_steps,
            epf,
            conventions,
            model,
            face_export,
            face,
        }) => {
            let enc = EncodeOptions {
                fap_quant,
                bap_quant,
                intra_period,
                bap_steps,
                verify: true,
            };
            convert_to(
                &inputs,
                &output,
                &enc,
                epf.as_deref(),
                conventions,
                GlbFace {
                    model: model.as_deref(),
                    export: face_export,
                    face,
                },
            )
        }
        Some(Command::Render(args)) => render(args),
        Some(Command::Sheet {
            output,
            tile,
            model,
        }) => sheet(&output, tile, model.as_deref()),
        Some(Command::Pose {
            files,
            frame,
            loa,
            reading,
            model,
            json,
        }) => pose(&files, model.as_deref(), frame, loa, reading, json),
    }
}

/// Nowhere to open a window: describe the bundled demo instead.
fn describe_demo() -> Result<(), Failure> {
    eprintln!(
        "fbaview: no display (DISPLAY or WAYLAND_DISPLAY) to open the viewer on; the bundled demo:"
    );
    let files = load::demo()?;
    print_info(&files, false, None, None)
}

/// `completions`: the shell's completion script on stdout.
fn completions(shell: clap_complete::Shell) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    cli_docs::completions(shell, &mut out);
    out.flush().map_err(|e| internal(e.into()))
}

/// `man`: the man page on stdout, or with `--dir` every page written there.
fn man(dir: Option<&Path>) -> Result<(), Failure> {
    let Some(dir) = dir else {
        let mut out = std::io::stdout().lock();
        return cli_docs::man_page(&mut out).map_err(|e| internal(e.into()));
    };
    let pages = cli_docs::man_pages(dir)
        .map_err(|e| internal(anyhow::anyhow!("{}: {e}", dir.display())))?;
    eprintln!(
        "fbaview: wrote {} man pages to {}",
        pages.len(),
        dir.display()
    );
    Ok(())
}

/// `info`: a summary of each file (a model, an `.epf` or an animation), as text or JSON.
fn info(
    files: &[PathBuf],
    json: bool,
    convention: Option<ConventionId>,
    bap_angle_unit: Option<BapAngleUnit>,
    opts: &LoadOptions,
) -> Result<(), Failure> {
    for f in files {
        if is_model(f) {
            let avatar = Avatar::from_path(f).map_err(|e| bad_input(e.to_string()))?;
            let info = report::avatar_info(&avatar);
            if json {
                println_json(&serde_json::to_value(&info).map_err(|e| internal(e.into()))?)?;
            } else {
                print_out(&info.to_text())?;
            }
            continue;
        }
        if TextFormat::from_path(f) == Some(TextFormat::Epf) {
            let (text, value) = epf_info(f)?;
            if json {
                println_json(&value)?;
            } else {
                print_out(&text)?;
            }
            continue;
        }
        match load::load_file_with(f, opts) {
            Ok(l) => print_info(&[l], json, convention, bap_angle_unit)?,
            // A broken stream: describe what was decoded, then fail.
            Err(LoadError::Bitstream {
                partial,
                file,
                error,
            }) => {
                print_info(&[*partial], json, convention, bap_angle_unit)?;
                return Err(LoadError::Bitstream {
                    file,
                    error,
                    partial: Box::new(empty_loaded()),
                }
                .into());
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok(())
}

/// `dump`: the values in effect per frame of `frames`, as text or JSON (with the conventions
/// that read them).
fn dump(
    files: &[PathBuf],
    frames: Option<FrameRange>,
    json: bool,
    convention: Option<ConventionId>,
    opts: &LoadOptions,
) -> Result<(), Failure> {
    let (loaded, failure) = load_files_partial(files, opts)?;
    let anim = load::combine(&loaded)?;
    let reading = convention::detect_files(&loaded, convention);
    let range = frames.unwrap_or(FrameRange {
        first: 0,
        last: None,
    });
    if json {
        let mut v = report::dump_json(&anim, range);
        if let Some(m) = v.as_object_mut() {
            m.insert(
                "convention".into(),
                serde_json::json!({
                    "face": anim.face.as_ref().map(|_| reading.face.0.name()),
                    "body": anim.body.as_ref().map(|_| reading.body.0.name()),
                }),
            );
        }
        println_json(&v)?;
    } else {
        let stdout = std::io::stdout();
        let mut out = std::io::BufWriter::new(stdout.lock());
        report::dump_text(&anim, range, &mut out)
            .and_then(|()| out.flush())
            .map_err(|e| internal(e.into()))?;
    }
    failure.map_or(Ok(()), Err)
}

/// `convert`: to `.glb`, `.bvh`, or a text or `.fba` format, by the output's extension; the
/// options that apply only to some outputs are refused elsewhere.
fn convert_to(
    inputs: &[PathBuf],
    output: &Path,
    enc: &EncodeOptions,
    epf: Option<&Path>,
    conventions: ConventionArgs,
    glb: GlbFace,
) -> Result<(), Failure> {
    let gltf_output = output
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"));
    if gltf_output {
        return convert_gltf(inputs, output, enc.bap_steps, epf, glb, conventions);
    }
    if glb.model.is_some() || glb.face.is_some() {
        return Err(bad_input(
            "--model and --face apply only to .glb output".into(),
        ));
    }
    if is_bvh(output) {
        return convert_bvh(inputs, output, enc.bap_steps, epf, conventions);
    }
    if conventions.overrides() || conventions.convention.is_some() {
        return Err(bad_input(
            "--convention, --bap-signs and --bap-angle-unit apply only to .bvh and .glb output (the text and .fba formats carry the file's own numbers)".into(),
        ));
    }
    convert(inputs, output, enc, epf)
}

/// Whether a window can be opened: a display server is named (Linux and the BSDs; elsewhere
/// there always is one).
fn display_available() -> bool {
    if cfg!(any(
        target_os = "linux",
        target_os = "freebsd",
        target_os = "openbsd",
        target_os = "netbsd",
        target_os = "dragonfly"
    )) {
        ["DISPLAY", "WAYLAND_DISPLAY"]
            .iter()
            .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()))
    } else {
        true
    }
}

/// `view` (and bare files): check the files, then run the viewer until its window closes.
fn view(a: ViewArgs) -> Result<(), Failure> {
    let live = a
        .listen
        .as_deref()
        .map(|url| {
            url.parse().map(|endpoint| fbaview::ui::live::LiveSpec {
                delay: a.delay,
                ..fbaview::ui::live::LiveSpec::new(endpoint)
            })
        })
        .transpose()?;
    view_with(a, live)
}

/// The viewer, with a live take to show when `live` says so.
fn view_with(a: ViewArgs, live: Option<fbaview::ui::live::LiveSpec>) -> Result<(), Failure> {
    for f in &a.files {
        if !f.exists() {
            return Err(bad_input(format!(
                "{}: no such file (commands: view, info, dump, convert, render, pose; see --help)",
                f.display()
            )));
        }
    }
    let overlays = a
        .overlays
        .as_deref()
        .map(fbaview::stage::Overlays::parse)
        .transpose()
        .map_err(bad_input)?;
    fbaview::ui::run(fbaview::ui::WindowOptions {
        files: a.files,
        size: a.size.map(|s| (s.0, s.1)),
        play: a.play,
        frame: a.frame,
        every_frame: a.every_frame,
        overlays,
        stats: a.stats,
        camera: a.camera,
        fap_vectors: a.fap_vectors,
        exit_after_frames: a.exit_after_frames,
        screenshot: a.screenshot,
        antialiasing: a.antialiasing,
        convention: a.convention,
        face: a.face,
        no_settings: a.no_settings,
        listen: live,
    })
    .map_err(|e| internal(anyhow::anyhow!(e)))
}

/// `--size WxH`.
#[derive(Debug, Clone, Copy)]
struct Size(u32, u32);

impl std::str::FromStr for Size {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not a size (expected WxH, e.g. 640x480, each 16-8192)");
        let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
        let w: u32 = w.trim().parse().map_err(|_| bad())?;
        let h: u32 = h.trim().parse().map_err(|_| bad())?;
        if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
            return Err(bad());
        }
        Ok(Size(w, h))
    }
}

/// The arguments of `render`.
#[derive(clap::Args, Debug)]
struct RenderArgs {
    /// Animation files: one .fap and/or one .bap, or one .fba.
    files: Vec<PathBuf>,
    /// One frame of the animation's frame grid.
    #[arg(long, conflicts_with_all = ["time", "frames", "all"])]
    frame: Option<u64>,
    /// The frame in effect at this time (seconds).
    #[arg(long, conflicts_with_all = ["frames", "all"])]
    time: Option<f64>,
    /// Frames A..B (both included), A.., ..B or N.
    #[arg(long, conflicts_with = "all")]
    frames: Option<FrameRange>,
    /// Every frame.
    #[arg(long)]
    all: bool,
    /// out.png, a sequence 'frames/f_{frame:04}.png', or a video (.mp4 .mkv .webm .mov .gif,
    /// through ffmpeg).
    #[arg(short, long)]
    output: String,
    /// Image size WxH.
    #[arg(long, default_value = "640x480")]
    size: Size,
    /// Camera: front, upper, side, three-quarter, face or follow.
    #[arg(long, value_enum, default_value = "front")]
    camera: fbaview::stage::CameraPreset,
    /// Overlays: any of skeleton,joints,feature-points,grid,wireframe (or none).
    #[arg(long, default_value = "grid")]
    overlays: String,
    /// The avatar (default: the embedded one).
    #[arg(long)]
    model: Option<PathBuf>,
    /// How the face plays: fp (the FAPs move the feature points and the skin around them) or
    /// blendshapes (the FAPs drive the model's named face targets, ARKit names on the embedded
    /// avatar, through the blendshape fit).
    #[arg(long, value_enum, default_value = "fp")]
    face: FaceMode,
    #[command(flatten)]
    reading: BapReading,
    /// Compare the (last) frame with this image; exit 1 and write <output>.diff.png when
    /// they differ.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Largest fraction of pixels (0-1) that may differ from the reference by more than 2
    /// levels.
    #[arg(long, default_value_t = 0.0005)]
    reference_threshold: f64,
}

/// Which producer convention reads the files, and finer BAP overrides (`render`, `pose`,
/// `convert`).
#[derive(clap::Args, Debug, Clone, Copy, Default)]
struct ConventionArgs {
    /// Producer convention: mpeg4, greta, vreng or xface (default: the one each file's header
    /// points to; `info` says which and why).
    #[arg(long)]
    convention: Option<ConventionId>,
    /// Finer override: read the body with the standard BAP table and these signs (visage or
    /// greta) instead of the convention's table.
    #[arg(long)]
    bap_signs: Option<SignPreset>,
    /// Finer override of the convention's angle unit: 1e-5rad, pi-1e-5rad, deg/1745 or deg/555.
    #[arg(long)]
    bap_angle_unit: Option<BapAngleUnit>,
}

impl ConventionArgs {
    /// The conventions of `files` (detected unless forced) and the body options they give,
    /// with the overrides applied.
    fn resolve(self, files: &[LoadedFile]) -> (Reading, PoseOptions) {
        let reading = convention::detect_files(files, self.convention);
        let mut o = reading.pose_options();
        if let Some(s) = self.bap_signs {
            o = o.with_signs(s);
        }
        if let Some(u) = self.bap_angle_unit {
            o.angle_unit = u;
        }
        (reading, o)
    }

    /// Whether any BAP override is given.
    fn overrides(self) -> bool {
        self.bap_signs.is_some() || self.bap_angle_unit.is_some()
    }
}

/// How BAP values are read (`render`, `pose`).
#[derive(clap::Args, Debug, Clone, Copy)]
struct BapReading {
    #[command(flatten)]
    conventions: ConventionArgs,
    /// BAP step table for .fba streams: experiment (the reference codec's) or standard.
    #[arg(long, default_value = "experiment")]
    bap_steps: BapSteps,
}

/// `render`: frames to PNG, sequence or video; `--reference` compares the last frame.
fn render(a: RenderArgs) -> Result<(), Failure> {
    use fbaview::export::images::OutputKind;
    use fbaview::render_job::{View, render_to};
    let overlays = fbaview::stage::Overlays::parse(&a.overlays).map_err(bad_input)?;
    let output = OutputKind::of(&a.output).map_err(|e| bad_input(e.to_string()))?;
    if !(0.0..=1.0).contains(&a.reference_threshold) {
        return Err(bad_input(
            "--reference-threshold is a fraction between 0 and 1".into(),
        ));
    }
    let loaded = load_files(
        &a.files,
        &LoadOptions {
            bap_steps: a.reading.bap_steps,
        },
    )?;
    let (reading, pose) = a.reading.conventions.resolve(&loaded);
    let character = load_character(a.model.as_deref(), reading, pose, a.face)?;
    let anim = if a.files.is_empty() {
        None
    } else {
        Some(load::combine(&loaded)?)
    };
    let frames = render_frames(&a, anim.as_ref())?;
    let view = View {
        camera: a.camera,
        overlays,
    };
    let bar = (frames.len() > 1).then(|| progress_bar(frames.len() as u64));
    let last = render_to(
        &character,
        anim.as_ref(),
        &frames,
        (a.size.0, a.size.1),
        view,
        &output,
        |_| {
            if let Some(b) = &bar {
                b.inc(1);
            }
        },
    )
    .map_err(Failure::from)?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    match &a.reference {
        Some(reference) => compare_with_reference(&a, reference, &last),
        None => Ok(()),
    }
}

/// The frames `render` draws: `--frame`, `--time`, `--frames` or `--all` of the animation's
/// frame grid (frame 0 when none is given or there is no animation).
fn render_frames(a: &RenderArgs, anim: Option<&Animation>) -> Result<Vec<u64>, Failure> {
    let count = anim.map_or(1, |x| x.frame_count());
    let past_end = |n: u64| {
        bad_input(format!(
            "frame {n} is past the end (the animation has {count} frames, 0..{})",
            count.saturating_sub(1)
        ))
    };
    Ok(match (anim, a.frame, a.time, a.frames, a.all) {
        (None, ..) => vec![0],
        (Some(_), Some(n), ..) => {
            if n >= count {
                return Err(past_end(n));
            }
            vec![n]
        }
        (Some(x), None, Some(t), ..) => {
            if !(t.is_finite() && t >= 0.0) {
                return Err(bad_input(format!("--time {t} is not a time in seconds")));
            }
            let n = (t * x.fps() + 1e-9).floor() as u64;
            if n >= count {
                return Err(past_end(n));
            }
            vec![n]
        }
        (Some(_), None, None, Some(r), _) => {
            let last = r.last.unwrap_or(count.saturating_sub(1));
            if r.first >= count || last >= count {
                return Err(past_end(r.first.max(last)));
            }
            (r.first..=last).collect()
        }
        (Some(_), None, None, None, true) => (0..count).collect(),
        (Some(_), None, None, None, false) => vec![0],
    })
}

/// The progress bar of a render of `frames` frames.
fn progress_bar(frames: u64) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::new(frames);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} rendering [{bar:40}] {pos}/{len} frames, {per_sec}, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    b
}

/// `--reference`: compares the last frame rendered with the image; when they differ, writes
/// `<output>.diff.png` and fails.
fn compare_with_reference(
    a: &RenderArgs,
    reference: &Path,
    last: &image::RgbaImage,
) -> Result<(), Failure> {
    let expected = image::open(reference)
        .map_err(|e| bad_input(format!("{}: {e}", reference.display())))?
        .to_rgba8();
    let tolerance = fbaview::render::Tolerance {
        max_differing_fraction: a.reference_threshold,
        ..Default::default()
    };
    let cmp = fbaview::render::compare(last, &expected, tolerance)
        .map_err(|e| internal(anyhow::anyhow!("{}: {e}", reference.display())))?;
    if !cmp.passed() {
        let diff = format!("{}.diff.png", a.output);
        fbaview::render::write_diff(&cmp, Path::new(&diff))
            .map_err(|e| internal(anyhow::anyhow!("{diff}: {e}")))?;
        return Err(internal(anyhow::anyhow!(
            "the render differs from {}: {} (diff: {diff})",
            reference.display(),
            cmp.summary()
        )));
    }
    Ok(())
}

/// A glTF model (`.glb`, `.gltf`, `.vrm`).
fn is_model(path: &Path) -> bool {
    fbaview::avatar::is_model_file(path)
}

fn is_bvh(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("bvh"))
}

/// The `.glb` options of `convert`: the avatar and how its face is written.
#[derive(Debug, Clone, Copy)]
struct GlbFace<'a> {
    model: Option<&'a Path>,
    export: fbaview::export::gltf::FaceExport,
    face: Option<FaceMode>,
}

/// `convert IN... -o OUT.glb`: the animation baked onto the avatar (`export::gltf`), named after
/// the first input's stem.
fn convert_gltf(
    inputs: &[PathBuf],
    output: &Path,
    bap_steps: BapSteps,
    epf: Option<&Path>,
    glb: GlbFace,
    conventions: ConventionArgs,
) -> Result<(), Failure> {
    use fbaview::export::gltf::{FaceExport, GltfOptions};
    only_fba_takes_epf(epf, false)?;
    if glb.export == FaceExport::Targets && glb.face == Some(FaceMode::Fp) {
        return Err(bad_input(
            "--face fp: named targets are the blendshape face; --face-export frames writes the feature-point face".into(),
        ));
    }
    let (loaded, anim) = load_inputs(inputs, &LoadOptions { bap_steps })?;
    let (reading, pose) = conventions.resolve(&loaded);
    let face = match glb.export {
        FaceExport::Frames => glb.face.unwrap_or_default(),
        FaceExport::Targets => FaceMode::Fp,
    };
    let character = load_character(glb.model, reading, pose, face)?;
    let options = GltfOptions {
        name: inputs
            .first()
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        face: glb.export,
    };
    fbaview::export::gltf::write_gltf_file(&character, &anim, output, &options)
        .map_err(Failure::from)
}

/// The avatar of `--model`, or the embedded one, reading files with `reading` and `pose`.
/// `sheet -o OUT.png`: the face presets' contact sheet.
fn sheet(output: &Path, tile: u32, model: Option<&Path>) -> Result<(), Failure> {
    if !(32..=1024).contains(&tile) {
        return Err(bad_input(format!(
            "--tile {tile}: expected 32 to 1024 pixels"
        )));
    }
    let character = load_character(
        model,
        Reading::default(),
        PoseOptions::default(),
        FaceMode::Fp,
    )?;
    let img = fbaview::render_job::presets_sheet(&character, tile)
        .map_err(|e| internal(anyhow::anyhow!(e)))?;
    fbaview::export::images::write_png(output, &img)?;
    eprintln!(
        "fbaview: wrote {} ({}x{}: neutral, 6 expressions, 14 visemes)",
        output.display(),
        img.width(),
        img.height()
    );
    Ok(())
}

fn load_character(
    model: Option<&Path>,
    reading: Reading,
    pose: PoseOptions,
    face: FaceMode,
) -> Result<Character, Failure> {
    let avatar = match model {
        Some(m) => Avatar::from_path(m).map_err(|e| bad_input(e.to_string()))?,
        None => Avatar::default_avatar().map_err(|e| internal(e.into()))?,
    };
    let source = avatar.source.clone();
    Character::with_reading(avatar, reading, Some(pose))
        .with_face_mode(face)
        .map_err(|e| bad_input(format!("--face blendshapes: {source}: {e}")))
}

/// `convert IN... -o OUT.bvh`: the body posed on the full skeleton, one BVH frame per frame.
fn convert_bvh(
    inputs: &[PathBuf],
    output: &Path,
    bap_steps: BapSteps,
    epf: Option<&Path>,
    conventions: ConventionArgs,
) -> Result<(), Failure> {
    only_fba_takes_epf(epf, false)?;
    let (loaded, anim) = load_inputs(inputs, &LoadOptions { bap_steps })?;
    let rig = PoseRig::full(conventions.resolve(&loaded).1);
    fbaview::export::bvh::write_bvh_file(&anim, &rig, output).map_err(Failure::from)
}

/// `pose`: one frame's joint positions and rotations, as JSON or a table.
fn pose(
    files: &[PathBuf],
    model: Option<&Path>,
    frame: u64,
    loa: u8,
    reading: BapReading,
    json: bool,
) -> Result<(), Failure> {
    let skeleton = Skeleton::loa(loa).map_err(|e| bad_input(e.to_string()))?;
    let loaded = load_files(
        files,
        &LoadOptions {
            bap_steps: reading.bap_steps,
        },
    )?;
    let (found, opts) = reading.conventions.resolve(&loaded);
    let rig = PoseRig::new(skeleton, opts);
    let character = load_character(model, found.clone(), opts, FaceMode::Fp)?;
    let mut frame_values = Animation::default().frame(0);
    let baps = if files.is_empty() {
        [0.0; fbaview::standard::NUM_BAPS]
    } else {
        let anim = load::combine(&loaded)?;
        let count = anim.frame_count();
        if frame >= count {
            return Err(bad_input(format!(
                "frame {frame} is past the end (the animation has {count} frames, 0..{})",
                count.saturating_sub(1)
            )));
        }
        frame_values = anim.frame(frame);
        frame_values.baps
    };
    let p = rig.pose(&baps);
    let mut posed = character.new_posed();
    character.pose_into(&frame_values, &mut posed);
    let upm = character.avatar.units_per_metre;
    let fps: Vec<(String, [f32; 3])> = character
        .feature_point_positions(&posed)
        .into_iter()
        .map(|(l, v)| (l, (v / upm).to_array()))
        .collect();
    let report = report::PoseReport {
        frame,
        loa,
        convention: found.body.0.to_string(),
        joint_table: match opts.joints {
            fbaview::body::JointTable::Standard { signs, .. } => format!("BAP signs {signs}"),
            fbaview::body::JointTable::Listed(_) => "its own BAP table".to_string(),
        },
        angle_unit: opts.angle_unit.name().to_string(),
        joints: rig
            .skeleton()
            .joints()
            .iter()
            .enumerate()
            .map(|(i, j)| report::JointPose {
                name: j.name.to_string(),
                position: p.positions[i].to_array(),
                rotation: p.rotations[i].to_array(),
            })
            .collect(),
        model: character.avatar.source.to_string(),
        feature_points: fps,
    };
    if json {
        println_json(&report::pose_json(&report))
    } else {
        print_out(&report::pose_text(&report))
    }
}

fn empty_loaded() -> LoadedFile {
    LoadedFile {
        path: PathBuf::new(),
        animation: Animation::default(),
        source: Default::default(),
        warnings: Vec::new(),
        stream: None,
    }
}

fn load_animation(files: &[PathBuf], opts: &LoadOptions) -> Result<Animation, Failure> {
    Ok(load_inputs(files, opts)?.1)
}

/// Loads files and combines them into one animation.
fn load_inputs(
    files: &[PathBuf],
    opts: &LoadOptions,
) -> Result<(Vec<LoadedFile>, Animation), Failure> {
    let loaded = load_files(files, opts)?;
    let anim = load::combine(&loaded)?;
    Ok((loaded, anim))
}

/// Loads files (warnings to stderr); a broken `.fba` stream fails.
fn load_files(files: &[PathBuf], opts: &LoadOptions) -> Result<Vec<LoadedFile>, Failure> {
    match load_files_partial(files, opts)? {
        (loaded, None) => Ok(loaded),
        (_, Some(failure)) => Err(failure),
    }
}

/// Loads files; a broken `.fba` stream gives what was decoded before the error together with
/// the failure to report after it.
fn load_files_partial(
    files: &[PathBuf],
    opts: &LoadOptions,
) -> Result<(Vec<LoadedFile>, Option<Failure>), Failure> {
    let mut loaded: Vec<LoadedFile> = Vec::new();
    let mut failure = None;
    for f in files {
        match load::load_file_with(f, opts) {
            Ok(l) => loaded.push(l),
            Err(LoadError::Bitstream {
                file,
                error,
                partial,
            }) if failure.is_none() => {
                loaded.push(*partial);
                failure = Some(Failure::from(LoadError::Bitstream {
                    file,
                    error,
                    partial: Box::new(empty_loaded()),
                }));
            }
            Err(e) => return Err(e.into()),
        }
    }
    for f in &loaded {
        for w in &f.warnings {
            eprintln!("{w}");
        }
    }
    Ok((loaded, failure))
}

fn epf_info(path: &Path) -> Result<(String, serde_json::Value), Failure> {
    let e = formats::epf::read_epf_file(path)?;
    let planes = &e.value.planes;
    let intra = planes.iter().filter(|p| p.is_intra).count();
    let mut text = format!(
        "{}\n  format   epf\n  planes   {} ({} I, {} P)\n",
        path.display(),
        planes.len(),
        intra,
        planes.len() - intra
    );
    for w in &e.warnings {
        text.push_str(&format!("  {w}\n"));
    }
    let json = serde_json::json!({
        "file": path.display().to_string(),
        "format": "epf",
        "planes": planes.len(),
        "i_planes": intra,
        "warnings": e.warnings.iter().map(ToString::to_string).collect::<Vec<_>>(),
    });
    Ok((text, json))
}

fn print_info(
    files: &[LoadedFile],
    json: bool,
    convention: Option<ConventionId>,
    unit: Option<BapAngleUnit>,
) -> Result<(), Failure> {
    for f in files {
        let info = report::file_info(f, convention, unit);
        if json {
            let v = serde_json::to_value(&info).map_err(|e| internal(e.into()))?;
            println_json(&v)?;
        } else {
            print_out(&info.to_text())?;
        }
    }
    Ok(())
}

fn print_out(s: &str) -> Result<(), Failure> {
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    lock.write_all(s.as_bytes())
        .and_then(|()| lock.flush())
        .map_err(|e| internal(e.into()))
}

fn println_json(v: &serde_json::Value) -> Result<(), Failure> {
    let s = serde_json::to_string(v).map_err(|e| internal(e.into()))?;
    print_out(&format!("{s}\n"))
}

fn convert(
    inputs: &[PathBuf],
    output: &Path,
    enc: &EncodeOptions,
    epf: Option<&Path>,
) -> Result<(), Failure> {
    only_fba_takes_epf(epf, FileType::from_path(output) == Some(FileType::Fba))?;
    let out_type = FileType::from_path(output).ok_or_else(|| {
        bad_input(format!(
            "{}: unknown output type (expected .fap, .bap, .fba, .epf or .bvh)",
            output.display()
        ))
    })?;
    if out_type == FileType::Text(TextFormat::Epf) {
        let [input] = inputs else {
            return Err(bad_input(
                "an .epf output takes exactly one .epf input".into(),
            ));
        };
        if TextFormat::from_path(input) != Some(TextFormat::Epf) {
            return Err(bad_input(format!(
                "{}: an .epf output needs an .epf input",
                input.display()
            )));
        }
        let e = formats::epf::read_epf_file(input)?;
        for w in &e.warnings {
            eprintln!("{w}");
        }
        formats::epf::write_epf_file(&e.value, output)?;
        return Ok(());
    }
    let anim = load_animation(
        inputs,
        &LoadOptions {
            bap_steps: enc.bap_steps,
        },
    )?;
    match out_type {
        FileType::Text(TextFormat::Fap) => formats::fap::write_fap_file(&anim, output)?,
        FileType::Text(TextFormat::Bap) => formats::bap::write_bap_file(&anim, output)?,
        FileType::Fba => {
            let params = match epf {
                Some(p) => {
                    let e = formats::epf::read_epf_file(p)?;
                    for w in &e.warnings {
                        eprintln!("{w}");
                    }
                    Some(e.value)
                }
                None => None,
            };
            let encoded = match &params {
                Some(p) => codec::encode_with_epf(&anim, p, enc),
                None => codec::encode(&anim, enc),
            };
            let report = encoded.map_err(|e| Failure {
                bad_input: !matches!(e, codec::encode::EncodeError::Verify(_)),
                error: anyhow::anyhow!("{}: {e}", output.display()),
            })?;
            for w in &report.warnings {
                eprintln!("{}: warning: {w}", output.display());
            }
            formats::write_atomically(output, |w| w.write_all(&report.bytes))?;
        }
        FileType::Text(TextFormat::Epf) => unreachable!("handled above"),
    }
    Ok(())
}
