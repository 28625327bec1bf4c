// Draw each vertex as one point on its own pixel (vertex i at pixel (i % width,
// i / width)) with the same varyings as render/pixel.vert, so that the per-pixel
// fragment shader can be evaluated exactly at the mesh's vertices.
in vec3 in_position;
in vec3 in_normal;
in vec3 in_albedo;
in vec3 in_emission;
uniform ivec2 u_probe_size;

out vec3 v_position;
out vec3 v_normal;
flat out vec3 v_albedo;
flat out vec3 v_emission;

void main() {
    v_position = in_position;
    v_normal = in_normal;
    v_albedo = in_albedo;
    v_emission = in_emission;
    vec2 pixel = vec2(gl_VertexID % u_probe_size.x, gl_VertexID / u_probe_size.x) + 0.5;
    gl_Position = vec4(2.0 * pixel / vec2(u_probe_size) - 1.0, 0.0, 1.0);
    gl_PointSize = 1.0;
}
