// meshbits: glTF 2.0 (.gltf / .glb) reading with tinygltf, phase by phase.
//
// tinygltf parses the document (its model is dropped after load); our own pass over the JSON text
// finds the spans a save patches (json_text.hpp) and the files the buffers refer to. Saving never
// re-serialises the document (gltf_save.cpp). See docs/io.md.
#include <tiny_gltf.h>

#include <algorithm>
#include <limits>
#include <map>
#include <tuple>

#include "gltf_internal.hpp"

namespace meshbits::detail {
namespace fs = std::filesystem;
namespace jt = json_text;

// Deepest JSON nesting accepted (tinygltf parses recursively; 15,000 levels overflow the stack).
constexpr size_t kMaxJsonDepth = 256;

const unsigned char* GltfLoad::buffer_data(uint32_t i) const {
  return g.buffers[i].kind == GltfBuffer::Kind::kGlbBin ? bytes.data() + g.bin_begin
                                                        : model.buffers[i].data.data();
}

namespace {

// ---- tinygltf glue -----------------------------------------------------------------------

bool noop_image_loader(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                       const unsigned char*, int, void*) {
  return true;  // images are never decoded: meshbits does not need them
}

// tinygltf asks for files by its own decoding of the uri; we answer only for the buffer files we
// resolved ourselves (so images are never read and nothing is looked up in the working directory).
struct FsContext {
  std::map<std::string, fs::path> files;  // tinygltf's name -> our resolved path
  std::string read_error;
  // meshopt fallback buffers (no uri, no bytes in the file): tinygltf is given a uri for each
  // (inserted at `at` in the JSON text it parses) and reads byteLength zero bytes, which the
  // decoder then overwrites (gltf_compressed.cpp).
  std::map<std::string, size_t> zero_files;             // name -> byteLength
  std::vector<std::pair<size_t, std::string>> inserts;  // (offset after '{', text)
};

bool fs_exists(const std::string& name, void* user) {
  const auto* ctx = static_cast<FsContext*>(user);
  return ctx->files.count(name) != 0 || ctx->zero_files.count(name) != 0;
}
std::string fs_expand(const std::string& name, void*) { return name; }
bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& name,
             void* user) {
  auto* ctx = static_cast<FsContext*>(user);
  if (auto z = ctx->zero_files.find(name); z != ctx->zero_files.end()) {
    out->assign(z->second, 0);
    return true;
  }
  auto it = ctx->files.find(name);
  if (it == ctx->files.end()) return false;
  auto bytes = read_file(it->second);
  if (!bytes) {
    ctx->read_error = bytes.error().message;
    if (err) *err = bytes.error().message;
    return false;
  }
  *out = std::move(*bytes);
  return true;
}
bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err = "meshbits never writes through tinygltf";
  return false;
}

// ---- phase 1: the JSON text and the GLB chunks ---------------------------------------------

Result<void> locate_json(const GltfLoad& load, const fs::path& path, FileFormat format) {
  const std::vector<uint8_t>& bytes = load.bytes;
  GltfState& g = load.g;
  if (format == FileFormat::kGlb) {
    auto layout = parse_glb(path, bytes);
    if (!layout) return layout.error();
    g.json = {layout->json_begin, layout->json_begin + layout->json_size};
    // Some writers pad the JSON chunk with NULs instead of spaces: they are not part of the text.
    while (g.json.end > g.json.begin && bytes[g.json.end - 1] == 0) --g.json.end;
    if (layout->has_bin) {
      g.bin_begin = layout->bin_begin;
      g.bin_size = layout->bin_size;
    }
  } else {
    if (bytes.size() >= 4 && read_u32(bytes.data()) == kGlbMagic)
      return load.parse_error("this is a binary glTF (GLB) file; name it .glb");
    g.json = {0, bytes.size()};
  }
  return {};
}

std::string_view json_text_of(const GltfLoad& load) {
  return {reinterpret_cast<const char*>(load.bytes.data()) + load.g.json.begin, load.g.json.size()};
}

