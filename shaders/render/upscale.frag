// The render scale's last step (flowlight.apps.view.draw.ScaledView): the 3D view, drawn
// into a texture at a fraction of the view's pixels, scaled up to the view's rectangle
// of the window, bilinear (at scale 1 the view is drawn straight into the window).
uniform sampler2D u_picture;
uniform vec4 u_rect;   // the view in window pixels: x, y (from the bottom), width, height

out vec4 out_display;

void main() {
    out_display = texture(u_picture, (gl_FragCoord.xy - u_rect.xy) / u_rect.zw);
}
