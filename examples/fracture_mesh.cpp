// fracture_mesh: a pre-fractured asset at load time. The mesh file carries a fracture record in
// its positions; the program rebuilds the sealed fragments with the CGAL boolean engine and
// writes them as one GLB (one node per fragment, cut faces as their own material).
//   fracture_mesh MESH OUT.glb               the mesh already carries a fracture record
//   fracture_mesh MESH RECIPE.json OUT.glb   encode the recipe into the (in-memory) mesh first
// Links meshbits::io (files) and meshbits::boolean_cgal (GPL-3.0-or-later: LICENSE); a program
// with its own boolean library passes its own BooleanEngine instead.
// Exit 0 on success, 1 on usage, 2 on any error (printed as "fracture_mesh: error: ...").
#include <meshbits/fracture/boolean_cgal.hpp>
#include <meshbits/fracture/encode_fracture.hpp>
#include <meshbits/io/mesh_file.hpp>

#include <cmath>
#include <cstdio>
#include <string>

namespace {

int fail(const std::string& where, const meshbits::Error& e) {
  std::fprintf(stderr, "fracture_mesh: error: %s: %s (%s)\n", where.c_str(), e.message.c_str(),
               meshbits::status_name(e.status));
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::fprintf(stderr, "usage: fracture_mesh MESH [RECIPE.json] OUT.glb\n");
    return 1;
  }
  const std::string mesh_path = argv[1], out = argv[argc - 1];
  const meshbits::BooleanEngine& engine = meshbits::cgal_boolean_engine();

  meshbits::Result<meshbits::MeshFile> file = meshbits::MeshFile::load(mesh_path);
  if (!file) return fail(mesh_path, file.error());
  std::printf("%s: %zu vertices, %zu triangles\n", mesh_path.c_str(), file->mesh().vertex_count(),
              file->mesh().triangle_count());

  if (argc == 4) {
    meshbits::Result<meshbits::Recipe> recipe = meshbits::read_recipe_json(argv[2]);
    if (!recipe) return fail(argv[2], recipe.error());
    meshbits::Result<meshbits::EncodeFractureReport> enc =
        meshbits::encode_fracture(file->ref(), *recipe, engine);
    if (!enc) return fail(mesh_path, enc.error());
    std::printf(
        "encoded %s: fracture record of %zu bytes (%zu planes, %zu cylinders, %zu volumes), "
        "max displacement %.3g (bound %.3g)\n",
        argv[2], enc->record_bytes, enc->quantized.planes.size(), enc->quantized.cylinders.size(),
        enc->quantized.volumes.size(),
        std::fmax(
            enc->write.measured_displacement[0],
            std::fmax(enc->write.measured_displacement[1], enc->write.measured_displacement[2])),
        enc->write.bound.max());
  }

  // Load time: the positions and triangles are all the decoder needs.
  meshbits::Result<meshbits::DecodedFracture> dec =
      meshbits::decode_fracture(file->positions(), file->mesh().triangles, engine);
  if (!dec) return fail(mesh_path, dec.error());
  double sum = 0;
  size_t triangles = 0;
  for (size_t i = 0; i < dec->fragments.size(); ++i) {
    sum += dec->volumes[i];
    triangles += dec->fragments[i].triangle_count();
  }
  std::printf(
      "fracture record '%s': %zu fragments, %zu triangles, volumes sum %.6g of %.6g "
      "(%.2g relative), %.0f ms (booleans %.0f ms)\n",
      meshbits::escape_name(dec->record).c_str(), dec->fragments.size(), triangles, sum,
      dec->input_volume, std::fabs(sum - dec->input_volume) / std::fabs(dec->input_volume),
      dec->ms.decode + dec->ms.check_mesh + dec->ms.cutters + dec->ms.fracture + dec->ms.convert,
      dec->ms.fracture);

  if (meshbits::Result<void> w = meshbits::write_fragments(out, dec->fragments); !w)
    return fail(out, w.error());
  std::printf("wrote %s\n", out.c_str());
  return 0;
}
