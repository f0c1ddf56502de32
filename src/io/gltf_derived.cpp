// meshbits: a glTF output that is re-serialised rather than byte-preserving: a copy with vertex
// colours (and an AO attribute). It passes the Khronos glTF-Validator; every GLB goes through
// assemble_glb() (gltf_glb.cpp). Fragments are written by fragments_write.cpp.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "gltf_internal.hpp"

namespace meshbits::detail {
namespace fs = std::filesystem;

namespace {

std::span<const uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

// The BIN chunk of assemble_glb(): one piece, or none (no BIN chunk) when `bin` is empty.
std::vector<std::span<const uint8_t>> pieces_of(std::span<const uint8_t> bin) {
  if (bin.empty()) return {};
  return {bin};
}

// New attribute data: per reservoir accessor, its colours then (optionally) its AO values.
struct ColorData {
  std::vector<uint8_t> extra;
  std::vector<size_t> color_offset, ao_offset;  // per slot, bytes into the colours / AO values
  size_t colors_size = 0;
};

ColorData color_data(const GltfState& g, std::span<const float> rgb, std::span<const float> ao) {
  ColorData d;
  std::vector<uint8_t>& extra = d.extra;
  d.color_offset.resize(g.positions.size());
  d.ao_offset.resize(g.positions.size());
  std::vector<float> tmp;
  for (size_t s = 0; s < g.positions.size(); ++s) {
    const GltfPositionAccessor& pa = g.positions[s];
    d.color_offset[s] = extra.size();
    tmp.resize(size_t{pa.count} * 3);
    for (uint32_t i = 0; i < pa.count; ++i)
      for (size_t c = 0; c < 3; ++c) {
        float x = rgb[size_t{pa.vertex(i)} * 3 + c];
        tmp[size_t{i} * 3 + c] = std::isnan(x) ? 0.0f : std::fmin(std::fmax(x, 0.0f), 1.0f);
      }
    append_floats(extra, tmp.data(), tmp.size());
  }
  d.colors_size = extra.size();
  if (!ao.empty()) {
    for (size_t s = 0; s < g.positions.size(); ++s) {
      const GltfPositionAccessor& pa = g.positions[s];
      d.ao_offset[s] = extra.size() - d.colors_size;
      tmp.resize(pa.count);
      for (uint32_t i = 0; i < pa.count; ++i) tmp[i] = ao[pa.vertex(i)];
      append_floats(extra, tmp.data(), tmp.size());
    }
  }
  return d;
}

// Buffer views and accessors of the new attributes (in buffer `buffer_index` from `base_offset`),
// and COLOR_0 (and _AO) on every primitive whose POSITION is a reservoir accessor. Throws what
// nlohmann::json throws on a document of unexpected shape.
void add_color_accessors(nlohmann::json& doc, const GltfState& g, const ColorData& d, bool with_ao,
                         size_t buffer_index, size_t base_offset) {
  auto& views = doc["bufferViews"];
  auto add_view = [&](size_t offset, size_t length, size_t stride) {
    nlohmann::json v;
    v["buffer"] = buffer_index;
    v["byteOffset"] = base_offset + offset;
    v["byteLength"] = length;
    v["byteStride"] = stride;
    v["target"] = 34962;
    views.push_back(v);
    return views.size() - 1;
  };
  const size_t color_view = add_view(0, d.colors_size, 12);
  const size_t ao_view = !with_ao ? 0 : add_view(d.colors_size, d.extra.size() - d.colors_size, 4);
  auto& accessors = doc["accessors"];
  std::map<uint32_t, std::pair<size_t, size_t>> new_accessors;  // position accessor -> (color, ao)
  auto add_accessor = [&](size_t view, size_t offset, uint32_t count, const char* type) {
    nlohmann::json a;
    a["bufferView"] = view;
    a["byteOffset"] = offset;
    a["componentType"] = kComponentFloat;
    a["count"] = count;
    a["type"] = type;
    accessors.push_back(a);
    return accessors.size() - 1;
  };
  for (size_t s = 0; s < g.positions.size(); ++s) {
    const GltfPositionAccessor& pa = g.positions[s];
    if (pa.count == 0) continue;
    const size_t ci = add_accessor(color_view, d.color_offset[s], pa.count, "VEC3");
    const size_t ai = with_ao ? add_accessor(ao_view, d.ao_offset[s], pa.count, "SCALAR") : 0;
    new_accessors[pa.accessor] = {ci, ai};
  }
  if (doc.contains("meshes"))
    for (auto& m : doc["meshes"]) {
      if (!m.contains("primitives")) continue;
      for (auto& p : m["primitives"]) {
        if (!p.contains("attributes") || !p["attributes"].contains("POSITION")) continue;
        const auto& pv = p["attributes"]["POSITION"];
        if (!pv.is_number_unsigned()) continue;
        auto it = new_accessors.find(pv.get<uint32_t>());
        if (it == new_accessors.end()) continue;
        p["attributes"]["COLOR_0"] = it->second.first;
        if (with_ao) p["attributes"]["_AO"] = it->second.second;
      }
    }
}

}  // namespace

Result<void> save_gltf_with_vertex_colors(const MeshFileState& state, const fs::path& out,
                                          std::span<const float> rgb, std::span<const float> ao,
                                          const MeshFile::SaveOptions& options_in) {
  const GltfState& g = *state.gltf;
  MeshFile::SaveOptions options = options_in;
  options.allow_overwrite_input = false;
  auto built = build_gltf(state, out, options, /*zero_copy=*/false);
  if (!built) return built.error();
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(built->json);
  } catch (const std::exception& e) {
    return Error{Status::kParseError, file_prefix(state.path) + "JSON: " + e.what()};
  }
  const ColorData data = color_data(g, rgb, ao);
  const std::vector<uint8_t>& extra = data.extra;
  if (extra.empty())
    return Error{Status::kInvalidArgument,
                 file_prefix(state.path) + "no POSITION accessor to attach colours to"};

