// meshbits: the volume cutter from a field sampled by the caller (src/fracture/cutter_mesh.cpp),
// for fracture_recipe.cpp's build_volume(), which samples the recipe's noise in parallel. Not
// installed.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "meshbits/fracture/cutter.hpp"
#include "meshbits/fracture/marching_cubes.hpp"

namespace meshbits {

// make_volume_cutter(vol, crop) with the field already sampled: samples[(k * q + j) * q + i] is
// the field at grid point (-1 + 2i / (q - 1), ...) for q = vol.quality, for every sample
// volume_sample_range(vol, vol.region) keeps (the others are ignored). vol.field is not called.
// The samples become the grid (no copy). The same result and errors as make_volume_cutter() when
// they are the field's values; kInvalidArgument when there are not q^3 of them.
Result<SolidMesh> make_volume_cutter_from_samples(const VolumeCutterParams& vol,
                                                  std::vector<double> samples,
                                                  CutterCrop* crop = nullptr);

// marching_cubes(grid, threshold) for a window of a larger grid: grid's sample (i, j, k) is the
// larger grid's sample first + (i, j, k), and vertex positions are computed from the larger
// grid's indices (origin + spacing * (first + ...), the same doubles). The window's surface is the
// larger grid's, triangle for triangle and in the same order, when every sample of the larger
// grid outside the window is outside (NaN or <= threshold) and the window has one layer of such
// samples on each side that does not reach the larger grid's boundary.
SolidMesh marching_cubes_window(const ScalarGrid& grid, double threshold,
                                const std::array<int64_t, 3>& first);

}  // namespace meshbits
