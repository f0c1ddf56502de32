// meshbits (private): check_solid() with the caller's advice for a self-intersection, so that a
// cutter's error says what to change in its parameters and a mesh's does not.
#pragma once

#include <string_view>

#include "meshbits/fracture/boolean.hpp"

namespace meshbits::fracture_detail {

// What to do about a self-intersecting mesh or part (check_solid()'s advice).
inline constexpr const char* kMeshSelfIntersectionHint =
    "remove the self-intersections, e.g. MeshLab or PMP::autorefine";
// ... and about a self-intersecting cutter.
inline constexpr const char* kCutterSelfIntersectionHint =
    "reduce the cutter's displacement strength or raise its quality";

// check_solid(), with `self_intersection_hint` as the advice when the solid intersects itself.
Result<void> check_solid_hinted(const SolidMesh& solid, const BooleanEngine& engine,
                                std::string_view what, const char* self_intersection_hint);

}  // namespace meshbits::fracture_detail
