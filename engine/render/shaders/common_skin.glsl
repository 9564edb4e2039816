// Translation skinning (DESIGN §2): p' = p + sum_k w_k * offset[j_k], at most 4 influences.
// Included by the vertex shaders that need it; MAX_JOINTS is defined by the loader.
uniform vec3 u_offsets[MAX_JOINTS];

vec3 skin_offset(ivec4 joints, vec4 weights) {
    return weights.x * u_offsets[joints.x] + weights.y * u_offsets[joints.y]
         + weights.z * u_offsets[joints.z] + weights.w * u_offsets[joints.w];
}
