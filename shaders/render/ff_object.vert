// Fixed-function mode, dynamic objects: the fixed-function lighting equation per vertex,
// colour = albedo * (ambient + sum_i max(0, n . d_i) * colour_i), at most MAX_LIGHTS
// directional lights (eight, as on the talk's hardware).
in vec3 in_position;
in vec3 in_normal;
uniform mat4 u_view_projection;
uniform int u_light_count;
uniform vec3 u_light_directions[MAX_LIGHTS];
uniform vec3 u_light_colours[MAX_LIGHTS];
uniform vec3 u_ambient;
uniform vec3 u_albedo;

out vec3 v_colour;
out vec3 v_position;
out vec3 v_normal;

void main() {
    vec3 total = u_ambient;
    for (int i = 0; i < u_light_count; ++i) {
        total += max(0.0, dot(in_normal, u_light_directions[i])) * u_light_colours[i];
    }
    v_colour = u_albedo * total;
    v_position = in_position;
    v_normal = in_normal;
    gl_Position = u_view_projection * vec4(in_position, 1.0);
}
