//! The viewer's live mode (issue #15): a take received on a worker thread
//! ([`crate::live::listen`]) and shown while it grows. The worker hands over each new frame as
//! it is taken (a tail of the take, [`crate::live::TakeSoFar::tail`], stamped with its arrival),
//! the app appends it to its document, and while "Live" is on the playhead follows the take's
//! [`Playout`] schedule: each frame shown a buffer's delay after its time, the sender's clock
//! drift absorbed. A TCP or Thrift sender that reconnects, or a UDP sender that starts again,
//! begins a new take on the same port ([`LiveSpec::again`]).

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, channel};
use std::time::Duration;

use web_time::Instant;

use super::loading::{Document, LoadError};
use super::stats::Summary;
use crate::anim::{Animation, Records};
use crate::live::playout::{Delay, Playout};
use crate::live::receive::Report;
use crate::live::{Endpoint, ListenOptions, Take, TakeStatus};
use crate::load::LoadedFile;

/// How often the worker hands over the counters (frames are handed over as they come).
pub const STATUS_EVERY: Duration = Duration::from_millis(100);

/// Arrivals kept for the latency of frames not shown yet.
const ARRIVALS_KEPT: usize = 4096;

/// Latencies kept for the statistics (the F3 overlay).
const LATENCIES_KEPT: usize = 1000;

/// What a take does when it ends, besides being shown (e.g. `--record`); what it says (or its
/// error) is shown on the status line. Its argument counts the takes (1 for the first).
pub type OnEnd = Arc<dyn Fn(&Take, usize) -> Result<String, OnEndError> + Send + Sync>;

/// Why an [`OnEnd`] failed (a recording that could not be written, say): the caller's own error.
pub type OnEndError = Box<dyn std::error::Error + Send + Sync>;

/// Why a take ended without being shown whole.
#[derive(Debug, thiserror::Error)]
enum TakeError {
    /// Listening failed.
    #[error(transparent)]
    Listen(#[from] crate::live::LiveError),
    /// What the take does at its end failed.
    #[error(transparent)]
    OnEnd(OnEndError),
    /// The take's animation makes no document.
    #[error(transparent)]
    Document(#[from] LoadError),
}

/// What to listen to: the endpoint, how long at most, what to do with the take at its end.
#[derive(Clone)]
pub struct LiveSpec {
    /// Where the stream arrives.
    pub endpoint: Endpoint,
    /// End the take after this long.
    pub duration: Option<Duration>,
    /// Run on the worker when the take ends.
    pub on_end: Option<OnEnd>,
    /// The jitter buffer.
    pub delay: Delay,
    /// Listen again on the same address when a take ends (a sender that reconnects or starts
    /// again); not for `vreng://`, whose session is ours to start.
    pub again: bool,
    /// The most frames a take keeps ([`crate::live::take::MAX_FRAMES`]).
    pub cap: u64,
}

impl LiveSpec {
    /// Listening on `endpoint` with the defaults: no duration, nothing at the end, the default
    /// buffer, listening again after each take.
    pub fn new(endpoint: Endpoint) -> Self {
        LiveSpec {
            endpoint,
            duration: None,
            on_end: None,
            delay: Delay::default(),
            again: true,
            cap: crate::live::take::MAX_FRAMES,
        }
    }
}

impl std::fmt::Debug for LiveSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveSpec")
            .field("endpoint", &self.endpoint)
            .field("duration", &self.duration)
            .field("on_end", &self.on_end.as_ref().map(|_| "…"))
            .field("delay", &self.delay)
            .field("again", &self.again)
            .finish()
    }
}

/// Frames handed over, and when they arrived.
struct Arrived {
    /// The frame numbers of the new records (on the take's own grid).
    numbers: Vec<u64>,
    at: Instant,
}

/// What the worker tells the viewer.
enum Update {
    Bound(SocketAddr),
    /// A take's first frames: a new document.
    Started(Box<Document>, Arrived),
    /// Frames since the last update.
    Tail(Box<Animation>, Arrived),
    Status(TakeStatus),
    Bad(String),
    /// The take as it ended (its warnings with it), what `on_end` said; or why it failed.
    Ended(Result<(Box<Document>, TakeStatus, Option<String>), TakeError>),
    /// The worker is done: no take will follow.
    Done,
}

