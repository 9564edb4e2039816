// Transform feedback: the GPU-skinned positions, read back to compare with the numpy path.
in vec3 in_pos;
in ivec4 in_joints;
in vec4 in_weights;

out vec3 out_pos;

#include "common_skin.glsl"

void main() {
    out_pos = in_pos + skin_offset(in_joints, in_weights);
}
