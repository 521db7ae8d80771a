// The ground grid at y = 0 (src/render/grid.rs): one quad under the camera target, lines every
// 0.1 m (fading out where they would crowd) and every 1 m, the X and Z axes tinted, everything
// fading out with distance from the eye. Blended over the background, depth-tested, not written.

struct GridOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
}

@vertex
fn vs_main(@builtin(vertex_index) corner: u32) -> GridOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(1.0, -1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, 1.0),
    );
    let xz = corners[corner % 6u] * globals.options.y + globals.grid_centre.xz;
    var out: GridOut;
    out.world = vec3<f32>(xz.x, 0.0, xz.y);
    out.clip = globals.view_proj * vec4<f32>(out.world, 1.0);
    return out;
}

// Coverage (0..1) of lines `spacing` apart, about one pixel wide, antialiased. A family of
// lines whose cells shrink to a few pixels would merge into a solid band (towards the
// horizon), so it fades out between 12 and 5 pixels per cell.
fn lines_at(xz: vec2<f32>, spacing: f32, px: vec2<f32>) -> f32 {
    let c = xz / spacing;
    let cells_per_px = max(px / spacing, vec2<f32>(1e-6));
    let dist_px = abs(fract(c - 0.5) - 0.5) / cells_per_px;
    let lod = 1.0 - smoothstep(vec2<f32>(0.08), vec2<f32>(0.2), cells_per_px);
    let line = (1.0 - min(dist_px, vec2<f32>(1.0))) * lod;
    return max(line.x, line.y);
}

@fragment
fn fs_main(in: GridOut) -> @location(0) vec4<f32> {
    let xz = in.world.xz;
    let px = fwidth(xz); // world metres per pixel along x and z
    let minor = lines_at(xz, 0.1, px);
    let major = lines_at(xz, 1.0, px);
    // The X axis (z = 0) reddish, the Z axis (x = 0) bluish.
    let on_x_axis = 1.0 - min(abs(xz.y) / max(px.y, 1e-6), 1.0);
    let on_z_axis = 1.0 - min(abs(xz.x) / max(px.x, 1e-6), 1.0);
    var color = vec3<f32>(0.55, 0.57, 0.6);
    color = mix(color, vec3<f32>(0.75, 0.3, 0.3), on_x_axis);
    color = mix(color, vec3<f32>(0.3, 0.4, 0.8), on_z_axis);
    let dist = distance(in.world, globals.eye.xyz);
    let fade = 1.0 - smoothstep(globals.options.z, globals.options.w, dist);
    let alpha = max(max(minor * 0.2, major * 0.4), max(on_x_axis, on_z_axis) * 0.6) * fade;
    return vec4<f32>(color, alpha);
}
