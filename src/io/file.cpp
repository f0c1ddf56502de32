// meshbits: whole-file reads, atomic writes, and the MeshFile front end (format dispatch).
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <random>
#include <system_error>

#include "internal.hpp"
#include "meshbits/io/mesh_file.hpp"
#include "surface_internal.hpp"

namespace meshbits {
namespace fs = std::filesystem;

namespace {

std::string os_error(int err) { return std::strerror(err); }

// ---- pending temporaries (removed by a signal handler) ---------------------------------------

// A fixed table, so that the signal handler needs no allocation or lock: state 0 free, 1 being
// filled, 2 holds a path to unlink.
struct PendingSlot {
  std::atomic<int> state{0};
  char path[4096];
};
PendingSlot g_pending[32];

int register_pending(const fs::path& p) {
  const std::string& s = p.native();
  if (s.size() >= sizeof g_pending[0].path) return -1;
  for (int i = 0; i < static_cast<int>(std::size(g_pending)); ++i) {
    int expected = 0;
    if (!g_pending[i].state.compare_exchange_strong(expected, 1)) continue;
    std::memcpy(g_pending[i].path, s.c_str(), s.size() + 1);
    g_pending[i].state.store(2);
    return i;
  }
  return -1;  // more than 32 concurrent named temporaries: not cleaned on a signal, still on a kill
}

void unregister_pending(int slot) {
  if (slot >= 0) g_pending[slot].state.store(0);
}

// `.<name>.tmp-<pid>-<16 hex digits>`: the pid lets a later run tell a leftover of a killed
// process.
std::string temp_prefix(const fs::path& target) {
  std::string name(1, '.');  // built by appends: GCC 12 warns (-Wrestrict) on "." + std::string
  name.append(target.filename().string()).append(".tmp-");
  return name;
}

// Removes `.<name>.tmp-<pid>-*` beside `target` whose process no longer runs: what a SIGKILL (or
// power loss) between creating and renaming a named temporary leaves. Only names of exactly our
// pattern for this very target are looked at.
void remove_stale_temps(const fs::path& dir, const fs::path& target) {
  const std::string prefix = temp_prefix(target);
  std::error_code ec;
  fs::directory_iterator it(dir, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const std::string n = it->path().filename().string();
    if (n.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = n.substr(prefix.size());
    const size_t dash = rest.find('-');
    if (dash == 0 || dash == std::string::npos || dash > 10 || rest.size() != dash + 17) continue;
    if (rest.find_first_not_of("0123456789") != dash) continue;
    if (rest.find_first_not_of("0123456789abcdef", dash + 1) != std::string::npos) continue;
    const long pid = std::strtol(rest.substr(0, dash).c_str(), nullptr, 10);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH)
      continue;  // still running (or not ours)
    struct stat st {};
    if (::lstat(it->path().c_str(), &st) == 0 && S_ISREG(st.st_mode)) ::unlink(it->path().c_str());
  }
}

uint64_t random_suffix() {
  static std::random_device device;
  static std::mt19937_64 rng((static_cast<uint64_t>(device()) << 32) ^ device() ^
                             static_cast<uint64_t>(::getpid()));
  return rng();
}

fs::path temp_name(const fs::path& dir, const fs::path& target) {
  char suffix[48];
  std::snprintf(suffix, sizeof suffix, "%ld-%016llx", static_cast<long>(::getpid()),
                static_cast<unsigned long long>(random_suffix()));
  return dir / (temp_prefix(target) + suffix);
}

// Create a new named temporary file beside `target`; returns the fd and fills `tmp`.
int create_temp_beside(const fs::path& dir, const fs::path& target, fs::path& tmp, int& slot,
                       int& err) {
  for (int attempt = 0; attempt < 64; ++attempt) {
    tmp = temp_name(dir, target);
    slot = register_pending(tmp);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) return fd;
    unregister_pending(slot);
    slot = -1;
    if (errno != EEXIST) {
      err = errno;
      return -1;
    }
  }
  err = EEXIST;
  return -1;
}

// All pieces back to back, with as few system calls as possible (writev of up to 1024 pieces;
// a partial write resumes where it stopped).
bool write_pieces(int fd, const std::vector<std::span<const uint8_t>>& pieces, int& err) {
  constexpr size_t kMaxIov = 1024;  // POSIX guarantees at least 16; Linux allows 1024
  constexpr size_t kMaxBytes = size_t{1} << 30;
  size_t next = 0, skip = 0;  // first piece not fully written, and how much of it is
  iovec iov[kMaxIov];
  while (next < pieces.size()) {
    size_t n = 0, bytes = 0;
    for (size_t k = next; k < pieces.size() && n < kMaxIov && bytes < kMaxBytes; ++k) {
      const size_t from = k == next ? skip : 0;
      const size_t len = std::min(pieces[k].size() - from, kMaxBytes - bytes);
      if (len == 0) continue;
      iov[n].iov_base = const_cast<uint8_t*>(pieces[k].data() + from);
      iov[n].iov_len = len;
      ++n;
      bytes += len;
    }
    if (n == 0) break;  // only empty pieces left
    const ssize_t w = ::writev(fd, iov, static_cast<int>(n));
    if (w < 0) {
      if (errno == EINTR) continue;
      err = errno;
      return false;
    }
    if (w == 0) {  // no progress on a regular file: treat as an I/O error rather than spin
      err = EIO;
      return false;
    }
    size_t done = static_cast<size_t>(w);
    while (next < pieces.size() && done >= pieces[next].size() - skip) {
      done -= pieces[next].size() - skip;
      skip = 0;
      ++next;
    }
    skip += done;
  }
  return true;
}

}  // namespace

