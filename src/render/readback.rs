//! Copying a rendered RGBA8 texture into CPU memory: a `MAP_READ` buffer kept between frames,
//! rows padded to wgpu's 256-byte copy alignment, unpadded into an [`image::RgbaImage`].

use std::sync::mpsc;
use std::time::Duration;

use image::RgbaImage;

use super::RenderError;

/// Bytes per pixel of the RGBA8 formats read back.
const BYTES_PER_PIXEL: u32 = 4;

/// How long to wait for the map callback once the GPU is idle.
const MAP_TIMEOUT: Duration = Duration::from_secs(10);

/// A read-back buffer for `width × height` RGBA8 images.
pub struct Readback {
    buffer: wgpu::Buffer,
    width: u32,
    height: u32,
    padded_row: u32,
}

/// Row pitch of a copy of `width` RGBA8 pixels: rounded up to
/// [`wgpu::COPY_BYTES_PER_ROW_ALIGNMENT`].
pub fn padded_bytes_per_row(width: u32) -> u32 {
    let unpadded = width * BYTES_PER_PIXEL;
    unpadded.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

/// Copies `height` rows of `width` RGBA8 pixels out of `padded` (rows `padded_row` bytes
/// apart) into the tightly packed `out`.
pub fn unpad_rows(padded: &[u8], padded_row: usize, width: u32, height: u32, out: &mut [u8]) {
    let row = (width * BYTES_PER_PIXEL) as usize;
    for (dst, src) in out
        .chunks_exact_mut(row)
        .zip(padded.chunks(padded_row))
        .take(height as usize)
    {
        dst.copy_from_slice(&src[..row]);
    }
}

impl Readback {
    /// A buffer for images of `width × height`.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let padded_row = padded_bytes_per_row(width);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            buffer,
            width,
            height,
            padded_row,
        }
    }

    /// Records the copy of `texture` (RGBA8, this size, `COPY_SRC`) into the buffer.
    pub fn encode_copy(&self, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Waits for the submitted copy and unpads it into `image` (resized if its size differs).
    pub fn read_into(
        &self,
        device: &wgpu::Device,
        image: &mut RgbaImage,
    ) -> Result<(), RenderError> {
        let pending = self.request();
        self.wait_into(device, &pending, image)
    }

    /// Waits for the read `pending` asked for and unpads it into `image`.
    pub fn wait_into(
        &self,
        device: &wgpu::Device,
        pending: &PendingRead,
        image: &mut RgbaImage,
    ) -> Result<(), RenderError> {
        device.poll(wgpu::PollType::wait_indefinitely())?;
        // On a device shared between threads, another thread's poll may have taken our
        // callback and be about to run it, so the result can arrive just after our poll.
        match pending.done.recv_timeout(MAP_TIMEOUT) {
            Ok(result) => self.finish(result, image),
            Err(_) => Err(RenderError::Readback("the buffer was not mapped".into())),
        }
    }

    /// Asks for the buffer to be mapped once the submitted copy is done, without waiting: a
    /// page cannot block on the GPU (issue #18), so it polls with [`Readback::try_read_into`]
    /// between turns of its event loop.
    pub fn request(&self) -> PendingRead {
        let (tx, done) = mpsc::channel();
        self.buffer
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |result| {
                // The receiver lives in the PendingRead; a failed send only means it is gone.
                let _ = tx.send(result);
            });
        PendingRead { done }
    }

    /// Polls the device once; when the read `pending` asked for is mapped, unpads it into
    /// `image` and returns `Some`. `None`: not yet, call again later.
    pub fn try_read_into(
        &self,
        device: &wgpu::Device,
        pending: &PendingRead,
        image: &mut RgbaImage,
    ) -> Option<Result<(), RenderError>> {
        if let Err(e) = device.poll(wgpu::PollType::Poll) {
            return Some(Err(e.into()));
        }
        match pending.done.try_recv() {
            Ok(result) => Some(self.finish(result, image)),
            Err(mpsc::TryRecvError::Empty) => None,
            Err(mpsc::TryRecvError::Disconnected) => Some(Err(RenderError::Readback(
                "the buffer was not mapped".into(),
            ))),
        }
    }

    /// Unpads the mapped buffer into `image` and unmaps it.
    fn finish(
        &self,
        mapped: Result<(), wgpu::BufferAsyncError>,
        image: &mut RgbaImage,
    ) -> Result<(), RenderError> {
        mapped.map_err(|e| RenderError::Readback(e.to_string()))?;
        if image.dimensions() != (self.width, self.height) {
            *image = RgbaImage::new(self.width, self.height);
        }
        let slice = self.buffer.slice(..);
        let result = slice
            .get_mapped_range()
            .map(|data| {
                unpad_rows(
                    &data,
                    self.padded_row as usize,
                    self.width,
                    self.height,
                    image,
                )
            })
            .map_err(|e| RenderError::Readback(e.to_string()));
        self.buffer.unmap();
        result
    }
}

/// A read asked for by [`Readback::request`]: answered when the GPU has copied the frame.
pub struct PendingRead {
    done: mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_padded_to_256_bytes() {
        assert_eq!(padded_bytes_per_row(64), 256);
        assert_eq!(padded_bytes_per_row(65), 512);
        assert_eq!(padded_bytes_per_row(150), 768);
        assert_eq!(padded_bytes_per_row(640), 2560);
    }

    #[test]
    fn unpadding_drops_the_row_tails() {
        let (w, h) = (3u32, 2u32);
        let pitch = 16;
        let mut padded = vec![0xEEu8; pitch * h as usize];
        for y in 0..h as usize {
            for x in 0..(w * 4) as usize {
                padded[y * pitch + x] = (y * 100 + x) as u8;
            }
        }
        let mut out = vec![0u8; (w * h * 4) as usize];
        unpad_rows(&padded, pitch, w, h, &mut out);
        assert_eq!(&out[..12], &(0..12).collect::<Vec<u8>>()[..]);
        assert_eq!(&out[12..], &(100..112).collect::<Vec<u8>>()[..]);
    }
}
