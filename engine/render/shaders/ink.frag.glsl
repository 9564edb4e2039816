// Ink pass (screen-space outlines): a line where the ink group changes (silhouettes against
// the background, eyes, iris, brows, mouth, hair) or where depth creases (the nose or an ear
// seen from the side: the depth Laplacian). Cheaper than an inverted hull on llvmpipe, since
// its cost does not grow with the triangle count, and it draws the inner lines too.
uniform sampler2D u_color;  // the toon pass (premultiplied over the clear colour)
uniform sampler2D u_data;   // (linear depth / head size, ink group)
uniform int u_width;        // tap distance in pixels (the line is about twice as wide)
uniform vec3 u_ink;
uniform vec2 u_crease;      // depth-Laplacian thresholds (in head sizes)
uniform ivec2 u_origin;     // where the source textures start in this framebuffer
uniform bool u_straight;    // output straight alpha (readback) instead of premultiplied

out vec4 f_color;

float edge_to(vec2 m, vec2 a, vec2 b) {
    float lap = abs(a.x + b.x - 2.0 * m.x);
    float e = smoothstep(u_crease.x, u_crease.y, lap);
    bool ga = a.y != m.y && a.y > 0.0 && m.y > 0.0;
    bool gb = b.y != m.y && b.y > 0.0 && m.y > 0.0;
    return (ga || gb) ? 1.0 : e;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy) - u_origin;
    ivec2 top = textureSize(u_data, 0) - 1;
    vec4 c = texelFetch(u_color, p, 0);
    vec2 m = texelFetch(u_data, p, 0).xy;
    ivec2 dx = ivec2(u_width, 0), dy = ivec2(0, u_width);
    float e = max(
        edge_to(m, texelFetch(u_data, clamp(p - dx, ivec2(0), top), 0).xy,
                   texelFetch(u_data, clamp(p + dx, ivec2(0), top), 0).xy),
        edge_to(m, texelFetch(u_data, clamp(p - dy, ivec2(0), top), 0).xy,
                   texelFetch(u_data, clamp(p + dy, ivec2(0), top), 0).xy));
    vec3 ink = mix(u_ink, c.rgb * 0.3, 0.3);
    vec4 o = vec4(mix(c.rgb, ink, e), mix(c.a, 1.0, e));
    if (u_straight && o.a > 0.0) o.rgb /= o.a;
    f_color = o;
}
