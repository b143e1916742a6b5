#version 330 core
// The overlay's text image (RGBA, premultiplied, rows from the top) over the picture.
uniform sampler2D uText;
in vec2 vUv;
out vec4 fragColor;
void main() {
    fragColor = texture(uText, vUv);
}
