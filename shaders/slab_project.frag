#version 330 core
// One eye's slab projection (proto/include/slabcast/proto/Geometry.hpp). Fragment (u, v) is image
// pixel (u, v), row 0 at the top (glReadPixels returns row 0 first). The geometry comes from the CPU
// in float64 and arrives as float uniforms relative to the eye; no trig happens here.
//
// Specialised by #defines inserted after #version:
//   MODE        0 mip, 1 minip, 2 mean
//   WEIGHTED    1 when the depth falloff is non-zero (mip: w_n g(v_n); mean: weighted average)
//   OUTPUT_HU   1: write the projection in HU (or NO_SAMPLE) into an R32F target for the window pass;
//               0: write the quantised display value into the R8/R16 target
//   MANUAL_FILTER 1: trilinear from 8 texelFetch with float32 weights (the reference's filter, for
//               GPUs whose texture units use 8-bit weights); 0: the texture unit's GL_LINEAR
//
// The ray of pixel (u, v) is eye + t d. Plane n sits at z_n; with m = n - firstInside the crossing
// is affine in m: p_m = p_0 + m dp. The planes where the crossing lies in the box and in front of
// the eye form one interval of m, worked out per pixel, so the loop only samples and accumulates.

uniform sampler3D uVolume;     // R16 unorm (texel = (hu + 32768) / 65535), R16F (hu) or R8 (display value); clamp to edge
uniform vec3 uRay0;            // pixel origin - eye (mm): d(u, v) = uRay0 + (u + .5) uStepU + (v + .5) uStepV
uniform vec3 uStepU;
uniform vec3 uStepV;
uniform vec3 uScreen0;         // pixel origin on the screen (mm): S(u, v) = uScreen0 + (u + .5) uStepU + (v + .5) uStepV
uniform vec3 uHalfExtent;      // half the box (mm)
uniform vec3 uInvExtent;       // 1 / box (1/mm): texcoord = p / extent + 0.5
uniform float uPlane0Z;        // z of plane firstInside (mm)
uniform float uDz;             // plane step (mm), > 0
uniform float uLastM;          // lastInside - firstInside (>= 0)
uniform vec2 uTexToHu;         // hu = texel * x + y (GlRenderer: per TexturePrecision)
uniform vec2 uFrontM;          // first m with zeta > 0, last m with zeta < 0 (exact, from the CPU)
uniform float uWeight0;        // log2 of the first sampled plane's weight base (see below)
uniform float uLog2Decay;      // -falloffPerPlane / ln 2: w_n = exp2(uWeight0 + uLog2Decay n')
uniform vec2 uWindow;          // level (HU), 1 / width (1/HU)
uniform float uScale;          // 255 or 65535
uniform vec3 uDims;            // volume size in voxels (MANUAL_FILTER, the brick skip)
uniform bool uBrickSkip;       // mip and minip: skip samples whose brick cannot change the result
uniform sampler3D uBricks;     // RG32F per brick of 16x16x8 voxels: greatest, least texel (GlBrickBounds.hpp)

out vec4 fragColor;

const float NO_SAMPLE = -1.0e30;
const float BIG = 1.0e30;

// The m interval where |x0 + m dx| <= h (empty as lo > hi).
vec2 axisRange(float x0, float dx, float h) {
    if (dx == 0.0) {
        return abs(x0) <= h ? vec2(-BIG, BIG) : vec2(BIG, -BIG);
    }
    float a = (-h - x0) / dx;
    float b = (h - x0) / dx;
    return vec2(min(a, b), max(a, b));
}

// The texel value t at texture coordinate tc: hu = t * uTexToHu.x + uTexToHu.y.
float sampleVolume(vec3 tc) {
#if MANUAL_FILTER
    // As the reference: continuous index clamped to the outermost centres, then 8 neighbours.
    vec3 c = clamp(tc * uDims - 0.5, vec3(0.0), uDims - 1.0);
    vec3 c0 = floor(c);
    vec3 f = c - c0;
    ivec3 i0 = ivec3(c0);
    ivec3 i1 = min(i0 + 1, ivec3(uDims) - 1);
    float v000 = texelFetch(uVolume, i0, 0).r;
    float v100 = texelFetch(uVolume, ivec3(i1.x, i0.y, i0.z), 0).r;
    float v010 = texelFetch(uVolume, ivec3(i0.x, i1.y, i0.z), 0).r;
    float v110 = texelFetch(uVolume, ivec3(i1.x, i1.y, i0.z), 0).r;
    float v001 = texelFetch(uVolume, ivec3(i0.x, i0.y, i1.z), 0).r;
    float v101 = texelFetch(uVolume, ivec3(i1.x, i0.y, i1.z), 0).r;
    float v011 = texelFetch(uVolume, ivec3(i0.x, i1.y, i1.z), 0).r;
    float v111 = texelFetch(uVolume, i1, 0).r;
    float y0 = mix(mix(v000, v100, f.x), mix(v010, v110, f.x), f.y);
    float y1 = mix(mix(v001, v101, f.x), mix(v011, v111, f.x), f.y);
    return mix(y0, y1, f.z);
#else
    return textureLod(uVolume, tc, 0.0).r;
#endif
}

