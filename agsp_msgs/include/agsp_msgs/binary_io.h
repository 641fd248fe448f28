#pragma once
// Header-only: the fixed-width binary fields of the suite's state dumps (checkpoints and the
// save/load of replay buffers, queues, predictors). Fields are in the machine's byte order
// (every ROS 1 target, x86-64 and arm64, is little-endian); files carry a magic by which the
// other byte order is recognised and refused. Callers check the stream after reading.
#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace agsp::binary {

/// \brief Writes one trivially copyable value as its bytes.
template <typename T>
void put(std::ostream& o, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>, "binary::put needs a plain value");
  o.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

/// \brief Reads one value written by put (leaves the stream failed if it ends early).
template <typename T>
void get(std::istream& i, T& v) {
  static_assert(std::is_trivially_copyable_v<T>, "binary::get needs a plain value");
  i.read(reinterpret_cast<char*>(&v), sizeof(T));
}

/// \brief Writes n values of an array.
template <typename T>
void putArray(std::ostream& o, const T* v, std::size_t n) {
  static_assert(std::is_trivially_copyable_v<T>, "binary::putArray needs plain values");
  o.write(reinterpret_cast<const char*>(v), static_cast<std::streamsize>(n * sizeof(T)));
}

/// \brief Reads n values into an array.
template <typename T>
void getArray(std::istream& i, T* v, std::size_t n) {
  static_assert(std::is_trivially_copyable_v<T>, "binary::getArray needs plain values");
  i.read(reinterpret_cast<char*>(v), static_cast<std::streamsize>(n * sizeof(T)));
}

/// \brief A length-prefixed string.
inline void putString(std::ostream& o, const std::string& s) {
  put(o, static_cast<std::uint64_t>(s.size()));
  o.write(s.data(), static_cast<std::streamsize>(s.size()));
}

/// \brief Reads a putString string; its length is checked against the bytes left in the stream
/// first, so a damaged length throws std::runtime_error instead of allocating gigabytes.
inline std::string getString(std::istream& i) {
  std::uint64_t n = 0;
  get(i, n);
  const auto here = i.tellg();
  i.seekg(0, std::ios::end);
  const auto end = i.tellg();
  i.seekg(here);
  if (!i || here < 0 || end < here || n > static_cast<std::uint64_t>(end - here))
    throw std::runtime_error("corrupt data (bad string length)");
  std::string s(n, '\0');
  i.read(s.data(), static_cast<std::streamsize>(n));
  return s;
}

}  // namespace agsp::binary