// The root object of the JSON text, nesting depth checked.
Result<jt::Span> json_root(const GltfLoad& load, std::string_view text) {
  auto root = jt::document(text);
  if (!root) return load.parse_error("invalid JSON: " + root.error().message.substr(6));
  if (const size_t depth = jt::nesting_depth(text); depth > kMaxJsonDepth)
    return load.parse_error("the JSON nests arrays and objects " + std::to_string(depth) +
                            " levels deep; meshbits reads at most " +
                            std::to_string(kMaxJsonDepth) +
                            " (a glTF needs fewer than 10; deeper \"extras\" are refused)");
  if (jt::kind_of(text, *root) != jt::Kind::kObject)
    return load.parse_error("the JSON document is not an object");
  return *root;
}

// The elements of the root's array `key` (none when it is absent). Messages without the prefix.
Result<std::vector<jt::Span>> list_of(std::string_view text, jt::Span root, std::string_view key) {
  auto arr = jt::member(text, root, key);
  if (!arr) {
    if (arr.status() == Status::kNotFound) return std::vector<jt::Span>{};
    return arr.error();
  }
  if (jt::kind_of(text, *arr) != jt::Kind::kArray)
    return Error{Status::kParseError, "'" + std::string(key) + "' is not an array"};
  return jt::elements(text, *arr);
}

// ---- phase 2: our own pass over the JSON text ----------------------------------------------

Result<void> check_integer_fields(const GltfLoad& load, std::string_view text, jt::Span root) {
  // Sizes and offsets must be non-negative integers (tinygltf silently reads a negative or
  // fractional byteOffset as 0 or truncates it, and the glTF validator calls both errors).
  for (const auto& [list, fields] :
       {std::pair<const char*, std::vector<const char*>>{
            "accessors", {"byteOffset", "count", "bufferView", "componentType"}},
        {"bufferViews", {"byteOffset", "byteLength", "byteStride", "buffer"}},
        {"buffers", {"byteLength"}}}) {
    auto items = list_of(text, root, list);
    if (!items) return load.parse_error(items.error().message);
    for (size_t i = 0; i < items->size(); ++i) {
      const jt::Span item = (*items)[i];
      if (jt::kind_of(text, item) != jt::Kind::kObject)
        return load.parse_error(std::string(list) + "[" + std::to_string(i) + "] is not an object");
      for (const char* field : fields) {
        auto v = jt::member(text, item, field);
        if (!v) continue;
        const std::string_view token = text.substr(v->begin, v->size());
        if (jt::kind_of(text, *v) != jt::Kind::kNumber ||
            token.find_first_not_of("0123456789") != std::string_view::npos || token.size() > 19)
          return load.parse_error(std::string(list) + "[" + std::to_string(i) + "]." + field +
                                  " is " + std::string(token.substr(0, 40)) +
                                  ", not a non-negative integer");
      }
    }
  }
  return {};
}

