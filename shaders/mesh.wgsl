// Skinned, lit triangle meshes (src/render/mesh.rs).
// Linear-blend skinning on the GPU (skin_matrix in common.wgsl): the per-vertex offset (face
// deformation) is added to the bind-space position first, then position and normal go through
// the same blended matrix.

struct Material {
    // Linear RGBA (glTF baseColorFactor convention); alpha is ignored (opaque).
    base_color: vec4<f32>,
    // x: glTF roughnessFactor (0 glossy .. 1 matte).
    surface: vec4<f32>,
}

// Wrapped diffuse: light reaches a little past the terminator, as it does through skin.
const WRAP: f32 = 0.2;
// The warm tint of the light that wraps (scattered under the surface, its blue absorbed).
const SCATTER: vec3<f32> = vec3<f32>(0.22, 0.06, 0.03);

fn wrapped(n_dot_l: f32) -> f32 {
    return max((n_dot_l + WRAP) / (1.0 + WRAP), 0.0);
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
    let key_wrap = wrapped(dot(n, key_l));
    let diffuse = globals.key_color.rgb * key_wrap
        + globals.fill_color.rgb * wrapped(dot(n, globals.fill_dir.xyz));
    // Where the wrap adds light beyond the plain Lambert term it comes out warmer.
    let scatter = globals.key_color.rgb * SCATTER * max(key_wrap - n_key, 0.0);
    // A Blinn-Phong highlight from the key light: smaller and brighter the smoother the
    // material (glossy eyes, matte skin; roughness 0.6 gives the old exponent 40 and 0.12).
    let rough = clamp(material.surface.x, 0.15, 1.0);
    let shininess = 40.0 * (0.6 / rough) * (0.6 / rough);
    let strength = 0.12 * (0.6 / rough);
    let h = normalize(key_l + v);
    let specular = globals.key_color.rgb * (strength * pow(max(dot(n, h), 0.0), shininess) * step(1e-4, n_key));
    // Rim: grazing angles lit from behind separate the silhouette from the background.
    let fresnel = pow(1.0 - max(dot(n, v), 0.0), 3.0);
    let rim = globals.rim_color.rgb * fresnel * (0.4 + 0.6 * max(dot(n, globals.rim_dir.xyz), 0.0));
    return vec4<f32>(base * (ambient + diffuse + scatter) + specular + rim, 1.0);
}
