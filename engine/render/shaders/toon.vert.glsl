// Toon pass, vertex stage. GPU_SKINNING = 1 skins here from the joint-offset uniform array;
// 0 takes positions that were already skinned on the CPU (the faster path on llvmpipe).
in vec3 in_pos;
in vec3 in_normal;
in int in_part;
in ivec4 in_joints;
in vec4 in_weights;

uniform mat4 u_view;
uniform mat4 u_proj;
uniform float u_mask[MAX_JOINTS];  // 1 for the joints of the highlighted region

out vec3 v_normal;    // view space
out vec3 v_view_pos;  // view space
out float v_glow;     // how much the highlighted region moves this vertex (0..1)
flat out int v_part;

#include "common_skin.glsl"

void main() {
    vec3 p = in_pos;
#if GPU_SKINNING
    p += skin_offset(in_joints, in_weights);
#endif
    vec4 view_pos = u_view * vec4(p, 1.0);
    v_view_pos = view_pos.xyz;
    v_normal = mat3(u_view) * in_normal;
    v_part = in_part;
    v_glow = in_weights.x * u_mask[in_joints.x] + in_weights.y * u_mask[in_joints.y]
           + in_weights.z * u_mask[in_joints.z] + in_weights.w * u_mask[in_joints.w];
    gl_Position = u_proj * view_pos;
}
