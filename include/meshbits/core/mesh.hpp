// meshbits: the in-memory mesh the library works on.
//
// `positions` are the reservoir's vertices: every float32 position stored in the file, each
// stored element exactly once (a glTF POSITION accessor shared by several primitives contributes
// its vertices once). `triangles` index into them as the file draws them; `instances` say where
// a range of triangles is drawn in the scene (glTF node transforms; identity for OBJ).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "meshbits/core/attributes.hpp"

namespace meshbits {

struct Instance {
  // Column-major 4x4 local-to-world transform (glTF convention), identity for OBJ.
  std::array<float, 16> transform{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  uint32_t first_triangle = 0;  // range in Mesh::triangles, counted in triangles
  uint32_t triangle_count = 0;
  std::string name;  // node or object name, may be empty
};

struct Mesh {
  std::vector<float> positions;     // x,y,z per vertex, float32 exactly as stored in the file
  std::vector<uint32_t> triangles;  // 3 indices per triangle into positions (vertex numbers)
  std::vector<Instance> instances;  // where triangle ranges are drawn; may repeat a range

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return triangles.size() / 3; }
  // True when the instances draw triangles with more than one transform (several nodes, GPU
  // instancing, meshes under different nodes). write_fragments() places the pieces with the first
  // instance's transform only: a caller may warn (the meshbits CLI does).
  bool has_several_transforms() const {
    for (const Instance& i : instances)
      if (i.transform != instances[0].transform) return true;
    return false;
  }
};

// One piece of a fractured mesh (decode_fracture() makes them, write_fragments_glb() writes
// them), in the fragment's local frame: the world position of a vertex is positions + offset.
struct FragmentMesh {
  std::string name;                 // node and mesh name
  std::vector<float> positions;     // x,y,z per vertex (finite)
  std::vector<uint32_t> triangles;  // 3 vertex numbers per triangle, counter-clockwise = front
  std::vector<uint8_t> interior;  // 1 per triangle: 1 = face created by a cut, 0 = original surface
  std::array<float, 3> offset{0, 0, 0};  // translation of the fragment's node
  // With DecodeFractureOptions::attributes: the input surface's channels (same names, plus NORMAL
  // and TEXCOORD_0 when the input lacks them), one element per fragment VERTEX (vertices are split
  // where the input's attributes are, e.g. UV seams, and at the crack's rim). Empty: positions only.
  std::vector<AttributeChannel> attributes;
  // Per triangle: the input's material index for surface faces, kInteriorMaterial for cut faces
  // (attributes.hpp). Empty: not known (every surface face in the default material).
  std::vector<int32_t> materials;

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return triangles.size() / 3; }
};

}  // namespace meshbits