/// Where the take stands.
#[derive(Debug, Clone, PartialEq)]
pub enum LiveState {
    /// Binding the socket.
    Starting,
    /// Listening on this address, no frame yet.
    Listening(SocketAddr),
    /// Frames are arriving.
    Receiving,
    /// The take ended: what it said when it did (what `on_end` said, or why it failed).
    Ended(String),
}

/// What [`LiveFeed::poll`] brings, in the order it came.
#[derive(Debug)]
pub enum Polled {
    /// A new take's first frames: show this document.
    Started(Document),
    /// Frames to append to the document shown.
    Tail(Animation),
    /// The take ended: its whole document (with the readers' warnings).
    Ended(Document),
}

/// A live take shown in the viewer.
pub struct LiveFeed {
    /// The URL listened on.
    pub url: String,
    /// Where it stands.
    pub state: LiveState,
    /// The counters as last handed over.
    pub status: TakeStatus,
    /// The first message of each kind of bad line, newest last (at most 8 kept).
    pub bad: Vec<String>,
    /// Keep the playhead on the take's schedule (the "Live" toggle).
    pub follow: bool,
    /// Takes begun (a sender that reconnects begins another).
    pub takes: usize,
    /// Takes ended (or failed).
    pub ended: usize,
    /// The last take that ended: its counters and what it said.
    pub last_said: Option<String>,
    delay: Delay,
    /// The schedule of the current take (from its first frame).
    playout: Option<Playout>,
    /// The instant the schedule's times count from.
    origin: Instant,
    /// Arrivals of frames not shown yet: `(frame number, when)`.
    arrivals: VecDeque<(u64, Instant)>,
    /// The newest frame shown while following.
    shown: Option<u64>,
    /// From arrival to presentation, of the frames shown while following.
    latencies: VecDeque<Duration>,
    /// Where the playhead was put last, to tell a user's move from ours.
    pub(crate) placed: Option<f64>,
    worker_done: bool,
    rx: Receiver<Update>,
}

impl LiveFeed {
    /// Starts receiving on a worker thread.
    pub fn start(spec: LiveSpec) -> Self {
        let (tx, rx) = channel();
        let url = spec.endpoint.to_string();
        let delay = spec.delay;
        std::thread::Builder::new()
            .name("fbaview live".into())
            .spawn(move || {
                worker(spec, |u| tx.send(u).is_ok());
            })
            .expect("spawning a thread");
        LiveFeed {
            url,
            state: LiveState::Starting,
            status: TakeStatus::default(),
            bad: Vec::new(),
            follow: true,
            takes: 0,
            ended: 0,
            last_said: None,
            delay,
            playout: None,
            origin: Instant::now(),
            arrivals: VecDeque::new(),
            shown: None,
            latencies: VecDeque::new(),
            placed: None,
            worker_done: false,
            rx,
        }
    }

    /// Takes what the worker sent, in order.
    pub fn poll(&mut self) -> Vec<Polled> {
        let mut out = Vec::new();
        while let Ok(u) = self.rx.try_recv() {
            match u {
                Update::Bound(a) => self.state = LiveState::Listening(a),
                Update::Started(doc, arrived) => {
                    self.state = LiveState::Receiving;
                    self.takes += 1;
                    self.status = TakeStatus::default();
                    self.playout = Some(Playout::new(doc.animation.fps(), self.delay));
                    self.arrivals.clear();
                    self.shown = None;
                    self.placed = None;
                    self.arrived(arrived);
                    out.push(Polled::Started(*doc));
                }
                Update::Tail(tail, arrived) => {
                    self.arrived(arrived);
                    out.push(Polled::Tail(*tail));
                }
                Update::Status(status) => self.status = status,
                Update::Bad(m) => {
                    self.bad.push(m);
                    if self.bad.len() > 8 {
                        self.bad.remove(0);
                    }
                }
                Update::Ended(Ok((doc, status, said))) => {
                    self.ended += 1;
                    self.status = status;
                    let said = said.unwrap_or_else(|| "the take ended".into());
                    self.last_said = Some(format!("{}; {said}", self.status.line()));
                    self.state = LiveState::Ended(said);
                    out.push(Polled::Ended(*doc));
                }
                Update::Ended(Err(e)) => {
                    self.ended += 1;
                    self.last_said = Some(e.to_string());
                    self.state = LiveState::Ended(e.to_string());
                }
                Update::Done => self.worker_done = true,
            }
        }
        out
    }

