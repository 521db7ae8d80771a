//! `fbaview listen` and `fbaview send` (issue #15): the command-line side of [`fbaview::live`].
//! Part of the binary (declared in `main.rs`).

use std::path::{Path, PathBuf};
use std::time::Duration;

use fbaview::codec::EncodeOptions;
use fbaview::formats::TextFormat;
use fbaview::live::{self, Endpoint, ListenOptions, SendOptions, receive::Report};
use fbaview::load::FileType;

use crate::{Failure, bad_input};

/// `fbaview listen` options.
#[derive(clap::Args, Debug)]
pub struct ListenArgs {
    /// Where the stream arrives: udp://HOST:PORT (.fap/.bap text, one datagram per frame; an
    /// empty datagram ends the take), tcp://HOST:PORT (.fap/.bap text, or .fba bytes, told
    /// apart by the first bytes; the end of the connection ends the take; port 0 takes any free
    /// port and prints it) or vreng://HOST[:4150]/FILE[?rate=R] (asks VREng's vaps server to
    /// play FILE).
    pub url: String,
    /// Write what arrived to OUT when the take ends: in the stream's own format as it came
    /// (.fap or .bap text, .fba bytes), or converted (text encoded to .fba; a bitstream decoded
    /// to .fap or .bap).
    #[arg(long, value_name = "OUT")]
    pub record: Option<PathBuf>,
    /// End the take after this many seconds, whatever arrives.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Receive without a window, printing the status line once a second and exiting when the
    /// take ends (the default without a display). With a display, the viewer shows the take as
    /// it grows, and when it ends listens again for the next (a TCP or Greta sender that
    /// reconnects, a UDP sender that starts again); the takes after the first are recorded
    /// beside OUT as OUT-2, OUT-3, ….
    #[arg(long)]
    pub headless: bool,
    /// The viewer's jitter buffer: each frame is shown this long after its time (frames of the
    /// stream, `2`, or a time, `80ms`), so that frames that arrive unevenly play evenly; a
    /// frame later than that is counted as after its time.
    #[arg(long, value_name = "DELAY", default_value = "2")]
    pub delay: fbaview::live::playout::Delay,
}

/// `fbaview serve` options.
#[derive(clap::Args, Debug)]
pub struct ServeArgs {
    /// Answer VREng clients as VREng's vaps server does, on this TCP port (4150 when no port is
    /// given): `setup p=PORT r=RATE f=FILE`, `play f=FILE`, `stop`, `teardown`; files play as
    /// datagrams to the client.
    #[arg(long, value_name = "PORT", num_args = 0..=1, default_missing_value = "4150", required = true)]
    pub vreng: Option<u16>,
    /// The address to listen on.
    #[arg(long, default_value = "0.0.0.0")]
    pub host: String,
    /// The folder the files clients name are looked up in (nothing outside it is played).
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub dir: PathBuf,
    /// End after this many sessions (default: serve until stopped).
    #[arg(long, value_name = "N")]
    pub sessions: Option<usize>,
}

/// `fbaview serve --vreng`.
pub fn serve(a: ServeArgs) -> Result<(), Failure> {
    if !a.dir.is_dir() {
        return Err(bad_input(format!(
            "--dir {}: not a folder",
            a.dir.display()
        )));
    }
    let port = a.vreng.unwrap_or(fbaview::live::endpoint::VAPS_PORT);
    let options = fbaview::live::serve::ServeOptions {
        dir: a.dir,
        sessions: a.sessions,
    };
    use fbaview::live::serve::ServeReport as R;
    fbaview::live::serve::serve_vreng(&format!("{}:{port}", a.host), &options, |r| match r {
        R::Bound(addr) => eprintln!("fbaview: serving VREng clients on {addr}"),
        R::Connected(peer) => eprintln!("fbaview: {peer} connected"),
        R::Played { peer, file, frames } => {
            eprintln!("fbaview: played {file} to {peer} ({frames} frames)")
        }
        R::Refused { peer, why } => eprintln!("fbaview: {peer}: {why}"),
        R::Ended(peer) => eprintln!("fbaview: {peer} disconnected"),
    })?;
    Ok(())
}

/// `fbaview send` options.
#[derive(clap::Args, Debug)]
pub struct SendArgs {
    /// The .fap, .bap or .fba file to stream (.fba over tcp:// only).
    pub file: PathBuf,
    /// Where to: udp://HOST:PORT (VREng's way: one datagram per frame, mask and values joined)
    /// or tcp://HOST:PORT (the text, two lines per frame).
    #[arg(long, value_name = "URL")]
    pub to: String,
    /// Speed: 1 at the file's frame rate, 10 ten times as fast, 0 as fast as the socket takes.
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    /// Times through the file (frame numbers go on counting from pass to pass).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub passes: u32,
}

fn endpoint(url: &str) -> Result<Endpoint, Failure> {
    url.parse::<Endpoint>().map_err(Failure::from)
}

/// Where take `number` (1 for the first) is recorded: `OUT` for the first, `OUT-N` before the
/// extension for the others (`take.fap`, `take-2.fap`).
fn numbered(out: &Path, number: usize) -> PathBuf {
    if number <= 1 {
        return out.to_path_buf();
    }
    let stem = out.file_stem().unwrap_or_default().to_string_lossy();
    let name = match out.extension() {
        Some(e) => format!("{stem}-{number}.{}", e.to_string_lossy()),
        None => format!("{stem}-{number}"),
    };
    out.with_file_name(name)
}

