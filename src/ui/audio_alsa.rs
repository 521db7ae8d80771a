//! Sound out through ALSA, loaded at run time: `libasound.so.2` is opened with [`libloading`]
//! when the first sound plays, so building needs no ALSA headers or pkg-config, and a machine
//! without the library or a sound device plays silently and says why ([`AudioError`]).
//!
//! [`AlsaSink`] is the [`AudioSink`] of the desktop viewer. A writer thread owns the device: it
//! takes start and stop commands, feeds the [`Pcm`] from the start frame in short chunks, and
//! after each chunk publishes the frame being heard (frames written minus `snd_pcm_delay`). The
//! UI thread only sends commands and reads what was published, so it never waits on the device.

use std::ffi::{CStr, CString, c_char, c_int, c_long, c_uint, c_ulong, c_void};
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use super::audio_out::{AudioError, AudioSink, LIBRARY};
use crate::formats::wav::Pcm;

/// The device played to unless `FBAVIEW_AUDIO_DEVICE` names another (`hw:1`, `null`, ...).
pub const DEFAULT_DEVICE: &str = "default";

/// How much sound ALSA keeps queued, in microseconds: what a seek costs before the new sound
/// is heard is nothing (the queue is dropped), so this only guards against underruns.
const LATENCY_US: c_uint = 100_000;

// From alsa/pcm.h: snd_pcm_stream_t, snd_pcm_format_t and snd_pcm_access_t values.
const SND_PCM_STREAM_PLAYBACK: c_int = 0;
#[cfg(target_endian = "little")]
const SND_PCM_FORMAT_S16: c_int = 2; // SND_PCM_FORMAT_S16_LE
#[cfg(target_endian = "big")]
const SND_PCM_FORMAT_S16: c_int = 3; // SND_PCM_FORMAT_S16_BE
const SND_PCM_ACCESS_RW_INTERLEAVED: c_int = 3;

/// An opaque `snd_pcm_t *`.
type PcmHandle = *mut c_void;

/// The few ALSA functions used, with their C signatures from alsa/pcm.h and alsa/error.h.
struct Alsa {
    open: unsafe extern "C" fn(*mut PcmHandle, *const c_char, c_int, c_int) -> c_int,
    set_params:
        unsafe extern "C" fn(PcmHandle, c_int, c_int, c_uint, c_uint, c_int, c_uint) -> c_int,
    writei: unsafe extern "C" fn(PcmHandle, *const c_void, c_ulong) -> c_long,
    delay: unsafe extern "C" fn(PcmHandle, *mut c_long) -> c_int,
    recover: unsafe extern "C" fn(PcmHandle, c_int, c_int) -> c_int,
    drop: unsafe extern "C" fn(PcmHandle) -> c_int,
    prepare: unsafe extern "C" fn(PcmHandle) -> c_int,
    close: unsafe extern "C" fn(PcmHandle) -> c_int,
    strerror: unsafe extern "C" fn(c_int) -> *const c_char,
    /// Keeps the function pointers above valid.
    _library: libloading::Library,
}

impl Alsa {
    /// Loads the library and looks up the functions.
    fn load() -> Result<Alsa, AudioError> {
        // SAFETY: libasound's initialisers only set up the library's own state (no conflicting
        // global constructors); the library stays loaded as long as `Alsa` lives.
        let library =
            unsafe { libloading::Library::new(LIBRARY) }.map_err(|e| AudioError::Library {
                reason: e.to_string(),
            })?;
        /// The function `name` as a pointer of type `T`.
        ///
        /// # Safety
        /// `T` must be the C signature of `name`.
        unsafe fn get<T: Copy>(
            library: &libloading::Library,
            name: &'static str,
        ) -> Result<T, AudioError> {
            // SAFETY: the caller names the right type; the pointer is copied out of the
            // `Symbol` and used only while the library stays loaded (it is kept in `Alsa`).
            unsafe { library.get::<T>(name.as_bytes()) }
                .map(|s| *s)
                .map_err(|e| AudioError::Symbol {
                    symbol: name,
                    reason: e.to_string(),
                })
        }
        // SAFETY: each type below is the function's prototype in alsa/pcm.h or alsa/error.h
        // (enums as int, snd_pcm_uframes_t as unsigned long, snd_pcm_sframes_t as long).
        unsafe {
            Ok(Alsa {
                open: get(&library, "snd_pcm_open")?,
                set_params: get(&library, "snd_pcm_set_params")?,
                writei: get(&library, "snd_pcm_writei")?,
                delay: get(&library, "snd_pcm_delay")?,
                recover: get(&library, "snd_pcm_recover")?,
                drop: get(&library, "snd_pcm_drop")?,
                prepare: get(&library, "snd_pcm_prepare")?,
                close: get(&library, "snd_pcm_close")?,
                strerror: get(&library, "snd_strerror")?,
                _library: library,
            })
        }
    }