    fn arrived(&mut self, arrived: Arrived) {
        let at = arrived
            .at
            .saturating_duration_since(self.origin)
            .as_secs_f64();
        for n in arrived.numbers {
            if let Some(p) = &mut self.playout {
                p.arrive(n, at);
            }
            if self.arrivals.len() == ARRIVALS_KEPT {
                self.arrivals.pop_front();
            }
            self.arrivals.push_back((n, arrived.at));
        }
    }

    /// Where the playhead is to be for a frame drawn at `now` that will be on screen `ahead`
    /// later (the time a frame takes to draw: the schedule is read for the moment the picture
    /// shows, as a video player presents at its timestamps), in frames, fractional; `None`
    /// before a take's first frame. At most one frame interval ahead is taken. Moves the
    /// schedule on (call it once per drawn frame).
    pub fn playhead(&mut self, now: Instant, ahead: Duration) -> Option<f64> {
        let p = self.playout.as_mut()?;
        let ahead = ahead.as_secs_f64().clamp(0.0, 1.0 / p.fps());
        let t = now.saturating_duration_since(self.origin).as_secs_f64();
        p.playhead(t + ahead)
    }

    /// How long until the schedule reaches its next frame (when to draw again).
    pub fn until_next_frame(&self, now: Instant) -> Option<Duration> {
        let t = now.saturating_duration_since(self.origin).as_secs_f64();
        self.playout
            .as_ref()?
            .until_next_frame(t)
            .map(Duration::from_secs_f64)
    }

    /// Frame `frame` is on screen at `now` while following: the latency of every frame
    /// received up to it and not shown before is counted (a frame the playhead passed without
    /// drawing it counts at the moment the one after it is drawn).
    pub fn presented(&mut self, frame: u64, now: Instant) {
        if self.shown.is_some_and(|s| frame <= s) {
            return;
        }
        self.shown = Some(frame);
        while let Some(&(n, at)) = self.arrivals.front() {
            if n > frame {
                break;
            }
            self.arrivals.pop_front();
            if n == frame {
                if self.latencies.len() == LATENCIES_KEPT {
                    self.latencies.pop_front();
                }
                self.latencies.push_back(now.saturating_duration_since(at));
            }
        }
    }

    /// From arrival to presentation over the last frames shown (milliseconds; p95 is the
    /// field `Summary` has, p99 is [`LiveFeed::latency_p99`]).
    pub fn latency(&self) -> Summary {
        super::stats::summarise(&self.latencies)
    }

    /// The 99th percentile of [`LiveFeed::latency`], milliseconds.
    pub fn latency_p99(&self) -> f64 {
        super::stats::percentile(&self.latencies, 0.99)
    }

    /// The buffer's delay, once the stream's rate is known (else as asked).
    pub fn delay_text(&self) -> String {
        match &self.playout {
            Some(p) => format!("{:.0} ms", p.delay() * 1e3),
            None => self.delay.to_string(),
        }
    }

    /// Frames of the current take that came after their presentation time.
    pub fn late_for_buffer(&self) -> u64 {
        self.playout.as_ref().map_or(0, Playout::late)
    }

    /// The address bound, once it is.
    pub fn bound(&self) -> Option<SocketAddr> {
        match self.state {
            LiveState::Listening(a) => Some(a),
            _ => None,
        }
    }

    /// The worker still listens (a take is going, or the next one is awaited).
    pub fn running(&self) -> bool {
        !self.worker_done
    }

    /// A take is going.
    pub fn receiving(&self) -> bool {
        self.state == LiveState::Receiving
    }

    /// One line for the transport bar: where from, how many frames, late / lost / bad, the
    /// buffer.
    pub fn line(&self) -> String {
        let buffer = format!(
            "buffer {}, {} after their time",
            self.delay_text(),
            self.late_for_buffer()
        );
        let last = self
            .last_said
            .as_ref()
            .map(|s| format!(" (last take: {s})"))
            .unwrap_or_default();
        match &self.state {
            LiveState::Starting => format!("{}: starting", self.url),
            LiveState::Listening(a) => {
                format!("{}: listening on {a}, no frame yet{last}", self.url)
            }
            LiveState::Receiving => format!("{}: {}; {buffer}", self.url, self.status.line()),
            LiveState::Ended(said) => {
                let waiting = if self.running() {
                    "; waiting for the next take"
                } else {
                    ""
                };
                format!("{}: {}; {said}{waiting}", self.url, self.status.line())
            }
        }
    }
}

