#version 330 core
// A quad (triangle strip, gl_VertexID 0..3) at uRect: x, y, width, height in pixels from the
// viewport's top-left; vUv from the top-left of the text image.
uniform vec2 uViewport;
uniform vec4 uRect;
out vec2 vUv;
void main() {
    vec2 corner = vec2(gl_VertexID & 1, gl_VertexID >> 1);
    vec2 px = uRect.xy + corner * uRect.zw;
    vUv = corner;
    gl_Position = vec4(px.x / uViewport.x * 2.0 - 1.0, 1.0 - px.y / uViewport.y * 2.0, 0.0, 1.0);
}
