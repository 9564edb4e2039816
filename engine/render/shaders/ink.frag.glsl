// Ink pass (screen-space outlines): a line where the ink group changes (silhouettes against
// the background, eyes, iris, brows, mouth, hair) or where depth creases (the nose or an ear
// seen from the side: the depth Laplacian). Cheaper than an inverted hull on llvmpipe, since
// its cost does not grow with the triangle count, and it draws the inner lines too.
uniform sampler2D u_color;  // the toon pass: rgb (premultiplied over the clear), a = group code
uniform sampler2D u_depth;  // the toon pass's depth buffer
uniform vec3 u_depth_params;  // proj[2][2], proj[2][3], 1 / head size
uniform int u_width;        // tap distance in pixels (the line is about twice as wide)
uniform vec3 u_ink;
uniform vec2 u_crease;      // depth-Laplacian thresholds (in head sizes)
uniform ivec2 u_origin;     // where the source textures start in this framebuffer
uniform float u_bg_alpha;   // the background's alpha
uniform bool u_straight;    // output straight alpha (readback) instead of premultiplied

out vec4 f_color;

const float NO_LINE = 254.0;  // the catch-light: never a line

vec2 sample_at(ivec2 q) {
    // (linear depth in head sizes, ink-group code)
    float d = texelFetch(u_depth, q, 0).r * 2.0 - 1.0;
    float code = texelFetch(u_color, q, 0).a * 255.0;
    return vec2(u_depth_params.y / (d + u_depth_params.x) * u_depth_params.z, code);
}

float edge_to(vec2 m, vec2 a, vec2 b) {
    float lap = abs(a.x + b.x - 2.0 * m.x);
    float e = smoothstep(u_crease.x, u_crease.y, lap);
    bool skip = m.y > NO_LINE - 0.5;
    bool ga = abs(a.y - m.y) > 0.5 && a.y < NO_LINE - 0.5;
    bool gb = abs(b.y - m.y) > 0.5 && b.y < NO_LINE - 0.5;
    return skip ? 0.0 : ((ga || gb) ? 1.0 : e);
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy) - u_origin;
    ivec2 top = textureSize(u_color, 0) - 1;
    vec4 c = texelFetch(u_color, p, 0);
    vec2 m = sample_at(p);
    ivec2 dx = ivec2(u_width, 0), dy = ivec2(0, u_width);
    float e = max(
        edge_to(m, sample_at(clamp(p - dx, ivec2(0), top)), sample_at(clamp(p + dx, ivec2(0), top))),
        edge_to(m, sample_at(clamp(p - dy, ivec2(0), top)), sample_at(clamp(p + dy, ivec2(0), top))));
    // the outer contour is drawn thicker than the inner lines (a cartoon convention): a pixel
    // of the character with background two taps away is ink too
    if (m.y > 0.5) {
        ivec2 fx = 2 * dx, fy = 2 * dy;
        float bg = min(min(texelFetch(u_color, clamp(p - fx, ivec2(0), top), 0).a,
                           texelFetch(u_color, clamp(p + fx, ivec2(0), top), 0).a),
                       min(texelFetch(u_color, clamp(p - fy, ivec2(0), top), 0).a,
                           texelFetch(u_color, clamp(p + fy, ivec2(0), top), 0).a));
        e = max(e, bg < 0.5 / 255.0 ? 1.0 : 0.0);
    }
    // coverage: the background code is 0; MSAA edges (fractional codes) are under a line
    float a = m.y < 0.5 ? u_bg_alpha : 1.0;
    vec3 ink = mix(u_ink, c.rgb * 0.3, 0.3);
    vec4 o = vec4(mix(c.rgb, ink, e), mix(a, 1.0, e));
    if (u_straight && o.a > 0.0) o.rgb /= o.a;
    f_color = o;
}
