// Line segments as screen-space quads of a given pixel width (src/render/lines.rs).
// One instance per segment, six vertices (two triangles) per instance.

struct SegmentIn {
    @builtin(vertex_index) corner: u32,
    @location(0) a: vec3<f32>,
    @location(1) width: f32,
    @location(2) b: vec3<f32>,
    @location(3) color: vec4<f32>,
}

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
}

@vertex
fn vs_main(s: SegmentIn) -> LineOut {
    var out: LineOut;
    out.color = s.color;
    var ca = globals.view_proj * vec4<f32>(s.a, 1.0);
    var cb = globals.view_proj * vec4<f32>(s.b, 1.0);
    // Clip the segment at the near plane (z = 0 in wgpu clip space), so both ends have w > 0
    // and the screen-space expansion stays valid.
    if ca.z < 0.0 && cb.z < 0.0 {
        out.clip = vec4<f32>(0.0, 0.0, 2.0, 1.0); // beyond the far plane: clipped
        return out;
    }
    if ca.z < 0.0 {
        ca = mix(ca, cb, ca.z / (ca.z - cb.z));
    }
    if cb.z < 0.0 {
        cb = mix(cb, ca, cb.z / (cb.z - ca.z));
    }
    let half_px = globals.viewport.xy * 0.5;
    let d = (cb.xy / cb.w - ca.xy / ca.w) * half_px;
    let len = length(d);
    var dir = vec2<f32>(1.0, 0.0);
    if len > 1e-6 {
        dir = d / len;
    }
    let side = vec2<f32>(-dir.y, dir.x);
    // Corners (end, side): (a,-) (a,+) (b,-) | (b,-) (a,+) (b,+).
    var at_b = array<bool, 6>(false, false, true, true, false, true);
    var sides = array<f32, 6>(-1.0, 1.0, -1.0, -1.0, 1.0, 1.0);
    let i = s.corner % 6u;
    let clip = select(ca, cb, at_b[i]);
    out.clip = offset_clip_px(clip, side * sides[i] * 0.5 * max(s.width, 0.0));
    return out;
}

@fragment
fn fs_main(in: LineOut) -> @location(0) vec4<f32> {
    // Alpha goes to coverage (alpha-to-coverage), so overlays need no sorting.
    return in.color;
}
