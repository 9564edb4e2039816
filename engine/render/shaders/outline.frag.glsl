flat in int v_part;

uniform vec3 u_palette[NUM_PARTS];
uniform vec3 u_ink;

out vec4 f_color;

void main() {
    // ink tinted by the part colour: warm dark lines, not flat black
    f_color = vec4(mix(u_ink, u_palette[v_part] * 0.35, 0.35), 1.0);
}
