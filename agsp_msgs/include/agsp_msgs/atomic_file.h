#pragma once
// Header-only: writing a whole file so that a reader never sees half of it, and so that after a
// power loss the new file is on disk before anything that refers to it (shared by the suite's
// writers of checkpoints, weights, exports and recorded data; POSIX, no ROS).
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

namespace agsp::files {

/// \brief fsync of a file, or (directory = true) of a directory, which makes the renames in it
/// durable. Throws std::runtime_error naming the path if it cannot be opened or synced.
inline void syncPath(const std::string& path, bool directory = false) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  const bool ok = fd >= 0 && ::fsync(fd) == 0;
  if (fd >= 0) ::close(fd);
  if (!ok) throw std::runtime_error("cannot sync " + path + " to disk");
}

/// \brief The directory that holds `path` ("." for a bare file name).
inline std::string parentDirectory(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

/// \brief Makes a completely written temporary file `tmp` the file `path`: syncs it, renames it
/// over `path` and syncs the directory. On failure the temporary goes (a partial checkpoint can
/// be hundreds of MB on a full disk), the previous `path` stays, and std::runtime_error names it.
inline void commitTemporary(const std::string& tmp, const std::string& path) {
  try {
    syncPath(tmp);
  } catch (const std::runtime_error&) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write " + path + " (disk full or not writable)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write " + path);
  }
  syncPath(parentDirectory(path), true);
}

/// \brief Writes `bytes` to `path` through `path.tmp`, fsync and a rename: a failed write (a full
/// disk) leaves the previous file intact and no temporary behind, and throws std::runtime_error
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
  commitTemporary(tmp, path);
}

}  // namespace agsp::files