// The buffers' kinds, uris and resolved files (registered in fs_ctx for tinygltf's callbacks).
Result<void> read_buffer_uris(const GltfLoad& load, std::string_view text, jt::Span root,
                              const fs::path& path, FileFormat format,
                              const MeshFile::LoadOptions& options, bool in_memory,
                              FsContext& fs_ctx) {
  GltfState& g = load.g;
  auto buffers_json = list_of(text, root, "buffers");
  if (!buffers_json) return load.parse_error(buffers_json.error().message);
  for (size_t i = 0; i < buffers_json->size(); ++i) {
    const jt::Span b = (*buffers_json)[i];
    GltfBuffer buf;
    if (jt::kind_of(text, b) != jt::Kind::kObject)
      return load.parse_error("buffer " + std::to_string(i) + " is not an object");
    auto uri = jt::member(text, b, "uri");
    if (!uri && uri.status() != Status::kNotFound) return load.parse_error(uri.error().message);
    if (!uri && is_meshopt_fallback(text, b)) {
      // Its bytes are the decoded meshopt views (gltf_compressed.cpp).
      auto len = jt::member(text, b, "byteLength");
      const std::string token = len ? std::string(text.substr(len->begin, len->size())) : "";
      if (token.empty() || token.size() > 12 ||
          token.find_first_not_of("0123456789") != std::string::npos)
        return load.parse_error("meshopt fallback buffer " + std::to_string(i) +
                                " has no valid byteLength");
      const std::string name = "meshbits-meshopt-fallback-" + std::to_string(i) + ".bin";
      fs_ctx.zero_files[name] = static_cast<size_t>(std::stoull(token));
      fs_ctx.inserts.push_back({b.begin + 1, "\"uri\":\"" + name + "\","});
      buf.kind = GltfBuffer::Kind::kDecoded;
      g.buffers.push_back(std::move(buf));
      continue;
    }
    if (!uri) {
      if (format != FileFormat::kGlb || i != 0)
        return load.parse_error(
            "buffer " + std::to_string(i) + " has no uri" +
            (format == FileFormat::kGlb ? " (only buffer 0 of a GLB may use the BIN chunk)" : ""));
      if (g.bin_size == 0)
        return load.parse_error("buffer 0 refers to the GLB BIN chunk, but the file has none");
      buf.kind = GltfBuffer::Kind::kGlbBin;
    } else {
      auto value = jt::string_value(text, *uri);
      if (!value)
        return load.parse_error("buffer " + std::to_string(i) + " uri is not a valid string");
      buf.uri = *uri;
      if (is_data_uri(*value)) {
        buf.kind = GltfBuffer::Kind::kDataUri;
      } else if (has_scheme(*value)) {
        return load.unsupported(
            "buffer " + std::to_string(i) + " refers to '" + *value +
            "', which is not a local file (download it and use a relative uri)");
      } else {
        buf.kind = GltfBuffer::Kind::kExternal;
        if (in_memory)
          return load.unsupported("buffer " + std::to_string(i) + " refers to the external file '" +
                                  *value +
                                  "', and this glTF was loaded from memory (load it from its "
                                  "file, or embed the buffer "
                                  "as a data: uri or GLB)");
        auto resolved =
            resolve_input_uri(path, percent_decode(*value), "buffer " + std::to_string(i),
                              options.allow_outside_uris);
        if (!resolved) return resolved.error();
        buf.file = *resolved;
        const std::string key = tinygltf_urldecode(*value);
        auto [it, inserted] = fs_ctx.files.emplace(key, buf.file);
        if (!inserted && it->second != buf.file)
          return load.unsupported("buffer uris '" + *value +
                                  "' and another one are ambiguous for the glTF parser");
      }
    }
    g.buffers.push_back(std::move(buf));
  }
  return {};
}

// tinygltf requires a bufferView on every indices accessor, which a Draco primitive's indices
// accessor has not (its data is in the Draco stream): the copy of the JSON that tinygltf parses
// gives it the Draco stream's view (gltf_compressed.cpp then points it at the decoded indices).
void prepare_draco_for_parser(std::string_view text, jt::Span root, FsContext& fs_ctx) {
  auto meshes_json = list_of(text, root, "meshes");
  auto accessors_json = list_of(text, root, "accessors");
  if (!meshes_json || !accessors_json) return;
  for (const jt::Span m : *meshes_json) {
    if (jt::kind_of(text, m) != jt::Kind::kObject) continue;
    auto prims = jt::member(text, m, "primitives");
    if (!prims || jt::kind_of(text, *prims) != jt::Kind::kArray) continue;
    auto list = jt::elements(text, *prims);
    if (!list) continue;
    for (const jt::Span p : *list) {
      if (jt::kind_of(text, p) != jt::Kind::kObject) continue;
      auto ext = jt::member(text, p, "extensions");
      if (!ext || jt::kind_of(text, *ext) != jt::Kind::kObject) continue;
      auto draco = jt::member(text, *ext, "KHR_draco_mesh_compression");
      if (!draco || jt::kind_of(text, *draco) != jt::Kind::kObject) continue;
      auto view = jt::member(text, *draco, "bufferView");
      auto indices = jt::member(text, p, "indices");
      if (!view || !indices || jt::kind_of(text, *view) != jt::Kind::kNumber ||
          jt::kind_of(text, *indices) != jt::Kind::kNumber)
        continue;
      const std::string_view index = text.substr(indices->begin, indices->size());
      if (index.empty() || index.size() > 9 ||
          index.find_first_not_of("0123456789") != std::string_view::npos)
        continue;
      const size_t a = static_cast<size_t>(std::stoul(std::string(index)));
      if (a >= accessors_json->size()) continue;
      const jt::Span acc = (*accessors_json)[a];
      if (jt::kind_of(text, acc) != jt::Kind::kObject || jt::member(text, acc, "bufferView"))
        continue;
      std::string ins = "\"bufferView\":";
      ins += text.substr(view->begin, view->size());
      ins += ",";
      fs_ctx.inserts.push_back({acc.begin + 1, ins});
    }
  }
  std::sort(fs_ctx.inserts.begin(), fs_ctx.inserts.end());
  fs_ctx.inserts.erase(std::unique(fs_ctx.inserts.begin(), fs_ctx.inserts.end()),
                       fs_ctx.inserts.end());
}

