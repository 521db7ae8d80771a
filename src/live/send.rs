//! The sender (`fbaview send`, issue #15): a `.fap`, `.bap` or `.fba` file streamed at its frame
//! rate, as a producer streams it. An `.fba` goes over TCP, each plane's bytes when its time
//! comes. Over UDP as VREng's `vaps` server sends (philippedax/vreng
//! `src/servers/vaps/vaps.cpp`: the header line in one datagram, then one datagram per frame
//! with the mask line and the value line joined by a space, then an empty datagram); over TCP
//! as the file's text, a frame's two lines at a time, then the end of the stream.

use std::io::Write;
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::path::Path;
use std::time::Duration;

use web_time::Instant;

use super::{Endpoint, LiveError};
use crate::formats::lex::parse_int;
use crate::formats::{TextFormat, bap, fap};

/// How a file is sent.
#[derive(Debug, Clone)]
pub struct SendOptions {
    /// Speed: 1 at the file's frame rate, 2 twice as fast; 0 as fast as the socket takes it.
    pub rate: f64,
    /// Times through the file (frame numbers go on counting from one pass to the next).
    pub passes: u32,
    /// How long to keep trying to connect to a TCP receiver that is not listening yet.
    pub connect_for: Duration,
}

impl Default for SendOptions {
    fn default() -> Self {
        SendOptions {
            rate: 1.0,
            passes: 1,
            connect_for: Duration::from_secs(5),
        }
    }
}

/// A text file cut into what goes on the wire.
pub(crate) struct Script {
    /// The header line, comment lines and frames, in the file's order.
    pub(crate) items: Vec<Item>,
    pub(crate) fps: f64,
}

/// One thing sent.
pub(crate) enum Item {
    /// The header, or a comment line (`#`): sent as it stands.
    Line(Vec<u8>),
    /// A frame: the mask line, the value line's frame number and the rest of the value line.
    Frame(Vec<u8>, u64, Vec<u8>),
}

/// Puts bytes on the wire (a datagram, or a piece of the TCP stream).
type Wire = dyn FnMut(&[u8]) -> std::io::Result<usize>;

/// What was sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sent {
    /// Frames sent.
    pub frames: u64,
    /// Bytes sent.
    pub bytes: u64,
}

/// Sends `file` (`.fap` or `.bap`) to `to`; `progress` hears the frames sent so far.
pub fn send(
    file: &Path,
    to: &Endpoint,
    options: &SendOptions,
    progress: impl FnMut(u64),
) -> Result<Sent, LiveError> {
    if crate::load::FileType::from_path(file) == Some(crate::load::FileType::Fba) {
        return send_fba(file, to, options, progress);
    }
    send_text(file, to, options, progress)
}

/// An `.fba` file over TCP: its bytes, each plane's as far as its last bit when its time comes
/// (`docs/BITSTREAM.md` §1: planes are bit-packed, so a plane's last byte is also the next one's
/// first).
fn send_fba(
    file: &Path,
    to: &Endpoint,
    options: &SendOptions,
    mut progress: impl FnMut(u64),
) -> Result<Sent, LiveError> {
    let name = file.display().to_string();
    let Endpoint::Tcp(_) = to else {
        return Err(LiveError::Url {
            url: to.to_string(),
            why: ".fba streams go over tcp:// (a bitstream has no datagram boundaries)".into(),
        });
    };
    if options.passes > 1 {
        return Err(LiveError::Url {
            url: name,
            why: "an .fba stream is sent once (--passes applies to text)".into(),
        });
    }
    let bytes = std::fs::read(file).map_err(|source| LiveError::Io {
        what: name.clone(),
        source,
    })?;
    let decoded = crate::codec::decode(&bytes, Default::default());
    if let Some(e) = decoded.error {
        return Err(LiveError::Url {
            url: name,
            why: format!("not sent: {e}"),
        });
    }
    let fps = decoded
        .frame_rate
        .unwrap_or(crate::codec::decode::DEFAULT_FRAME_RATE);
    let interval = (options.rate > 0.0).then(|| 1.0 / (fps * options.rate));
    let mut stream =
        connect(to.resolve()?, options.connect_for).map_err(|source| LiveError::Io {
            what: format!("{to}: cannot connect"),
            source,
        })?;
    stream.set_nodelay(true).ok();
    let mut sent = Sent {
        frames: 0,
        bytes: 0,
    };
    let start = Instant::now();
    let mut put = |end: usize, sent: &mut Sent| -> Result<(), LiveError> {
        let from = sent.bytes as usize;
        if end > from {
            stream
                .write_all(&bytes[from..end])
                .map_err(|source| LiveError::Io {
                    what: format!("{to}: sending"),
                    source,
                })?;
            sent.bytes = end as u64;
        }
        Ok(())
    };
    for p in &decoded.planes {
        wait_for_frame(start, sent.frames, interval);
        put((p.bit_offset + p.bits).div_ceil(8) as usize, &mut sent)?;
        sent.frames += 1;
        progress(sent.frames);
    }
    put(bytes.len(), &mut sent)?;
    Ok(sent)
}

