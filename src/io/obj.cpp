// meshbits: exact Wavefront OBJ reading and token-preserving writing.
//
// Only `v`, `f`, `o` and `g` statements are interpreted; every byte of the file is kept and save()
// replaces only the coordinate tokens whose float32 value changed, with the shortest text that
// std::from_chars<float> reads back to the same bits (std::to_chars).
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "internal.hpp"
#include "obj_text.hpp"

namespace meshbits::detail {
namespace fs = std::filesystem;

namespace {

std::string shortest(float f) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, f);
  return std::string(buf, r.ptr);
}

Error line_error(const fs::path& path, size_t line, const std::string& what) {
  return Error{Status::kParseError,
               file_prefix(path) + "line " + std::to_string(line) + ": " + what};
}

uint32_t bits_of(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

}  // namespace

Result<MeshFileState> load_obj(const fs::path& path, std::vector<uint8_t> bytes,
                               const MeshFile::LoadOptions& options) {
  MeshFileState state;
  state.format = FileFormat::kObj;
  state.path = path;
  auto obj = std::make_unique<ObjState>();
  const char* d = reinterpret_cast<const char*>(bytes.data());
  const size_t n = bytes.size();
  Mesh& mesh = state.mesh;
  // An OBJ is text: a NUL byte means binary data (or a file that is not an OBJ at all).
  if (const void* nul = n > 0 ? std::memchr(d, 0, n) : nullptr; nul != nullptr)
    return Error{Status::kParseError, file_prefix(path) + "byte " +
                                          std::to_string(static_cast<const char*>(nul) - d) +
                                          " is a NUL: this is binary data, not an OBJ text file"};

  std::vector<Token> tokens;
  std::vector<uint32_t> face;
  size_t p = 0, lines = 0;
  int64_t max_forward = -1;  // largest 1-based index that referred to a not-yet-defined vertex
  size_t max_forward_line = 0;
  Instance current;
  auto close_instance = [&]() {
    current.triangle_count =
        static_cast<uint32_t>(mesh.triangles.size() / 3) - current.first_triangle;
    if (current.triangle_count > 0) mesh.instances.push_back(current);
  };

  while (p < n) {
    const size_t line = lines + 1;
    p = read_line(d, n, p, tokens, lines);
    if (tokens.empty()) continue;
    const std::string_view key(d + tokens[0].begin, tokens[0].end - tokens[0].begin);
    auto tok = [&](size_t i) {
      return std::string_view(d + tokens[i].begin, tokens[i].end - tokens[i].begin);
    };
    if (key == "v") {
      const size_t count = tokens.size() - 1;
      if (count < 3 || count > 7)
        return line_error(
            path, line,
            "'v' needs 3 to 7 numbers (x y z [w] [r g b]), found " + std::to_string(count));
      if (mesh.positions.size() / 3 >= std::numeric_limits<uint32_t>::max())
        return line_error(path, line, "more than 2^32 - 1 vertices");
      for (size_t i = 1; i <= count; ++i) {
        float f;
        if (!parse_float(tok(i), f)) {
          std::string what(
              1, '\'');  // built by appends: GCC 12 warns (-Wrestrict) on "'" + std::string
          what.append(tok(i))
              .append("' is not a number (vertex coordinate ")
              .append(std::to_string(i))
              .append(")");
          return line_error(path, line, what);
        }
        if (i <= 3) {
          mesh.positions.push_back(f);
          obj->token_begin.push_back(tokens[i].begin);
          obj->token_length.push_back(static_cast<uint32_t>(tokens[i].end - tokens[i].begin));
        }
      }
      obj->numbers_end.push_back(tokens[count].end);
    } else if (key == "f") {
      // Faces are validated with every load option (so that every command accepts and refuses
      // the same files); only a full load stores their triangles.
      if (tokens.size() < 4)
        return line_error(
            path, line,
            "a face needs at least 3 vertices, found " + std::to_string(tokens.size() - 1));
      const int64_t defined = static_cast<int64_t>(mesh.positions.size() / 3);
      face.clear();
      for (size_t i = 1; i < tokens.size(); ++i) {
        const std::string_view ref = tok(i);
        // v, v/vt, v//vn or v/vt/vn: the position index is required, the others only checked.
        std::string_view parts[3];
        size_t nparts = 0, start = 0;
        bool bad = false;
        for (size_t k = 0; k <= ref.size(); ++k) {
          if (k == ref.size() || ref[k] == '/') {
            if (nparts == 3) {
              bad = true;
              break;
            }
            parts[nparts++] = ref.substr(start, k - start);
            start = k + 1;
          }
        }
        int64_t v = 0, other = 0;
        if (!bad) bad = !parse_int(parts[0], v) || v == 0;
        if (!bad && nparts == 2) bad = !parse_int(parts[1], other) || other == 0;
        if (!bad && nparts == 3)
          bad = (!parts[1].empty() && (!parse_int(parts[1], other) || other == 0)) ||
                !parse_int(parts[2], other) || other == 0;
        if (bad)
          return line_error(
              path, line,
              "bad face vertex '" + std::string(ref) + "' (expected v, v/vt, v//vn or v/vt/vn)");
        int64_t index;
        if (v < 0) {
          index = defined + v;
          if (index < 0)
            return line_error(path, line,
                              "face index " + std::to_string(v) +
                                  " refers before the first vertex (" + std::to_string(defined) +
                                  " defined so far)");
        } else {
          index = v - 1;
          if (index >= std::numeric_limits<uint32_t>::max())
            return line_error(path, line, "face index too large");
          if (index >= defined && v > max_forward) {
            if (max_forward < 0) max_forward_line = line;
            max_forward = v;
          }
        }
        face.push_back(static_cast<uint32_t>(index));
      }
      for (size_t i = 1; options.triangles && i + 1 < face.size(); ++i) {
        mesh.triangles.push_back(face[0]);
        mesh.triangles.push_back(face[i]);
        mesh.triangles.push_back(face[i + 1]);
      }
    } else if (options.triangles && (key == "o" || key == "g")) {
      close_instance();
      current = Instance{};
      current.first_triangle = static_cast<uint32_t>(mesh.triangles.size() / 3);
      for (size_t i = 1; i < tokens.size(); ++i) {
        if (i > 1) current.name += ' ';
        current.name += tok(i);
      }
    }
  }
  close_instance();
  const int64_t total = static_cast<int64_t>(mesh.positions.size() / 3);
  if (total == 0)
    return Error{Status::kParseError,
                 file_prefix(path) +
                     (n == 0 ? std::string("the file is empty")
                             : "no vertex ('v x y z' line) in " + std::to_string(lines) + " line" +
                                   (lines == 1 ? "" : "s")) +
                     ": not an OBJ mesh"};
  if (max_forward > total)
    return line_error(path, max_forward_line,
                      "face index " + std::to_string(max_forward) +
                          " is out of range (the file has " + std::to_string(total) + " vertices)");
  if (mesh.triangles.size() / 3 > std::numeric_limits<uint32_t>::max())
    return Error{Status::kUnsupported, file_prefix(path) + "more than 2^32 - 1 triangles"};
  obj->original = mesh.positions;
  obj->file = std::move(bytes);
  state.obj = std::move(obj);
  return state;
}

