#pragma once
// The one place where a run-time dimension becomes a template argument.
#include <stdexcept>
#include <string>
#include <type_traits>

namespace modmd {

// Calls f(std::integral_constant<int, 2>{}) or f(std::integral_constant<int, 3>{}) for
// `dimension` 2 or 3 and returns what f returns; std::invalid_argument for any other value.
// Inside f, `decltype(d)::value` (or `d()`) is the dimension as a constant expression.
template <class F>
decltype(auto) with_dimension(int dimension, F&& f) {
  if (dimension == 2) return f(std::integral_constant<int, 2>{});
  if (dimension != 3) throw std::invalid_argument("dimension " + std::to_string(dimension) + ": modmd runs 2 or 3");
  return f(std::integral_constant<int, 3>{});
}

}  // namespace modmd
