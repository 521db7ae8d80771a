// The wireframe overlay (src/render/mesh.rs): every edge of a mesh's triangles as a line,
// skinned and deformed exactly like the surface (SkinnedVertex and skin_matrix in common.wgsl),
// depth-tested against the meshes and blended over them.

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
}

// How far each vertex is pulled towards the eye, as a fraction of its distance: enough for the
// edges of the visible surface to win the depth test against that surface, too little for the
// edges of the far side to show through.
const PULL: f32 = 0.0015;

@vertex
fn vs_main(v: SkinnedVertex) -> VertexOut {
    let world = (skin_matrix(v.joints, v.weights) * vec4<f32>(v.position + v.offset, 1.0)).xyz;
    let pulled = world + (globals.eye.xyz - world) * PULL;
    var out: VertexOut;
    out.clip = globals.view_proj * vec4<f32>(pulled, 1.0);
    return out;
}

// Dark blue-grey, partly transparent: reads over skin and stays quiet where edges are dense.
@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(0.02, 0.03, 0.06, 0.55);
}
