// flowlight: the rectangles that cover every texel of the tiles in use (the one tile
// in 2D; in 3D the slices' tiles and the two gutter tiles), gutters included.
#include "flow/common.glsl"
in vec2 in_position;

void main() {
    gl_Position = vec4(in_position, 0.0, 1.0);
}