// Relative image uris (kept working when a save writes elsewhere).
Result<void> read_image_uris(const GltfLoad& load, std::string_view text, jt::Span root,
                             const fs::path& path) {
  const fs::path base = path.has_parent_path() ? path.parent_path() : fs::path(".");
  auto images_json = list_of(text, root, "images");
  if (!images_json) return load.parse_error(images_json.error().message);
  for (const jt::Span im : *images_json) {
    if (jt::kind_of(text, im) != jt::Kind::kObject) continue;
    auto uri = jt::member(text, im, "uri");
    if (!uri) continue;
    auto value = jt::string_value(text, *uri);
    if (!value || is_data_uri(*value) || has_scheme(*value) || value->empty()) continue;
    load.g.images.push_back({*uri, base / percent_decode(*value)});
  }

  return {};
}

// ---- phase 3: tinygltf -----------------------------------------------------------------------

// The model (buffers are loaded through fs_read, images never decoded or read).
Result<void> parse_model(const GltfLoad& load, std::string_view text, FileFormat format,
                         FsContext& fs_ctx, tinygltf::Model& model) {
  const std::vector<uint8_t>& bytes = load.bytes;
  GltfState& g = load.g;
  {
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(&noop_image_loader, nullptr);
    tinygltf::FsCallbacks callbacks{&fs_exists, &fs_expand, &fs_read, &fs_write, &fs_ctx};
    loader.SetFsCallbacks(callbacks);
    std::string err, warn;
    bool ok = false;
    // With meshopt fallback buffers, tinygltf parses a copy of the JSON that gives them uris
    // (the indices of everything stay the same; our own spans keep referring to `text`).
    std::string edited;
    std::vector<uint8_t> edited_glb;
    std::string_view parse_text = text;
    std::span<const uint8_t> parse_bytes = bytes;
    if (!fs_ctx.inserts.empty()) {
      size_t from = 0;
      for (const auto& [at, ins] : fs_ctx.inserts) {
        edited.append(text.substr(from, at - from));
        edited += ins;
        from = at;
      }
      edited.append(text.substr(from));
      parse_text = edited;
      if (format == FileFormat::kGlb) {
        std::string chunk = edited;
        while (chunk.size() % 4) chunk += ' ';
        const size_t rest = 20 + size_t{read_u32(bytes.data() + 12)};  // the JSON chunk's end
        append_u32(edited_glb, kGlbMagic);
        append_u32(edited_glb, 2);
        append_u32(edited_glb, static_cast<uint32_t>(12 + 8 + chunk.size() + bytes.size() - rest));
        append_u32(edited_glb, static_cast<uint32_t>(chunk.size()));
        append_u32(edited_glb, kChunkJson);
        edited_glb.insert(edited_glb.end(), chunk.begin(), chunk.end());
        edited_glb.insert(edited_glb.end(), bytes.begin() + static_cast<ptrdiff_t>(rest),
                          bytes.end());
        parse_bytes = edited_glb;
      }
    }
    try {
      if (format == FileFormat::kGlb) {
        if (parse_bytes.size() > std::numeric_limits<unsigned int>::max())
          return load.unsupported("GLB files of 4 GiB or more");
        ok = loader.LoadBinaryFromMemory(&model, &err, &warn, parse_bytes.data(),
                                         static_cast<unsigned int>(parse_bytes.size()), "");
      } else {
        ok = loader.LoadASCIIFromString(&model, &err, &warn, parse_text.data(),
                                        static_cast<unsigned int>(parse_text.size()), "");
      }
    } catch (const std::exception& e) {
      ok = false;
      err = e.what();
    }
    if (!ok) {
      if (!fs_ctx.read_error.empty()) return Error{Status::kIoError, fs_ctx.read_error};
      while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
      std::replace(err.begin(), err.end(), '\n', ';');
      return load.parse_error("glTF parser: " + (err.empty() ? std::string("unknown error") : err));
    }
  }
  if (model.buffers.size() != g.buffers.size()) return load.parse_error("inconsistent buffer list");
  for (size_t i = 0; i < g.buffers.size(); ++i) {
    GltfBuffer& b = g.buffers[i];
    b.byte_length = model.buffers[i].data.size();
    if (b.kind == GltfBuffer::Kind::kGlbBin && b.byte_length > g.bin_size)
      return load.parse_error("buffer 0 is longer than the BIN chunk");
  }
  return {};
}

