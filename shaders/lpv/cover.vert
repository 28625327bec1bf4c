// flowlight: one rectangle over the whole target (the LPV's grid or sliced atlas).
in vec2 in_position;

void main() {
    gl_Position = vec4(in_position, 0.0, 1.0);
}
