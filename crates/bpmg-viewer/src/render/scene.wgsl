// The 3D scene: lit instanced meshes (joint spheres, bone cylinders) and unlit lines (grid,
// root-motion trail). Colours arrive linear; the target is an sRGB texture, so the hardware
// encodes them on write.

struct Globals {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light_dir: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) world: vec3<f32>,
    @location(2) colour: vec3<f32>,
};

@vertex
fn vs_mesh(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) colour: vec4<f32>,
) -> MeshOut {
    let model = mat4x4<f32>(m0, m1, m2, m3);
    let world = model * vec4<f32>(position, 1.0);
    var out: MeshOut;
    out.clip = globals.view_proj * world;
    out.world = world.xyz;
    // Instances are scaled non-uniformly (cylinders), so transform the normal by the inverse
    // transpose of the upper 3x3; its columns scaled by 1/scale² give the same direction.
    let c0 = m0.xyz / max(dot(m0.xyz, m0.xyz), 1e-12);
    let c1 = m1.xyz / max(dot(m1.xyz, m1.xyz), 1e-12);
    let c2 = m2.xyz / max(dot(m2.xyz, m2.xyz), 1e-12);
    out.normal = mat3x3<f32>(c0, c1, c2) * normal;
    out.colour = colour.rgb;
    return out;
}

@fragment
fn fs_mesh(in: MeshOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let l = normalize(globals.light_dir.xyz);
    let v = normalize(globals.eye.xyz - in.world);
    let h = normalize(l + v);
    // Half-Lambert keeps the unlit side readable; a small rim separates limbs that overlap.
    let diffuse = 0.5 * dot(n, l) + 0.5;
    let spec = pow(max(dot(n, h), 0.0), 32.0) * 0.25;
    let rim = pow(1.0 - max(dot(n, v), 0.0), 3.0) * 0.15;
    let rgb = in.colour * (0.25 + 0.8 * diffuse * diffuse) + vec3<f32>(spec + rim);
    return vec4<f32>(rgb, 1.0);
}

// Skinned characters: linear blend skinning of a static mesh by one character's joint
// matrices (joint world × inverse bind), then the character's placement in the view. The
// matrices sit in a uniform block (one per character, at a dynamic offset) so that the
// pipeline also runs where vertex shaders cannot read storage buffers (WebGL2 limits).

const MAX_SKIN_JOINTS: u32 = 252u;

struct Skin {
    model: mat4x4<f32>,
    joints: array<mat4x4<f32>, 252>,
};

@group(1) @binding(0) var<uniform> skin: Skin;

@vertex
fn vs_skin(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) joints: vec4<u32>,
    @location(3) weights: vec4<f32>,
    @location(4) colour: vec4<f32>,
) -> MeshOut {
    var blend = mat4x4<f32>(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
    for (var k = 0u; k < 4u; k = k + 1u) {
        if (weights[k] != 0.0 && joints[k] < MAX_SKIN_JOINTS) {
            blend = blend + skin.joints[joints[k]] * weights[k];
        }
    }
    let world = skin.model * (blend * vec4<f32>(position, 1.0));
    var out: MeshOut;
    out.clip = globals.view_proj * world;
    out.world = world.xyz;
    // The model matrix scales uniformly and the joints' matrices (nearly) so: the normal keeps
    // its direction through them; the fragment shader normalises it.
    out.normal = (skin.model * (blend * vec4<f32>(normal, 0.0))).xyz;
    out.colour = colour.rgb;
    return out;
}

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) colour: vec4<f32>,
};

@vertex
fn vs_line(@location(0) position: vec3<f32>, @location(1) colour: vec4<f32>) -> LineOut {
    var out: LineOut;
    out.clip = globals.view_proj * vec4<f32>(position, 1.0);
    out.colour = colour;
    return out;
}

@fragment
fn fs_line(in: LineOut) -> @location(0) vec4<f32> {
    return in.colour;
}
