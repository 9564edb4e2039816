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

const float PINHOLE_DEPTH = 0.004;  // head sizes: a pinhole lies this much behind its rim

float linear_depth(ivec2 q) {
    float d = texelFetch(u_depth, q, 0).r * 2.0 - 1.0;
    return u_depth_params.y / (d + u_depth_params.x) * u_depth_params.z;
}

float code_of(ivec2 q) {
    return texelFetch(u_color, clamp(q, ivec2(0), textureSize(u_color, 0) - 1), 0).a * 255.0;
}

// (the rim's depth, the rim's group) when the pixel is a pinhole, else (depth, -1): a pixel of
// another group between two of one group (above and below, or left and right), behind them: a
// sliver thinner than a pixel seen through a surface. Nearly closed lips showed the dark mouth
// interior or the teeth through their seam at a few pixel centres, each a "+" (or a dash) of
// ink (docs/rendering.md); a sliver of one pixel now reads as closed lips. Behind its rim
// only, so thin things in front (lashes, whiskers, a brow's tip) keep their lines.
vec2 pinhole_rim(ivec2 q, float code, float depth) {
    ivec2 e = textureSize(u_color, 0) - 1;
    ivec2 up = ivec2(0, 1), side = ivec2(1, 0);
    float u = code_of(q + up), d = code_of(q - up);
    float l = code_of(q - side), r = code_of(q + side);
    bool v = abs(u - d) < 0.5 && abs(u - code) > 0.5;
    bool h = abs(l - r) < 0.5 && abs(l - code) > 0.5;
    float rim = v ? u : (h ? l : -1.0);
    if (rim < 0.5 || rim > NO_LINE - 0.5) return vec2(depth, -1.0);  // nor the background
    ivec2 a = v ? up : side;
    float around = 0.5 * (linear_depth(clamp(q - a, ivec2(0), e)) + linear_depth(clamp(q + a, ivec2(0), e)));
    return depth > around + PINHOLE_DEPTH ? vec2(around, rim) : vec2(depth, -1.0);
}

vec2 plain_at(ivec2 q) {
    // (linear depth in head sizes, ink-group code)
    return vec2(linear_depth(q), texelFetch(u_color, q, 0).a * 255.0);
}

vec2 sample_at(ivec2 q) {
    // (linear depth in head sizes, ink-group code; a pinhole takes its rim's depth and group)
    float depth = linear_depth(q);
    float code = texelFetch(u_color, q, 0).a * 255.0;
    vec2 rim = pinhole_rim(q, code, depth);
    return rim.y < 0.0 ? vec2(depth, code) : rim;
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
    ivec2 dx = ivec2(u_width, 0), dy = ivec2(0, u_width);
    ivec2 q0 = clamp(p - dx, ivec2(0), top), q1 = clamp(p + dx, ivec2(0), top);
    ivec2 q2 = clamp(p - dy, ivec2(0), top), q3 = clamp(p + dy, ivec2(0), top);
    vec2 m = plain_at(p), s0 = plain_at(q0), s1 = plain_at(q1), s2 = plain_at(q2), s3 = plain_at(q3);
    // a pinhole only matters where groups meet (most pixels skip the extra fetches)
    if (max(max(abs(s0.y - m.y), abs(s1.y - m.y)), max(abs(s2.y - m.y), abs(s3.y - m.y))) > 0.5) {
        m = sample_at(p);
        s0 = sample_at(q0);
        s1 = sample_at(q1);
        s2 = sample_at(q2);
        s3 = sample_at(q3);
        if (abs(m.y - c.a * 255.0) > 0.5) {  // a pinhole: its rim's colour
            ivec2 a = abs(code_of(p + ivec2(0, 1)) - m.y) < 0.5 ? ivec2(0, 1) : ivec2(1, 0);
            c = 0.5 * (texelFetch(u_color, clamp(p + a, ivec2(0), top), 0)
                     + texelFetch(u_color, clamp(p - a, ivec2(0), top), 0));
        }
    }
    float e = max(edge_to(m, s0, s1), edge_to(m, s2, s3));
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