namespace detail {

void advise_huge_pages(void* p, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  if (p == nullptr || bytes < 2 * kHuge) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (end > begin)
    ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // advice only
#else
  (void)p;
  (void)bytes;
#endif
}

bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec1, ec2;
  const bool ea = fs::exists(a, ec1), eb = fs::exists(b, ec2);
  if (ea && eb) {
    std::error_code ec;
    const bool eq = fs::equivalent(a, b, ec);
    if (!ec) return eq;
  }
  std::error_code ec;
  const fs::path ca = fs::weakly_canonical(fs::absolute(a, ec), ec);
  const fs::path cb = fs::weakly_canonical(fs::absolute(b, ec), ec);
  return ca.lexically_normal() == cb.lexically_normal();
}

namespace {

// True if `p` is reached through a file-descriptor link (/dev/stdout -> /proc/self/fd/1 -> ...):
// such a path names an already open stream, not a place for a new file.
bool through_fd_link(const fs::path& p) {
  fs::path cur = p;
  for (int hop = 0; hop < 40; ++hop) {
    const std::string s = cur.lexically_normal().generic_string();
    if (s.rfind("/dev/fd/", 0) == 0 || s == "/dev/stdout" || s == "/dev/stderr") return true;
    if (s.rfind("/proc/", 0) == 0 && s.find("/fd/") != std::string::npos) return true;
    std::error_code ec;
    if (!fs::is_symlink(cur, ec)) return false;
    const fs::path next = fs::read_symlink(cur, ec);
    if (ec) return false;
    cur = next.is_absolute() ? next : cur.parent_path() / next;
  }
  return false;
}

enum class TargetKind { kNew, kReplace, kStream, kAppend };

struct Target {
  TargetKind kind = TargetKind::kNew;
  fs::path real;  // kNew/kReplace: where the file is renamed to (symbolic links resolved)
  mode_t mode = 0;
};

bool is_protected(const struct stat& st, const std::vector<struct stat>& protect) {
  for (const struct stat& p : protect)
    if (p.st_dev == st.st_dev && p.st_ino == st.st_ino) return true;
  return false;
}

Result<Target> classify(const OutputFile& f, const std::vector<struct stat>& protect) {
  auto refuse = [&](const std::string& why) {
    return Error{Status::kInvalidArgument, detail::file_prefix(f.path) + why};
  };
  Target t;
  struct stat lst {};
  if (::lstat(f.path.c_str(), &lst) != 0) {
    if (errno != ENOENT)
      return Error{Status::kIoError,
                   detail::file_prefix(f.path) + "cannot write: " + os_error(errno)};
    t.kind = TargetKind::kNew;
    t.real = f.path;
    return t;
  }
  struct stat st {};
  if (::stat(f.path.c_str(), &st) != 0) {
    if (S_ISLNK(lst.st_mode))
      return refuse("is a symbolic link to a missing file; refusing to write through it");
    return Error{Status::kIoError,
                 detail::file_prefix(f.path) + "cannot write: " + os_error(errno)};
  }
  if (S_ISDIR(st.st_mode))
    return Error{Status::kIoError, detail::file_prefix(f.path) + "cannot write: it is a directory"};
  if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
    t.kind = TargetKind::kStream;
    return t;
  }
  if (!S_ISREG(st.st_mode))
    return refuse(std::string("is a ") + (S_ISBLK(st.st_mode) ? "block device" : "socket") +
                  "; meshbits writes only regular files, character devices and FIFOs");
  if (is_protected(st, protect))
    return refuse("is an input of this operation; refusing to overwrite it");
  if (through_fd_link(f.path)) {
    t.kind = TargetKind::kAppend;
    return t;
  }
  if (!f.replace_existing) return refuse("already exists; refusing to replace it");
  std::error_code ec;
  t.real = fs::canonical(f.path, ec);
  if (ec)
    return Error{Status::kIoError, detail::file_prefix(f.path) + "cannot resolve: " + ec.message()};
  t.kind = TargetKind::kReplace;
  t.mode = st.st_mode & 07777;
  return t;
}

