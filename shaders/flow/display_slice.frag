// flowlight: slice z of the GL backend's light drawn straight from its textures into
// an (nx, ny) target, one fragment a cell (flow/display.glsl): a display's simplest form.
#include "flow/display.glsl"
uniform int z;
out vec4 colour;

void main() {
    colour = light_at(ivec3(ivec2(gl_FragCoord.xy), z));
}
