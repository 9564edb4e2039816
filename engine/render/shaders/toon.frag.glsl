// Toon pass, fragment stage: 3 light bands with tinted shadows, a soft rim, glossy eyes with a
// sharp catch-light, an unlit dark mouth interior, per-part colours, the region highlight.
in vec3 v_normal;
in vec3 v_view_pos;
in float v_glow;
flat in int v_part;

uniform vec3 u_palette[NUM_PARTS];
uniform int u_mode[NUM_PARTS];      // 0 toon, 1 glossy (eyes), 2 unlit dark, 3 emissive, 4 satin
uniform vec3 u_light;               // unit direction towards the key light, view space
uniform vec3 u_fill;                // unit direction towards the fill light, view space
uniform vec4 u_glow_color;          // rgb, strength
uniform vec3 u_shadow_tint;

out vec4 f_color;

float band(float x, float edge) {
    float w = fwidth(x) * 0.75 + 1e-4;
    return smoothstep(edge - w, edge + w, x);
}

void main() {
    vec3 base = u_palette[v_part];
    int mode = u_mode[v_part];
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;
    vec3 v = normalize(-v_view_pos);
    vec3 color;
    if (mode == 3) {
        color = base;                                        // catch-light: pure colour
    } else if (mode == 2) {
        float lift = 0.25 * max(dot(n, u_light), 0.0);       // dark interior, barely lit
        color = base * (0.75 + lift);
    } else {
        float d = dot(n, u_light);
        float lit = band(d, 0.38);
        float mid = band(d, -0.12);
        vec3 shadow = base * u_shadow_tint;
        vec3 middle = mix(shadow, base, 0.72);
        color = mix(mix(shadow, middle, mid), base, lit);
        // a little fill from the other side keeps the shadow side from going flat
        color += base * 0.06 * max(dot(n, u_fill), 0.0);
        float facing = max(dot(n, v), 0.0);
        if (mode == 1) {
            vec3 r = reflect(-u_light, n);
            float s = dot(r, v);
            color = mix(color, vec3(1.0), band(s, 0.965));   // sharp catch-light
            color = mix(color, vec3(1.0), 0.55 * band(dot(reflect(-u_fill, n), v), 0.985));
        } else {
            float rim = smoothstep(0.55, 0.95, 1.0 - facing) * (0.35 + 0.65 * mid);
            color = mix(color, min(base * 1.35 + 0.12, vec3(1.0)), 0.45 * rim);
            if (mode == 4) {
                vec3 h = normalize(u_light + v);
                color = mix(color, vec3(1.0), 0.35 * band(dot(n, h), 0.93));
            }
        }
    }
    float g = clamp(v_glow, 0.0, 1.0) * u_glow_color.a;
    color = mix(color, u_glow_color.rgb, g);
    f_color = vec4(color, 1.0);
}