/// The worker: one take after another (while `spec.again`), each frame handed over as it
/// comes. `send` returns false once the viewer is gone.
fn worker(spec: LiveSpec, send: impl Fn(Update) -> bool) {
    let LiveSpec {
        mut endpoint,
        duration,
        on_end,
        again,
        cap,
        ..
    } = spec;
    let url = endpoint.to_string();
    let mut options = ListenOptions {
        duration,
        status_every: STATUS_EVERY,
        cap,
        begin_with: None,
    };
    let mut take_number = 0;
    loop {
        let mut handed = Records::default();
        let mut bound = None;
        let mut gone = false;
        let mut result = crate::live::listen(&endpoint, &options, |r| match r {
            Report::Bound(a) => {
                bound = Some(a);
                gone |= !send(Update::Bound(a));
            }
            Report::Connected(_) => {}
            Report::Frames(take) => {
                let at = Instant::now();
                if handed == Records::default() {
                    if let Some(l) = take.snapshot()
                        && let Ok(doc) = document(&url, l)
                    {
                        handed = take.records();
                        let numbers = numbers(&doc.animation, Records::default());
                        gone |= !send(Update::Started(Box::new(doc), Arrived { numbers, at }));
                    }
                } else if let Some(tail) = take.tail(handed) {
                    handed = take.records();
                    let numbers = numbers(&tail, Records::default());
                    gone |= !send(Update::Tail(Box::new(tail), Arrived { numbers, at }));
                }
            }
            Report::Status(take) => {
                gone |= !send(Update::Status(take.status().clone()));
            }
            Report::Bad(m) => {
                gone |= !send(Update::Bad(m.to_string()));
            }
        });
        // A sender that started again without ending: its first datagram begins the next take.
        options.begin_with = result.as_mut().ok().and_then(|t| t.next.take());
        let ended = result.map_err(TakeError::from).and_then(|take| {
            take_number += 1;
            let said = on_end
                .as_ref()
                .map(|f| f(&take, take_number))
                .transpose()
                .map_err(TakeError::OnEnd)?;
            let doc = document(&url, take.animation)?;
            Ok((Box::new(doc), take.status, said))
        });
        gone |= !send(Update::Ended(ended));
        // A socket that could not be bound will not be bound by trying again: no address, no
        // next take.
        match bound.and_then(|a| endpoint.at(a)) {
            Some(e) if again && !gone => endpoint = e,
            _ => break,
        }
    }
    send(Update::Done);
}

/// The frame numbers of `animation`'s records from `from` on, on its frame grid, in order.
fn numbers(animation: &Animation, from: Records) -> Vec<u64> {
    let fps = animation.fps();
    let mut out: Vec<u64> = Vec::new();
    for (t, from) in [(&animation.face, from.face), (&animation.body, from.body)] {
        let Some(t) = t else { continue };
        for i in from..t.len() {
            out.push(crate::anim::grid_frame(t.frame(i).number, t.fps(), fps));
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The document of a take's animation.
fn document(
    url: &str,
    l: crate::formats::Loaded<crate::anim::Animation>,
) -> Result<Document, super::loading::LoadError> {
    let file = LoadedFile {
        path: PathBuf::from(url),
        animation: l.value,
        source: l.source,
        warnings: l.warnings,
        stream: None,
    };
    Document::from_loaded(std::slice::from_ref(&file), url.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_on_the_grid_of_the_animation() {
        let mut b = crate::anim::TrackBuilder::new(crate::anim::TrackKind::Face, 25.0);
        for n in [0u32, 1, 3, 4] {
            b.push(n, crate::anim::ParamMask::EMPTY, &[]).unwrap();
        }
        let a = Animation {
            name: String::new(),
            face: Some(b.finish()),
            body: None,
        };
        assert_eq!(numbers(&a, Records::default()), vec![0, 1, 3, 4]);
        assert_eq!(numbers(&a, Records { face: 2, body: 0 }), vec![3, 4]);
    }
}
