#version 150
// The composed frame (premultiplied RGBA: colour, or the source-colour view) over the
// viewer's background.
uniform sampler2D frame;
uniform vec3 background;
in vec2 uv;
out vec4 colour;

void main() {
  vec4 c = texture(frame, uv);
  colour = vec4(c.rgb + (1.0 - c.a) * background, 1.0);
}
