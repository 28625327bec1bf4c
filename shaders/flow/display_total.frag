// flowlight: the light a renderer draws, indirect plus direct at the cells, written
// into DESIGN.md's plain sliced atlas (no gutters; slice z at tile column z % columns,
// tile row z / columns; unused tiles 0) as RGBA32F, grey repeated into r, g and b and
// alpha 0: the texture flowlight.render.Renderer.upload_volume makes from
// DynamicSimulation.total_light(), made on the device instead (GLFrame.total_atlas).
// The indirect light comes from the backend's light textures (flow/display.glsl,
// light_k), the direct light from the frame's cells pass (flow/frame_cells.frag,
// direct_k); one fragment a cell of the target.
#include "flow/display.glsl"

#if PHASES == 2
uniform sampler2D direct_0; uniform sampler2D direct_1;
#define DIRECT_PHASE(k, p) ((k) == 0 ? texelFetch(direct_0, p, 0) : texelFetch(direct_1, p, 0))
#else
uniform sampler2D direct_0; uniform sampler2D direct_1; uniform sampler2D direct_2; uniform sampler2D direct_3;
#define DIRECT_PHASE(k, p) ((k) == 0 ? texelFetch(direct_0, p, 0) : (k) == 1 ? texelFetch(direct_1, p, 0) \
                            : (k) == 2 ? texelFetch(direct_2, p, 0) : texelFetch(direct_3, p, 0))
#endif

uniform int columns;  // the plain atlas's tile columns (flowlight.model.atlas.atlas_columns)
out vec4 colour;

void main() {
    ivec2 t = ivec2(gl_FragCoord.xy);
    int tile_x = t.x / TILE_W, tile_y = t.y / NY;
    ivec3 cell = ivec3(t.x - tile_x * TILE_W, t.y - tile_y * NY, tile_y * columns + tile_x);
    if (cell.z >= NZ) {
        colour = vec4(0.0);
        return;
    }
    vec4 indirect = light_at(cell);
    ivec2 texel = texel_of(cell);
    vec4 direct = DIRECT_PHASE(texel.x % PHASES, ivec2(texel.x / PHASES, texel.y));
    // one float32 addition, as DynamicSimulation.total_light's float64 sum of two
    // float32 values rounded to float32 (53 >= 2 * 24 + 2 bits: the same rounding)
#if CHANNELS == 1
    precise float v = indirect.r + direct.r;
    colour = vec4(v, v, v, 0.0);
#else
    precise vec3 v = indirect.rgb + direct.rgb;
    colour = vec4(v, 0.0);
#endif
}
