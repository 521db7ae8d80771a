//! `fbaview serve --vreng` (issue #15): answers VREng clients as VREng's `vaps` server does
//! (philippedax/vreng `src/servers/vaps/vaps.cpp`, read for its protocol): a TCP session of text
//! commands, `setup [p=PORT] [r=RATE] [f=FILE]`, `play f=FILE`, `stop`, `teardown`; a file is
//! played as datagrams to the session's address at PORT (default 4150): its header line, then one
//! datagram per frame holding the mask line and the value line with their newlines turned into
//! spaces, one every `max(1/file rate, 1/RATE)` seconds, then an empty datagram. Comment lines
//! are not sent. Multicast (`a=`, `t=`) is not supported and is refused.

use std::io::{ErrorKind, Read};
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::path::{Component, Path, PathBuf};
use std::sync::mpsc::{Sender, channel};
use std::time::Duration;

use web_time::Instant;

use super::LiveError;
use super::endpoint::VAPS_PORT;
use super::send::{Item, Script};

/// How the server runs.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// The folder the files named by clients are looked up in (nothing outside it is served).
    pub dir: PathBuf,
    /// End after this many sessions (`None`: serve until killed).
    pub sessions: Option<usize>,
}

/// What the server has to say.
#[derive(Debug, Clone, PartialEq)]
pub enum ServeReport {
    /// Listening on this address.
    Bound(SocketAddr),
    /// A client connected.
    Connected(SocketAddr),
    /// A file played to a client: the frames sent.
    Played {
        peer: SocketAddr,
        file: String,
        frames: u64,
    },
    /// A command refused, and why.
    Refused { peer: SocketAddr, why: String },
    /// A client's session ended.
    Ended(SocketAddr),
}

/// Serves VREng clients on `addr` until `options.sessions` sessions have ended.
pub fn serve_vreng(
    addr: &str,
    options: &ServeOptions,
    mut report: impl FnMut(ServeReport),
) -> Result<(), LiveError> {
    let listener = TcpListener::bind(addr).map_err(|source| LiveError::Io {
        what: format!("{addr}: cannot bind"),
        source,
    })?;
    let bound = listener.local_addr().map_err(|source| LiveError::Io {
        what: addr.to_string(),
        source,
    })?;
    report(ServeReport::Bound(bound));
    let (tx, rx) = channel();
    let mut sessions = Vec::new();
    let mut ended = 0;
    loop {
        if options.sessions.is_some_and(|n| sessions.len() >= n) {
            break;
        }
        let (stream, peer) = listener.accept().map_err(|source| LiveError::Io {
            what: format!("{bound}: accepting"),
            source,
        })?;
        report(ServeReport::Connected(peer));
        let (tx, dir) = (tx.clone(), options.dir.clone());
        sessions.push(std::thread::spawn(move || session(stream, peer, &dir, &tx)));
        while let Ok(r) = rx.try_recv() {
            ended += usize::from(matches!(r, ServeReport::Ended(_)));
            report(r);
        }
    }
    drop(tx);
    for r in rx {
        ended += usize::from(matches!(r, ServeReport::Ended(_)));
        report(r);
    }
    for s in sessions {
        let _ = s.join();
    }
    let _ = ended;
    Ok(())
}

/// What a `setup` or `play` has said so far.
#[derive(Debug, Default)]
struct Setup {
    port: Option<u16>,
    rate: Option<f64>,
    file: Option<String>,
}

