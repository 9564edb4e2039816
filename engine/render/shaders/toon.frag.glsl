// Toon pass, fragment stage: 3 light bands with tinted shadows, a soft rim, glossy eyes with a
// sharp catch-light, an unlit dark mouth interior, per-part colours, the region highlight.
// Alpha carries the part's ink-group code (n/255) for the ink pass; the ink pass turns it back
// into coverage (one colour attachment is cheaper than two on llvmpipe).
in vec3 v_normal;
flat in int v_part;
#if HIGHLIGHT
in float v_glow;
uniform vec4 u_glow_color;  // rgb, strength
#endif

uniform vec3 u_palette[NUM_PARTS];
uniform int u_mode[NUM_PARTS];     // 0 toon, 1 glossy (eyes), 2 unlit dark, 3 emissive, 4 satin
uniform float u_group[NUM_PARTS];  // ink-group code / 255: a line where the code changes
uniform vec3 u_light;              // unit direction towards the key light, view space
uniform vec3 u_fill;               // unit direction towards the fill light, view space
uniform vec3 u_shadow_tint;
uniform vec4 u_screen;             // 2/width, 2/height, proj[0][0], proj[1][1]

out vec4 f_color;

float band(float x, float edge) {
    return smoothstep(edge - 0.05, edge + 0.05, x);
}

void main() {
    vec3 base = u_palette[v_part];
    int mode = u_mode[v_part];
    vec3 n = normalize(v_normal);
    vec2 ndc = gl_FragCoord.xy * u_screen.xy - 1.0;
    vec3 v = normalize(vec3(-ndc.x / u_screen.z, -ndc.y / u_screen.w, 1.0));
    vec3 color;
    if (mode == 3) {
        color = base;                                        // catch-light: pure colour
    } else if (mode == 2) {
        color = base * (0.8 + 0.25 * max(dot(n, u_light), 0.0));  // dark interior
    } else {
        float d = dot(n, u_light);
        float lit = band(d, 0.12);
        float mid = band(d, -0.30);
        vec3 shadow = base * u_shadow_tint;
        color = mix(mix(shadow, mix(shadow, base, 0.7), mid), base, lit);
        color += base * 0.07 * max(dot(n, u_fill), 0.0);
        if (mode == 1) {
            float s = dot(reflect(-u_light, n), v);
            color = mix(color, vec3(1.0), smoothstep(0.955, 0.965, s));  // catch-light
            float s2 = dot(reflect(-u_fill, n), v);
            color = mix(color, vec3(1.0), 0.6 * smoothstep(0.985, 0.99, s2));
        } else {
            float facing = max(dot(n, v), 0.0);
            float rim = smoothstep(0.6, 0.95, 1.0 - facing) * (0.3 + 0.7 * mid);
            color = mix(color, min(base * 1.3 + 0.1, vec3(1.0)), 0.5 * rim);
            if (mode == 4) {  // satin: a soft, tinted sheen (hair, lips, tongue)
                float h = dot(n, normalize(u_light + v));
                color = mix(color, min(base * 1.5 + 0.15, vec3(1.0)), 0.35 * smoothstep(0.9, 0.96, h));
            }
        }
    }
#if HIGHLIGHT
    color = mix(color, u_glow_color.rgb, clamp(v_glow, 0.0, 1.0) * u_glow_color.a);
#endif
    f_color = vec4(color, u_group[v_part]);
}