    /// ALSA's words for error code `err`.
    fn describe(&self, err: c_int) -> String {
        // SAFETY: snd_strerror takes any int and returns a static NUL-terminated string (or
        // null, checked).
        let text = unsafe { (self.strerror)(err) };
        if text.is_null() {
            return format!("error {err}");
        }
        // SAFETY: non-null, NUL-terminated and static (see above).
        unsafe { CStr::from_ptr(text) }
            .to_string_lossy()
            .into_owned()
    }
}

/// An open playback device, set up for one sample rate and channel count. Lives on the writer
/// thread only.
struct Device {
    alsa: Arc<Alsa>,
    pcm: PcmHandle,
    rate: u32,
    channels: u16,
}

impl Device {
    /// Opens `name` for interleaved 16-bit sound of `rate` and `channels`.
    fn open(alsa: Arc<Alsa>, name: &str, rate: u32, channels: u16) -> Result<Device, AudioError> {
        let c_name = CString::new(name).map_err(|_| AudioError::Open {
            device: name.to_owned(),
            reason: "a NUL in the name".into(),
        })?;
        let mut pcm: PcmHandle = std::ptr::null_mut();
        // SAFETY: `pcm` is a valid out pointer and `c_name` a NUL-terminated string, both live
        // for the call; mode 0 is a blocking open.
        let err = unsafe { (alsa.open)(&mut pcm, c_name.as_ptr(), SND_PCM_STREAM_PLAYBACK, 0) };
        if err < 0 || pcm.is_null() {
            return Err(AudioError::Open {
                device: name.to_owned(),
                reason: alsa.describe(err),
            });
        }
        // From here on `Drop` closes the handle.
        let device = Device {
            alsa,
            pcm,
            rate,
            channels,
        };
        // SAFETY: `pcm` was just opened; the arguments are plain values (resampling allowed).
        let err = unsafe {
            (device.alsa.set_params)(
                device.pcm,
                SND_PCM_FORMAT_S16,
                SND_PCM_ACCESS_RW_INTERLEAVED,
                c_uint::from(channels),
                rate,
                1,
                LATENCY_US,
            )
        };
        if err < 0 {
            return Err(AudioError::Format {
                rate,
                channels,
                reason: device.alsa.describe(err),
            });
        }
        Ok(device)
    }

    /// Drops what is queued and makes the device ready to play again from empty.
    fn restart(&mut self) -> Result<(), AudioError> {
        // SAFETY: `self.pcm` is open (closed only in `Drop`).
        let err = unsafe {
            (self.alsa.drop)(self.pcm);
            (self.alsa.prepare)(self.pcm)
        };
        if err < 0 {
            return Err(AudioError::Write(self.alsa.describe(err)));
        }
        Ok(())
    }

    /// Stops at once, dropping what is queued.
    fn halt(&mut self) {
        // SAFETY: `self.pcm` is open.
        unsafe { (self.alsa.drop)(self.pcm) };
    }

    /// Writes whole interleaved frames, blocking while the queue is full; recovers from an
    /// underrun or a suspend. Returns the frames taken.
    fn write(&mut self, samples: &[i16]) -> Result<u64, AudioError> {
        let channels = usize::from(self.channels.max(1));
        let frames = samples.len() / channels;
        let mut done = 0;
        while done < frames {
            let rest = &samples[done * channels..frames * channels];
            // SAFETY: `rest` holds `frames - done` whole frames of the format and channel count
            // the device was set up with, and outlives the call.
            let n = unsafe {
                (self.alsa.writei)(self.pcm, rest.as_ptr().cast(), (frames - done) as c_ulong)
            };
            if n >= 0 {
                done += n as usize;
                continue;
            }
            // SAFETY: `self.pcm` is open; silent = 1 (no message on stderr).
            let err = unsafe { (self.alsa.recover)(self.pcm, n as c_int, 1) };
            if err < 0 {
                return Err(AudioError::Write(self.alsa.describe(err)));
            }
        }
        Ok(done as u64)
    }

