// Points as screen-space discs of a given pixel diameter (src/render/points.rs).
// One instance per point, six vertices (a quad) per instance; the disc edge is antialiased
// through alpha-to-coverage.

struct PointIn {
    @builtin(vertex_index) corner: u32,
    @location(0) position: vec3<f32>,
    @location(1) size: f32,
    @location(2) color: vec4<f32>,
}

struct PointOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
    // Offset from the disc centre in pixels, and the radius in pixels.
    @location(1) local: vec2<f32>,
    @location(2) radius: f32,
}

@vertex
fn vs_main(p: PointIn) -> PointOut {
    var out: PointOut;
    out.color = p.color;
    out.radius = max(p.size, 0.0) * 0.5;
    let clip = globals.view_proj * vec4<f32>(p.position, 1.0);
    if clip.z < 0.0 {
        out.clip = vec4<f32>(0.0, 0.0, 2.0, 1.0); // in front of the near plane: clipped
        return out;
    }
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(-1.0, 1.0),
        vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
    );
    // One pixel of slack around the disc for the antialiased edge.
    out.local = corners[p.corner % 6u] * (out.radius + 1.0);
    // Clip space has +y up, like `local`.
    out.clip = offset_clip_px(clip, out.local);
    return out;
}

@fragment
fn fs_main(in: PointOut) -> @location(0) vec4<f32> {
    let coverage = clamp(in.radius + 0.5 - length(in.local), 0.0, 1.0);
    if coverage <= 0.0 {
        discard;
    }
    return vec4<f32>(in.color.rgb, in.color.a * coverage);
}