// ---- phase 4: the reservoir's POSITION accessors ------------------------------------------

struct Reservoir {
  std::vector<int> slot_of_accessor;    // per accessor: its slot, or -1
  std::vector<int> position_accessors;  // reservoir accessors, ascending index
  std::vector<ElementRange> ranges;     // per slot
  size_t total = 0;                     // elements of all slots
};

// Refuses what we cannot write exactly.
Result<void> find_position_accessors(const GltfLoad& load, Reservoir& res) {
  const tinygltf::Model& model = load.model;
  std::vector<int>& slot_of_accessor = res.slot_of_accessor;
  std::vector<int>& position_accessors = res.position_accessors;
  slot_of_accessor.assign(model.accessors.size(), -1);

  for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
    const auto& prims = model.meshes[mi].primitives;
    for (size_t pi = 0; pi < prims.size(); ++pi) {
      const tinygltf::Primitive& p = prims[pi];
      auto it = p.attributes.find("POSITION");
      if (it == p.attributes.end()) continue;
      const int a = it->second;
      if (a < 0 || static_cast<size_t>(a) >= model.accessors.size())
        return load.parse_error(where(mi, pi) + " POSITION refers to accessor " +
                                std::to_string(a) + ", which does not exist");
      const tinygltf::Accessor& acc = model.accessors[static_cast<size_t>(a)];
      if (acc.type != TINYGLTF_TYPE_VEC3)
        return load.parse_error("POSITION accessor " + std::to_string(a) + " (" + where(mi, pi) +
                                ") is not VEC3");
      if (acc.componentType != kComponentFloat)
        return load.unsupported(
            "POSITION accessor " + std::to_string(a) + " (" + where(mi, pi) + ") stores " +
            component_name(acc.componentType) +
            " components (KHR_mesh_quantization): integer positions have no float mantissa bits "
            "to "
            "carry data (re-export with float positions, e.g. `gltf-transform dequantize in.glb "
            "out.glb`, or gltfpack with -noq)");
      if (acc.sparse.isSparse)
        return load.unsupported(
            "POSITION accessor " + std::to_string(a) + " (" + where(mi, pi) +
            ") is a sparse accessor: its values are split between a base buffer view and sparse "
            "substitutions, which meshbits does not rewrite (densify it first, e.g. "
            "`gltf-transform sparse in.gltf out.glb --ratio 0`)");
      if (acc.bufferView < 0)
        return load.unsupported(
            "POSITION accessor " + std::to_string(a) + " (" + where(mi, pi) +
            ") has no bufferView (all zeros): there are no stored positions to use");
      if (slot_of_accessor[static_cast<size_t>(a)] < 0) {
        slot_of_accessor[static_cast<size_t>(a)] = 0;
        position_accessors.push_back(a);
      }
    }
  }
  std::sort(position_accessors.begin(), position_accessors.end());
  for (size_t s = 0; s < position_accessors.size(); ++s)
    slot_of_accessor[static_cast<size_t>(position_accessors[s])] = static_cast<int>(s);

  return {};
}

