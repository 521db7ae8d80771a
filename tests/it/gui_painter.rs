//! The window's egui painter (`ui::gui_painter`) against egui-wgpu's renderer, the reference:
//! the same tessellated UI (text, filled and stroked shapes, a partial font-atlas update, a
//! clipped region) drawn by both on the headless adapter must give the same pixels within
//! rounding. egui-wgpu runs with dithering off (our painter does not dither).

use egui::{Color32, Pos2, Rect, Stroke, vec2};
use fbaview::render::Gpu;
use fbaview::render::readback::Readback;
use fbaview::render::targets::texture_2d;
use fbaview::ui::{GuiPainter, Screen};
use image::RgbaImage;

const W: u32 = 320;
const H: u32 = 200;
const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// A few frames of a small UI; the last frame's primitives and every texture delta on the way.
fn ui_frames() -> (Vec<egui::ClippedPrimitive>, Vec<egui::TexturesDelta>, f32) {
    let ctx = egui::Context::default();
    let mut deltas = Vec::new();
    let mut last = Vec::new();
    let ppp = 1.0;
    for i in 0..3 {
        let input = egui::RawInput {
            screen_rect: Some(Rect::from_min_size(Pos2::ZERO, vec2(W as f32, H as f32))),
            ..Default::default()
        };
        let out = ctx.run_ui(input, |ui| {
            ui.heading("fbaview");
            ui.label(format!("frame {i}: the quick brown fox"));
            let mut on = true;
            ui.checkbox(&mut on, "Grid");
            let painter = ui.painter();
            painter.circle_filled(Pos2::new(250.0, 60.0), 30.0, Color32::from_rgb(200, 80, 40));
            painter.rect_stroke(
                Rect::from_min_size(Pos2::new(200.0, 110.0), vec2(100.0, 60.0)),
                6.0,
                Stroke::new(2.0, Color32::LIGHT_BLUE),
                egui::StrokeKind::Inside,
            );
            // Clipped: half of this circle is outside the clip rectangle.
            painter
                .with_clip_rect(Rect::from_min_max(
                    Pos2::new(0.0, 150.0),
                    Pos2::new(60.0, 200.0),
                ))
                .circle_filled(
                    Pos2::new(60.0, 175.0),
                    20.0,
                    Color32::from_rgba_unmultiplied(40, 200, 90, 160),
                );
        });
        deltas.push(out.textures_delta);
        last = ctx.tessellate(out.shapes, ppp);
    }
    (last, deltas, ppp)
}

fn target(device: &wgpu::Device) -> (wgpu::Texture, wgpu::TextureView) {
    let t = texture_2d(
        device,
        "gui test",
        (W, H),
        1,
        FORMAT,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let v = t.create_view(&wgpu::TextureViewDescriptor::default());
    (t, v)
}

fn pass<'a>(
    encoder: &'a mut wgpu::CommandEncoder,
    view: &'a wgpu::TextureView,
) -> wgpu::RenderPass<'static> {
    encoder
        .begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("gui test"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 0.1,
                        g: 0.1,
                        b: 0.12,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            ..Default::default()
        })
        .forget_lifetime()
}

fn read(gpu: &Gpu, texture: &wgpu::Texture) -> RgbaImage {
    let readback = Readback::new(gpu.device(), W, H);
    let mut encoder = gpu.device().create_command_encoder(&Default::default());
    readback.encode_copy(&mut encoder, texture);
    gpu.queue().submit([encoder.finish()]);
    let mut img = RgbaImage::new(W, H);
    readback
        .read_into(gpu.device(), &mut img)
        .expect("read back");
    img
}

#[test]
fn our_painter_matches_egui_wgpu() {
    let gpu = match Gpu::headless() {
        Ok(g) => g,
        Err(e) => panic!("a GPU adapter (scripts/test installs lavapipe): {e}"),
    };
    let (device, queue) = (gpu.device(), gpu.queue());
    let (jobs, mut deltas, ppp) = ui_frames();

    let mut ours = GuiPainter::new(device, FORMAT);
    let (ours_tex, ours_view) = target(device);
    let mut theirs = egui_wgpu::Renderer::new(
        device,
        FORMAT,
        egui_wgpu::RendererOptions {
            dithering: false,
            ..Default::default()
        },
    );
    let (theirs_tex, theirs_view) = target(device);
    // Applied, and drained as egui requires.
    for d in &mut deltas {
        for (id, list) in d.set.drain() {
            for delta in &list {
                ours.update_texture(device, queue, id, delta);
                theirs.update_texture(device, queue, id, delta);
            }
        }
        d.free.clear();
    }
    let screen = Screen {
        size_in_pixels: [W, H],
        pixels_per_point: ppp,
    };
    let descriptor = egui_wgpu::ScreenDescriptor {
        size_in_pixels: [W, H],
        pixels_per_point: ppp,
    };
    let mut encoder = device.create_command_encoder(&Default::default());
    ours.prepare(device, queue, &jobs, screen);
    {
        let mut p = pass(&mut encoder, &ours_view);
        ours.paint(&mut p);
    }
    let extra = theirs.update_buffers(device, queue, &mut encoder, &jobs, &descriptor);
    {
        let mut p = pass(&mut encoder, &theirs_view);
        theirs.render(&mut p, &jobs, &descriptor);
    }
    queue.submit(extra.into_iter().chain([encoder.finish()]));

    let a = read(&gpu, &ours_tex);
    let b = read(&gpu, &theirs_tex);
    let background = *a.get_pixel(W - 1, 0);
    let drawn = a.pixels().filter(|p| **p != background).count();
    assert!(drawn > 3000, "only {drawn} pixels drawn");
    let (mut worst, mut differing) = (0u8, 0usize);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let d =
            p.0.iter()
                .zip(q.0)
                .map(|(x, y)| x.abs_diff(y))
                .max()
                .unwrap_or(0);
        worst = worst.max(d);
        differing += usize::from(d > 1);
    }
    assert!(
        worst <= 2 && differing < 20,
        "largest channel difference {worst}, {differing} pixels differ by more than 1"
    );
    // The clip rectangle holds: nothing of the clipped circle right of x = 60.
    let green = |x: u32, y: u32| {
        let p = a.get_pixel(x, y);
        p[1] > p[0].saturating_add(40)
    };
    assert!(
        green(50, 175),
        "the clipped circle inside its clip rectangle"
    );
    assert!(
        !green(70, 175),
        "the clipped circle outside its clip rectangle"
    );
}
