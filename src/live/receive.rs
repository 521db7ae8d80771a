//! The receivers (`fbaview listen`, issue #15): bind the endpoint, take what arrives until the
//! take ends (an empty datagram, the end of the TCP stream, or the duration), and report as it
//! goes. Sockets poll with a short timeout, so a silent sender never stalls the duration or the
//! status reports.

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, UdpSocket};
use std::time::Duration;

use web_time::Instant;

use super::fba_take::FbaTake;
use super::take::{LineOutcome, Take, TakeSoFar, TextTake};
use super::thrift;
use super::{Endpoint, LiveError};
use crate::anim::Records;
use crate::formats::lex::MAX_LINE_LEN;

/// How long a socket waits before the receiver looks at the clock again.
const POLL: Duration = Duration::from_millis(50);

/// How often a TCP receiver looks for its sender while none has connected.
const ACCEPT_POLL: Duration = Duration::from_millis(5);

/// The largest datagram (UDP's own limit).
const MAX_DATAGRAM: usize = 65_536;

/// How a take is received.
#[derive(Debug, Clone)]
pub struct ListenOptions {
    /// End the take after this long, whatever arrives (`None`: when the stream ends).
    pub duration: Option<Duration>,
    /// How often [`Report::Status`] is given.
    pub status_every: Duration,
    /// The most frames a text take keeps ([`super::take::MAX_FRAMES`] by default; frames
    /// beyond it are counted, not kept).
    pub cap: u64,
    /// A datagram to take first: what began this stream at the end of the last take
    /// ([`Take::next`]; UDP only).
    pub begin_with: Option<Vec<u8>>,
}

impl Default for ListenOptions {
    fn default() -> Self {
        ListenOptions {
            duration: None,
            status_every: Duration::from_secs(1),
            cap: super::take::MAX_FRAMES,
            begin_with: None,
        }
    }
}