// Where each reservoir accessor's elements are.
Result<void> locate_positions(const GltfLoad& load, Reservoir& res) {
  const tinygltf::Model& model = load.model;
  std::vector<ElementRange>& ranges = res.ranges;
  size_t& total = res.total;
  for (int a : res.position_accessors) {
    auto r = element_range(model, a, 12, "POSITION");
    if (!r) return load.parse_error(r.error().message);
    // What the glTF validator calls errors in the bytes meshbits writes: a stride that is not a
    // multiple of 4 in 12..252, and float data not aligned to 4 bytes.
    const tinygltf::BufferView& pv =
        model.bufferViews[static_cast<size_t>(model.accessors[static_cast<size_t>(a)].bufferView)];
    if (pv.byteStride != 0 && (pv.byteStride % 4 != 0 || pv.byteStride > 252))
      return load.parse_error("POSITION accessor " + std::to_string(a) + " uses bufferView " +
                              std::to_string(model.accessors[static_cast<size_t>(a)].bufferView) +
                              " with byteStride " + std::to_string(pv.byteStride) +
                              " (glTF requires a multiple of 4, at most 252)");
    if (r->offset % 4 != 0)
      return load.parse_error(
          "POSITION accessor " + std::to_string(a) + " starts at byte " +
          std::to_string(r->offset) +
          " of its buffer, not a multiple of 4 (glTF requires float data aligned to 4 bytes)");
    ranges.push_back(*r);
    total += r->count;
  }
  if (total >= std::numeric_limits<uint32_t>::max())
    return load.unsupported("more than 2^32 - 1 positions");
  return {};
}

// True when any two POSITION accessors share bytes (then vertices are numbered per element).
bool positions_overlap(const std::vector<ElementRange>& ranges) {
  struct Interval {
    uint32_t buffer;
    size_t begin, end, slot;
  };
  std::vector<Interval> intervals;
  for (size_t s = 0; s < ranges.size(); ++s)
    if (ranges[s].count > 0)
      intervals.push_back({ranges[s].buffer, ranges[s].offset,
                           ranges[s].offset + (ranges[s].count - 1) * ranges[s].stride + 12, s});
  std::sort(intervals.begin(), intervals.end(), [](const Interval& x, const Interval& y) {
    return std::tie(x.buffer, x.begin) < std::tie(y.buffer, y.begin);
  });
  bool overlap = false;
  for (size_t i = 1; i < intervals.size(); ++i)
    if (intervals[i].buffer == intervals[i - 1].buffer && intervals[i].begin < intervals[i - 1].end)
      overlap = true;
  // (Sorted by begin, any overlap shows between neighbours only if ends are monotone; check all.)
  if (!overlap) {
    size_t max_end = 0;
    uint32_t buf = std::numeric_limits<uint32_t>::max();
    for (const Interval& iv : intervals) {
      if (iv.buffer != buf) {
        buf = iv.buffer;
        max_end = 0;
      }
      if (iv.begin < max_end) overlap = true;
      max_end = std::max(max_end, iv.end);
    }
  }
  return overlap;
}

