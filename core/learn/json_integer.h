// json_integer<T>(j): an integer field of a model's JSON (signature, VFSM,
// ML, k-NN codecs), checked. nlohmann's get<int>() on a floating-point value
// such as 1e50 is a float-to-integer conversion out of range, which is
// undefined behaviour (found by the vfsm_json fuzz harness); here a value
// that is not an integer, or does not fit T, throws nlohmann::json::type_error
// or out_of_range — the exceptions every from_json already turns into an
// Error naming the model. json_array(j) likewise insists on an array (a bare
// value would otherwise iterate as itself). Pure; thread-safe.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

#include <nlohmann/json.hpp>

namespace verbd {

// Throws type_error unless `j` is an array (what get<std::vector<…>>() did).
inline const nlohmann::json& json_array(const nlohmann::json& j) {
  if (!j.is_array()) {
    throw nlohmann::json::type_error::create(302, "type must be array, but is " + std::string(j.type_name()), &j);
  }
  return j;
}

template <typename T>
T json_integer(const nlohmann::json& j) {
  static_assert(std::is_integral_v<T>);
  if (!j.is_number_integer()) {
    throw nlohmann::json::type_error::create(302, "type must be an integer, but is " + std::string(j.type_name()), &j);
  }
  constexpr auto kMax = static_cast<std::uint64_t>(std::numeric_limits<T>::max());
  if (j.is_number_unsigned()) {
    const auto v = j.get<std::uint64_t>();
    if (v > kMax) throw nlohmann::json::out_of_range::create(406, "integer " + j.dump() + " out of range", &j);
    return static_cast<T>(v);
  }
  const auto v = j.get<std::int64_t>();
  const bool fits = v < 0 ? std::is_signed_v<T> && v >= static_cast<std::int64_t>(std::numeric_limits<T>::min())
                          : static_cast<std::uint64_t>(v) <= kMax;
  if (!fits) throw nlohmann::json::out_of_range::create(406, "integer " + j.dump() + " out of range", &j);
  return static_cast<T>(v);
}

}  // namespace verbd