// The brick bounds of the cell a sample at tc reads (its first voxel's brick; bounds include the
// next voxel along each axis).
vec2 brickBounds(vec3 tc) {
    ivec3 i0 = ivec3(floor(clamp(tc * uDims - 0.5, vec3(0.0), uDims - 1.0)));
    return texelFetch(uBricks, i0 / ivec3(16, 16, 8), 0).rg;
}

float display(float hu) {
    return clamp((hu - uWindow.x) * uWindow.y + 0.5, 0.0, 1.0);
}

// round(scale g), written so that the target's float -> unorm conversion gives exactly that count
// whether the driver rounds or truncates.
float quantised(float g) {
    return (floor(g * uScale + 0.5) + 0.25) / uScale;
}

void main() {
    vec3 d = uRay0 + gl_FragCoord.x * uStepU + gl_FragCoord.y * uStepV;
    // The crossing is anchored at the pixel's screen point, not at the eye: both are near the slab,
    // so nothing cancels however far the eye is (at distance_mm 1e7 and parallax 5 degrees the eye
    // is 875 m off axis; eye + zeta q would lose the voxel in float).
    vec3 s = uScreen0 + gl_FragCoord.x * uStepU + gl_FragCoord.y * uStepV;
    float lo = BIG, hi = -BIG;
    vec3 p0 = vec3(0.0), dp = vec3(0.0);
    // Parallel rays give no sample (the reference's |d.z| <= 1e-12 |d|).
    if (abs(d.z) > 1.0e-12 * length(d)) {
        vec2 q = d.xy / d.z;
        vec2 xy0 = s.xy + (uPlane0Z - s.z) * q;
        vec2 dxy = uDz * q;
        vec2 rx = axisRange(xy0.x, dxy.x, uHalfExtent.x);
        vec2 ry = axisRange(xy0.y, dxy.y, uHalfExtent.y);
        lo = max(max(rx.x, ry.x), 0.0);
        hi = min(min(rx.y, ry.y), uLastM);
        // In front of the eye: t = zeta / d.z > 0.
        if (d.z > 0.0) {
            lo = max(lo, uFrontM.x);
        } else {
            hi = min(hi, uFrontM.y);
        }
        lo = ceil(lo);
        hi = floor(hi);
        p0 = vec3(xy0 + lo * dxy, uPlane0Z + lo * uDz);
        dp = vec3(dxy, uDz);
    }
    int count = lo <= hi ? int(hi - lo) + 1 : 0;
    vec3 tc0 = p0 * uInvExtent + 0.5;
    vec3 dtc = dp * uInvExtent;

#if MODE == 0 && WEIGHTED
    // max_n w_n g(v_n), w_n = exp(-b'(n + 0.5)); uWeight0 is log2 w at m = 0.
    float acc = 0.0;
    float lw = uWeight0 + uLog2Decay * lo;
    for (int k = 0; k < count; ++k) {
        float t = sampleVolume(tc0 + float(k) * dtc);
        float w = exp2(lw + uLog2Decay * float(k));
        acc = max(acc, w * display(t * uTexToHu.x + uTexToHu.y));
    }
    fragColor = vec4(quantised(acc), 0.0, 0.0, 1.0);
#else
#if MODE == 0
    float acc = -BIG;  // texels may be negative HU (R16F)
    vec3 tc = tc0;
    for (int k = 0; k < count; ++k) {
        // A sample is a convex mix of its cell's texels: at most the brick's greatest.
        if (!uBrickSkip || brickBounds(tc).r > acc) {
            acc = max(acc, sampleVolume(tc));
        }
        tc += dtc;
    }
    float t = acc;
#elif MODE == 1
    float acc = BIG;
    vec3 tc = tc0;
    for (int k = 0; k < count; ++k) {
        if (!uBrickSkip || brickBounds(tc).g < acc) {
            acc = min(acc, sampleVolume(tc));
        }
        tc += dtc;
    }
    float t = acc;
#else
    // Weights relative to the first valid plane (w = 1 there), as the reference does, so that the
    // sum cannot underflow to 0 when the falloff is steep.
    float sum = 0.0, weights = 0.0;
    vec3 tc = tc0;
    for (int k = 0; k < count; ++k) {
        float v = sampleVolume(tc);
        tc += dtc;
#if WEIGHTED
        float w = exp2(uLog2Decay * float(k));
        sum += w * v;
        weights += w;
#else
        sum += v;
#endif
    }
#if !WEIGHTED
    weights = float(count);
#endif
    float t = count > 0 ? sum / weights : 0.0;
#endif
    float hu = count > 0 ? t * uTexToHu.x + uTexToHu.y : NO_SAMPLE;
#if OUTPUT_HU
    fragColor = vec4(hu, 0.0, 0.0, 1.0);
#else
    fragColor = vec4(count > 0 ? quantised(display(hu)) : 0.0, 0.0, 0.0, 1.0);
#endif
#endif
}