// The reservoir slots (g.positions) and their vertex numbers: elements at the same bytes are one
// vertex. Returns the number of vertices.
Result<uint32_t> number_vertices(const GltfLoad& load, const Reservoir& res) {
  GltfState& g = load.g;
  const std::vector<ElementRange>& ranges = res.ranges;
  const std::vector<int>& position_accessors = res.position_accessors;
  const size_t total = res.total;
  const bool overlap = positions_overlap(ranges);
  g.positions.resize(ranges.size());
  for (size_t s = 0; s < ranges.size(); ++s) {
    GltfPositionAccessor& pa = g.positions[s];
    pa.accessor = static_cast<uint32_t>(position_accessors[s]);
    pa.buffer = ranges[s].buffer;
    pa.offset = ranges[s].offset;
    pa.stride = ranges[s].stride;
    pa.count = static_cast<uint32_t>(ranges[s].count);
  }
  uint32_t vertex_count = 0;
  if (!overlap) {
    for (GltfPositionAccessor& pa : g.positions) {
      pa.first_vertex = vertex_count;
      vertex_count += pa.count;
    }
  } else {
    // Element level: elements at the same bytes are one vertex; partially overlapping ones are
    // refused (a byte cannot hold two different coordinates).
    struct Elem {
      uint32_t buffer;
      size_t offset;
      uint32_t global;  // slot-major element number
    };
    std::vector<uint32_t> slot_base(ranges.size());
    std::vector<Elem> elems;
    elems.reserve(total);
    uint32_t global = 0;
    for (size_t s = 0; s < ranges.size(); ++s) {
      slot_base[s] = global;
      for (size_t i = 0; i < ranges[s].count; ++i)
        elems.push_back({ranges[s].buffer, ranges[s].offset + i * ranges[s].stride, global++});
    }
    std::sort(elems.begin(), elems.end(), [](const Elem& x, const Elem& y) {
      return std::tie(x.buffer, x.offset, x.global) < std::tie(y.buffer, y.offset, y.global);
    });
    std::vector<uint32_t> rep(total);
    auto slot_of_global = [&](uint32_t e) {
      return static_cast<size_t>(std::upper_bound(slot_base.begin(), slot_base.end(), e) -
                                 slot_base.begin() - 1);
    };
    for (size_t i = 0; i < elems.size();) {
      size_t j = i;
      while (j < elems.size() && elems[j].buffer == elems[i].buffer &&
             elems[j].offset == elems[i].offset)
        rep[elems[j++].global] = elems[i].global;
      if (j < elems.size() && elems[j].buffer == elems[i].buffer &&
          elems[j].offset < elems[i].offset + 12)
        return load.unsupported(
            "POSITION accessors " +
            std::to_string(position_accessors[slot_of_global(elems[i].global)]) + " and " +
            std::to_string(position_accessors[slot_of_global(elems[j].global)]) +
            " overlap partially (elements at bytes " + std::to_string(elems[i].offset) + " and " +
            std::to_string(elems[j].offset) + " of buffer " + std::to_string(elems[i].buffer) +
            " share bytes): one byte cannot hold two coordinates");
      i = j;
    }
    std::vector<uint32_t> vertex_of(total);
    for (uint32_t e = 0; e < total; ++e)
      vertex_of[e] = rep[e] == e ? vertex_count++ : vertex_of[rep[e]];
    for (size_t s = 0; s < ranges.size(); ++s) {
      GltfPositionAccessor& pa = g.positions[s];
      pa.remap.assign(vertex_of.begin() + slot_base[s],
                      vertex_of.begin() + slot_base[s] + pa.count);
    }
  }
  return vertex_count;
}

// The positions into mesh.positions, and the min/max tokens to patch when the values change.
Result<void> read_positions(const GltfLoad& load, std::string_view text, jt::Span root,
                            Mesh& mesh) {
  const tinygltf::Model& model = load.model;
  auto accessors_json = list_of(text, root, "accessors");  // spans of every accessor, found once
  if (!accessors_json) return load.parse_error(accessors_json.error().message);
  for (GltfPositionAccessor& pa : load.g.positions) {
    const unsigned char* data = load.buffer_data(pa.buffer);
    for (uint32_t i = 0; i < pa.count; ++i)
      std::memcpy(&mesh.positions[size_t{pa.vertex(i)} * 3], data + pa.offset + i * pa.stride, 12);
    // min/max tokens, to patch when the values change.
    const tinygltf::Accessor& acc = model.accessors[pa.accessor];
    if (pa.accessor >= accessors_json->size() ||
        jt::kind_of(text, (*accessors_json)[pa.accessor]) != jt::Kind::kObject)
      return load.parse_error("accessor " + std::to_string(pa.accessor) +
                              " not found in the JSON text");
    const jt::Span* acc_span = &(*accessors_json)[pa.accessor];
    for (int which = 0; which < 2; ++which) {
      const std::vector<double>& values = which == 0 ? acc.minValues : acc.maxValues;
      auto arr = jt::member(text, *acc_span, which == 0 ? "min" : "max");
      if (!arr || values.size() != 3 || jt::kind_of(text, *arr) != jt::Kind::kArray) continue;
      auto items = jt::elements(text, *arr);
      if (!items || items->size() != 3) continue;
      bool numbers = true;
      for (const jt::Span& it : *items)
        numbers = numbers && jt::kind_of(text, it) == jt::Kind::kNumber;
      if (!numbers) continue;
      for (size_t c = 0; c < 3; ++c) {
        (which == 0 ? pa.min : pa.max)[c] = values[c];
        (which == 0 ? pa.min_token : pa.max_token)[c] = (*items)[c];
      }
      (which == 0 ? pa.has_min : pa.has_max) = true;
    }
  }
  return {};
}

}  // namespace

