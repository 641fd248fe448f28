#pragma once

#include <map>
#include <string>

namespace agsp::learner::bench {

/// \brief --key value options of one agsp_bench subcommand.
class Options {
 public:
  /// \brief Parses argv[first..]; throws std::invalid_argument on a flag without a value.
  Options(int argc, char** argv, int first);
  bool has(const std::string& key) const { return values_.count(key) > 0; }
  long getLong(const std::string& key, long fallback) const;
  double getDouble(const std::string& key, double fallback) const;
  std::string getString(const std::string& key, const std::string& fallback) const;
  /// \brief A 0|1 switch (absent: false); throws std::invalid_argument naming the key otherwise.
  bool getFlag(const std::string& key) const;

 private:
  std::map<std::string, std::string> values_;
};

int runEnvBench(const Options& opt);
int runTd3Bench(const Options& opt);
int runPredictorBench(const Options& opt);
int runRosBench(const Options& opt);

}  // namespace agsp::learner::bench
