// meshbits: lossless compressed glTF inputs, decoded after tinygltf has parsed the document:
// EXT_meshopt_compression / KHR_meshopt_compression buffer views (meshoptimizer's decoders,
// written into the fallback buffer where the plain bytes belong) and KHR_draco_mesh_compression
// primitives (Draco's decoder, into a new in-memory buffer that the POSITION and indices accessors
// then refer to). Such files are read (info, verify, extract, decode) and never written: the
// compressed stream would have to be re-encoded. Positions that the compressor quantized are
// refused by the caller (integer accessors) or here (a Draco POSITION with a quantization
// transform). See docs/io.md, "Compressed inputs".
#include <tiny_gltf.h>

#include <cstring>
#include <limits>

#include "gltf_internal.hpp"

#if MESHBITS_HAVE_MESHOPT
#include <meshoptimizer.h>
#endif
#if MESHBITS_HAVE_DRACO
#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/mesh/mesh.h>
#endif

namespace meshbits::detail {
namespace {

const tinygltf::Value* meshopt_ext(const tinygltf::ExtensionMap& ext) {
  for (const char* name : {"EXT_meshopt_compression", "KHR_meshopt_compression"}) {
    auto it = ext.find(name);
    if (it != ext.end() && it->second.IsObject()) return &it->second;
  }
  return nullptr;
}

// A non-negative integer member of `v` (`fallback` when absent), or -1 when it is not one.
int64_t int_member(const tinygltf::Value& v, const char* key, int64_t fallback) {
  if (!v.Has(key)) return fallback;
  const tinygltf::Value& m = v.Get(key);
  if (!m.IsNumber()) return -1;
  const double d = m.GetNumberAsDouble();
  if (!(d >= 0) || d > 9.0e15 || d != static_cast<double>(static_cast<int64_t>(d))) return -1;
  return static_cast<int64_t>(d);
}

std::string string_member(const tinygltf::Value& v, const char* key, const char* fallback) {
  if (!v.Has(key) || !v.Get(key).IsString()) return fallback;
  return v.Get(key).Get<std::string>();
}

// Why a save is refused, and what to do.
std::string write_refusal(const std::string& what) {
  std::string s = "it is compressed with ";
  s += what;
  s += ", which meshbits reads but does not write (the compressed stream would have to be "
       "re-encoded); decompress it first (e.g. `gltf-transform cp in.glb out.glb`, or gltfpack "
       "-noq without -c/-cc), then embed into that file and compress it again without quantizing "
       "positions";
  return s;
}

Result<void> decode_meshopt_views(const GltfLoad& load, tinygltf::Model& model, bool& any) {
  for (size_t i = 0; i < model.bufferViews.size(); ++i) {
    tinygltf::BufferView& bv = model.bufferViews[i];
    const tinygltf::Value* ext = meshopt_ext(bv.extensions);
    if (!ext) continue;
    any = true;
    const std::string view = "bufferView " + std::to_string(i);
#if !MESHBITS_HAVE_MESHOPT
    return load.unsupported(view +
                            " is compressed with EXT_meshopt_compression, and this meshbits was "
                            "built without meshoptimizer (decode it first, e.g. `gltf-transform cp "
                            "in.glb out.glb`)");
#else
    const int64_t src = int_member(*ext, "buffer", -1), off = int_member(*ext, "byteOffset", 0),
                  len = int_member(*ext, "byteLength", -1),
                  stride = int_member(*ext, "byteStride", -1),
                  count = int_member(*ext, "count", -1);
    const std::string mode = string_member(*ext, "mode", "");
    const std::string filter = string_member(*ext, "filter", "NONE");
    if (src < 0 || static_cast<size_t>(src) >= model.buffers.size() || off < 0 || len < 0 ||
        stride <= 0 || stride > 256 || count < 0)
      return load.parse_error(view + ": invalid EXT_meshopt_compression fields");
    const std::vector<unsigned char>& in = model.buffers[static_cast<size_t>(src)].data;
    if (static_cast<uint64_t>(off) + static_cast<uint64_t>(len) > in.size())
      return load.parse_error(view + ": its compressed bytes run past the end of buffer " +
                              std::to_string(src));
    if (bv.buffer < 0 || static_cast<size_t>(bv.buffer) >= model.buffers.size())
      return load.parse_error(view + " refers to a buffer that does not exist");
    std::vector<unsigned char>& out = model.buffers[static_cast<size_t>(bv.buffer)].data;
    const uint64_t bytes = static_cast<uint64_t>(count) * static_cast<uint64_t>(stride);
    if (bytes > bv.byteLength || bv.byteOffset + bv.byteLength > out.size())
      return load.parse_error(view + ": the decoded data (" + std::to_string(bytes) +
                              " bytes) does not fit its byteLength in buffer " +
                              std::to_string(bv.buffer));
    unsigned char* dst = out.data() + bv.byteOffset;
    const unsigned char* data = in.data() + off;
    const size_t n = static_cast<size_t>(count), s = static_cast<size_t>(stride),
                 l = static_cast<size_t>(len);
    int rc = -1;
    if (mode == "ATTRIBUTES") {
      rc = meshopt_decodeVertexBuffer(dst, n, s, data, l);
    } else if (mode == "TRIANGLES" && (s == 2 || s == 4) && n % 3 == 0) {
      rc = meshopt_decodeIndexBuffer(dst, n, s, data, l);
    } else if (mode == "INDICES" && (s == 2 || s == 4)) {
      rc = meshopt_decodeIndexSequence(dst, n, s, data, l);
    } else {
      return load.parse_error(view + ": EXT_meshopt_compression mode '" + mode +
                              "' with byteStride " + std::to_string(stride) + " is not valid");
    }
    if (rc != 0)
      return load.parse_error(view +
                              ": its EXT_meshopt_compression stream does not decode (error " +
                              std::to_string(rc) + ")");
    if (filter == "OCTAHEDRAL" && mode == "ATTRIBUTES" && (s == 4 || s == 8)) {
      meshopt_decodeFilterOct(dst, n, s);
    } else if (filter == "QUATERNION" && mode == "ATTRIBUTES" && s == 8) {
      meshopt_decodeFilterQuat(dst, n, s);
    } else if (filter == "EXPONENTIAL" && mode == "ATTRIBUTES" && s % 4 == 0) {
      meshopt_decodeFilterExp(dst, n, s);
    } else if (filter != "NONE") {
      return load.parse_error(view + ": EXT_meshopt_compression filter '" + filter +
                              "' is not valid for mode " + mode + " and byteStride " +
                              std::to_string(stride));
    }
#endif
  }
  return {};
}

Result<void> decode_draco_primitives(const GltfLoad& load, tinygltf::Model& model, bool& any,
                                     std::vector<unsigned char>& decoded) {
  for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
    for (size_t pi = 0; pi < model.meshes[mi].primitives.size(); ++pi) {
      tinygltf::Primitive& p = model.meshes[mi].primitives[pi];
      auto it = p.extensions.find("KHR_draco_mesh_compression");
      if (it == p.extensions.end()) continue;
      any = true;
#if !MESHBITS_HAVE_DRACO
      return load.unsupported(where(mi, pi) +
                              " uses KHR_draco_mesh_compression, and this meshbits was built "
                              "without Draco (decode it first, e.g. `gltf-transform cp in.glb "
                              "out.glb`)");
#else
      const tinygltf::Value& ext = it->second;
      const int64_t view = ext.IsObject() ? int_member(ext, "bufferView", -1) : -1;
      if (view < 0 || static_cast<size_t>(view) >= model.bufferViews.size() ||
          !ext.Has("attributes") || !ext.Get("attributes").IsObject())
        return load.parse_error(where(mi, pi) + ": invalid KHR_draco_mesh_compression fields");
      const tinygltf::BufferView& bv = model.bufferViews[static_cast<size_t>(view)];
      if (bv.buffer < 0 || static_cast<size_t>(bv.buffer) >= model.buffers.size() ||
          bv.byteOffset + bv.byteLength > model.buffers[static_cast<size_t>(bv.buffer)].data.size())
        return load.parse_error(where(mi, pi) + ": its Draco bufferView is out of bounds");
      auto pos = p.attributes.find("POSITION");
      if (pos == p.attributes.end()) continue;
      const int64_t pos_id = int_member(ext.Get("attributes"), "POSITION", -1);
      if (pos_id < 0 || pos->second < 0 ||
          static_cast<size_t>(pos->second) >= model.accessors.size())
        return load.parse_error(where(mi, pi) + ": the Draco stream has no POSITION attribute");
      draco::DecoderBuffer buf;
      buf.Init(reinterpret_cast<const char*>(
                   model.buffers[static_cast<size_t>(bv.buffer)].data.data() + bv.byteOffset),
               bv.byteLength);
      draco::Decoder decoder;
      // Keep the quantized integers when the encoder quantized: that must be refused, not hidden.
      decoder.SetSkipAttributeTransform(draco::GeometryAttribute::POSITION);
      auto mesh_or = decoder.DecodeMeshFromBuffer(&buf);
      if (!mesh_or.ok())
        return load.parse_error(where(mi, pi) + ": the Draco stream does not decode (" +
                                mesh_or.status().error_msg_string() + ")");
      const std::unique_ptr<draco::Mesh>& dm = mesh_or.value();
      const draco::PointAttribute* attr = dm->GetAttributeByUniqueId(static_cast<uint32_t>(pos_id));
      if (!attr)
        return load.parse_error(where(mi, pi) + ": the Draco stream has no attribute " +
                                std::to_string(pos_id) + " (POSITION)");
      if (attr->GetAttributeTransformData() != nullptr || attr->data_type() != draco::DT_FLOAT32 ||
          attr->num_components() != 3) {
        std::string m = where(mi, pi) +
                        " uses KHR_draco_mesh_compression with quantized positions (its Draco "
                        "encoder rounded them to a grid";
        if (attr->GetAttributeTransformData() != nullptr) {
          const draco::AttributeTransformData& t = *attr->GetAttributeTransformData();
          if (t.transform_type() == draco::ATTRIBUTE_QUANTIZATION_TRANSFORM) {
            m += " of ";
            m += std::to_string(t.GetParameterValue<int32_t>(0));
            m += " bits";
          }
        }
        m += "): the float mantissa bits that carry data are gone and cannot be recovered "
             "(re-encode the original file with float positions, e.g. `gltf-transform draco "
             "in.glb out.glb --quantize-position 0`, or leave it uncompressed)";
        return load.unsupported(m);
      }
      tinygltf::Accessor& pacc = model.accessors[static_cast<size_t>(pos->second)];
      if (dm->num_points() != pacc.count)
        return load.parse_error(where(mi, pi) + ": the Draco stream holds " +
                                std::to_string(dm->num_points()) +
                                " points, the POSITION accessor " + std::to_string(pacc.count));
      // Positions, then indices, appended to the decoded buffer (4-byte aligned).
      while (decoded.size() % 4) decoded.push_back(0);
      const size_t pos_at = decoded.size();
      decoded.resize(pos_at + size_t{dm->num_points()} * 12);
      for (draco::PointIndex i(0); i < dm->num_points(); ++i) {
        float xyz[3];
        attr->GetMappedValue(i, xyz);
        std::memcpy(decoded.data() + pos_at + size_t{i.value()} * 12, xyz, 12);
      }
      tinygltf::BufferView pv;
      pv.buffer = static_cast<int>(model.buffers.size());  // the decoded buffer, appended last
      pv.byteOffset = pos_at;
      pv.byteLength = size_t{dm->num_points()} * 12;
      model.bufferViews.push_back(pv);
      pacc.bufferView = static_cast<int>(model.bufferViews.size() - 1);
      pacc.byteOffset = 0;
      if (p.indices >= 0 && static_cast<size_t>(p.indices) < model.accessors.size()) {
        tinygltf::Accessor& iacc = model.accessors[static_cast<size_t>(p.indices)];
        const size_t isize = iacc.componentType == 5121 ? 1 : iacc.componentType == 5123 ? 2 : 4;
        if (iacc.count != size_t{dm->num_faces()} * 3)
          return load.parse_error(
              where(mi, pi) + ": the Draco stream holds " + std::to_string(dm->num_faces()) +
              " triangles, the indices accessor " + std::to_string(iacc.count) + " indices");
        while (decoded.size() % 4) decoded.push_back(0);
        const size_t idx_at = decoded.size();
        decoded.resize(idx_at + iacc.count * isize);
        for (draco::FaceIndex f(0); f < dm->num_faces(); ++f) {
          for (size_t k = 0; k < 3; ++k) {
            const uint32_t v = dm->face(f)[k].value();
            std::memcpy(decoded.data() + idx_at + (size_t{f.value()} * 3 + k) * isize, &v, isize);
          }
        }
        tinygltf::BufferView ib;
        ib.buffer = static_cast<int>(model.buffers.size());
        ib.byteOffset = idx_at;
        ib.byteLength = iacc.count * isize;
        model.bufferViews.push_back(ib);
        iacc.bufferView = static_cast<int>(model.bufferViews.size() - 1);
        iacc.byteOffset = 0;
      }
#endif
    }
  }
  return {};
}

}  // namespace

