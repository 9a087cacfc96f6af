// Atomic durable writes, whole-file reads and SHA-256 (FIPS 180-4) without extra dependencies.
#include "core/fileutil.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <cerrno>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/test_hook.h"

namespace unislam {
namespace fs = std::filesystem;

std::string temp_path_for(const std::string& path) {
  static std::atomic<uint64_t> counter{0};
  return path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
}

bool is_temp_name(const std::string& filename) {
  // "<name>.tmp.<digits>.<digits>", optionally followed by an extension (".png").
  size_t pos = filename.find(".tmp.");
  while (pos != std::string::npos) {
    size_t k = pos + 5;
    int groups = 0;
    for (; groups < 2; ++groups) {
      const size_t begin = k;
      while (k < filename.size() && std::isdigit(static_cast<unsigned char>(filename[k]))) ++k;
      if (k == begin) break;
      if (groups == 0) {
        if (k >= filename.size() || filename[k] != '.') break;
        ++k;
      }
    }
    if (groups == 2 && (k == filename.size() || filename[k] == '.')) return true;
    pos = filename.find(".tmp.", pos + 1);
  }
  return false;
}

Result<size_t> remove_temp_files(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return size_t{0};
  std::vector<fs::path> found;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    if (it->is_regular_file(ec) && is_temp_name(it->path().filename().string())) found.push_back(it->path());
  if (ec) return error_at(dir, "cannot list folder: " + ec.message());
  for (const fs::path& p : found) {
    fs::remove(p, ec);
    if (ec) return error_at(p.string(), "cannot remove temporary file: " + ec.message());
  }
  return found.size();
}

Status ensure_dir(const std::string& path) {
  if (path.empty()) return Status::Ok();
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) return error_at(path, "cannot create folder: " + ec.message());
  return Status::Ok();
}

