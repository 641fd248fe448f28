#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

namespace agsp::leg_controller {

/// \brief FNV-1a (64 bit) of the first `bytes` bytes of a file (all of it by default). Exports
/// record it for their weight files and checkpoints end with it, so a file that is not the one
/// written with them (an interrupted export, a damaged copy) is refused instead of run.
/// Throws std::runtime_error if the file cannot be read that far.
std::uint64_t fileChecksum(const std::string& path,
                           std::uint64_t bytes = std::numeric_limits<std::uint64_t>::max());

/// \brief The checksum as 16 lower-case hex digits (as policy.json stores it).
std::string checksumHex(std::uint64_t checksum);

/// \brief FNV-1a (64 bit) of bytes in memory (equal to fileChecksum of a file holding them).
std::uint64_t bytesChecksum(const std::string& bytes);

/// \brief bytesChecksum of the first `n` bytes at `data` (a prefix, without a copy).
std::uint64_t bytesChecksum(const char* data, std::size_t n);

/// \brief A whole file's bytes. Throws std::runtime_error naming `what` and `path` if it does not
/// exist or cannot be read.
std::string readWholeFile(const std::string& path, const std::string& what);

/// \brief Throws std::runtime_error naming `what` and `path` unless `bytes` (the file as read
/// once, the same bytes the caller then loads: a file renamed into place between a check and a
/// second read cannot slip through) have the checksum `expected_hex` (as written by checksumHex).
void checkChecksum(const std::string& bytes, const std::string& path,
                   const std::string& expected_hex, const std::string& what);

}  // namespace agsp::leg_controller
