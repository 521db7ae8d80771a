//! A vertex buffer of per-instance data that is rewritten every frame and grows (doubling)
//! only when a frame needs more room than any before it.

use bytemuck::Pod;

/// Growable instance buffer for one overlay kind.
pub(crate) struct InstanceBuffer {
    label: &'static str,
    buffer: wgpu::Buffer,
    capacity: u64,
    len: u32,
}

impl InstanceBuffer {
    pub(crate) fn new(device: &wgpu::Device, label: &'static str, capacity: u64) -> Self {
        Self {
            label,
            buffer: create(device, label, capacity),
            capacity,
            len: 0,
        }
    }

    /// Replaces the contents with `items` (number of instances recorded for [`Self::len`]).
    pub(crate) fn write<T: Pod>(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        items: &[T],
    ) {
        let bytes: &[u8] = bytemuck::cast_slice(items);
        let needed = bytes.len() as u64;
        if needed > self.capacity {
            self.capacity = needed.next_power_of_two();
            self.buffer = create(device, self.label, self.capacity);
        }
        if !bytes.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
        self.len = u32::try_from(items.len()).unwrap_or(u32::MAX);
    }

    /// Instances written by the last [`Self::write`].
    pub(crate) fn len(&self) -> u32 {
        self.len
    }

    /// The buffer (never empty: capacity is at least one instance).
    pub(crate) fn buffer(&self) -> &wgpu::Buffer {
        &self.buffer
    }
}

fn create(device: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}