    /// Frames written but not heard yet (0 when ALSA cannot tell).
    fn delay(&mut self) -> u64 {
        let mut d: c_long = 0;
        // SAFETY: `self.pcm` is open and `d` a valid out pointer.
        let err = unsafe { (self.alsa.delay)(self.pcm, &mut d) };
        if err < 0 { 0 } else { d.max(0) as u64 }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: `self.pcm` is open and closed only here; nothing uses it afterwards.
        unsafe {
            (self.alsa.drop)(self.pcm);
            (self.alsa.close)(self.pcm);
        }
    }
}

/// What the UI thread asks of the writer thread; `run` numbers each start.
enum Command {
    Start { run: u64, pcm: Arc<Pcm>, from: i64 },
    Stop { run: u64 },
}

/// What the writer thread last said about a run.
#[derive(Debug, Clone, PartialEq)]
enum Report {
    /// Opening the device or filling its queue.
    Starting,
    /// Sample frame `frame` (from the run's start frame on) was being heard at `at`.
    Heard { frame: f64, at: Instant, rate: u32 },
    /// Stopped.
    Stopped,
    /// No sound: why.
    Failed(AudioError),
}

/// The writer thread's last report and the run it is about.
struct Shared {
    run: u64,
    report: Report,
}

fn lock(shared: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    // A panic on the writer thread leaves plain data behind: still readable.
    shared.lock().unwrap_or_else(|e| e.into_inner())
}

/// Sound out through ALSA's `device` (see the module comment).
pub struct AlsaSink {
    device: String,
    /// Commands to the writer thread (started at the first [`AudioSink::start`]).
    commands: Option<Sender<Command>>,
    shared: Arc<Mutex<Shared>>,
    /// The current run's number.
    run: u64,
    /// The position last handed out (it never goes back within a run).
    last: f64,
    /// Set when the thread could not be started.
    broken: Option<AudioError>,
}

impl AlsaSink {
    /// An output to ALSA's `device`; nothing is loaded or opened before the first start.
    pub fn new(device: &str) -> AlsaSink {
        AlsaSink {
            device: device.to_owned(),
            commands: None,
            shared: Arc::new(Mutex::new(Shared {
                run: 0,
                report: Report::Stopped,
            })),
            run: 0,
            last: f64::NEG_INFINITY,
            broken: None,
        }
    }

    /// The output to `FBAVIEW_AUDIO_DEVICE`, or to [`DEFAULT_DEVICE`].
    pub fn from_env() -> AlsaSink {
        let device = std::env::var("FBAVIEW_AUDIO_DEVICE")
            .ok()
            .filter(|d| !d.is_empty())
            .unwrap_or_else(|| DEFAULT_DEVICE.to_owned());
        AlsaSink::new(&device)
    }

    fn send(&mut self, command: Command) {
        if self.commands.is_none() && self.broken.is_none() {
            let (tx, rx) = channel();
            let shared = self.shared.clone();
            let device = self.device.clone();
            match std::thread::Builder::new()
                .name("fbaview-audio".into())
                .spawn(move || writer(&device, &rx, &shared))
            {
                Ok(_) => self.commands = Some(tx),
                Err(e) => self.broken = Some(AudioError::Thread(e.to_string())),
            }
        }
        if let Some(tx) = &self.commands {
            // A closed channel means the thread is gone (it panicked): report it.
            if tx.send(command).is_err() {
                self.commands = None;
                self.broken = Some(AudioError::Thread("the audio thread stopped".into()));
            }
        }
    }
}

impl AudioSink for AlsaSink {
    fn start(&mut self, pcm: Arc<Pcm>, from: i64) {
        self.run += 1;
        self.last = f64::NEG_INFINITY;
        let run = self.run;
        *lock(&self.shared) = Shared {
            run,
            report: Report::Starting,
        };
        self.send(Command::Start { run, pcm, from });
    }

    fn stop(&mut self) {
        if self.commands.is_some() {
            self.send(Command::Stop { run: self.run });
        }
    }