namespace {

Result<void> check_not_input(const MeshFileState& state, const fs::path& out,
                             const MeshFile::SaveOptions& options) {
  if (!options.allow_overwrite_input && !state.path.empty() && same_file(out, state.path))
    return Error{Status::kInvalidArgument,
                 file_prefix(out) +
                     "refusing to overwrite the input file (write elsewhere, or set "
                     "SaveOptions::allow_overwrite_input)"};
  return {};
}

// What the writer must never touch: the input (unless it may be replaced) and options.protect.
std::vector<fs::path> protected_files(const MeshFileState& state,
                                      const MeshFile::SaveOptions& options) {
  std::vector<fs::path> p = options.protect;
  if (!options.allow_overwrite_input && !state.path.empty()) p.push_back(state.path);
  return p;
}

}  // namespace

Result<void> save_obj(const MeshFileState& state, const fs::path& out,
                      const MeshFile::SaveOptions& options) {
  if (auto r = check_not_input(state, out, options); !r) return r;
  const ObjState& obj = *state.obj;
  const std::vector<float>& now = state.mesh.positions;
  std::vector<uint8_t> bytes;
  bytes.reserve(obj.file.size() + obj.file.size() / 8);
  size_t at = 0;
  for (size_t i = 0; i < now.size(); ++i) {
    if (bits_of(now[i]) == bits_of(obj.original[i])) continue;
    if (!std::isfinite(now[i]))
      return Error{Status::kInvalidMesh, file_prefix(out) + "vertex " + std::to_string(i / 3) +
                                             " coordinate " + std::to_string(i % 3) +
                                             " is not finite; refusing to write it"};
    const std::string text = shortest(now[i]);
    bytes.insert(bytes.end(), obj.file.begin() + static_cast<std::ptrdiff_t>(at),
                 obj.file.begin() + static_cast<std::ptrdiff_t>(obj.token_begin[i]));
    bytes.insert(bytes.end(), text.begin(), text.end());
    at = obj.token_begin[i] + obj.token_length[i];
  }
  bytes.insert(bytes.end(), obj.file.begin() + static_cast<std::ptrdiff_t>(at), obj.file.end());
  return write_files_atomically({OutputFile{out, {bytes}}}, protected_files(state, options));
}

