#include "agsp_predictor/pair_set.h"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "agsp_leg_controller/file_checksum.h"
#include "agsp_msgs/atomic_file.h"

namespace agsp::predictor {

namespace {

constexpr std::uint32_t kMagic = 0x41475053;  // "AGPS"
// Version 2: the trailing checksum is the suite's (leg_controller::bytesChecksum); version 1
// used another FNV-1a basis and is refused by its version.
constexpr std::uint32_t kVersion = 2;

template <typename T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
void putVector(std::string& out, const std::vector<T>& v) {
  put(out, static_cast<std::uint64_t>(v.size()));
  out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& path) : b_(bytes), path_(path) {}
  template <typename T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  template <typename T>
  std::vector<T> getVector(const char* field) {
    const auto n = get<std::uint64_t>();
    // Against the bytes left: a damaged count must not allocate gigabytes before failing.
    if (n > (b_.size() - at_) / sizeof(T))
      throw std::runtime_error(path_ + ": " + field + " is longer than the file (damaged)");
    std::vector<T> v(n);
    std::memcpy(v.data(), b_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
    return v;
  }

 private:
  void need(std::size_t n) const {
    if (b_.size() - at_ < n) throw std::runtime_error(path_ + " is truncated");
  }
  const std::string& b_;
  std::string path_;
  std::size_t at_ = 0;
};

}  // namespace

void PairSet::toWorld(int row, const float* h, float* w) const {
  const float c = yaw_cs[2 * row], s = yaw_cs[2 * row + 1], x = h[0], y = h[1];
  w[0] = c * x - s * y;
  w[1] = s * x + c * y;
  w[2] = h[2];
}

void PairSet::check(const std::string& what) const {
  const auto fail = [&what](const std::string& why) {
    throw std::runtime_error(what + ": " + why);
  };
  if (legs < 4 || seq_len < 1 || token_dim < 1) fail("legs, seq_len or token_dim out of range");
  const std::size_t n = static_cast<std::size_t>(rows());
  if (targets.size() % 3 != 0) fail("targets is not rows x 3");
  if (windows.size() != n * static_cast<std::size_t>(windowSize()))
    fail("windows has " + std::to_string(windows.size()) + " values, expected rows x " +
         std::to_string(windowSize()));
  if (world.size() != 3 * n) fail("world is not rows x 3");
  if (yaw_cs.size() != 2 * n) fail("yaw_cs is not rows x 2");
  if (!run_pred.empty() && run_pred.size() != 3 * n) fail("run_pred is neither empty nor rows x 3");
  for (std::size_t i = 0; i < episode_start.size(); ++i)
    if (episode_start[i] < 0 || episode_start[i] > rows() ||
        (i > 0 && episode_start[i] < episode_start[i - 1]))
      fail("episode_start is not an increasing list of rows");
}

void savePairSet(const PairSet& set, const std::string& path) {
  set.check(path);
  std::string b;
  put(b, kMagic);
  put(b, kVersion);
  put(b, static_cast<std::int32_t>(set.legs));
  put(b, static_cast<std::int32_t>(set.seq_len));
  put(b, static_cast<std::int32_t>(set.token_dim));
  put(b, static_cast<std::int64_t>(set.env_steps));
  putVector(b, set.windows);
  putVector(b, set.targets);
  putVector(b, set.world);
  putVector(b, set.yaw_cs);
  putVector(b, set.run_pred);
  putVector(b, set.episode_start);
  put(b, leg_controller::bytesChecksum(b));
  agsp::files::writeFileAtomically(path, b);
}

PairSet loadPairSet(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot be read");
  std::ostringstream all;
  all << in.rdbuf();
  const std::string bytes = all.str();
  if (bytes.size() < 2 * sizeof(std::uint32_t) + sizeof(std::uint64_t))
    throw std::runtime_error(path + " is not a pair set (too short)");
  std::uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - sizeof(stored), sizeof(stored));
  Reader r(bytes, path);
  if (r.get<std::uint32_t>() != kMagic) throw std::runtime_error(path + " is not a pair set");
  const auto version = r.get<std::uint32_t>();
  if (version != kVersion)
    throw std::runtime_error(path + ": pair set version " + std::to_string(version) +
                             " is not supported (this build reads version " +
                             std::to_string(kVersion) + "; record it again with agsp_rollouts)");
  if (stored != leg_controller::bytesChecksum(bytes.data(), bytes.size() - sizeof(stored)))
    throw std::runtime_error(path + " is damaged (checksum mismatch)");
  PairSet s;
  s.legs = r.get<std::int32_t>();
  s.seq_len = r.get<std::int32_t>();
  s.token_dim = r.get<std::int32_t>();
  s.env_steps = static_cast<long>(r.get<std::int64_t>());
  s.windows = r.getVector<float>("windows");
  s.targets = r.getVector<float>("targets");
  s.world = r.getVector<float>("world");
  s.yaw_cs = r.getVector<float>("yaw_cs");
  s.run_pred = r.getVector<float>("run_pred");
  s.episode_start = r.getVector<int>("episode_start");
  s.check(path);
  return s;
}

}  // namespace agsp::predictor
