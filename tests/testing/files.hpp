// Test-only: small file helpers shared by the I/O and CLI suites.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "testing/point_meshes.hpp"

namespace meshbits::testing {

// Writes `s` to `p` as it is (binary), replacing the file.
inline void write_text(const std::filesystem::path& p, std::string_view s) {
  std::ofstream f(p, std::ios::binary);
  f.write(s.data(), static_cast<std::streamsize>(s.size()));
}

// The names in `dir`, sorted: what a write left behind.
inline std::vector<std::string> directory_entries(const std::filesystem::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

inline std::vector<uint8_t> bytes_of(std::string_view s) { return {s.begin(), s.end()}; }

// A closed UV sphere with seam duplicates as an OBJ (positions + triangles), written with 9 digits.
inline void write_sphere_obj(const std::filesystem::path& path, int rings = 24, int segments = 40) {
  const auto p = seamed_sphere(rings, segments, 1.0f, 0.25f, 0.5f, -0.125f);
  std::ofstream o(path);
  o << "# generated sphere\no sphere\n";
  char buf[128];
  for (size_t v = 0; v < p.size() / 3; ++v) {
    std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", double{p[3 * v]}, double{p[3 * v + 1]},
                  double{p[3 * v + 2]});
    o << buf;
  }
  const int w = segments + 1;
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      const int a = i * w + j + 1, b = a + 1, c = a + w, d = c + 1;
      o << "f " << a << " " << c << " " << b << "\nf " << b << " " << c << " " << d << "\n";
    }
  }
}

}  // namespace meshbits::testing