    fn position(&mut self) -> Result<Option<f64>, AudioError> {
        if let Some(e) = &self.broken {
            return Err(e.clone());
        }
        let shared = lock(&self.shared);
        if shared.run != self.run {
            return Ok(None);
        }
        match &shared.report {
            Report::Starting | Report::Stopped => Ok(None),
            Report::Failed(e) => Err(e.clone()),
            Report::Heard { frame, at, rate } => {
                // Between two reports the device plays on at its rate; at most two chunks
                // ahead of the last report (a stalled thread does not run the clock away).
                let rate = f64::from(*rate);
                let ahead = (at.elapsed().as_secs_f64() * rate).min(2.0 * chunk_frames(rate));
                let p = (frame + ahead).max(self.last);
                self.last = p;
                Ok(Some(p))
            }
        }
    }
}

/// Frames written at a time: 10 ms.
fn chunk_frames(rate: f64) -> f64 {
    (rate / 100.0).max(64.0).floor()
}

/// The writer thread: runs commands until the sink is dropped.
fn writer(name: &str, commands: &Receiver<Command>, shared: &Mutex<Shared>) {
    let report = |run: u64, report: Report| {
        let mut s = lock(shared);
        // A report about an older run than the one asked for is stale.
        if s.run == run {
            s.report = report;
        }
    };
    let mut alsa: Option<Result<Arc<Alsa>, AudioError>> = None;
    let mut device: Option<Device> = None;
    let mut next: Option<Command> = None;
    loop {
        let command = match next.take() {
            Some(c) => c,
            None => match commands.recv() {
                Ok(c) => c,
                Err(_) => return,
            },
        };
        let (run, pcm, from) = match command {
            Command::Stop { run } => {
                if let Some(d) = &mut device {
                    d.halt();
                }
                report(run, Report::Stopped);
                continue;
            }
            Command::Start { run, pcm, from } => (run, pcm, from),
        };
        let library = alsa.get_or_insert_with(|| Alsa::load().map(Arc::new));
        let library = match library {
            Ok(l) => l.clone(),
            Err(e) => {
                report(run, Report::Failed(e.clone()));
                continue;
            }
        };
        // The device is kept open between runs; a new format opens it again.
        if device
            .as_ref()
            .is_some_and(|d| (d.rate, d.channels) != (pcm.rate, pcm.channels))
        {
            device = None;
        }
        if device.is_none() {
            match Device::open(library, name, pcm.rate, pcm.channels) {
                Ok(d) => device = Some(d),
                Err(e) => {
                    report(run, Report::Failed(e));
                    continue;
                }
            }
        }
        let Some(d) = device.as_mut() else { continue };
        if let Err(e) = d.restart() {
            device = None;
            report(run, Report::Failed(e));
            continue;
        }
        match feed(d, &pcm, from, run, commands, &report) {
            Ok(Some(c)) => next = Some(c),
            Ok(None) => return,
            Err(e) => {
                device = None;
                report(run, Report::Failed(e));
            }
        }
    }
}

/// Plays `pcm` from frame `from` (silence outside it) until a command comes (returned) or the
/// sink is gone (`None`), reporting the frame heard after each chunk.
fn feed(
    d: &mut Device,
    pcm: &Pcm,
    from: i64,
    run: u64,
    commands: &Receiver<Command>,
    report: &impl Fn(u64, Report),
) -> Result<Option<Command>, AudioError> {
    let channels = usize::from(pcm.channels.max(1));
    let chunk = chunk_frames(f64::from(pcm.rate)) as usize;
    let total = pcm.frames() as i64;
    let mut buffer = vec![0i16; chunk * channels];
    let mut cursor = from;
    let mut written: u64 = 0;
    let began = Instant::now();
    let rate = f64::from(pcm.rate.max(1));
    let queue = 2.0 * f64::from(LATENCY_US) / 1e6 * rate;
    loop {
        match commands.try_recv() {
            Ok(c) => return Ok(Some(c)),
            Err(TryRecvError::Disconnected) => return Ok(None),
            Err(TryRecvError::Empty) => {}
        }
        fill(&mut buffer, pcm, cursor, total, channels);
        let n = d.write(&buffer)?;
        written += n;
        cursor += n as i64;
        // A device that takes sound faster than it plays (ALSA's "null" takes it at once) is
        // held to about real time: at most 1 % fast (far beyond any real clock's error) plus
        // the queue, a chunk's time of sleep at a time.
        let allowed = began.elapsed().as_secs_f64() * rate * 1.01 + queue;
        if written as f64 > allowed {
            let wait = ((written as f64 - allowed) / rate).min(0.01);
            std::thread::sleep(std::time::Duration::from_secs_f64(wait));
        }
        let heard = written.saturating_sub(d.delay());
        report(
            run,
            Report::Heard {
                frame: from as f64 + heard as f64,
                at: Instant::now(),
                rate: pcm.rate,
            },
        );
    }
}