Result<void> save_obj_with_vertex_colors(const MeshFileState& state, const fs::path& out,
                                         std::span<const float> rgb,
                                         const MeshFile::SaveOptions& options_in) {
  MeshFile::SaveOptions options = options_in;
  options.allow_overwrite_input = false;
  if (auto r = check_not_input(state, out, options); !r) return r;
  const ObjState& obj = *state.obj;
  const std::vector<float>& now = state.mesh.positions;
  std::vector<uint8_t> bytes;
  bytes.reserve(obj.file.size() + obj.numbers_end.size() * 30);
  auto append = [&](std::string_view s) { bytes.insert(bytes.end(), s.begin(), s.end()); };
  size_t at = 0;
  for (size_t v = 0; v < obj.numbers_end.size(); ++v) {
    bytes.insert(bytes.end(), obj.file.begin() + static_cast<std::ptrdiff_t>(at),
                 obj.file.begin() + static_cast<std::ptrdiff_t>(obj.token_begin[3 * v]));
    for (size_t c = 0; c < 3; ++c) {
      const size_t i = 3 * v + c;
      if (c > 0) append(" ");
      if (bits_of(now[i]) == bits_of(obj.original[i])) {
        append(std::string_view(reinterpret_cast<const char*>(obj.file.data()) + obj.token_begin[i],
                                obj.token_length[i]));
      } else {
        if (!std::isfinite(now[i]))
          return Error{Status::kInvalidMesh,
                       file_prefix(out) + "vertex " + std::to_string(v) + " is not finite"};
        append(shortest(now[i]));
      }
    }
    for (size_t c = 0; c < 3; ++c) {
      float x = rgb[3 * v + c];
      x = std::isnan(x) ? 0.0f : std::fmin(std::fmax(x, 0.0f), 1.0f);
      append(" ");
      append(shortest(x));
    }
    at = obj.numbers_end[v];
  }
  bytes.insert(bytes.end(), obj.file.begin() + static_cast<std::ptrdiff_t>(at), obj.file.end());
  return write_files_atomically({OutputFile{out, {bytes}}}, protected_files(state, options));
}

}  // namespace meshbits::detail
