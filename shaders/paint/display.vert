// The classroom paint demo's display, vertex stage: one cell of the grid = one texel, drawn with
// nearest filtering so cells stay large squares. Light is tone-mapped as
// flowlight.io.images.tone_map does (x = L * 2^exposure, d = 1 - exp(-x), sRGB).
out vec2 uv;
void main() {
    // a full-viewport triangle strip from gl_VertexID, no buffers needed
    vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
    uv = vec2(corner.x, 1.0 - corner.y);  // row 0 of the grid at the top
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