/// A `.fap` or `.bap` file as text.
fn send_text(
    file: &Path,
    to: &Endpoint,
    options: &SendOptions,
    mut progress: impl FnMut(u64),
) -> Result<Sent, LiveError> {
    let script = Script::read(file)?;
    let addr = to.resolve()?;
    let interval = (options.rate > 0.0).then(|| 1.0 / (script.fps * options.rate));
    let mut wire = open_wire(to, addr, options)?;
    let udp = matches!(to, Endpoint::Udp(_));
    let mut sent = Sent {
        frames: 0,
        bytes: 0,
    };
    let mut put = |bytes: &[u8], sent: &mut Sent| -> Result<(), LiveError> {
        let n = wire(bytes).map_err(|source| LiveError::Io {
            what: format!("{to}: sending"),
            source,
        })?;
        sent.bytes += n as u64;
        Ok(())
    };
    let span = script.span();
    let start = Instant::now();
    let mut buf = Vec::with_capacity(4096);
    for pass in 0..u64::from(options.passes.max(1)) {
        for item in &script.items {
            let (mask, number, values) = match item {
                // The header and comments go once, in the first pass.
                Item::Line(line) if pass == 0 => {
                    buf.clear();
                    buf.extend_from_slice(line);
                    buf.push(b'\n');
                    put(&buf, &mut sent)?;
                    continue;
                }
                Item::Line(_) => continue,
                Item::Frame(mask, number, values) => (mask, number, values),
            };
            wait_for_frame(start, sent.frames, interval);
            buf.clear();
            buf.extend_from_slice(mask);
            buf.push(if udp { b' ' } else { b'\n' });
            write!(buf, "{}", number + pass * span).expect("writing to a Vec");
            buf.extend_from_slice(values);
            buf.push(b'\n');
            put(&buf, &mut sent)?;
            sent.frames += 1;
            progress(sent.frames);
        }
    }
    if udp {
        put(&[], &mut sent)?;
    }
    Ok(sent)
}

