// Picking pass: the same (skinned) geometry; the fragment writes the triangle index + 1.
in vec3 in_pos;
in ivec4 in_joints;
in vec4 in_weights;

uniform mat4 u_mvp;   // proj * view
uniform mat3 u_nview; // the view's rotation, for normals

#include "common_skin.glsl"

void main() {
    vec3 p = in_pos;
#if GPU_SKINNING
    p += skin_offset(in_joints, in_weights);
#endif
    gl_Position = u_mvp * vec4(p, 1.0);
}
