#pragma once
// Start-up parameter reading for the suite's nodes and nodelets: every value is read once, and a
// missing or malformed one throws an error naming the parameter and the expected form.
#include <ros/console.h>
#include <ros/node_handle.h>

#include <exception>
#include <functional>
#include <stdexcept>
#include <string>

namespace agsp::params {

/// \brief Thrown for a missing or malformed parameter; what() names it and the expected form.
class ParamError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
template <typename T>
std::string describe(const ros::NodeHandle& nh, const std::string& name) {
  return "parameter '" + nh.resolveName(name) + "'";
}
}  // namespace detail

/// \brief Reads `name` (relative to nh); absent -> `fallback`. Throws ParamError when the value
/// has another type or `valid` rejects it; `form` says what is expected ("an even integer >= 4").
template <typename T>
T get(const ros::NodeHandle& nh, const std::string& name, const T& fallback, const std::string& form,
      const std::function<bool(const T&)>& valid = nullptr) {
  if (!nh.hasParam(name)) return fallback;
  T v{};
  if (!nh.getParam(name, v)) {
    throw ParamError(detail::describe<T>(nh, name) + " is malformed: expected " + form);
  }
  if (valid && !valid(v)) throw ParamError(detail::describe<T>(nh, name) + " is out of range: expected " + form);
  return v;
}

/// \brief Like get() but the parameter must be set.
template <typename T>
T require(const ros::NodeHandle& nh, const std::string& name, const std::string& form,
          const std::function<bool(const T&)>& valid = nullptr) {
  if (!nh.hasParam(name)) throw ParamError(detail::describe<T>(nh, name) + " is missing: expected " + form);
  return get<T>(nh, name, T{}, form, valid);
}

/// \brief Runs a nodelet's start-up and logs why it failed before rethrowing: the nodelet
/// loader swallows the exception (it logs only "Failed to load nodelet"), so without this the
/// ParamError naming the parameter would never reach the user.
template <typename F>
void reportStartupErrors(const std::string& nodelet_name, F&& init) {
  try {
    init();
  } catch (const std::exception& e) {
    ROS_FATAL("%s: %s", nodelet_name.c_str(), e.what());
    throw;
  }
}

}  // namespace agsp::params