// Test hook (io_internal.hpp): write named temporaries even where O_TMPFILE works.
std::atomic<bool> g_named_temps_only{false};

}  // namespace

void use_named_temporaries_for_tests(bool on) { g_named_temps_only.store(on); }

Result<void> write_files_atomically(const std::vector<OutputFile>& files,
                                    const std::vector<fs::path>& protect_paths) {
  std::vector<struct stat> protect;
  for (const fs::path& p : protect_paths) {
    struct stat st {};
    if (!p.empty() && ::stat(p.c_str(), &st) == 0) protect.push_back(st);
  }
  std::vector<Target> targets;
  for (const OutputFile& f : files) {
    auto t = classify(f, protect);
    if (!t) return t.error();
    targets.push_back(std::move(*t));
  }
  for (size_t i = 0; i < files.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (detail::same_file(files[i].path, files[j].path))
        return Error{Status::kInvalidArgument,
                     detail::file_prefix(files[i].path) + "is written twice by one save"};

  // Streams: opened and written (only a single output can go to a stream).
  for (size_t i = 0; i < files.size(); ++i) {
    if (targets[i].kind != TargetKind::kStream && targets[i].kind != TargetKind::kAppend) continue;
    if (files.size() > 1)
      return Error{Status::kInvalidArgument, detail::file_prefix(files[i].path) +
                                                 "is a stream, and this output consists of several "
                                                 "files (write a .glb, or name a file)"};
    const int fd =
        ::open(files[i].path.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC |
                                          (targets[i].kind == TargetKind::kAppend ? O_APPEND : 0));
    if (fd < 0)
      return Error{Status::kIoError,
                   detail::file_prefix(files[i].path) + "cannot open: " + os_error(errno)};
    int err = 0;
    bool ok = write_pieces(fd, files[i].pieces, err);
    if (::close(fd) != 0 && ok) {
      ok = false;
      err = errno;
    }
    if (!ok)
      return Error{Status::kIoError,
                   detail::file_prefix(files[i].path) + "cannot write: " + os_error(err)};
    return {};
  }

  // Regular files: every temporary written and synced first, then each linked and renamed.
  struct Temp {
    int fd = -1;   // unnamed (O_TMPFILE) until linked
    fs::path tmp;  // named temporary (registered for signal cleanup)
    int slot = -1;
    fs::path target;
  };
  std::vector<Temp> temps;
  auto cleanup = [&](size_t from) {
    for (size_t i = from; i < temps.size(); ++i) {
      if (temps[i].fd >= 0) ::close(temps[i].fd);
      if (!temps[i].tmp.empty()) ::unlink(temps[i].tmp.c_str());
      unregister_pending(temps[i].slot);
    }
  };
  for (size_t i = 0; i < files.size(); ++i) {
    const OutputFile& f = files[i];
    const fs::path dir =
        targets[i].real.has_parent_path() ? targets[i].real.parent_path() : fs::path(".");
    remove_stale_temps(dir, targets[i].real);
    Temp t;
    t.target = targets[i].real;
    int err = 0;
#ifdef O_TMPFILE
    if (!g_named_temps_only.load()) {
      t.fd = ::open(dir.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
      if (t.fd < 0 && errno != EOPNOTSUPP && errno != EISDIR && errno != EINVAL && errno != ENOENT)
        err = errno;
    }
#endif
    if (t.fd < 0 && err == 0) {
      t.fd = create_temp_beside(dir, targets[i].real, t.tmp, t.slot, err);
      if (t.fd < 0) t.tmp.clear();
    }
    if (t.fd < 0) {
      cleanup(0);
      return Error{Status::kIoError,
                   detail::file_prefix(f.path) +
                       "cannot create a temporary file in its directory: " + os_error(err)};
    }
    temps.push_back(t);
    Temp& cur = temps.back();
    if (targets[i].kind == TargetKind::kReplace)
      ::fchmod(cur.fd, targets[i].mode);  // keep the replaced file's mode
    bool ok = write_pieces(cur.fd, f.pieces, err);
    // Durability: the data must be on disk before the rename makes it visible under `path`, or
    // a crash could leave an empty or partial file in place of the old one.
    if (ok && ::fsync(cur.fd) != 0) {
      ok = false;
      err = errno;
    }
    if (!ok) {
      cleanup(0);
      return Error{Status::kIoError,
                   detail::file_prefix(f.path) + "cannot write: " + os_error(err)};
    }
  }
  for (size_t i = 0; i < temps.size(); ++i) {
    Temp& t = temps[i];
    if (t.tmp.empty()) {
      // Give the unnamed file a name only now: a kill before this point leaves nothing behind,
      // after it the name is registered (signals) and recognisable (the next run removes it).
      const fs::path dir = t.target.has_parent_path() ? t.target.parent_path() : fs::path(".");
      bool linked = false;
      int err = 0;
      for (int attempt = 0; attempt < 16 && !linked; ++attempt) {
        t.tmp = temp_name(dir, t.target);
        t.slot = register_pending(t.tmp);
        const std::string proc = "/proc/self/fd/" + std::to_string(t.fd);
        if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, t.tmp.c_str(), AT_SYMLINK_FOLLOW) == 0) {
          linked = true;
        } else {
          err = errno;
          unregister_pending(t.slot);
          t.slot = -1;
          if (err != EEXIST) break;
        }
      }
      if (!linked) {
        t.tmp.clear();
        cleanup(0);
        return Error{Status::kIoError, detail::file_prefix(t.target) +
                                           "cannot link the temporary file: " + os_error(err)};
      }
    }
    if (::close(t.fd) != 0) {
      const int err = errno;
      t.fd = -1;
      cleanup(0);
      return Error{Status::kIoError,
                   detail::file_prefix(t.target) + "cannot write: " + os_error(err)};
    }
    t.fd = -1;
  }
  for (size_t i = 0; i < temps.size(); ++i) {
    if (::rename(temps[i].tmp.c_str(), temps[i].target.c_str()) != 0) {
      const int err = errno;
      cleanup(i);
      return Error{Status::kIoError,
                   detail::file_prefix(temps[i].target) +
                       "cannot rename the temporary file into place: " + os_error(err)};
    }
    unregister_pending(temps[i].slot);
    temps[i].slot = -1;
  }
  return {};
}

}  // namespace detail

