#pragma once

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

namespace agsp::learner::cli {

/// \brief Minimal --flag [value] parser shared by agsp_train and agsp_eval.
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
  long integer(const std::string& k, long min) const {
    const std::string& v = values_.at(k);
    std::size_t pos = 0;
    long x = 0;
    try {
      x = std::stol(v, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    if (pos == 0 || pos != v.size() || x < min) {
      throw std::invalid_argument("--" + k + " expects an integer >= " + std::to_string(min) + ", got '" + v + "'");
    }
    return x;
  }
  /// \brief A finite number >= min (the whole value must parse: "1e-3x" is refused).
  double real(const std::string& k, double min) const {
    const std::string& v = values_.at(k);
    std::size_t pos = 0;
    double x = 0;
    try {
      x = std::stod(v, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    if (pos == 0 || pos != v.size() || !std::isfinite(x) || x < min) {
      std::ostringstream m;
      m << "--" << k << " expects a number >= " << min << ", got '" << v << "'";
      throw std::invalid_argument(m.str());
    }
    return x;
  }

 private:
  std::map<std::string, std::string> values_;
};

}  // namespace agsp::learner::cli
