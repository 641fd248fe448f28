#pragma once

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace agsp::cli {

/// \brief Minimal --flag [value] parser shared by the suite's command-line tools.
class Args {
 public:
  /// \brief `flags` take no value; every other known option takes one. Unknown options throw.
  Args(int argc, char** argv, const std::set<std::string>& options, const std::set<std::string>& flags) {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a.rfind("--", 0) != 0) throw std::invalid_argument("unexpected argument '" + a + "'");
      const std::string key = a.substr(2);
      if (flags.count(key)) {
        values_[key] = "1";
      } else if (options.count(key)) {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        values_[key] = argv[++i];
      } else {
        throw std::invalid_argument("unknown option '" + a + "'");
      }
    }
  }
  bool has(const std::string& k) const { return values_.count(k) > 0; }
  std::string str(const std::string& k) const { return values_.at(k); }
  /// \brief An integer in [min, max] (the whole value must parse: "1.5" is refused; a value out
  /// of range is refused, never wrapped).
  long integer(const std::string& k, long min, long max = std::numeric_limits<int>::max()) const {
    return parsed<long>(k, min, max, "an integer");
  }
  /// \brief "K[,K2...]": distinct integers in [0, n), at least one, in the order given.
  std::vector<int> indices(const std::string& k, int n) const {
    const std::string& v = values_.at(k);
    std::vector<int> out;
    std::stringstream s(v);
    std::string item;
    bool ok = !v.empty() && v.back() != ',';
    while (ok && std::getline(s, item, ',')) {
      std::size_t pos = 0;
      int x = -1;
      try {
        x = std::stoi(item, &pos);
      } catch (const std::exception&) {
        pos = 0;
      }
      ok = pos != 0 && pos == item.size() && x >= 0 && x < n;
      for (int y : out) ok = ok && y != x;
      out.push_back(x);
    }
    if (!ok)
      throw std::invalid_argument("--" + k + " expects distinct integers in [0, " +
                                  std::to_string(n) + ") separated by commas, got '" + v + "'");
    return out;
  }
  /// \brief A finite number >= min (the whole value must parse: "1e-3x" is refused).
  double real(const std::string& k, double min) const {
    return parsed<double>(k, min, std::numeric_limits<double>::max(), "a number");
  }

 private:
  template <typename T>
  T parsed(const std::string& k, T min, T max, const char* kind) const {
    const std::string& v = values_.at(k);
    std::size_t pos = 0;
    T x{};
    try {
      if constexpr (std::is_integral_v<T>)
        x = std::stol(v, &pos);
      else
        x = std::stod(v, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    bool ok = pos != 0 && pos == v.size() && x >= min && x <= max;
    if constexpr (!std::is_integral_v<T>) ok = ok && std::isfinite(x);
    if (!ok) {
      std::ostringstream m;
      m << "--" << k << " expects " << kind << " >= " << min;
      if (max < std::numeric_limits<T>::max()) m << " and <= " << max;
      m << ", got '" << v << "'";
      throw std::invalid_argument(m.str());
    }
    return x;
  }

  std::map<std::string, std::string> values_;
};

}  // namespace agsp::cli
