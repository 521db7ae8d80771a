// egui's triangles (src/ui/gui_painter.rs): positions in points, premultiplied sRGB vertex
// colours, one texture per draw; drawn into a gamma-space (non-sRGB) target with premultiplied
// alpha blending, as egui expects. No branches: llvmpipe runs both sides of a branch under a
// mask, so a shader that offers several paths pays for all of them on every pixel.

struct Screen {
    // Width and height in points.
    size: vec2<f32>,
    // WebGL2 binds uniforms in whole 16-byte rows (the buffer is 16 bytes).
    _pad: vec2<f32>,
}

@group(0) @binding(0) var<uniform> screen: Screen;
@group(1) @binding(0) var gui_texture: texture_2d<f32>;
@group(1) @binding(1) var gui_sampler: sampler;

struct VertexIn {
    @location(0) pos: vec2<f32>,
    @location(1) uv: vec2<f32>,
    // Unorm8x4: premultiplied sRGB, 0..1.
    @location(2) color: vec4<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) color: vec4<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = vec4<f32>(
        2.0 * v.pos.x / screen.size.x - 1.0,
        1.0 - 2.0 * v.pos.y / screen.size.y,
        0.0,
        1.0,
    );
    out.uv = v.uv;
    out.color = v.color;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return in.color * textureSample(gui_texture, gui_sampler, in.uv);
}

// The sRGB encoding of linear `c` (IEC 61966-2-1), without branches.
fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let low = c * 12.92;
    let high = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(high, low, c <= vec3<f32>(0.0031308));
}

// For a texture stored sRGB-encoded whose sampling decodes it (the 3D view in a web build, where
// WebGL2 cannot copy an sRGB image into a linear one): encoded again, as egui blends in gamma
// space. A pipeline of its own, so fs_main stays branch-free.
@fragment
fn fs_srgb(in: VertexOut) -> @location(0) vec4<f32> {
    let t = textureSample(gui_texture, gui_sampler, in.uv);
    return in.color * vec4<f32>(srgb_encode(t.rgb), t.a);
}
