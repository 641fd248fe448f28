#pragma once
// Header-only: writing a whole file so that a reader never sees half of it (shared by the
// suite's writers of weights, exports and recorded data; no ROS).
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

namespace agsp::files {

/// \brief Writes `bytes` to `path` through `path.tmp` and a rename: a failed write (a full disk)
/// leaves the previous file intact and no temporary behind, and throws std::runtime_error
/// naming the file and the likely cause.
inline void writeFileAtomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
    o.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    o.close();  // the last buffered bytes are written here
    if (!o) {
      std::remove(tmp.c_str());
      throw std::runtime_error("cannot write " + path + " (disk full or not writable)");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write " + path);
  }
}

}  // namespace agsp::files
