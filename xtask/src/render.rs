//! Check renders: an orthographic, z-buffered, flat-shaded rasteriser of triangles with markers
//! for joints and feature points, written as PNG (no GPU, no image crate: the PNG is stored
//! with a zlib stream from `flate2`). For looking at the avatar, not for the viewer.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use glam::Vec3;

/// An orthographic view: `toward` points from the scene to the viewer.
#[derive(Debug, Clone, Copy)]
pub struct View {
    pub name: &'static str,
    pub right: Vec3,
    pub up: Vec3,
    pub toward: Vec3,
    /// Centre of the picture (world).
    pub centre: Vec3,
    /// Half the picture height in metres.
    pub half_height: f32,
    /// Leave out triangles lying wholly at x > this (a cut through the figure).
    pub clip_x: Option<f32>,
}

/// Triangles with one colour.
pub struct Layer<'a> {
    pub positions: &'a [Vec3],
    pub triangles: &'a [[u32; 3]],
    pub colour: [u8; 3],
}

/// An RGB picture with its depth buffer.
pub struct Picture {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
    depth: Vec<f32>,
    view: View,
}

impl Picture {
    /// Renders the layers.
    pub fn new(view: View, w: usize, h: usize, layers: &[Layer]) -> Picture {
        let mut pic = Picture {
            w,
            h,
            rgb: vec![235; w * h * 3],
            depth: vec![f32::NEG_INFINITY; w * h],
            view,
        };
        let light = (view.toward + view.up * 0.6 + view.right * 0.3).normalize();
        for layer in layers {
            for t in layer.triangles {
                let p = t.map(|i| layer.positions[i as usize]);
                if view.clip_x.is_some_and(|c| p.iter().all(|q| q.x > c)) {
                    continue;
                }
                let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
                let shade = 0.3 + 0.7 * n.dot(light).abs();
                let c = layer
                    .colour
                    .map(|c| (f32::from(c) * shade).min(255.0) as u8);
                pic.triangle(p.map(|q| pic.project(q)), c);
            }
        }
        pic
    }

    /// Screen position (pixels) and depth (larger is nearer).
    fn project(&self, p: Vec3) -> Vec3 {
        let v = &self.view;
        let d = p - v.centre;
        let scale = self.h as f32 * 0.5 / v.half_height;
        Vec3::new(
            self.w as f32 * 0.5 + d.dot(v.right) * scale,
            self.h as f32 * 0.5 - d.dot(v.up) * scale,
            d.dot(v.toward),
        )
    }

    fn triangle(&mut self, s: [Vec3; 3], c: [u8; 3]) {
        let area = (s[1].x - s[0].x) * (s[2].y - s[0].y) - (s[2].x - s[0].x) * (s[1].y - s[0].y);
        if area.abs() < 1e-12 {
            return;
        }
        let x0 = s
            .iter()
            .map(|p| p.x)
            .fold(f32::INFINITY, f32::min)
            .floor()
            .max(0.0) as usize;
        let x1 = s
            .iter()
            .map(|p| p.x)
            .fold(f32::NEG_INFINITY, f32::max)
            .ceil();
        let y0 = s
            .iter()
            .map(|p| p.y)
            .fold(f32::INFINITY, f32::min)
            .floor()
            .max(0.0) as usize;
        let y1 = s
            .iter()
            .map(|p| p.y)
            .fold(f32::NEG_INFINITY, f32::max)
            .ceil();
        let x1 = (x1.max(0.0) as usize).min(self.w);
        let y1 = (y1.max(0.0) as usize).min(self.h);
        for y in y0..y1 {
            for x in x0..x1 {
                let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                let e = |a: Vec3, b: Vec3| (b.x - a.x) * (py - a.y) - (px - a.x) * (b.y - a.y);
                let w0 = e(s[1], s[2]) / area;
                let w1 = e(s[2], s[0]) / area;
                let w2 = e(s[0], s[1]) / area;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * s[0].z + w1 * s[1].z + w2 * s[2].z;
                let k = y * self.w + x;
                if z > self.depth[k] {
                    self.depth[k] = z;
                    self.rgb[k * 3..k * 3 + 3].copy_from_slice(&c);
                }
            }
        }
    }

    /// True when `p` is not behind the rendered surface at its pixel by more than `tolerance`
    /// (metres); points outside the picture count as hidden.
    pub fn visible(&self, p: Vec3, tolerance: f32) -> bool {
        let s = self.project(p);
        if s.x < 0.0 || s.y < 0.0 || s.x >= self.w as f32 || s.y >= self.h as f32 {
            return false;
        }
        s.z >= self.depth[s.y as usize * self.w + s.x as usize] - tolerance
    }

    /// A filled square marker, drawn over everything (hidden markers are drawn hollow).
    pub fn marker(&mut self, p: Vec3, colour: [u8; 3], radius: i32) {
        let s = self.project(p);
        let (cx, cy) = (s.x as i32, s.y as i32);
        let visible = {
            let (x, y) = (
                cx.clamp(0, self.w as i32 - 1),
                cy.clamp(0, self.h as i32 - 1),
            );
            s.z >= self.depth[y as usize * self.w + x as usize] - 0.004
        };
        for dy in -radius..=radius {
            for dx in -radius..=radius {
                let edge = dx.abs() == radius || dy.abs() == radius;
                if !visible && !edge {
                    continue;
                }
                let (x, y) = (cx + dx, cy + dy);
                if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
                    let k = (y as usize * self.w + x as usize) * 3;
                    self.rgb[k..k + 3].copy_from_slice(&colour);
                }
            }
        }
    }

    /// A horizontal line at world height `y` (for the ground), in the picture's plane.
    pub fn hline(&mut self, y: f32, colour: [u8; 3]) {
        let s = self.project(self.view.centre + self.view.up * (y - self.view.centre.y));
        let row = s.y as i32;
        if row >= 0 && (row as usize) < self.h {
            for x in 0..self.w {
                let k = (row as usize * self.w + x) * 3;
                self.rgb[k..k + 3].copy_from_slice(&colour);
            }
        }
    }

    /// Writes the picture as an 8-bit RGB PNG.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        let mut raw = Vec::with_capacity((self.w * 3 + 1) * self.h);
        for row in self.rgb.chunks(self.w * 3) {
            raw.push(0); // filter: none
            raw.extend_from_slice(row);
        }
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&raw)?;
        let idat = z.finish()?;
        let mut ihdr = Vec::new();
        ihdr.extend_from_slice(&(self.w as u32).to_be_bytes());
        ihdr.extend_from_slice(&(self.h as u32).to_be_bytes());
        ihdr.extend_from_slice(&[8, 2, 0, 0, 0]); // 8 bits, RGB, deflate, no filter, no interlace
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        for (kind, data) in [(b"IHDR", &ihdr), (b"IDAT", &idat), (b"IEND", &Vec::new())] {
            png.extend_from_slice(&(data.len() as u32).to_be_bytes());
            let mut crc = flate2::Crc::new();
            crc.update(kind);
            crc.update(data);
            png.extend_from_slice(kind);
            png.extend_from_slice(data);
            png.extend_from_slice(&crc.sum().to_be_bytes());
        }
        std::fs::write(path, png).with_context(|| format!("writing {}", path.display()))
    }
}