Result<std::vector<uint8_t>> read_file(const fs::path& path) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer; only regular files are read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0)
    return Error{Status::kIoError, detail::file_prefix(path) + "cannot open: " + os_error(errno)};
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    return Error{Status::kIoError, detail::file_prefix(path) + "cannot read: " + os_error(err)};
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return Error{
        Status::kIoError,
        detail::file_prefix(path) +
            (S_ISDIR(st.st_mode) ? std::string("is a directory")
                                 : std::string("is not a regular file (a device, FIFO or "
                                               "socket); meshbits reads only regular files")) +
            ""};
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  std::vector<uint8_t> bytes;
  try {
    detail::reserve_large(bytes, static_cast<size_t>(st.st_size));
    bytes.resize(static_cast<size_t>(st.st_size));
  } catch (const std::exception&) {  // bad_alloc, or length_error beyond max_size()
    ::close(fd);
    return Error{Status::kIoError, detail::file_prefix(path) + "too large to read into memory"};
  }
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      return Error{Status::kIoError, detail::file_prefix(path) + "cannot read: " + os_error(err)};
    }
    if (n == 0) break;  // the file shrank while we read it
    done += static_cast<size_t>(n);
  }
  bytes.resize(done);
  ::close(fd);
  return bytes;
}

Result<uint64_t> regular_file_size(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return Error{Status::kIoError, detail::file_prefix(path) + "cannot open: " + os_error(errno)};
  if (S_ISDIR(st.st_mode))
    return Error{Status::kIoError, detail::file_prefix(path) + "is a directory"};
  if (!S_ISREG(st.st_mode))
    return Error{Status::kIoError,
                 detail::file_prefix(path) +
                     "is not a regular file (a device, FIFO or socket); meshbits reads only "
                     "regular files"};
  return static_cast<uint64_t>(st.st_size);
}

