#include "agsp_leg_controller/file_checksum.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <vector>

namespace agsp::leg_controller {
namespace {

constexpr std::uint64_t kFnvOffset = 1469598103934665603ULL;

// FNV-1a over n more bytes, continuing from h.
std::uint64_t fnv1a(std::uint64_t h, const char* data, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) {
    h ^= static_cast<unsigned char>(data[k]);
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace

std::uint64_t fileChecksum(const std::string& path, std::uint64_t bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<char> buf(1 << 20);
  std::uint64_t h = kFnvOffset;
  const bool whole = bytes == std::numeric_limits<std::uint64_t>::max();
  while (bytes > 0) {
    const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(bytes, buf.size()));
    in.read(buf.data(), static_cast<std::streamsize>(want));
    const std::size_t n = static_cast<std::size_t>(in.gcount());
    if (n < want && !(whole && in.eof())) throw std::runtime_error("cannot read " + path);
    h = fnv1a(h, buf.data(), n);
    if (n < want) break;  // the end of the file (whole file)
    bytes -= n;
  }
  return h;
}

std::string checksumHex(std::uint64_t checksum) {
  char s[17];
  std::snprintf(s, sizeof(s), "%016llx", static_cast<unsigned long long>(checksum));
  return s;
}

std::uint64_t bytesChecksum(const char* data, std::size_t n) { return fnv1a(kFnvOffset, data, n); }

std::uint64_t bytesChecksum(const std::string& bytes) {
  return bytesChecksum(bytes.data(), bytes.size());
}

std::string readWholeFile(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(what + " '" + path + "' do not exist or are unreadable");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw std::runtime_error(what + " '" + path + "' cannot be read");
  return bytes;
}

void checkChecksum(const std::string& bytes, const std::string& path,
                   const std::string& expected_hex, const std::string& what) {
  const std::string actual = checksumHex(bytesChecksum(bytes));
  if (actual != expected_hex)
    throw std::runtime_error(what + " '" + path +
                             "' is not the file its policy.json was written with (checksum " +
                             actual + ", policy.json has " + expected_hex +
                             "): an interrupted export or a file copied from elsewhere");
}

}  // namespace agsp::leg_controller
