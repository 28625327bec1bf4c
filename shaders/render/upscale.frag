// The render scale's last step (flowlight.apps.view.draw.ScaledView): the 3D view, drawn
// into a texture at a fraction of the view's pixels, scaled up to the view's rectangle
// of the window, bilinear. At scale 1 each window pixel reads its own texel exactly, so
// the window shows every pixel as the 3D draw made it.
uniform sampler2D u_picture;
uniform vec4 u_rect;   // the view in window pixels: x, y (from the bottom), width, height
uniform int u_exact;   // 1: the picture lies at the rectangle's own place, read texel for pixel

out vec4 out_display;

void main() {
    vec2 inside = gl_FragCoord.xy - u_rect.xy;
    if (u_exact == 1) {
        out_display = texelFetch(u_picture, ivec2(gl_FragCoord.xy), 0);
    } else {
        out_display = texture(u_picture, inside / u_rect.zw);
    }
}
