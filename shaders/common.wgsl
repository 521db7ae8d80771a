// Bind group 0, shared by every pipeline; the Rust side is src/render/globals.rs.
// This file is prepended to each pipeline's shader.

struct Globals {
    view_proj: mat4x4<f32>,
    // xyz: eye position (world).
    eye: vec4<f32>,
    // Light rig: xyz of *_dir point towards the light; *_color are linear RGB × intensity.
    key_dir: vec4<f32>,
    key_color: vec4<f32>,
    fill_dir: vec4<f32>,
    fill_color: vec4<f32>,
    rim_dir: vec4<f32>,
    rim_color: vec4<f32>,
    // Hemisphere ambient: from above, from below.
    sky: vec4<f32>,
    ground: vec4<f32>,
    // width, height, 1/width, 1/height (pixels).
    viewport: vec4<f32>,
    // x: 1 = unlit; y: grid half size; z, w: grid fade start, end (distance from the eye).
    options: vec4<f32>,
    // xz: grid centre.
    grid_centre: vec4<f32>,
}

// Skinning matrices (joint world × inverse bind); MAX_JOINTS in globals.rs.
struct Palette {
    joints: array<mat4x4<f32>, 256>,
}

@group(0) @binding(0) var<uniform> globals: Globals;
@group(0) @binding(1) var<uniform> palette: Palette;

// Moves a clip-space position by a pixel offset (keeps depth).
fn offset_clip_px(clip: vec4<f32>, offset_px: vec2<f32>) -> vec4<f32> {
    return vec4<f32>(clip.xy + offset_px * 2.0 * globals.viewport.zw * clip.w, clip.zw);
}

// The skinned meshes' vertex (buffers 0 and 1 of src/render/mesh.rs).
struct SkinnedVertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) joints: vec4<u32>,
    @location(3) weights: vec4<f32>,
    @location(4) offset: vec3<f32>,
    // Linear RGBA vertex colour (glTF COLOR_0; white where the mesh has none).
    @location(5) color: vec4<f32>,
}

// The blended skinning matrix; weights are renormalised, and all-zero weights (a rigid mesh)
// give the identity.
fn skin_matrix(j: vec4<u32>, w: vec4<f32>) -> mat4x4<f32> {
    let total = w.x + w.y + w.z + w.w;
    if total <= 1e-6 {
        return mat4x4<f32>(
            vec4<f32>(1.0, 0.0, 0.0, 0.0),
            vec4<f32>(0.0, 1.0, 0.0, 0.0),
            vec4<f32>(0.0, 0.0, 1.0, 0.0),
            vec4<f32>(0.0, 0.0, 0.0, 1.0),
        );
    }
    let m = palette.joints[j.x] * w.x + palette.joints[j.y] * w.y
        + palette.joints[j.z] * w.z + palette.joints[j.w] * w.w;
    return m * (1.0 / total);
}
