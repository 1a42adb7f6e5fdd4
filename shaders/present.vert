#version 150
// The composed frame as one quad: `rect` is its corners in normalised device coordinates
// (x0, y0, x1, y1), placed to fit the widget with the frame's aspect kept.
uniform vec4 rect;
out vec2 uv;

void main() {
  // A triangle strip of four vertices, no vertex buffer: corner (0,0), (1,0), (0,1), (1,1).
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
  // Row 0 of the frame is its top row, texture row 0 its bottom one.
  uv = vec2(corner.x, 1.0 - corner.y);
  gl_Position = vec4(mix(rect.xy, rect.zw, corner), 0.0, 1.0);
}