namespace detail {

Result<fs::path> resolve_input_uri(const fs::path& path, const std::string& uri,
                                   const std::string& what, bool allow_outside) {
  const std::string prefix = file_prefix(path) + what + " ";
  if (uri.empty() || uri.find('\0') != std::string::npos)
    return Error{Status::kParseError, prefix + "has an empty uri or one with a NUL character"};
  const fs::path rel(uri);
  const fs::path base = path.has_parent_path() ? path.parent_path() : fs::path(".");
  auto outside = [&](const std::string& why) {
    return Error{
        Status::kUnsupported,
        prefix + "refers to '" + uri + "', " + why +
            ": meshbits reads only files inside the input's folder (copy the file there and use a "
            "relative uri, or pass --allow-outside-uris)"};
  };
  if (!allow_outside && rel.is_absolute()) return outside("an absolute path");
  const fs::path candidate = rel.is_absolute() ? rel : base / rel;
  std::error_code ec;
  const fs::path real = fs::canonical(candidate, ec);
  if (ec)
    return Error{Status::kIoError,
                 prefix + "'" + uri + "': cannot open " + candidate.string() + ": " + ec.message()};
  if (!allow_outside) {
    const fs::path real_base = fs::canonical(base, ec);
    if (ec)
      return Error{Status::kIoError, prefix + "cannot resolve the input's folder: " + ec.message()};
    auto b = real_base.begin();
    auto r = real.begin();
    for (; b != real_base.end(); ++b, ++r)
      if (r == real.end() || *r != *b)
        return outside("which resolves to " + real.string() + ", outside that folder");
  }
  auto size = regular_file_size(real);
  if (!size) return Error{Status::kIoError, prefix + "'" + uri + "': " + size.error().message};
  return real;
}

}  // namespace detail