/// `fbaview listen`.
pub fn listen(a: ListenArgs) -> Result<(), Failure> {
    let to = endpoint(&a.url)?;
    if let Some(out) = &a.record {
        record_format(out)?;
    }
    let duration = match a.duration {
        Some(s) if s.is_finite() && s > 0.0 => Some(Duration::from_secs_f64(s)),
        Some(s) => return Err(bad_input(format!("--duration {s}: expected seconds > 0"))),
        None => None,
    };
    if !a.headless && crate::display_available() {
        // In the viewer: the take is shown as it grows and recorded when it ends.
        let record = a.record.clone();
        let on_end: fbaview::ui::live::OnEnd =
            std::sync::Arc::new(move |take, number| match &record {
                Some(out) => {
                    let out = numbered(out, number);
                    record_take(take, &out)
                        .map(|()| {
                            format!(
                                "recorded {} frames to {}",
                                take.status.frames,
                                out.display()
                            )
                        })
                        .map_err(|f| format!("{:#}", f.error).into())
                }
                None => Ok("the take ended".into()),
            });
        let spec = fbaview::ui::live::LiveSpec {
            duration,
            on_end: Some(on_end),
            delay: a.delay,
            ..fbaview::ui::live::LiveSpec::new(to)
        };
        return crate::view_with(crate::ViewArgs::default(), Some(spec));
    }
    let options = ListenOptions {
        duration,
        ..ListenOptions::default()
    };
    let take = live::listen(&to, &options, |r| match r {
        Report::Bound(addr) => eprintln!("fbaview: listening on {to} ({addr})"),
        Report::Connected(peer) => eprintln!("fbaview: {to}: sender {peer} connected"),
        Report::Status(take) => eprintln!("fbaview: {to}: {}", take.status().line()),
        Report::Bad(m) => eprintln!("fbaview: {m}"),
        Report::Frames(_) => {}
    })?;
    for w in &take.animation.warnings {
        eprintln!("{w}");
    }
    if take.next.is_some() {
        eprintln!(
            "fbaview: {to}: a new stream began (a header after {} frames): the take ends before it; listen again, or use the viewer, which takes one stream after another",
            take.status.frames
        );
    }
    if let Some(out) = &a.record {
        record_take(&take, out)?;
        eprintln!(
            "fbaview: recorded {} frames to {}",
            take.status.frames,
            out.display()
        );
    }
    Ok(())
}

/// What `--record OUT` writes, from its extension.
fn record_format(out: &Path) -> Result<FileType, Failure> {
    match FileType::from_path(out) {
        Some(t @ (FileType::Text(TextFormat::Fap | TextFormat::Bap) | FileType::Fba)) => Ok(t),
        _ => Err(bad_input(format!(
            "--record {}: expected a .fap, .bap or .fba file",
            out.display()
        ))),
    }
}

/// Writes the take to `out`: as it came when `out` has the take's format (its text, or its
/// bytes), converted otherwise (text encoded to `.fba`, a bitstream decoded to `.fap` / `.bap`).
pub fn record_take(take: &live::Take, out: &Path) -> Result<(), Failure> {
    let ext = match take.format {
        FileType::Text(TextFormat::Bap) => "bap",
        FileType::Fba => "fba",
        _ => "fap",
    };
    let wanted = record_format(out)?;
    if wanted == take.format {
        fbaview::formats::write_atomically(out, |w| w.write_all(&take.bytes))?;
        return Ok(());
    }
    if matches!(take.format, FileType::Text(_)) && wanted != FileType::Fba {
        return Err(bad_input(format!(
            "--record {}: the take is a .{ext} stream; record it to .{ext} or .fba",
            out.display()
        )));
    }
    let dir = tempfile_dir()?;
    let taken = dir.join(format!("take.{ext}"));
    std::fs::write(&taken, &take.bytes)
        .map_err(|e| crate::internal(anyhow::anyhow!("{}: {e}", taken.display())))?;
    let done = crate::convert(
        std::slice::from_ref(&taken),
        out,
        &EncodeOptions::default(),
        None,
    );
    let _ = std::fs::remove_dir_all(&dir);
    done
}

/// A private temporary folder for a take's text on its way to the encoder.
fn tempfile_dir() -> Result<PathBuf, Failure> {
    let dir = std::env::temp_dir().join(format!("fbaview-take-{}", std::process::id()));
    std::fs::create_dir_all(&dir)
        .map_err(|e| crate::internal(anyhow::anyhow!("{}: {e}", dir.display())))?;
    Ok(dir)
}

/// `fbaview send`.
pub fn send(a: SendArgs) -> Result<(), Failure> {
    let to = endpoint(&a.to)?;
    if !(a.rate.is_finite() && a.rate >= 0.0) {
        return Err(bad_input(format!("--rate {}: expected 0 or more", a.rate)));
    }
    let options = SendOptions {
        rate: a.rate,
        passes: a.passes,
        ..SendOptions::default()
    };
    let sent = live::send(&a.file, &to, &options, |_| {})?;
    eprintln!(
        "fbaview: sent {} frames ({} bytes) of {} to {to}",
        sent.frames,
        sent.bytes,
        a.file.display()
    );
    Ok(())
}
