// flowlight: the rectangles that cover every cell of the light texture once
// (the whole texture in 2D; the filled tiles of the atlas in 3D).
in vec2 in_position;

void main() {
    gl_Position = vec4(in_position, 0.0, 1.0);
}
