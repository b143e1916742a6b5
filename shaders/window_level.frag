#version 330 core
// The window/level pass: re-maps one eye's cached HU projection (slab_project.frag with OUTPUT_HU)
// to display counts, so a level or width change costs one texel fetch a pixel instead of a cast.

uniform sampler2DArray uProjection;  // R32F, one layer per eye, HU or NO_SAMPLE
uniform int uLayer;
uniform vec2 uWindow;                // level (HU), 1 / width (1/HU)
uniform float uScale;                // 255 or 65535

out vec4 fragColor;

void main() {
    float hu = texelFetch(uProjection, ivec3(ivec2(gl_FragCoord.xy), uLayer), 0).r;
    float g = clamp((hu - uWindow.x) * uWindow.y + 0.5, 0.0, 1.0);
    // NO_SAMPLE (-1e30) marks a pixel with no sample: 0 whatever the window.
    float q = (floor(g * uScale + 0.5) + 0.25) / uScale;
    fragColor = vec4(hu > -1.0e29 ? q : 0.0, 0.0, 0.0, 1.0);
}
