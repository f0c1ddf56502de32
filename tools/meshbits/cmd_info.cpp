// meshbits info FILE [--json]: what the mesh is made of, how much it can carry, what it carries.
#include <nlohmann/json.hpp>

#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli.hpp"
#include "cmd_ao.hpp"
#include "cmd_fracture.hpp"
#include "meshbits/core/inspect.hpp"
#include "meshbits/core/records.hpp"

namespace meshbits::cli {
namespace {

// The rows of the capacity table after the default setting.
constexpr ReservoirSettings kFixedRows[] = {
    ReservoirSettings::fixed(4), ReservoirSettings::fixed(8), ReservoirSettings::fixed(10),
    ReservoirSettings::fixed(12), ReservoirSettings::fixed(16)};

std::string capacity_label(const SettingsCapacity& r, bool is_default, int e_ref) {
  if (is_default) return "default: " + r.settings.describe(e_ref);
  std::string s = "fixed ";
  s += std::to_string(r.settings.value);
  s += " bits";
  return s;
}

const char* format_name(FileFormat f) {
  switch (f) {
    case FileFormat::kGltf:
      return "gltf";
    case FileFormat::kGlb:
      return "glb";
    case FileFormat::kObj:
      return "obj";
  }
  return "?";
}

nlohmann::json record_json(const Record& r) {
  nlohmann::json j = {{"name", escape_name(r.name)},
                      {"type", record_type_name(r.type)},
                      {"type_id", r.type},
                      {"bytes", r.body.size()}};
  if (r.type == RecordType::kText) {
    if (auto t = printable_text(r)) j["text"] = *t;
  }
  return j;
}

std::string record_line(size_t i, const Record& r) {
  std::ostringstream o;
  o << "  " << i + 1 << ". " << record_type_name(r.type);
  if (static_cast<uint8_t>(r.type) > 4) o << " (type " << int(r.type) << ")";
  o << " '" << escape_name(r.name) << "', " << format_bytes(r.body.size());
  if (r.type == RecordType::kText) {
    if (auto t = printable_text(r)) {
      std::string s = *t;
      if (s.size() > 60) s = s.substr(0, 57) + "...";
      o << ": \"" << s << "\"";
    }
  }
  return o.str();
}

// The report as JSON on stdout.
void print_info_json(const std::string& path, const MeshFile& file, const MeshInspection& m) {
  const PositionStats& st = m.stats;
  const Result<PayloadInspection>& payload = m.payload;
  nlohmann::json j;
  j["file"] = path;
  j["format"] = format_name(file.format());
  j["vertices"] = st.vertices;
  j["triangles"] = file.mesh().triangle_count();
  j["groups"] = m.capacity[0].groups;
  j["coordinates"] = {{"usable", st.usable},
                      {"zero", st.zeros},
                      {"denormal", st.denormals},
                      {"nonfinite", st.nonfinite}};
  j["bounding_box"] = {{"min", st.min}, {"max", st.max}, {"diagonal", st.diagonal}};
  j["capacity"] = nlohmann::json::array();
  for (size_t i = 0; i < m.capacity.size(); ++i) {
    const SettingsCapacity& r = m.capacity[i];
    nlohmann::json c = {{"bits", r.bits},
                        {"payload_bytes", r.payload_bytes},
                        {"groups", r.groups},
                        {"max_displacement", r.bound.axis},
                        {"default", i == 0}};
    if (r.settings.mode == ReservoirSettings::Mode::kFixed) {
      c["mode"] = "fixed";
      c["bits_per_coordinate"] = r.settings.value;
    } else {
      c["mode"] = "tolerance";
      c["tolerance"] = r.tolerance;
      c["offset"] = r.settings.value;
    }
    j["capacity"].push_back(c);
  }
  if (payload.ok()) {
    nlohmann::json p = {{"status", "ok"},
                        {"bits", payload->bits},
                        {"groups", payload->groups_used},
                        {"settings", payload->container.settings.describe(payload->e_ref)}};
    if (!payload->axes.is_identity()) p["axes"] = payload->axes.describe();
    if (const auto& red = payload->redundancy) {
      p["redundancy"] = {{"parity_fraction", red->parity_fraction()},
                         {"codewords", red->codewords},
                         {"codeword_length", red->length},
                         {"parity_symbols", red->parity},
                         {"symbols", red->symbols},
                         {"cells", red->cells},
                         {"layout_bits", red->layout_bits},
                         {"container_bits", red->container_bits},
                         {"capacity_bits", red->capacity_bits},
                         {"capacity_bytes_estimate", red->capacity_bytes_estimate()},
                         {"cost_ratio", red->cost_ratio()},
                         {"erased_symbols", red->erased_symbols},
                         {"corrected_symbols", red->corrected_symbols}};
    } else {
      p["redundancy"] = nullptr;
    }
    p["records"] = nlohmann::json::array();
    for (size_t i = 0; i < payload->records.size(); ++i) {
      p["records"].push_back(record_json(payload->record(i)));
      if (auto d = describe_fracture_record(*payload, i); !d.empty())
        p["records"].back()["fracture"] = d;
      if (auto d = ao_record_json(payload->records[i]); !d.is_null()) p["records"].back()["ao"] = d;
    }
    j["payload"] = p;
  } else if (payload.status() == Status::kNoPayload) {
    j["payload"] = nullptr;
  } else {
    j["payload"] = {{"status", status_name(payload.status())},
                    {"message", payload.error().message}};
  }
  std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
}

// The report as text on stdout.
void print_info_text(const std::string& path, const MeshFile& file, const MeshInspection& m) {
  const PositionStats& st = m.stats;
  const Result<PayloadInspection>& payload = m.payload;
  std::ostringstream o;
  o << "file:         " << path << " (" << format_name(file.format()) << ")\n";
  o << "vertices:     " << st.vertices << " (" << m.capacity[0].groups
    << " position groups at the default setting), " << file.mesh().triangle_count()
    << " triangles\n";
  o << "coordinates:  " << st.usable << " usable, " << st.zeros << " zero, " << st.denormals
    << " denormal, " << st.nonfinite << " NaN/Inf\n";
  o << "bounding box: [" << st.min[0] << ", " << st.min[1] << ", " << st.min[2] << "] .. ["
    << st.max[0] << ", " << st.max[1] << ", " << st.max[2] << "], diagonal " << st.diagonal << "\n";
  o << "capacity:\n";
  o << "  " << std::left << std::setw(38) << "setting" << std::right << std::setw(11) << "bits"
    << std::setw(12) << "payload"
    << "  max displacement (x, y, z)\n";
  for (size_t i = 0; i < m.capacity.size(); ++i) {
    const SettingsCapacity& r = m.capacity[i];
    std::ostringstream d;
    d << std::setprecision(3) << r.bound.axis[0] << ", " << r.bound.axis[1] << ", "
      << r.bound.axis[2];
    o << "  " << std::left << std::setw(38) << capacity_label(r, i == 0, st.e_ref) << std::right
      << std::setw(11) << r.bits << std::setw(12) << format_bytes(r.payload_bytes) << "  "
      << d.str() << "\n";
  }
  if (payload.ok()) {
    const Container& c = payload->container;
    o << "payload:      " << c.records.size() << " record" << (c.records.size() == 1 ? "" : "s")
      << ", " << payload->bits << " bits in " << payload->groups_used << " groups, "
      << c.settings.describe(payload->e_ref) << "\n";
    if (!payload->axes.is_identity())
      o << "axes:         " << payload->axes.describe()
        << " (the file's axes were relabelled since the encode)\n";
    if (const auto& red = payload->redundancy) {
      o << "redundancy:   " << red->describe() << "; capacity cost x"
        << format_number(red->cost_ratio()) << " (holds about "
        << format_bytes(red->capacity_bytes_estimate()) << " of container against "
        << format_bytes(red->capacity_bits / 8) << " plain); " << red->erased_symbols
        << " symbols erased, " << red->corrected_symbols << " repaired\n";
    }
    for (size_t i = 0; i < c.records.size(); ++i) {
      const std::string fracture = describe_fracture_record(*payload, i);
      const std::string ao = describe_ao_record(payload->records[i]);
      o << record_line(i, c.records[i]) << (fracture.empty() ? "" : ": " + fracture)
        << (ao.empty() ? "" : ": " + ao) << "\n";
    }
  } else if (payload.status() == Status::kNoPayload) {
    o << "payload:      none\n";
  } else {
    o << "payload:      damaged: " << payload.error().message << "\n";
  }
  std::cout << o.str();
}

int run_info(const std::string& path, bool json) {
  int code = kExitOk;
  std::optional<MeshFile> file = load_mesh(path, code);
  if (!file) return code;
  const MeshInspection m = inspect_mesh(file->positions(), kFixedRows);
  if (json) {
    print_info_json(path, *file, m);
  } else {
    print_info_text(path, *file, m);
  }
  return kExitOk;
}

}  // namespace

void add_info(CLI::App& app, Commands& out) {
  auto* cmd = app.add_subcommand(
      "info", "Show vertices, usable coordinates, capacity and any payload of a mesh");
  add_input_flags(*cmd);
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("FILE", *path, "Mesh file (.glb, .gltf, .obj)")->required();
  cmd->add_flag("--json", *json, "Print the report as JSON on stdout");
  cmd->footer(
      "Capacity is listed at the default tolerance and at fixed 4, 8, 10, 12 and 16 bits per "
      "coordinate;\n"
      "'payload' is the largest body one unnamed record could have at that setting.");
  out.push_back({cmd, [=] { return run_info(*path, *json); }});
}

}  // namespace meshbits::cli