Result<void> write_file_atomically(const fs::path& path, std::span<const uint8_t> bytes,
                                   const WriteOptions& options) {
  return detail::write_files_atomically(
      {detail::OutputFile{path, {bytes}, options.replace_existing}}, options.protect);
}

void remove_pending_temporaries() noexcept {
  for (PendingSlot& slot : g_pending)
    if (slot.state.load() == 2) ::unlink(slot.path);
}

Result<FileFormat> format_from_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".gltf") return FileFormat::kGltf;
  if (ext == ".glb") return FileFormat::kGlb;
  if (ext == ".obj") return FileFormat::kObj;
  return Error{Status::kUnsupported, detail::file_prefix(path) + "unknown file type '" + ext +
                                         "' (use .gltf, .glb or .obj)"};
}

// ---- MeshFile ------------------------------------------------------------------------------

struct MeshFile::Impl : detail::MeshFileState {};

MeshFile::MeshFile(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MeshFile::MeshFile(MeshFile&&) noexcept = default;
MeshFile& MeshFile::operator=(MeshFile&&) noexcept = default;
MeshFile::~MeshFile() = default;

Result<MeshFile> MeshFile::load(const fs::path& path, const LoadOptions& options) {
  auto format = format_from_extension(path);
  if (!format) return format.error();
  auto bytes = read_file(path);
  if (!bytes) return bytes.error();
  Result<detail::MeshFileState> state =
      *format == FileFormat::kObj ? detail::load_obj(path, std::move(*bytes), options)
                                  : detail::load_gltf(path, *format, std::move(*bytes), options);
  if (!state) return state.error();
  auto impl = std::make_unique<Impl>();
  static_cast<detail::MeshFileState&>(*impl) = std::move(*state);
  impl->allow_outside_uris = options.allow_outside_uris;
  return MeshFile(std::move(impl));
}

Result<MeshFile> MeshFile::load_memory(std::vector<uint8_t> bytes, FileFormat format,
                                       const LoadOptions& options, const fs::path& name) {
  Result<detail::MeshFileState> state =
      format == FileFormat::kObj ? detail::load_obj(name, std::move(bytes), options)
                                 : detail::load_gltf(name, format, std::move(bytes), options, true);
  if (!state) return state.error();
  auto impl = std::make_unique<Impl>();
  static_cast<detail::MeshFileState&>(*impl) = std::move(*state);
  impl->in_memory = true;
  return MeshFile(std::move(impl));
}

FileFormat MeshFile::format() const { return impl_->format; }
const fs::path& MeshFile::path() const { return impl_->path; }
const Mesh& MeshFile::mesh() const { return impl_->mesh; }
std::span<float> MeshFile::positions() { return impl_->mesh.positions; }

std::vector<fs::path> MeshFile::input_files() const {
  std::vector<fs::path> out;
  if (impl_->in_memory) return out;
  out.push_back(impl_->path);
  if (impl_->gltf) {
    for (const detail::GltfBuffer& b : impl_->gltf->buffers)
      if (b.kind == detail::GltfBuffer::Kind::kExternal) out.push_back(b.file);
    for (const detail::GltfExternalRef& im : impl_->gltf->images) out.push_back(im.file);
  }
  return out;
}

Result<void> MeshFile::check_writable() const {
  if (impl_->gltf && !impl_->gltf->write_refusal.empty())
    return Error{Status::kUnsupported,
                 detail::file_prefix(impl_->path) + impl_->gltf->write_refusal};
  return {};
}

Result<SurfaceAttributes> MeshFile::surface_attributes() const {
  if (impl_->gltf) return detail::gltf_surface_attributes(*impl_);
  return detail::obj_surface_attributes(*impl_);
}

Result<std::vector<MaterialInfo>> MeshFile::materials() const {
  if (impl_->gltf) return detail::gltf_materials(*impl_);
  return detail::obj_materials(*impl_);
}

Result<void> MeshFile::check_static() const {
  if (impl_->gltf) return detail::gltf_check_static(*impl_);
  return {};
}

Result<void> write_fragments(const MeshFile& source, const fs::path& out,
                             const std::vector<FragmentMesh>& fragments,
                             const FragmentWriteOptions& options) {
  return detail::write_fragments_impl(source.impl_.get(), out, fragments, options);
}

Result<void> write_fragments(const fs::path& out, const std::vector<FragmentMesh>& fragments,
                             const FragmentWriteOptions& options) {
  return detail::write_fragments_impl(nullptr, out, fragments, options);
}

Result<void> write_fragments_glb(const fs::path& out, const std::vector<FragmentMesh>& fragments,
                                 const WriteOptions& options) {
  FragmentWriteOptions o;
  o.write = options;
  return detail::write_fragments_impl(nullptr, out, fragments, o, FileFormat::kGlb);
}

namespace {

// Shared checks of save() and save_with_vertex_colors(): the output format must match.
Result<void> check_output_format(const detail::MeshFileState& s, const fs::path& out) {
  auto format = format_from_extension(out);
  if (!format) return format.error();
  if (*format != s.format) {
    static constexpr const char* kNames[] = {".gltf", ".glb", ".obj"};
    return Error{Status::kInvalidArgument,
                 detail::file_prefix(out) + "output format " + kNames[static_cast<int>(*format)] +
                     " differs from the input's " + kNames[static_cast<int>(s.format)] +
                     " (save keeps the file as it is; convert with another tool first)"};
  }
  return {};
}

}  // namespace

Result<void> MeshFile::save(const fs::path& out, const SaveOptions& options) const {
  if (auto r = check_output_format(*impl_, out); !r) return r;
  if (impl_->format == FileFormat::kObj) return detail::save_obj(*impl_, out, options);
  return detail::save_gltf(*impl_, out, options);
}

Result<void> save_with_vertex_colors(const MeshFile& file, const fs::path& out,
                                     std::span<const float> rgb, std::span<const float> ao) {
  return save_with_vertex_colors(file, out, rgb, ao, MeshFile::SaveOptions{});
}

Result<void> save_with_vertex_colors(const MeshFile& file, const fs::path& out,
                                     std::span<const float> rgb, std::span<const float> ao,
                                     const MeshFile::SaveOptions& options) {
  const detail::MeshFileState& s = *file.impl_;
  if (auto r = check_output_format(s, out); !r) return r;
  const size_t n = s.mesh.vertex_count();
  if (rgb.size() != 3 * n)
    return Error{Status::kInvalidArgument,
                 "save_with_vertex_colors: rgb has " + std::to_string(rgb.size()) +
                     " floats, expected 3 per vertex (" + std::to_string(3 * n) + ")"};
  if (!ao.empty() && ao.size() != n)
    return Error{Status::kInvalidArgument,
                 "save_with_vertex_colors: ao has " + std::to_string(ao.size()) +
                     " floats, expected 1 per vertex (" + std::to_string(n) + ") or none"};
  if (s.format == FileFormat::kObj) {
    if (!ao.empty())
      return Error{Status::kInvalidArgument,
                   detail::file_prefix(out) +
                       "OBJ has no scalar per-vertex channel for ao (pass it in rgb, "
                       "e.g. r = g = b = ao, and an empty ao)"};
    return detail::save_obj_with_vertex_colors(s, out, rgb, options);
  }
  return detail::save_gltf_with_vertex_colors(s, out, rgb, ao, options);
}

}  // namespace meshbits
