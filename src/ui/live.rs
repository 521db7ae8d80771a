//! The viewer's live mode (issue #15): a take received on a worker thread
//! ([`crate::live::listen`]) and shown while it grows. Every [`SNAPSHOT_EVERY`] the thread hands
//! over a [`Document`] of the frames taken so far; the app installs it without moving the
//! playhead (or, following the newest frame, moves it there: the "Live" toggle).

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, channel};
use std::time::Duration;

use super::loading::Document;
use crate::live::receive::Report;
use crate::live::{Endpoint, ListenOptions, Take, TakeStatus};
use crate::load::LoadedFile;

/// How often the worker hands over the frames taken so far.
pub const SNAPSHOT_EVERY: Duration = Duration::from_millis(100);

/// What a take does when it ends, besides being shown (e.g. `--record`); what it says (or its
/// error) is shown on the status line.
pub type OnEnd = Arc<dyn Fn(&Take) -> Result<String, String> + Send + Sync>;

/// What to listen to: the endpoint, how long at most, what to do with the take at its end.
#[derive(Clone)]
pub struct LiveSpec {
    /// Where the stream arrives.
    pub endpoint: Endpoint,
    /// End the take after this long.
    pub duration: Option<Duration>,
    /// Run on the worker when the take ends.
    pub on_end: Option<OnEnd>,
}

impl std::fmt::Debug for LiveSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveSpec")
            .field("endpoint", &self.endpoint)
            .field("duration", &self.duration)
            .field("on_end", &self.on_end.as_ref().map(|_| "…"))
            .finish()
    }
}

/// What the worker tells the viewer.
enum Update {
    Bound(SocketAddr),
    Frames(Box<Document>, TakeStatus),
    Bad(String),
    Ended(Result<(Box<Document>, TakeStatus, Option<String>), String>),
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
    /// Keep the playhead on the newest frame (the "Live" toggle).
    pub follow: bool,
    rx: Receiver<Update>,
}

impl LiveFeed {
    /// Starts receiving on a worker thread.
    pub fn start(spec: LiveSpec) -> Self {
        let LiveSpec {
            endpoint,
            duration,
            on_end,
        } = spec;
        let (tx, rx) = channel();
        let url = endpoint.to_string();
        let worker_url = url.clone();
        std::thread::Builder::new()
            .name("fbaview live".into())
            .spawn(move || {
                let options = ListenOptions {
                    duration,
                    status_every: SNAPSHOT_EVERY,
                };
                let mut shown = 0;
                let result = crate::live::listen(&endpoint, &options, |r| match r {
                    Report::Bound(a) => {
                        let _ = tx.send(Update::Bound(a));
                    }
                    Report::Connected(_) => {}
                    Report::Status(take) => {
                        if take.status().frames != shown
                            && let Some(l) = take.snapshot()
                            && let Ok(doc) = document(&worker_url, l)
                        {
                            shown = take.status().frames;
                            let _ = tx.send(Update::Frames(Box::new(doc), take.status().clone()));
                        }
                    }
                    Report::Bad(m) => {
                        let _ = tx.send(Update::Bad(m.to_string()));
                    }
                });
                let ended = result.map_err(|e| e.to_string()).and_then(|take| {
                    let said = on_end.map(|f| f(&take)).transpose()?;
                    let doc = document(&worker_url, take.animation)?;
                    Ok((Box::new(doc), take.status, said))
                });
                let _ = tx.send(Update::Ended(ended));
            })
            .expect("spawning a thread");
        LiveFeed {
            url,
            state: LiveState::Starting,
            status: TakeStatus::default(),
            bad: Vec::new(),
            follow: true,
            rx,
        }
    }

    /// Takes what the worker sent: the newest document of frames, if any came.
    pub fn poll(&mut self) -> Option<Document> {
        let mut newest = None;
        while let Ok(u) = self.rx.try_recv() {
            match u {
                Update::Bound(a) => self.state = LiveState::Listening(a),
                Update::Frames(doc, status) => {
                    self.state = LiveState::Receiving;
                    self.status = status;
                    newest = Some(*doc);
                }
                Update::Bad(m) => {
                    self.bad.push(m);
                    if self.bad.len() > 8 {
                        self.bad.remove(0);
                    }
                }
                Update::Ended(Ok((doc, status, said))) => {
                    self.status = status;
                    self.state = LiveState::Ended(said.unwrap_or_else(|| "the take ended".into()));
                    newest = Some(*doc);
                }
                Update::Ended(Err(e)) => self.state = LiveState::Ended(e),
            }
        }
        newest
    }

    /// The address bound, once it is.
    pub fn bound(&self) -> Option<SocketAddr> {
        match self.state {
            LiveState::Listening(a) => Some(a),
            _ => None,
        }
    }

    /// The take is still going.
    pub fn running(&self) -> bool {
        !matches!(self.state, LiveState::Ended(_))
    }

    /// One line for the transport bar: where from, how many frames, late / lost / bad.
    pub fn line(&self) -> String {
        match &self.state {
            LiveState::Starting => format!("{}: starting", self.url),
            LiveState::Listening(a) => format!("{}: listening on {a}, no frame yet", self.url),
            LiveState::Receiving => format!("{}: {}", self.url, self.status.line()),
            LiveState::Ended(said) => {
                format!("{}: {}; {said}", self.url, self.status.line())
            }
        }
    }
}

/// The document of a take's animation.
fn document(
    url: &str,
    l: crate::formats::Loaded<crate::anim::Animation>,
) -> Result<Document, String> {
    let file = LoadedFile {
        path: PathBuf::from(url),
        animation: l.value,
        source: l.source,
        warnings: l.warnings,
        stream: None,
    };
    Document::from_loaded(std::slice::from_ref(&file), url.to_string())
}
