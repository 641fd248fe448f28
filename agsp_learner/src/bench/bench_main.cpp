// agsp_bench: the suite's benchmarks, one JSON object per run on stdout.
//   agsp_bench env [--steps K] [--rounds R] [--json]
//   agsp_bench td3 [--obs O] [--act A] [--batch B] [--hidden H] [--joint N] [--updates U] [--json]
//   agsp_bench predictor [--legs N] [--steps K] [--d_model D] [--updates U] [--predictor_updates P]
//   [--critic joint|local] [--agsp_ema D] [--predictor_async 0|1] [--json]
//   agsp_bench ros [--legs N] [--steps K] [--warmup W] [--critic joint|local] [--port P] [--json]
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <string>

#include "bench_common.h"

namespace agsp::learner::bench {

Options::Options(int argc, char** argv, int first) {
  for (int i = first; i < argc; ++i) {
    std::string key = argv[i];
    if (key.rfind("--", 0) != 0) throw std::invalid_argument("unexpected argument '" + key + "'");
    key = key.substr(2);
    if (key == "json") {  // output is always JSON; accepted for scripts that pass it
      values_[key] = "1";
      continue;
    }
    if (i + 1 >= argc) throw std::invalid_argument("--" + key + " needs a value");
    values_[key] = argv[++i];
  }
}

long Options::getLong(const std::string& key, long fallback) const {
  auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  std::size_t pos = 0;
  long v = 0;
  try {
    v = std::stol(it->second, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  if (pos == 0 || pos != it->second.size() || v <= 0) {
    throw std::invalid_argument("--" + key + " expects a positive integer, got '" + it->second + "'");
  }
  return v;
}

double Options::getDouble(const std::string& key, double fallback) const {
  auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  try {
    return std::stod(it->second);
  } catch (const std::exception&) {
    throw std::invalid_argument("--" + key + " expects a number, got '" + it->second + "'");
  }
}

std::string Options::getString(const std::string& key, const std::string& fallback) const {
  auto it = values_.find(key);
  return it == values_.end() ? fallback : it->second;
}

bool Options::getFlag(const std::string& key) const {
  const std::string v = getString(key, "0");
  if (v != "0" && v != "1")
    throw std::invalid_argument("--" + key + " expects 0 or 1, got '" + v + "'");
  return v == "1";
}

}  // namespace agsp::learner::bench

int main(int argc, char** argv) {
  const char* usage =
      "usage: agsp_bench env [--steps K] [--rounds R] [--json]\n"
      "       agsp_bench td3 [--obs O] [--act A] [--batch B] [--hidden H] [--joint N] [--updates "
      "U] [--json]\n"
      "       agsp_bench predictor [--legs N] [--steps K] [--d_model D] [--updates U] "
      "[--predictor_updates P] [--critic joint|local] [--agsp_ema D] [--predictor_async 0|1] "
      "[--json]\n"
      "       agsp_bench ros [--legs N] [--steps K] [--warmup W] [--critic local|joint] [--port P] "
      "[--json]";
  if (argc < 2) {
    std::cerr << usage << "\n";
    return 2;
  }
  const std::string cmd = argv[1];
  try {
    agsp::learner::bench::Options opt(argc, argv, 2);
    if (cmd == "env") return agsp::learner::bench::runEnvBench(opt);
    if (cmd == "td3") return agsp::learner::bench::runTd3Bench(opt);
    if (cmd == "predictor") return agsp::learner::bench::runPredictorBench(opt);
    if (cmd == "ros") return agsp::learner::bench::runRosBench(opt);
    std::cerr << "agsp_bench: unknown benchmark '" << cmd << "'\n" << usage << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "agsp_bench: error: " << e.what() << "\n";
    return 2;
  }
}
