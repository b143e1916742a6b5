#version 330 core
// Composes one stereo pair per framebuffer pixel. uMode (StereoPresenter's ShaderMode):
// 0 left, 1 right, 2 anaglyph (colour = uLeftMask * left + uRightMask * right), 3 row-interlaced
// (even rows from the window's top: left), 4 column-interlaced (even columns: left), 5 checkerboard
// ((column + row) even: left). Eye swap is the caller's: it binds the textures the other way round.
uniform sampler2D uLeft;
uniform sampler2D uRight;
uniform int uMode;
uniform vec2 uOrigin;    // the viewport's corner in framebuffer pixels (bottom-left, GL's)
uniform vec2 uViewport;  // the viewport's size in pixels
uniform vec4 uRect;      // the image within the viewport, from its top-left: x, y, width, height (px)
uniform vec3 uLeftMask;
uniform vec3 uRightMask;
out vec4 fragColor;

void main() {
    vec2 local = gl_FragCoord.xy - uOrigin;
    vec2 fromTop = vec2(local.x, uViewport.y - local.y);  // pixel centres at .5
    vec2 uv = (fromTop - uRect.xy) / uRect.zw;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) {
        fragColor = vec4(0.0, 0.0, 0.0, 1.0);
        return;
    }
    // Texture row 0 is the image's top row (rows arrive from the top).
    float l = texture(uLeft, uv).r;
    float r = texture(uRight, uv).r;
    int column = int(floor(fromTop.x));
    int row = int(floor(fromTop.y));
    vec3 c;
    if (uMode == 0) {
        c = vec3(l);
    } else if (uMode == 1) {
        c = vec3(r);
    } else if (uMode == 2) {
        c = uLeftMask * l + uRightMask * r;
    } else if (uMode == 3) {
        c = vec3((row % 2) == 0 ? l : r);
    } else if (uMode == 4) {
        c = vec3((column % 2) == 0 ? l : r);
    } else {
        c = vec3(((row + column) % 2) == 0 ? l : r);
    }
    fragColor = vec4(c, 1.0);
}
