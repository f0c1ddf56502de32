// meshbits: write_fragments(): fragments of a source mesh file as GLB / glTF (the source's
// materials, textures, images and samplers copied, the node transform kept) or OBJ + MTL.
#include "gltf_internal.hpp"
#include "surface_internal.hpp"

namespace meshbits::detail {

Result<void> write_fragments_impl(const MeshFileState&, const std::filesystem::path& out,
                                  const std::vector<FragmentMesh>&, const FragmentWriteOptions&) {
  return Error{Status::kUnsupported, file_prefix(out) + "write_fragments: not yet"};
}

}  // namespace meshbits::detail