// ---- load --------------------------------------------------------------------------------

Result<MeshFileState> load_gltf(const fs::path& path, FileFormat format, std::vector<uint8_t> bytes,
                                const MeshFile::LoadOptions& options, bool in_memory) {
  auto state_gltf = std::make_unique<GltfState>();
  GltfState& g = *state_gltf;
  tinygltf::Model model;  // filled by parse_model()
  const GltfLoad load{bytes, model, g, file_prefix(path)};
  if (auto r = locate_json(load, path, format); !r) return r.error();
  const std::string_view text = json_text_of(load);

  // Our own pass over the JSON text: the spans we will patch and the files buffers refer to.
  auto root = json_root(load, text);
  if (!root) return root.error();
  FsContext fs_ctx;
  if (auto r = check_integer_fields(load, text, *root); !r) return r.error();
  if (auto r = read_buffer_uris(load, text, *root, path, format, options, in_memory, fs_ctx); !r)
    return r.error();
  prepare_draco_for_parser(text, *root, fs_ctx);
  if (auto r = read_image_uris(load, text, *root, path); !r) return r.error();

  if (auto r = parse_model(load, text, format, fs_ctx, model); !r) return r.error();
  auto compressed = decode_compressed(load, model);  // meshopt views, Draco primitives
  if (!compressed) return compressed.error();

  // The reservoir: which accessors, where their bytes are, what else shares them, vertex numbers.
  Reservoir res;
  if (auto r = find_position_accessors(load, res); !r) return r.error();
  if (auto r = locate_positions(load, res); !r) return r.error();
  g.write_refusal = aliasing_refusal(model, res.ranges, res.slot_of_accessor);
  if (!compressed->empty()) g.write_refusal = *compressed;
  auto vertex_count = number_vertices(load, res);
  if (!vertex_count) return vertex_count.error();
  MeshFileState state;
  state.format = format;
  state.path = path;
  Mesh& mesh = state.mesh;
  reserve_large(mesh.positions, size_t{*vertex_count} * 3);
  mesh.positions.resize(size_t{*vertex_count} * 3);
  if (auto r = read_positions(load, text, *root, mesh); !r) return r.error();

  // Triangles, then instances. When only the reservoir is asked for, everything is still
  // validated (every command accepts and refuses the same files) but no triangle or instance is
  // stored.
  auto prim_tris = load_triangles(load, res.slot_of_accessor, options.triangles, mesh);
  if (!prim_tris) return prim_tris.error();
  if (auto r = load_instances(load, *prim_tris, options.triangles, mesh); !r) return r.error();

  // Keep the bytes of data-URI and external buffers; the GLB BIN stays inside `bytes`.
  for (size_t i = 0; i < g.buffers.size(); ++i) {
    if (g.buffers[i].kind != GltfBuffer::Kind::kGlbBin)
      g.buffers[i].data = std::move(model.buffers[i].data);
    std::vector<unsigned char>().swap(model.buffers[i].data);
  }
  g.file = std::move(bytes);
  // The document without its buffer bytes, for the attribute and material reads (gltf_surface.cpp).
  if (options.triangles) g.primitive_triangles = std::move(*prim_tris);
  g.model = std::make_shared<const tinygltf::Model>(std::move(model));
  state.gltf = std::move(state_gltf);
  return state;
}

}  // namespace meshbits::detail
