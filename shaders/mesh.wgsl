// Skinned, lit triangle meshes (src/render/mesh.rs).
// Linear-blend skinning on the GPU (skin_matrix in common.wgsl): the per-vertex offset (face
// deformation) is added to the bind-space position first, then position and normal go through
// the same blended matrix.

struct Material {
    // Linear RGBA (glTF baseColorFactor convention); alpha is ignored (opaque).
    base_color: vec4<f32>,
}

@group(1) @binding(0) var<uniform> material: Material;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
}

@vertex
fn vs_main(v: SkinnedVertex) -> VertexOut {
    let skin = skin_matrix(v.joints, v.weights);
    let world = skin * vec4<f32>(v.position + v.offset, 1.0);
    var out: VertexOut;
    out.clip = globals.view_proj * world;
    out.world = world.xyz;
    // Joint matrices are rigid (rotation + translation), so the normal takes the same matrix.
    out.normal = (skin * vec4<f32>(v.normal, 0.0)).xyz;
    out.color = v.color.rgb;
    return out;
}

// Triangles are single-sided (counter-clockwise seen from outside; back faces are culled).
@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let base = material.base_color.rgb * in.color;
    if globals.options.x > 0.5 {
        return vec4<f32>(base, 1.0);
    }
    let n = in.normal * inverseSqrt(max(dot(in.normal, in.normal), 1e-12));
    let v = normalize(globals.eye.xyz - in.world);
    let ambient = mix(globals.ground.rgb, globals.sky.rgb, n.y * 0.5 + 0.5);
    let key_l = globals.key_dir.xyz;
    let n_key = max(dot(n, key_l), 0.0);
    let diffuse = globals.key_color.rgb * n_key
        + globals.fill_color.rgb * max(dot(n, globals.fill_dir.xyz), 0.0);
    // A soft Blinn-Phong highlight from the key light shows curvature.
    let h = normalize(key_l + v);
    let specular = globals.key_color.rgb * (0.12 * pow(max(dot(n, h), 0.0), 40.0) * step(1e-4, n_key));
    // Rim: grazing angles lit from behind separate the silhouette from the background.
    let fresnel = pow(1.0 - max(dot(n, v), 0.0), 3.0);
    let rim = globals.rim_color.rgb * fresnel * (0.4 + 0.6 * max(dot(n, globals.rim_dir.xyz), 0.0));
    return vec4<f32>(base * (ambient + diffuse) + specular + rim, 1.0);
}
