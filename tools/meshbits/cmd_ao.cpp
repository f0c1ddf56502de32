// meshbits encode-ao FILE -o OUT [--bits 6] [--rays 256 | --fast | --exact] [--seed S] [--bias F]
//                  [--max-distance F] [--threads N] [--name ao] [--replace-all] [--json] [-q]
//
// Bakes per-vertex ambient occlusion with Embree (ao.hpp), averages it per reservoir group,
// quantizes it and stores it as an AO record (ao_record.hpp) in the mesh's bits; every other
// record is kept. docs/cli.md "encode-ao", docs/ao.md.
#include "cmd_ao.hpp"

#include <nlohmann/json.hpp>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "cli.hpp"
#include "meshbits/ao/ao_record.hpp"
#include "meshbits/ao/bake_ao.hpp"
#include "meshbits/ao/encode_ao.hpp"
#include "meshbits/core/bit_cast.hpp"

namespace meshbits::cli {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Ctrl-C (SIGINT) and SIGTERM only raise this flag while encode-ao runs; the bake's progress
// callback polls it and cancels, and nothing is written once it is set. SA_RESETHAND: a second
// Ctrl-C terminates the process the usual way.
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_interrupt(int) { g_interrupted = 1; }

class InterruptGuard {
 public:
  InterruptGuard() {
    struct sigaction sa {};
    sa.sa_handler = on_interrupt;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~InterruptGuard() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

int cancelled(const std::string& path) {
  std::cerr << "meshbits: " << path << ": cancelled, nothing written\n";
  return kExitCancelled;
}

struct EncodeAoArgs {
  std::string input, output, name = std::string(kAoRecordDefaultName);
  unsigned bits = 6;
  uint32_t rays = kAoRaysDefault;
  uint64_t seed = 0;
  float bias = AoOptions{}.bias;
  float max_distance = 0;
  double tolerance = std::nan("");  // a number: --tolerance given
  unsigned threads = 0;
  bool fast = false, exact = false, replace_all = false, discard_damaged = false, overwrite = false,
       json = false, quiet = false;
};

struct AoStats {
  double min = 1, max = 0, mean = 0;
};
AoStats stats_of(const AoRecord& r) {
  AoStats s;
  if (r.values.empty()) return {1, 1, 1};
  double sum = 0;
  for (size_t g = 0; g < r.values.size(); ++g) {
    const double a = r.ao(g);
    s.min = std::min(s.min, a);
    s.max = std::max(s.max, a);
    sum += a;
  }
  s.mean = sum / static_cast<double>(r.values.size());
  return s;
}

// What the user can do about an error of bake_and_encode_ao (the library says what is wrong).
std::string encode_ao_hint(const Error& e) {
  switch (e.status) {
    case Status::kDoesNotFit:
      return "use fewer --bits, a larger --tolerance, or a mesh with more vertices; nothing was "
             "written";
    case Status::kChecksumMismatch:
    case Status::kTruncated:
    case Status::kMalformedRecord:
    case Status::kUnsupportedVersion:
      return "pass --discard-damaged to replace the damaged payload";
    case Status::kInvalidArgument:  // a name clash, or a name the container refuses
      return e.message.starts_with("already carries ")
                 ? "choose another --name, or --replace-all to drop every record"
                 : e.message.starts_with("the mesh carries a ")
                     ? "encode without --tolerance, or --replace-all to drop every record"
                     : "check --name";
    default:
      return {};
  }
}

int run_encode_ao(EncodeAoArgs a) {
  if (!ao_record_bits_valid(a.bits)) return usage_error("--bits must be 1..8 or 16");
  if (a.fast) a.rays = kAoRaysFast;
  if (a.exact) a.rays = kAoRaysExact;
  if (!std::isfinite(a.bias) || a.bias < 0 || a.bias > kAoMaxBias)
    return usage_error("--bias must be a number in 0.." + format_number(kAoMaxBias) +
                       " (x bbox diagonal)");
  if (!std::isfinite(a.max_distance) || a.max_distance < 0 || a.max_distance > kAoMaxDistance) {
    return usage_error("--max-distance must be a number in 0.." + format_number(kAoMaxDistance) +
                       " (x bbox diagonal; 0 = infinite)");
  }
  if (!a.overwrite && same_file(a.input, a.output)) {
    return fail(a.output, Status::kInvalidArgument, "is the input file",
                "choose another -o, or pass --overwrite to replace the input");
  }
  const InterruptGuard guard;
  g_interrupted = 0;
  const auto t_start = Clock::now();
  int code = kExitOk;
  std::optional<MeshFile> file = load_mesh(a.input, code);
  if (!file) return code;
  if (Result<void> w = file->check_writable(); !w) return fail(a.input, w.error());
  if (g_interrupted) return cancelled(a.input);
  if (!check_finite(a.input, file->positions(), code)) return code;
  const double load_ms = ms_since(t_start);

  EncodeAoOptions opt;
  opt.bits = a.bits;
  opt.name = a.name;
  opt.replace_all = a.replace_all;
  opt.discard_damaged = a.discard_damaged;
  if (!std::isnan(a.tolerance)) {
    Result<ReservoirSettings> s = tolerance_settings(analyse_positions(file->positions()), a.tolerance);
    if (!s) return fail(a.input, s.error());
    opt.settings = *s;
  }
  opt.bake.rays = a.rays;
  opt.bake.seed = a.seed;
  opt.bake.bias = a.bias;
  opt.bake.max_distance = a.max_distance;
  opt.bake.threads = a.threads;
  const bool show = !a.quiet && ::isatty(STDERR_FILENO) == 1;
  bool shown = false;
  const auto t_bake = Clock::now();
  opt.bake.progress = [&](double f) {
    if (show && f < 1.0 && ms_since(t_bake) > 300) {  // quiet for quick bakes
      char line[96];
      std::snprintf(line, sizeof line, "\rmeshbits: baking AO (%u rays per vertex): %3.0f%%",
                    a.rays, 100 * f);
      std::fputs(line, stderr);
      shown = true;
    }
    return g_interrupted == 0;
  };
  Result<EncodeAoReport> rep = bake_and_encode_ao(file->ref(), opt);
  if (shown) std::fputs("\r\x1b[K", stderr);
  if (rep.status() == Status::kCancelled || g_interrupted) return cancelled(a.input);
  if (!rep) return fail(a.input, rep.error(), encode_ao_hint(rep.error()));

  // Once the atomic save has begun it completes (milliseconds); an interrupt after this point is
  // ignored.
  const auto t_save = Clock::now();
  if (Result<void> saved = file->save(a.output, save_options({}, a.overwrite)); !saved) {
    return fail(a.output, saved.error());
  }
  const double save_ms = ms_since(t_save);
  const double total_ms = ms_since(t_start);
  const AoPlan& plan = rep->plan;
  const WriteReport& w = rep->write;
  const std::string settings = plan.settings.describe(plan.e_ref);
  if (a.json) {
    nlohmann::json j = {{"output", a.output},
                        {"record", a.name},
                        {"vertices", plan.vertices},
                        {"triangles", file->mesh().triangle_count()},
                        {"groups", plan.groups},
                        {"ao", ao_json(rep->record)},
                        {"threads", a.threads},
                        {"record_bytes", rep->record_bytes},
                        {"record_bits", plan.record_bits},
                        {"container_bits", w.bits},
                        {"capacity_bits", plan.capacity_bits},
                        {"settings", settings},
                        {"coordinates_changed", w.coordinates_changed},
                        {"measured_displacement", w.measured_displacement},
                        {"max_displacement", w.bound.axis},
                        {"time_ms",
                         {{"load", load_ms},
                          {"bake", rep->bake_ms},
                          {"embed", rep->embed_ms},
                          {"save", save_ms},
                          {"total", total_ms}}}};
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else if (!a.quiet) {
    const AoStats st = stats_of(rep->record);
    const double measured = std::max(
        {w.measured_displacement[0], w.measured_displacement[1], w.measured_displacement[2]});
    std::cout << "encoded AO record '" << a.name << "' into " << a.output << ": " << a.bits
              << " bits x " << plan.groups << " groups (" << a.rays << " rays, seed " << a.seed
              << "), AO " << format_number(st.min) << ".." << format_number(st.max) << " (mean "
              << format_number(st.mean) << ")\n  record " << format_bytes(rep->record_bytes)
              << ", container " << w.bits << " of " << plan.capacity_bits << " bits at " << settings
              << "; max displacement " << format_number(measured) << " (bound "
              << format_number(w.bound.max()) << "); bake " << format_number(rep->bake_ms / 1000)
              << " s, total " << format_number(total_ms / 1000) << " s\n";
  }
  return kExitOk;
}

}  // namespace

std::string describe_ao(const AoRecord& r) {
  const AoStats s = stats_of(r);
  std::ostringstream o;
  o << r.bits << " bits, " << r.rays << " rays, seed " << r.seed;
  if (meshbits::bit_cast<uint32_t>(r.bias) != meshbits::bit_cast<uint32_t>(kAoRecordDefaultBias)) {
    o << ", bias " << format_number(r.bias);
  }
  if (r.max_distance != 0) o << ", max distance " << format_number(r.max_distance);
  o << ", " << r.values.size() << " groups, AO " << format_number(s.min) << ".."
    << format_number(s.max) << " (mean " << format_number(s.mean) << ")";
  return o.str();
}

nlohmann::json ao_json(const AoRecord& r) {
  const AoStats s = stats_of(r);
  return {{"bits", r.bits},
          {"rays", r.rays},
          {"seed", r.seed},
          {"bias", r.bias},
          {"max_distance", r.max_distance},
          {"groups", r.values.size()},
          {"min", s.min},
          {"max", s.max},
          {"mean", s.mean}};
}

std::string describe_ao_record(const RecordInspection& record) {
  if (!record.ao) return {};
  if (!*record.ao) return "cannot be decoded: " + record.ao->error().message;
  return describe_ao(**record.ao);
}

nlohmann::json ao_record_json(const RecordInspection& record) {
  if (!record.ao) return nullptr;
  if (!*record.ao)
    return {{"status", status_name(record.ao->status())}, {"message", record.ao->error().message}};
  return ao_json(**record.ao);
}

void add_encode_ao(CLI::App& app, Commands& out) {
  auto* cmd = app.add_subcommand("encode-ao",
                                 "Bake ambient occlusion (Embree) and store it in the mesh's bits");
  add_input_flags(*cmd);
  auto a = std::make_shared<EncodeAoArgs>();
  cmd->add_option("FILE", a->input, "Triangle mesh (.glb, .gltf, .obj)")->required();
  cmd->add_option("-o,--output", a->output,
                  "Output mesh (same format; never the input unless --overwrite)")
      ->required();
  cmd->add_option("--bits", a->bits, "Bits per AO value: 1..8, or 16 (default 6)")
      ->check(non_negative_integer());
  auto* rays = cmd->add_option("--rays", a->rays, "Rays per vertex (default 256)")
                   ->check(CLI::Range(1u, kAoMaxRays));
  auto* fast =
      cmd->add_flag("--fast", a->fast, "64 rays per vertex (about 0.8 six-bit steps RMS error)");
  auto* exact = cmd->add_flag("--exact", a->exact, "1024 rays per vertex");
  rays->excludes(fast)->excludes(exact);
  fast->excludes(exact);
  cmd->add_option("--seed", a->seed,
                  "Sampling seed (same seed and mesh: same output bytes; default 0)")
      ->check(non_negative_integer());
  cmd->add_option("--bias", a->bias,
                  "Ray origin offset along the normal, x bbox diagonal (default 1e-4)");
  cmd->add_option("--max-distance", a->max_distance,
                  "Ignore occluders farther than this x bbox diagonal (default 0 = infinite)");
  cmd->add_option("--threads", a->threads,
                  "Worker threads (0 = all cores; the output is the same for any)")
      ->check(CLI::Range(0u, 1024u));
  cmd->add_option("--name", a->name,
                  "Record name (default: ao; an AO record of that name is replaced)");
  cmd->add_option("--tolerance", a->tolerance,
                  "Max change per coordinate, in mesh units (rounded down to a power of two; "
                  "default 2^-21 of the diagonal, or the container's settings)");
  add_record_write_flags(*cmd, a->replace_all, a->discard_damaged, a->overwrite);
  cmd->add_flag("--json", a->json, "Print the report as JSON on stdout");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress and no report on success");
  cmd->footer(
      "AO = fraction of cosine-weighted rays that escape (1 = unoccluded), one value per position "
      "group,\n"
      "stored as round((2^bits - 1) * AO). Other records are kept, with the container's settings "
      "(the\n"
      "default tolerance for a new container) unless --tolerance is given. Ctrl-C cancels (exit "
      "130, nothing written).\n"
      "Exit codes: 2 unreadable or unusable mesh, 3 damaged payload, 4 the record does not fit.");
  out.push_back({cmd, [a] { return run_encode_ao(*a); }});
}

}  // namespace meshbits::cli
