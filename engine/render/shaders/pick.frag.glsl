out int f_id;

void main() {
    f_id = gl_PrimitiveID + 1;
}