/// Fills `buffer` with the frames of `pcm` from `cursor` on, silence where there are none.
fn fill(buffer: &mut [i16], pcm: &Pcm, cursor: i64, total: i64, channels: usize) {
    for (k, frame) in buffer.chunks_exact_mut(channels).enumerate() {
        let i = cursor + k as i64;
        if (0..total).contains(&i) {
            let at = i as usize * channels;
            frame.copy_from_slice(&pcm.samples[at..at + channels]);
        } else {
            frame.fill(0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(frames: usize, channels: u16) -> Pcm {
        Pcm {
            rate: 8000,
            channels,
            samples: (0..frames * usize::from(channels))
                .map(|i| i as i16)
                .collect(),
        }
    }

    #[test]
    fn chunks_take_the_samples_in_range_and_silence_around_them() {
        let pcm = ramp(4, 2);
        let mut b = vec![7i16; 8];
        fill(&mut b, &pcm, -2, 4, 2);
        assert_eq!(b, [0, 0, 0, 0, 0, 1, 2, 3]);
        fill(&mut b, &pcm, 3, 4, 2);
        assert_eq!(b, [6, 7, 0, 0, 0, 0, 0, 0]);
    }

    #[test]
    fn errors_say_what_is_missing() {
        let e = AudioError::Open {
            device: "default".into(),
            reason: "No such file or directory".into(),
        };
        assert_eq!(
            e.to_string(),
            "cannot open the sound device \"default\": No such file or directory"
        );
        let e = AudioError::Library {
            reason: "not found".into(),
        };
        assert!(e.to_string().contains("libasound.so.2"), "{e}");
    }

    /// Waits (at most 10 s) for the sink to report something other than "starting".
    fn settle(sink: &mut AlsaSink) -> Result<Option<f64>, AudioError> {
        let deadline = Instant::now() + std::time::Duration::from_secs(10);
        loop {
            let p = sink.position();
            if !matches!(p, Ok(None)) || Instant::now() > deadline {
                return p;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }

    /// Where libasound is installed, the real path runs against ALSA's "null" device (which
    /// takes sound as fast as it is written and plays it nowhere: the writer holds it to about
    /// real time); without the library the error names it.
    #[test]
    fn plays_to_the_null_device_or_says_what_is_missing() {
        let mut sink = AlsaSink::new("null");
        sink.start(Arc::new(ramp(800, 1)), 400);
        match settle(&mut sink) {
            Err(e @ (AudioError::Library { .. } | AudioError::Open { .. })) => {
                eprintln!("no ALSA null device here ({e}): the real path is not exercised");
                return;
            }
            Err(e) => panic!("the null device: {e}"),
            Ok(None) => panic!("the null device never reported"),
            Ok(Some(p)) => assert!(p >= 400.0, "{p}"),
        }
        // Positions only go forward within a run, from its start frame.
        let a = sink.position().unwrap().unwrap();
        let b = sink.position().unwrap().unwrap();
        assert!(b >= a && a >= 400.0, "{a} {b}");
        // A new run reports from its own start frame, never the old run's position.
        sink.start(Arc::new(ramp(800, 2)), -100);
        let p = settle(&mut sink).unwrap().unwrap();
        assert!(p >= -100.0, "{p}");
        sink.stop();
        let deadline = Instant::now() + std::time::Duration::from_secs(10);
        while sink.position() != Ok(None) && Instant::now() < deadline {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert_eq!(sink.position(), Ok(None), "stopped");
    }

    /// A device name ALSA does not know is an open error with ALSA's words, not a panic.
    #[test]
    fn an_unknown_device_is_an_open_error() {
        let mut sink = AlsaSink::new("fbaview-no-such-device");
        sink.start(Arc::new(ramp(80, 1)), 0);
        match settle(&mut sink) {
            Err(AudioError::Library { .. }) => {}
            Err(AudioError::Open { device, reason }) => {
                assert_eq!(device, "fbaview-no-such-device");
                assert!(!reason.is_empty());
            }
            other => panic!("{other:?}"),
        }
    }
}