namespace {

// fsync of an open descriptor, retried on EINTR.
bool sync_fd(int fd) {
  while (::fsync(fd) != 0)
    if (errno != EINTR) return false;
  return true;
}

// The folder's entry for a renamed file reaches the disk only when the folder itself is synced.
Status sync_parent_dir(const std::string& path) {
  std::string parent = fs::path(path).parent_path().string();
  if (parent.empty()) parent = ".";
  const int fd = ::open(parent.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return error_at(parent, std::string("cannot open folder to sync it: ") + std::strerror(errno));
  const bool ok = sync_fd(fd);
  const int err = errno;
  ::close(fd);
  if (!ok) return error_at(parent, std::string("cannot sync folder: ") + std::strerror(err));
  return Status::Ok();
}

// Renames tmp over path (tmp's bytes already on disk), then syncs the folder.
Status rename_and_sync(const std::string& tmp, const std::string& path) {
  if (test_pause_points_enabled()) test_pause_point("before-rename:" + fs::path(path).filename().string());
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return error_at(path, "cannot move " + tmp + " into place: " + ec.message());
  }
  if (test_pause_points_enabled()) test_pause_point("after-rename:" + fs::path(path).filename().string());
  return sync_parent_dir(path);
}

// Writes all of `content` to fd.
bool write_all(int fd, const std::string& content) {
  const char* p = content.data();
  size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

Status ensure_dir_durable(const std::string& path) {
  if (path.empty()) return Status::Ok();
  std::vector<fs::path> created;  // outermost first
  for (fs::path p = fs::path(path).lexically_normal(); !p.empty() && !fs::exists(p); p = p.parent_path()) {
    created.insert(created.begin(), p);
    if (p == p.parent_path()) break;
  }
  if (Status s = ensure_dir(path); !s) return s;
  for (const fs::path& p : created)
    if (Status s = sync_parent_dir(p.string()); !s) return s;
  return Status::Ok();
}

Status commit_temp(const std::string& tmp, const std::string& path) {
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  const bool synced = fd >= 0 && sync_fd(fd);
  const int err = errno;
  if (fd >= 0) ::close(fd);
  if (!synced) {
    std::error_code ec;
    fs::remove(tmp, ec);
    return error_at(path, "cannot sync " + tmp + ": " + std::strerror(err));
  }
  return rename_and_sync(tmp, path);
}

Status write_file_atomic(const std::string& path, const std::string& content) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) {
    Status s = ensure_dir(parent.string());
    if (!s) return s;
  }
  const std::string tmp = temp_path_for(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return error_at(path, std::string("cannot open for writing: ") + std::strerror(errno));
  std::string failure;  // empty: written, synced and closed
  if (!write_all(fd, content)) failure = std::string("write failed (disk full?): ") + std::strerror(errno);
  else if (!sync_fd(fd)) failure = std::string("cannot sync to disk: ") + std::strerror(errno);
  if (::close(fd) != 0 && failure.empty()) failure = std::string("write failed on close: ") + std::strerror(errno);
  if (!failure.empty()) {
    std::error_code ec;
    fs::remove(tmp, ec);
    return error_at(path, failure);
  }
  return rename_and_sync(tmp, path);
}

Result<std::string> read_file(const std::string& path) {
  std::error_code ec;
  // A folder opens as a stream on Linux and reads as empty: name it instead.
  if (fs::is_directory(path, ec)) return error_at(path, "is a folder, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (!fs::exists(path, ec)) return error_at(path, "file not found");
    return error_at(path, "cannot open for reading");
  }
  // One allocation and one read for regular files (the size is known); chunks otherwise (pipes).
  std::string content;
  const auto size = fs::is_regular_file(path, ec) ? fs::file_size(path, ec) : static_cast<uintmax_t>(0);
  if (!ec && size > 0) {
    content.resize(static_cast<size_t>(size));
    in.read(content.data(), static_cast<std::streamsize>(size));
    content.resize(static_cast<size_t>(in.gcount()));
  }
  std::vector<char> buf(1 << 16);
  while (in) {  // whatever is left (a file that grew, or one of unknown size)
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    content.append(buf.data(), static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) return error_at(path, "read error");
  return content;
}

namespace {
constexpr std::array<uint32_t, 64> kK = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

inline uint32_t rotr(uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

struct Sha256 {
  std::array<uint32_t, 8> h = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                               0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  std::array<uint8_t, 64> buf{};
  size_t buf_len = 0;
  uint64_t total = 0;

  void block(const uint8_t* p) {
    uint32_t w[64];
    for (int i = 0; i < 16; ++i)
      w[i] = (uint32_t(p[4 * i]) << 24) | (uint32_t(p[4 * i + 1]) << 16) | (uint32_t(p[4 * i + 2]) << 8) | p[4 * i + 3];
    for (int i = 16; i < 64; ++i) {
      const uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
      const uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
      w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
    for (int i = 0; i < 64; ++i) {
      const uint32_t s1 = rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25);
      const uint32_t ch = (e & f) ^ (~e & g);
      const uint32_t t1 = hh + s1 + ch + kK[i] + w[i];
      const uint32_t s0 = rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22);
      const uint32_t maj = (a & b) ^ (a & c) ^ (b & c);
      const uint32_t t2 = s0 + maj;
      hh = g; g = f; f = e; e = d + t1; d = c; c = b; b = a; a = t1 + t2;
    }
    h[0] += a; h[1] += b; h[2] += c; h[3] += d; h[4] += e; h[5] += f; h[6] += g; h[7] += hh;
  }
  void update(const uint8_t* p, size_t n) {
    total += n;
    while (n > 0) {
      const size_t take = std::min(n, 64 - buf_len);
      std::memcpy(buf.data() + buf_len, p, take);
      buf_len += take;
      p += take;
      n -= take;
      if (buf_len == 64) {
        block(buf.data());
        buf_len = 0;
      }
    }
  }
  std::string hex() {
    const uint64_t bits = total * 8;
    const uint8_t one = 0x80, zero = 0;
    update(&one, 1);
    while (buf_len != 56) update(&zero, 1);
    uint8_t len[8];
    for (int i = 0; i < 8; ++i) len[i] = static_cast<uint8_t>(bits >> (56 - 8 * i));
    update(len, 8);
    static const char* kHex = "0123456789abcdef";
    std::string out;
    for (uint32_t v : h)
      for (int s = 28; s >= 0; s -= 4) out += kHex[(v >> s) & 0xf];
    return out;
  }
};
}  // namespace

std::string sha256_hex(const std::string& bytes) {
  Sha256 s;
  s.update(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  return s.hex();
}

Result<std::string> sha256_file(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return error_at(path, "is a folder, expected a file to hash");
  std::ifstream in(path, std::ios::binary);
  if (!in) return error_at(path, "cannot open for hashing");
  Sha256 s;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    s.update(reinterpret_cast<const uint8_t*>(buf.data()), static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) return error_at(path, "read error while hashing");
  return s.hex();
}

}  // namespace unislam
