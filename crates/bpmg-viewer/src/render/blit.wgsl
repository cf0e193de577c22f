// Copies the resolved scene texture into egui's render pass, inside the callback's viewport.
// The scene texture is sRGB, so sampling returns linear colour; egui's target may be sRGB (the
// hardware encodes) or linear-format (we encode by hand).

@group(0) @binding(0) var scene: texture_2d<f32>;
@group(0) @binding(1) var scene_sampler: sampler;

struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> Out {
    // One triangle that covers the viewport.
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    var out: Out;
    out.clip = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

@fragment
fn fs_srgb_target(in: Out) -> @location(0) vec4<f32> {
    return vec4<f32>(textureSample(scene, scene_sampler, in.uv).rgb, 1.0);
}

fn encode(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

@fragment
fn fs_linear_target(in: Out) -> @location(0) vec4<f32> {
    return vec4<f32>(encode(textureSample(scene, scene_sampler, in.uv).rgb), 1.0);
}