  // Where the data goes: the GLB BIN buffer (appended), else a new buffer.
  std::vector<OutputFile> files;
  std::vector<uint8_t> bin;  // GLB: new BIN payload
  GlbPieces glb;
  std::string json;
  fs::path colors_file;
  size_t buffer_index = 0, base_offset = 0;
  const bool glb_bin = state.format == FileFormat::kGlb && !g.buffers.empty() &&
                       g.buffers[0].kind == GltfBuffer::Kind::kGlbBin;
  try {
    auto& buffers = doc["buffers"];
    if (glb_bin) {
      const std::span<const uint8_t> old =
          built->patched[0].empty()
              ? g.buffer_bytes(0)
              : std::span<const uint8_t>(built->patched[0]).first(g.buffers[0].byte_length);
      bin.assign(old.begin(), old.end());
      pad4(bin);
      base_offset = bin.size();
      bin.insert(bin.end(), extra.begin(), extra.end());
      buffers[0]["byteLength"] = bin.size();
      buffer_index = 0;
    } else {
      nlohmann::json b;
      b["byteLength"] = extra.size();
      if (state.format == FileFormat::kGlb) {
        b["uri"] = "data:application/octet-stream;base64," + base64_encode(extra);
      } else {
        const fs::path out_dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
        const std::string name = out.stem().string() + "_colors.bin";
        colors_file = out_dir / name;
        b["uri"] = percent_encode_path(name);
        bool clash = same_file(colors_file, state.path);
        for (const GltfBuffer& gb : g.buffers)
          clash =
              clash || (gb.kind == GltfBuffer::Kind::kExternal && same_file(colors_file, gb.file));
        for (const GltfExternalRef& im : g.images) clash = clash || same_file(colors_file, im.file);
        if (clash)
          return Error{Status::kInvalidArgument,
                       file_prefix(colors_file) + "would overwrite a file the input uses"};
      }
      buffer_index = buffers.is_array() ? buffers.size() : 0;
      buffers.push_back(b);
    }
    add_color_accessors(doc, g, data, !ao.empty(), buffer_index, base_offset);
    json = doc.dump();
    for (size_t i = 0; i < g.buffers.size(); ++i)
      if (!built->sidecar[i].empty())
        files.push_back({built->sidecar[i], {built->patched[i]}, built->sidecar_replace[i] != 0});
    if (!colors_file.empty())
      files.push_back(
          {colors_file,
           {extra},
           options.replace_other_files || referenced_by_existing_gltf(out, colors_file)});
    if (state.format == FileFormat::kGlb) {
      // Keep chunks that follow BIN (or JSON when there is no BIN) as they are.
      const size_t after = g.bin_size > 0 ? g.bin_begin + g.bin_size : json_chunk_end(g);
      const std::span<const uint8_t> trailing = std::span(g.file).subspan(after);
      std::span<const uint8_t> bin_span =
          glb_bin ? std::span<const uint8_t>(bin) : std::span<const uint8_t>();
      if (!glb_bin && g.bin_size > 0) bin_span = std::span(g.file).subspan(g.bin_begin, g.bin_size);
      auto assembled = assemble_glb(as_bytes(json), pieces_of(bin_span), trailing);
      if (!assembled)
        return Error{assembled.status(), file_prefix(out) + assembled.error().message};
      glb = std::move(*assembled);
      files.push_back({out, glb.pieces()});
    } else {
      files.push_back(
          {out, {std::span(reinterpret_cast<const uint8_t*>(json.data()), json.size())}});
    }
  } catch (const std::exception& e) {
    return Error{Status::kParseError, file_prefix(state.path) + "JSON: " + e.what()};
  }
  return write_files_atomically(files, built->protect);
}

}  // namespace meshbits::detail
