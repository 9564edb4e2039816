// Outline pass (inverted hull): back faces pushed out along the normal by a constant number of
// pixels in clip space, drawn dark. Only triangles of outlined parts are in its index buffer.
in vec3 in_pos;
in vec3 in_normal;
in int in_part;
in ivec4 in_joints;
in vec4 in_weights;

uniform mat4 u_view;
uniform mat4 u_proj;
uniform vec2 u_viewport;
uniform float u_width_px;

flat out int v_part;

#include "common_skin.glsl"

void main() {
    v_part = in_part;
    vec3 p = in_pos;
#if GPU_SKINNING
    p += skin_offset(in_joints, in_weights);
#endif
    vec4 clip = u_proj * (u_view * vec4(p, 1.0));
    vec3 n_view = mat3(u_view) * in_normal;
    vec2 n_clip = (mat3(u_proj) * n_view).xy;
    float len = length(n_clip);
    if (len > 1e-6) {
        clip.xy += n_clip / len * (u_width_px * 2.0 / u_viewport) * clip.w;
    }
    clip.z += 1e-4 * clip.w;  // slightly behind, so it never wins against its own surface
    gl_Position = clip;
}