Result<std::string> decode_compressed(const GltfLoad& load, tinygltf::Model& model) {
  bool meshopt = false, draco = false;
  if (auto r = decode_meshopt_views(load, model, meshopt); !r) return r.error();
  std::vector<unsigned char> decoded;
  if (auto r = decode_draco_primitives(load, model, draco, decoded); !r) return r.error();
  if (draco) {
    tinygltf::Buffer b;
    b.data = std::move(decoded);
    model.buffers.push_back(std::move(b));
    GltfBuffer gb;
    gb.kind = GltfBuffer::Kind::kDecoded;
    gb.byte_length = model.buffers.back().data.size();
    load.g.buffers.push_back(std::move(gb));
  }
  if (meshopt && draco)
    return write_refusal("EXT_meshopt_compression and KHR_draco_mesh_compression");
  if (meshopt) return write_refusal("EXT_meshopt_compression");
  if (draco) return write_refusal("KHR_draco_mesh_compression");
  return std::string();
}

bool is_meshopt_fallback(std::string_view text, json_text::Span buffer) {
  auto ext = json_text::member(text, buffer, "extensions");
  if (!ext || json_text::kind_of(text, *ext) != json_text::Kind::kObject) return false;
  for (const char* name : {"EXT_meshopt_compression", "KHR_meshopt_compression"}) {
    auto e = json_text::member(text, *ext, name);
    if (!e || json_text::kind_of(text, *e) != json_text::Kind::kObject) continue;
    auto f = json_text::member(text, *e, "fallback");
    if (f && text.substr(f->begin, f->size()) == "true") return true;
  }
  return false;
}

}  // namespace meshbits::detail
