//! Presents the window's frames on a thread of their own, so that the next frame is laid out,
//! recorded and rendered while this one reaches the screen.
//!
//! On a software adapter `present` is long and blocking: Mesa's WSI waits until the frame's
//! commands have executed, then copies the image to the window system (under Xvfb, through the
//! X socket: about 4 ms at 1280×720). On the UI thread that wait serialised everything: egui's
//! layout, the rasteriser's work and the copy followed one another, with one of the two cores
//! idle most of the time. With the [`Presenter`] the UI thread submits frame N+1 into the
//! offscreen frame while frame N is presented, and waits only before it acquires the surface
//! again (wgpu hands out one surface image at a time). Frames stay in order: one is in flight
//! at most.

use std::sync::mpsc;
use std::thread::JoinHandle;

/// A thread that presents [`wgpu::SurfaceTexture`]s, one at a time.
pub struct Presenter {
    frames: Option<mpsc::SyncSender<wgpu::SurfaceTexture>>,
    presented: mpsc::Receiver<()>,
    /// A frame was handed over and its present has not been seen to return.
    in_flight: bool,
    queue: wgpu::Queue,
    thread: Option<JoinHandle<()>>,
}

impl Presenter {
    /// Starts the thread. Without one (the system refused a thread) frames are presented on
    /// the caller's thread.
    pub fn new(queue: &wgpu::Queue) -> Self {
        let (frames, inbox) = mpsc::sync_channel::<wgpu::SurfaceTexture>(1);
        let (done, presented) = mpsc::sync_channel::<()>(1);
        let q = queue.clone();
        let thread = std::thread::Builder::new()
            .name("fbaview present".into())
            .spawn(move || {
                while let Ok(frame) = inbox.recv() {
                    q.present(frame);
                    if done.send(()).is_err() {
                        break;
                    }
                }
            })
            .ok();
        Presenter {
            frames: thread.is_some().then_some(frames),
            presented,
            in_flight: false,
            queue: queue.clone(),
            thread,
        }
    }

    /// Blocks until the frame handed over last has been presented (at once when none is in
    /// flight). Call it before acquiring the surface and before reconfiguring it.
    pub fn wait(&mut self) {
        if std::mem::take(&mut self.in_flight) {
            // An error means the thread has gone (it panicked): nothing is in flight then.
            let _ = self.presented.recv();
        }
    }

    /// Presents `frame` on the thread (after the one before it) and returns at once.
    pub fn present(&mut self, frame: wgpu::SurfaceTexture) {
        self.wait();
        let Some(frames) = &self.frames else {
            self.queue.present(frame);
            return;
        };
        match frames.send(frame) {
            Ok(()) => self.in_flight = true,
            Err(mpsc::SendError(frame)) => {
                // The thread has gone: present here from now on.
                self.frames = None;
                self.queue.present(frame);
            }
        }
    }
}

impl Drop for Presenter {
    fn drop(&mut self) {
        self.wait();
        self.frames = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