/// What the receiver has to say while it runs.
pub enum Report<'a> {
    /// Listening on this address (the port chosen when the URL gave 0).
    Bound(SocketAddr),
    /// A TCP sender connected from this address.
    Connected(SocketAddr),
    /// The take so far (its counters, [`TakeSoFar::status`], and frames,
    /// [`TakeSoFar::snapshot`]), every [`ListenOptions::status_every`] and when it ends.
    Status(&'a dyn TakeSoFar),
    /// The first line of a kind the take refused (later ones are only counted).
    Bad(&'a str),
    /// New frames were taken (as soon as they were, once per read: the viewer takes them with
    /// [`TakeSoFar::tail`] and stamps their arrival).
    Frames(&'a dyn TakeSoFar),
}

/// Receives one take from `endpoint`.
pub fn listen(
    endpoint: &Endpoint,
    options: &ListenOptions,
    mut report: impl FnMut(Report<'_>),
) -> Result<Take, LiveError> {
    let addr = endpoint.resolve()?;
    let io = |what: String| move |source| LiveError::Io { what, source };
    let mut take = TextTake::new(&endpoint.to_string()).with_cap(options.cap);
    let start = Instant::now();
    let mut clock = Clock {
        start,
        deadline: options.duration.map(|d| start + d),
        next_status: start + options.status_every,
        every: options.status_every,
        seen: Records::default(),
    };
    match endpoint {
        Endpoint::Udp(_) => {
            let socket = UdpSocket::bind(addr).map_err(io(format!("{endpoint}: cannot bind")))?;
            report(Report::Bound(
                socket.local_addr().map_err(io(endpoint.to_string()))?,
            ));
            let ended = match &options.begin_with {
                Some(d) => {
                    let (ended, outcomes) = take.datagram(d);
                    tell(&outcomes, &mut report);
                    clock.frames(&take, &mut report);
                    ended
                }
                None => false,
            };
            if !ended {
                receive_datagrams(&socket, endpoint, &mut take, &mut clock, &mut report)?;
            }
        }
        Endpoint::Greta(_) => {
            let listener =
                TcpListener::bind(addr).map_err(io(format!("{endpoint}: cannot bind")))?;
            report(Report::Bound(
                listener.local_addr().map_err(io(endpoint.to_string()))?,
            ));
            if let Some(stream) = accept_one(&listener, endpoint, &take, &mut clock, &mut report)? {
                receive_greta(stream, endpoint, &mut take, &mut clock, &mut report)?;
            }
        }
        Endpoint::Vreng { file, rate, .. } => receive_vaps(
            endpoint,
            addr,
            file,
            *rate,
            &mut take,
            &mut clock,
            &mut report,
        )?,
        Endpoint::Tcp(_) => {
            let listener =
                TcpListener::bind(addr).map_err(io(format!("{endpoint}: cannot bind")))?;
            report(Report::Bound(
                listener.local_addr().map_err(io(endpoint.to_string()))?,
            ));
            let stream = accept_one(&listener, endpoint, &take, &mut clock, &mut report)?;
            if let Some(stream) = stream
                && let Some(mut fba) =
                    receive_tcp(stream, endpoint, &mut take, &mut clock, &mut report)?
            {
                if let Some(message) = fba.end() {
                    report(Report::Bad(&message));
                }
                report(Report::Status(&fba));
                return fba.finish();
            }
        }
    }
    report(Report::Status(&take));
    take.finish()
}

/// VREng's vaps (philippedax/vreng src/servers/vaps/vaps.cpp): a TCP command
/// `setup p=PORT r=RATE f=FILE` makes the server play FILE as datagrams to the connection's
/// address at PORT; `teardown` ends the session.
fn receive_vaps(
    endpoint: &Endpoint,
    addr: SocketAddr,
    file: &str,
    rate: u32,
    take: &mut TextTake,
    clock: &mut Clock,
    report: &mut impl FnMut(Report<'_>),
) -> Result<(), LiveError> {
    let io = |what: String| move |source| LiveError::Io { what, source };
    let local: SocketAddr = if addr.is_ipv4() {
        ([0, 0, 0, 0], 0).into()
    } else {
        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
    };
    let socket = UdpSocket::bind(local).map_err(io(format!("{endpoint}: cannot bind")))?;
    let port = socket
        .local_addr()
        .map_err(io(endpoint.to_string()))?
        .port();
    let mut control = std::net::TcpStream::connect_timeout(&addr, Duration::from_secs(5))
        .map_err(io(format!("{endpoint}: cannot reach the vaps server")))?;
    report(Report::Bound(
        socket.local_addr().map_err(io(endpoint.to_string()))?,
    ));
    report(Report::Connected(addr));
    control
        .write_all(format!("setup p={port} r={rate} f={file}").as_bytes())
        .map_err(io(format!("{endpoint}: sending setup")))?;
    receive_datagrams(&socket, endpoint, take, clock, report)?;
    // The server may be gone already (it ends the session after the file).
    let _ = control.write_all(b"teardown");
    Ok(())
}

/// Waits for one TCP sender (or the end of the duration).
fn accept_one(
    listener: &TcpListener,
    endpoint: &Endpoint,
    take: &TextTake,
    clock: &mut Clock,
    report: &mut impl FnMut(Report<'_>),
) -> Result<Option<std::net::TcpStream>, LiveError> {
    let io = |what: String| move |source| LiveError::Io { what, source };
    listener
        .set_nonblocking(true)
        .map_err(io(endpoint.to_string()))?;
    loop {
        if clock.tick(take, report) {
            return Ok(None);
        }
        match listener.accept() {
            Ok((s, peer)) => {
                report(Report::Connected(peer));
                s.set_nonblocking(false)
                    .and_then(|()| s.set_read_timeout(Some(POLL)))
                    .map_err(io(endpoint.to_string()))?;
                return Ok(Some(s));
            }
            Err(e) if is_timeout(&e) => std::thread::sleep(ACCEPT_POLL),
            Err(e) => return Err(io(format!("{endpoint}: accepting"))(e)),
        }
    }
}

/// Greta's Thrift sender (`live::thrift`): calls read off the connection (unframed, or in
/// 4-byte length frames), answered, and each `send`'s frames given to `take` as the `.fap` /
/// `.bap` lines Greta's Java writer would write (FAPs 1 and 2 one value each), after a header
/// `2.1 greta 25 0` / `3.1|3.2 greta 25 0` (Greta plays at 25 fps). One kind of frame per take:
/// frames of the other kind are counted as bad.
fn receive_greta(
    mut stream: std::net::TcpStream,
    endpoint: &Endpoint,
    take: &mut TextTake,
    clock: &mut Clock,
    report: &mut impl FnMut(Report<'_>),
) -> Result<(), LiveError> {
    let mut greta = GretaConnection {
        endpoint,
        buf: Vec::new(),
        kind: None,
        told: std::collections::HashSet::new(),
    };
    let mut chunk = vec![0u8; 1 << 16];
    while !clock.tick(&*take, report) {
        let n = match read_some(&mut stream, &mut chunk, endpoint)? {
            Some(0) => break,
            Some(n) => n,
            None => continue,
        };
        greta.buf.extend_from_slice(&chunk[..n]);
        if !greta.take_calls(&mut stream, take, clock, report)? {
            return Ok(());
        }
    }
    Ok(())
}

/// Where the next Thrift call lies in what has arrived.
enum NextCall {
    /// Not all of it has arrived.
    Wait,
    /// A frame too long to wait for: the connection is dropped.
    Drop,
    /// The call's bytes (all that arrived, when unframed), and its frame's length.
    At(std::ops::Range<usize>, Option<usize>),
}

/// A Greta connection: what has arrived and not been read, the kind of frame the take plays
/// (and its mask length), and the problems already told.
struct GretaConnection<'a> {
    endpoint: &'a Endpoint,
    buf: Vec<u8>,
    kind: Option<(String, usize)>,
    told: std::collections::HashSet<String>,
}

impl GretaConnection<'_> {
    /// Reports `m` as bad, the first time only for each `key`.
    fn say(&mut self, report: &mut impl FnMut(Report<'_>), key: String, m: String) {
        if self.told.insert(key) {
            report(Report::Bad(&m));
        }
    }

    /// A frame length first, unless the message starts right away (0x80 0x01).
    fn next_call(&mut self, report: &mut impl FnMut(Report<'_>)) -> NextCall {
        match self.buf.first() {
            None => NextCall::Wait,
            Some(0x80) => NextCall::At(0..self.buf.len(), None),
            Some(_) if self.buf.len() < 4 => NextCall::Wait,
            Some(_) => {
                let len = u32::from_be_bytes(self.buf[..4].try_into().expect("4 bytes")) as usize;
                if len > MAX_DATAGRAM * 256 {
                    let m = format!(
                        "{}: a Thrift frame of {len} bytes; the connection is dropped",
                        self.endpoint
                    );
                    self.say(report, "thrift-frame".into(), m);
                    return NextCall::Drop;
                }
                if self.buf.len() < 4 + len {
                    return NextCall::Wait;
                }
                NextCall::At(4..4 + len, Some(len))
            }
        }
    }

    /// Reads, answers and plays every call that has arrived whole; false when the connection
    /// is dropped.
    fn take_calls(
        &mut self,
        stream: &mut std::net::TcpStream,
        take: &mut TextTake,
        clock: &mut Clock,
        report: &mut impl FnMut(Report<'_>),
    ) -> Result<bool, LiveError> {
        let endpoint = self.endpoint;
        loop {
            let (body, frame_len) = match self.next_call(report) {
                NextCall::Wait => return Ok(true),
                NextCall::Drop => return Ok(false),
                NextCall::At(body, frame_len) => (body, frame_len),
            };
            let call = match thrift::read_call(&self.buf[body]) {
                Ok(c) => c,
                Err(thrift::ThriftError::Truncated { .. }) if frame_len.is_none() => {
                    return Ok(true);
                }
                Err(e) => {
                    self.say(
                        report,
                        "thrift".into(),
                        format!("{endpoint}: Thrift: {e}; the connection is dropped"),
                    );
                    return Ok(false);
                }
            };
            let used = frame_len.map_or(call.len, |l| l + 4);
            if let Some(r) = thrift::reply(&call) {
                let r = match frame_len {
                    Some(_) => [&(r.len() as u32).to_be_bytes()[..], &r].concat(),
                    None => r,
                };
                stream.write_all(&r).map_err(|source| LiveError::Io {
                    what: format!("{endpoint}: replying"),
                    source,
                })?;
            }
            self.buf.drain(..used);
            if let Some(message) = call.message {
                self.play(&message, take, clock, report);
            }
        }
    }

    /// Gives a `send`'s frames to `take` as `.fap` / `.bap` lines, after the header when they
    /// are the take's first; frames of another type or kind are reported instead.
    fn play(
        &mut self,
        message: &thrift::Message,
        take: &mut TextTake,
        clock: &mut Clock,
        report: &mut impl FnMut(Report<'_>),
    ) {
        let endpoint = self.endpoint;
        let Some(first) = message.frames.first() else {
            return;
        };
        let (format, mask_len) = match message.kind.as_str() {
            "FAPFrames" => ("fap", 68),
            "BAPFrames" => ("bap", if first.entries > 187 { 296 } else { 186 }),
            other => {
                self.say(
                    report,
                    format!("type {other}"),
                    format!(
                        "{endpoint}: a message of type {other:?}; only FAPFrames and BAPFrames are played"
                    ),
                );
                return;
            }
        };
        match &self.kind {
            None => {
                let version = match (format, mask_len) {
                    ("fap", _) => "2.1",
                    (_, 296) => "3.2",
                    _ => "3.1",
                };
                take.line(format!("{version} greta 25 0").as_bytes());
                self.kind = Some((message.kind.clone(), mask_len));
            }
            Some((k, _)) if *k != message.kind => {
                let m = format!(
                    "{endpoint}: {} after {k}: one kind of frame per take (listen on another port for the other)",
                    message.kind
                );
                self.say(report, "other-kind".into(), m);
                return;
            }
            Some(_) => {}
        }
        let mask_len = self.kind.as_ref().map_or(mask_len, |(_, l)| *l);
        for f in &message.frames {
            let (mask, values) = thrift::frame_lines(f, mask_len);
            take.line(mask.as_bytes());
            let outcome = take.line(values.as_bytes());
            tell(&[outcome], report);
        }
        clock.frames(&*take, report);
    }
}

/// Takes datagrams until an empty one, or the duration is over.
fn receive_datagrams(
    socket: &UdpSocket,
    endpoint: &Endpoint,
    take: &mut TextTake,
    clock: &mut Clock,
    report: &mut impl FnMut(Report<'_>),
) -> Result<(), LiveError> {
    socket
        .set_read_timeout(Some(POLL))
        .map_err(|source| LiveError::Io {
            what: endpoint.to_string(),
            source,
        })?;
    let mut buf = vec![0u8; MAX_DATAGRAM];
    while !clock.tick(&*take, report) {
        match socket.recv_from(&mut buf) {
            Ok((n, _)) => {
                let (ended, outcomes) = take.datagram(&buf[..n]);
                tell(&outcomes, report);
                clock.frames(&*take, report);
                if ended {
                    break;
                }
            }
            Err(e) if is_timeout(&e) => {}
            Err(e) => {
                return Err(LiveError::Io {
                    what: format!("{endpoint}: receiving"),
                    source: e,
                });
            }
        }
    }
    Ok(())
}

/// Receives a TCP stream: `.fap` / `.bap` text into `take`, line by line, or, when its first
/// bytes are a start code prefix (`00 00 01`, `docs/BITSTREAM.md` §1), an `.fba` bitstream into
/// the [`FbaTake`] returned.
fn receive_tcp(
    mut stream: std::net::TcpStream,
    endpoint: &Endpoint,
    take: &mut TextTake,
    clock: &mut Clock,
    report: &mut impl FnMut(Report<'_>),
) -> Result<Option<FbaTake>, LiveError> {
    let mut buf = vec![0u8; 1 << 16];
    let mut fba: Option<FbaTake> = None;
    let mut head: Vec<u8> = Vec::new();
    let mut decided = false;
    // The text of a line not ended yet; inside a line longer than the readers take, its bytes
    // are dropped up to its newline.
    let mut line: Vec<u8> = Vec::with_capacity(4096);
    let mut skipping = false;
    loop {
        let so_far: &dyn TakeSoFar = match &fba {
            Some(f) => f,
            None => &*take,
        };
        if clock.tick(so_far, report) {
            break;
        }
        let n = match read_some(&mut stream, &mut buf, endpoint)? {
            Some(0) => break,
            Some(n) => n,
            None => continue,
        };
        let chunk = &buf[..n];
        if !decided {
            // Told apart by the first three bytes.
            head.extend_from_slice(chunk);
            if head.len() < 3 {
                continue;
            }
            decided = true;
            if head.starts_with(&[0, 0, 1]) {
                fba = Some(FbaTake::new(&endpoint.to_string(), Default::default()));
            }
            let start = std::mem::take(&mut head);
            feed(&start, &mut fba, take, &mut line, &mut skipping, report);
        } else {
            feed(chunk, &mut fba, take, &mut line, &mut skipping, report);
        }
        match &fba {
            Some(f) => clock.frames(f, report),
            None => clock.frames(&*take, report),
        }
    }
    if !decided {
        // A stream of fewer than three bytes: text.
        let start = std::mem::take(&mut head);
        feed(&start, &mut fba, take, &mut line, &mut skipping, report);
    }
    if fba.is_none() && !line.is_empty() && !skipping {
        // The end of the stream; a last line without its newline counts.
        let outcome = take.line(strip_newline(&line));
        tell(&[outcome], report);
    }
    Ok(fba)
}

/// Bytes of a TCP stream to the take they belong to.
fn feed(
    bytes: &[u8],
    fba: &mut Option<FbaTake>,
    take: &mut TextTake,
    line: &mut Vec<u8>,
    skipping: &mut bool,
    report: &mut impl FnMut(Report<'_>),
) {
    if let Some(f) = fba {
        if let Some(message) = f.bytes(bytes) {
            report(Report::Bad(&message));
        }
        return;
    }
    for piece in bytes.split_inclusive(|&b| b == b'\n') {
        if !*skipping {
            line.extend_from_slice(piece);
        }
        if piece.ends_with(b"\n") {
            if !std::mem::take(skipping) {
                let outcome = take.line(strip_newline(line));
                tell(&[outcome], report);
            }
            line.clear();
        } else if line.len() > MAX_LINE_LEN && !*skipping {
            // A runaway line: refused, and skipped up to its newline.
            let outcome = take.refuse_overlong(MAX_LINE_LEN);
            tell(&[outcome], report);
            *skipping = true;
            line.clear();
        }
    }
}

/// The take's clock: reports the status when due and says when the duration is over; and
/// reports new frames.
struct Clock {
    start: Instant,
    deadline: Option<Instant>,
    next_status: Instant,
    every: Duration,
    /// Records reported by [`Report::Frames`] so far.
    seen: Records,
}

impl Clock {
    /// Reports [`Report::Frames`] when the take has frames not reported yet.
    fn frames(&mut self, take: &dyn TakeSoFar, report: &mut impl FnMut(Report<'_>)) {
        let now = take.records();
        if now != self.seen {
            self.seen = now;
            report(Report::Frames(take));
        }
    }

    fn tick(&mut self, take: &dyn TakeSoFar, report: &mut impl FnMut(Report<'_>)) -> bool {
        let now = Instant::now();
        if now >= self.next_status {
            report(Report::Status(take));
            let periods = ((now - self.start).as_secs_f64() / self.every.as_secs_f64()).floor();
            self.next_status = self.start + self.every.mul_f64(periods + 1.0);
        }
        self.deadline.is_some_and(|d| now >= d)
    }
}

fn tell(outcomes: &[LineOutcome], report: &mut impl FnMut(Report<'_>)) {
    for o in outcomes {
        if let LineOutcome::Bad {
            first: Some(message),
            ..
        } = o
        {
            report(Report::Bad(message));
        }
    }
}

/// One read of a TCP connection: `Some(0)` at its end, `None` when nothing came within the poll.
fn read_some(
    stream: &mut std::net::TcpStream,
    buf: &mut [u8],
    endpoint: &Endpoint,
) -> Result<Option<usize>, LiveError> {
    match stream.read(buf) {
        Ok(n) => Ok(Some(n)),
        Err(e) if is_timeout(&e) => Ok(None),
        Err(e) => Err(LiveError::Io {
            what: format!("{endpoint}: receiving"),
            source: e,
        }),
    }
}

fn strip_newline(line: &[u8]) -> &[u8] {
    let line = line.strip_suffix(b"\n").unwrap_or(line);
    line.strip_suffix(b"\r").unwrap_or(line)
}

fn is_timeout(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
    )
}
