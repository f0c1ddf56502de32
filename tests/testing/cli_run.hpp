// Test-only: run the meshbits binary (MESHBITS_CLI, set by CMake) with captured stdout, stderr and
// exit code, for the end-to-end CLI tests in tests/cli/.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <set>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "testing/shared_data.hpp"

namespace meshbits::testing {

struct CliRun {
  int code = -1;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Single-quotes `s` for /bin/sh.
inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q.append("'\\''");
    } else {
      q.push_back(c);
    }
  }
  q.push_back('\'');
  return q;
}

// Runs `binary ARGS...` with no stdin; stdout and stderr captured through temporary files.
inline CliRun run_binary(const std::string& binary, const std::vector<std::string>& args) {
  static TempDir io;
  static int n = 0;
  const std::filesystem::path out = io.path() / std::string("out").append(std::to_string(n));
  const std::filesystem::path err = io.path() / std::string("err").append(std::to_string(n));
  ++n;
  std::string cmd = quote(binary);
  for (const auto& a : args) cmd.append(" ").append(quote(a));
  cmd.append(" >").append(quote(out.string())).append(" 2>").append(quote(err.string())).append(" </dev/null");
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

#ifdef MESHBITS_CLI
// Runs `meshbits ARGS...`.
inline CliRun meshbits(const std::vector<std::string>& args) { return run_binary(MESHBITS_CLI, args); }

// The JSON a command printed on stdout (a test failure, and a discarded value, when it is not JSON).
inline nlohmann::json json_of(const CliRun& r) {
  auto j = nlohmann::json::parse(r.out, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << r.out << r.err;
  return j;
}
#endif

#ifdef MESHBITS_GLTF_VALIDATOR
// Issue codes ("CODE@pointer") the Khronos glTF-Validator reports for `file`, via
// tests/validator/validate.mjs. `ran` is false when node or the validator could not run;
// `errors`/`warnings`, if given, receive the report's counts.
inline std::set<std::string> validator_codes(const std::filesystem::path& file, bool& ran, int* errors = nullptr,
                                             int* warnings = nullptr) {
  ran = false;
  std::string cmd = "node ";
  cmd.append(quote(MESHBITS_GLTF_VALIDATOR)).append(" ").append(quote(file.string())).append(" 2>/dev/null");
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {};
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  if (pclose(p) != 0) return {};
  const auto j = nlohmann::json::parse(out, nullptr, false);
  if (j.is_discarded()) return {};
  ran = true;
  if (errors) *errors = j["errors"].get<int>();
  if (warnings) *warnings = j["warnings"].get<int>();
  std::set<std::string> codes;
  for (const auto& c : j["codes"]) codes.insert(c.get<std::string>());
  return codes;
}
#endif

}  // namespace meshbits::testing