/// One client's session: commands until `stop`, `teardown` or the connection's end.
fn session(mut stream: TcpStream, peer: SocketAddr, dir: &Path, tx: &Sender<ServeReport>) {
    let mut setup = Setup::default();
    let mut buf = [0u8; 8192];
    loop {
        let n = match stream.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => n,
        };
        let text = String::from_utf8_lossy(&buf[..n]).into_owned();
        let mut words = text.split_whitespace();
        let verb = words.next().unwrap_or("");
        let refuse = |why: String| {
            let _ = tx.send(ServeReport::Refused { peer, why });
        };
        match verb {
            "setup" | "play" => {
                let mut stop = false;
                for w in words {
                    match w.split_once('=') {
                        Some(("p", v)) => match v.parse() {
                            Ok(p) => setup.port = Some(p),
                            Err(_) => refuse(format!("setup: bad port {v:?}")),
                        },
                        Some(("r", v)) => match v.parse::<f64>() {
                            Ok(r) if r > 0.0 => setup.rate = Some(r),
                            _ => refuse(format!("setup: bad rate {v:?}")),
                        },
                        Some(("f", v)) => setup.file = Some(v.to_string()),
                        Some(("a" | "t", _)) => {
                            refuse("multicast (a=, t=) is not supported; unicast only".into())
                        }
                        _ if w == "stop" => stop = true,
                        _ => refuse(format!("{verb}: unknown argument {w:?}")),
                    }
                }
                if stop {
                    break;
                }
                if let Some(file) = setup.file.take() {
                    match play(&mut stream, peer, dir, &file, &setup) {
                        Ok(frames) => {
                            let _ = tx.send(ServeReport::Played { peer, file, frames });
                        }
                        Err(e) => refuse(format!("{file}: {e}")),
                    }
                }
            }
            "stop" | "teardown" => break,
            "" => {}
            other => {
                // vaps ends the session on an unknown command.
                refuse(format!("unknown command {other:?}"));
                break;
            }
        }
    }
    let _ = tx.send(ServeReport::Ended(peer));
}

/// The path of `file` under `dir`, refusing anything that would leave it.
fn resolve(dir: &Path, file: &str) -> Result<PathBuf, String> {
    let p = Path::new(file);
    if p.components()
        .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
    {
        return Err("only files inside the served folder are played".into());
    }
    Ok(dir.join(p))
}

/// Plays `file` to `peer`; a `stop` or `teardown` on `control` while it plays ends it early.
fn play(
    control: &mut TcpStream,
    peer: SocketAddr,
    dir: &Path,
    file: &str,
    setup: &Setup,
) -> Result<u64, String> {
    let path = resolve(dir, file)?;
    let script = Script::read(&path).map_err(|e| e.to_string())?;
    let to = SocketAddr::new(peer.ip(), setup.port.unwrap_or(VAPS_PORT));
    let local: SocketAddr = if to.is_ipv4() {
        ([0, 0, 0, 0], 0).into()
    } else {
        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
    };
    let socket = UdpSocket::bind(local).map_err(|e| e.to_string())?;
    // vaps: one frame every max(1 / the file's rate, 1 / the rate asked for) seconds.
    let rate = setup.rate.map_or(script.fps, |r| r.min(script.fps));
    let interval = Duration::from_secs_f64(1.0 / rate.max(1e-3));
    control
        .set_read_timeout(Some(Duration::from_millis(1)))
        .map_err(|e| e.to_string())?;
    let send = |bytes: &[u8]| socket.send_to(bytes, to).map_err(|e| e.to_string());
    let start = Instant::now();
    let mut frames = 0u64;
    for item in &script.items {
        match item {
            Item::Line(line) if line.starts_with(b"#") => {}
            Item::Line(header) => {
                send(header)?;
            }
            Item::Frame(mask, number, values) => {
                let due = start + interval.mul_f64(frames as f64 + 1.0);
                while let Some(wait) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait.min(Duration::from_millis(20)));
                    if stopped(control) {
                        send(&[])?;
                        return Ok(frames);
                    }
                }
                let mut datagram = mask.clone();
                datagram.extend_from_slice(format!(" {number}").as_bytes());
                datagram.extend_from_slice(values);
                send(&datagram)?;
                frames += 1;
            }
        }
    }
    send(&[])?;
    control.set_read_timeout(None).map_err(|e| e.to_string())?;
    Ok(frames)
}

/// Whether the client said `stop` or `teardown` (or went away) while a file plays.
fn stopped(control: &mut TcpStream) -> bool {
    let mut buf = [0u8; 256];
    match control.read(&mut buf) {
        Ok(0) => true,
        Ok(n) => {
            let t = String::from_utf8_lossy(&buf[..n]);
            t.contains("stop") || t.contains("teardown")
        }
        Err(e) => !matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut),
    }
}
