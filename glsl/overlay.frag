#version 430
// The player's overlay: text rasterized by Pillow, alpha-blended over the panel.
uniform sampler2D overlay_text;
in vec2 v_uv;
out vec4 color;

void main() {
    color = texture(overlay_text, v_uv);
}
