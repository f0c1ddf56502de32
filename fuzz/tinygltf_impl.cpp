// tinygltf's implementation compiled into fuzz_gltf, so that the glTF parser the loader calls is
// instrumented (coverage, ASan, UBSan) too: the executable's definitions take precedence over the
// uninstrumented Debian libtinygltf.so that meshbits_io links. Same header, same configuration
// (nlohmann JSON, stb_image from libstb), as README.Debian of libtinygltf-dev describes.
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