/// Sleeps until frame `frames` is due, `interval` seconds a frame from `start` (at once when
/// there is no interval: as fast as the socket takes it).
fn wait_for_frame(start: Instant, frames: u64, interval: Option<f64>) {
    if let Some(dt) = interval {
        let due = start + Duration::from_secs_f64(frames as f64 * dt);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
}

/// The wire text goes on to `to` (at `addr`): a UDP socket, or a TCP stream; `greta://` and
/// `vreng://` are where others send from, refused.
fn open_wire(
    to: &Endpoint,
    addr: SocketAddr,
    options: &SendOptions,
) -> Result<Box<Wire>, LiveError> {
    let io = |what: String| move |source| LiveError::Io { what, source };
    if let Endpoint::Greta(_) = to {
        return Err(LiveError::Url {
            url: to.to_string(),
            why: "greta:// is where Greta's own senders connect (fbaview listen greta://…)".into(),
        });
    }
    if let Endpoint::Vreng { .. } = to {
        return Err(LiveError::Url {
            url: to.to_string(),
            why: "vreng:// asks a vaps server to play its file; to play to VREng, run \
                  `fbaview serve --vreng`"
                .into(),
        });
    }
    Ok(match to {
        Endpoint::Udp(_) => {
            let local: SocketAddr = if addr.is_ipv4() {
                ([0, 0, 0, 0], 0).into()
            } else {
                (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
            };
            let socket = UdpSocket::bind(local).map_err(io(format!("{to}: cannot bind")))?;
            socket
                .connect(addr)
                .map_err(io(format!("{to}: cannot address")))?;
            Box::new(move |b: &[u8]| socket.send(b))
        }
        Endpoint::Tcp(_) | Endpoint::Vreng { .. } | Endpoint::Greta(_) => {
            let mut stream =
                connect(addr, options.connect_for).map_err(io(format!("{to}: cannot connect")))?;
            stream.set_nodelay(true).ok();
            Box::new(move |b: &[u8]| stream.write_all(b).map(|()| b.len()))
        }
    })
}

/// Connects, retrying while the receiver is not listening yet.
pub(crate) fn connect(addr: SocketAddr, patience: Duration) -> std::io::Result<TcpStream> {
    let start = Instant::now();
    loop {
        match TcpStream::connect_timeout(&addr, Duration::from_secs(1)) {
            Ok(s) => return Ok(s),
            Err(e) if start.elapsed() < patience => {
                let _ = e;
                std::thread::sleep(Duration::from_millis(50));
            }
            Err(e) => return Err(e),
        }
    }
}

impl Script {
    /// The frame numbers a pass covers (the first to the last, both included): what the next
    /// pass adds to them.
    fn span(&self) -> u64 {
        let numbers = self.items.iter().filter_map(|i| match i {
            Item::Frame(_, n, _) => Some(*n),
            Item::Line(_) => None,
        });
        match (numbers.clone().min(), numbers.max()) {
            (Some(first), Some(last)) => last - first + 1,
            _ => 0,
        }
    }

    /// Reads `file` whole first (a file the readers refuse is not sent), then cuts its content
    /// lines into the header and the frames.
    pub(crate) fn read(file: &Path) -> Result<Script, LiveError> {
        let name = file.display().to_string();
        let format = TextFormat::from_path(file).filter(|f| *f != TextFormat::Epf);
        let loaded = match format {
            Some(TextFormat::Fap) => fap::read_fap_file(file)?,
            Some(TextFormat::Bap) => bap::read_bap_file(file)?,
            _ => {
                return Err(LiveError::Url {
                    url: name,
                    why: "only .fap, .bap and .fba files can be sent".into(),
                });
            }
        };
        let fps = loaded
            .value
            .face
            .as_ref()
            .or(loaded.value.body.as_ref())
            .map_or(crate::anim::DEFAULT_FPS, |t| t.fps());
        let text = std::fs::read(file).map_err(|source| LiveError::Io {
            what: name.clone(),
            source,
        })?;
        let is_mask = |l: &[u8]| {
            l.split(|b| crate::formats::lex::is_space(*b))
                .filter(|t| !t.is_empty())
                .take_while(|t| *t == b"0" || *t == b"1")
                .count()
                >= 60
        };
        let mut items = Vec::new();
        let mut mask: Option<Vec<u8>> = None;
        let mut seen_content = false;
        for line in text.split(|&b| b == b'\n') {
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            let trimmed = line.trim_ascii();
            if trimmed.is_empty() {
                continue;
            }
            if trimmed.starts_with(b"#") {
                items.push(Item::Line(trimmed.to_vec()));
                continue;
            }
            if !seen_content && !is_mask(trimmed) {
                // The header.
                seen_content = true;
                items.push(Item::Line(trimmed.to_vec()));
                continue;
            }
            seen_content = true;
            match mask.take() {
                None => mask = Some(trimmed.to_vec()),
                Some(m) => {
                    // The reader accepted the file, so the value line starts with its number.
                    let end = trimmed
                        .iter()
                        .position(|b| crate::formats::lex::is_space(*b))
                        .unwrap_or(trimmed.len());
                    let number = parse_int(&trimmed[..end]).unwrap_or(0).max(0) as u64;
                    items.push(Item::Frame(m, number, trimmed[end..].to_vec()));
                }
            }
        }
        Ok(Script { items, fps })
    }
}
