// Toon pass, vertex stage. Kept lean: on llvmpipe every attribute and varying is CPU work.
// GPU_SKINNING = 1 skins here from the joint-offset uniform array; 0 takes positions already
// skinned on the CPU (faster on llvmpipe). HIGHLIGHT = 1 adds the region glow.
in vec3 in_pos;
in vec3 in_normal;
in int in_part;
#if GPU_SKINNING || HIGHLIGHT
in ivec4 in_joints;
in vec4 in_weights;
#endif

uniform mat4 u_mvp;   // proj * view
uniform mat3 u_nview; // the view's rotation, for normals

out vec3 v_normal;  // view space
flat out int v_part;
#if HIGHLIGHT
uniform float u_mask[MAX_JOINTS];  // 1 for the joints of the highlighted region
out float v_glow;                  // how much the highlighted region moves this vertex
#endif

#include "common_skin.glsl"

void main() {
    vec3 p = in_pos;
#if GPU_SKINNING
    p += skin_offset(in_joints, in_weights);
#endif
    v_normal = u_nview * in_normal;
    v_part = in_part;
#if HIGHLIGHT
    v_glow = in_weights.x * u_mask[in_joints.x] + in_weights.y * u_mask[in_joints.y]
           + in_weights.z * u_mask[in_joints.z] + in_weights.w * u_mask[in_joints.w];
#endif
    gl_Position = u_mvp * vec4(p, 1.0);
}
