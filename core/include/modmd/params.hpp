#pragma once
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "modmd/error.hpp"

namespace modmd {

enum class ParamType { Bool, Int, Float, String, FloatArray, IntArray, StringArray };
const char* to_string(ParamType t);

using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<double>,
                                std::vector<std::int64_t>, std::vector<std::string>>;

// One entry of a plugin's parameter schema. The core validates scene keys against it (type,
// range, choices, required) before any factory runs, fills in defaults, and documents it
// (`modmd describe`).
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::Float;
  std::optional<ParamValue> default_value;  // no default and !optional: the key is required
  std::string unit;                         // "" for dimensionless
  std::string doc;
  double min = -std::numeric_limits<double>::infinity();  // applies to numbers and array entries
  double max = std::numeric_limits<double>::infinity();
  bool infinite = false;       // floats: false (the default) refuses inf and -inf; NaN is never accepted
  bool min_exclusive = false;  // true: value must be > min (e.g. strictly positive lengths)
  std::vector<std::string> choices;                       // allowed strings (String type)
  bool optional = false;   // may be absent without a default (plugin decides what absence means)
  int length = 0;          // arrays: required length; -1 = the scene's dimension; 0 = any
  // Non-empty: the key is no longer accepted; a scene that uses it gets an error with this text,
  // which says what to write instead. Such a key is neither listed nor documented.
  std::string removed;
};

// Fluent helpers so that a manifest reads like a table.
ParamSpec param_float(std::string name, std::optional<double> def, std::string unit, std::string doc,
                      double min = -std::numeric_limits<double>::infinity(),
                      double max = std::numeric_limits<double>::infinity());
ParamSpec param_int(std::string name, std::optional<std::int64_t> def, std::string doc,
                    std::int64_t min = std::numeric_limits<std::int64_t>::min(),
                    std::int64_t max = std::numeric_limits<std::int64_t>::max());
ParamSpec param_bool(std::string name, bool def, std::string doc);
ParamSpec param_string(std::string name, std::optional<std::string> def, std::string doc,
                       std::vector<std::string> choices = {});
ParamSpec param_floats(std::string name, std::optional<std::vector<double>> def, std::string unit,
                       std::string doc, int length = 0);
ParamSpec param_ints(std::string name, std::optional<std::vector<std::int64_t>> def, std::string doc,
                     int length = 0, std::int64_t min = std::numeric_limits<std::int64_t>::min());
ParamSpec optional_param(ParamSpec s);  // marks s optional (absent allowed, no default)
ParamSpec positive(ParamSpec s);        // requires value > 0
ParamSpec allow_infinite(ParamSpec s);  // accepts inf and -inf (e.g. "no limit"); within min and max
// A key the schema no longer has: using it is an error naming the key and saying `instead`.
ParamSpec removed_param(std::string name, std::string instead);

// The entry of `accepted` closest to `typed` (ignoring case) if it is close enough to be a
// misspelling of it, for "did you mean" hints; nullopt otherwise.
std::optional<std::string> closest_match(std::string_view typed, const std::vector<std::string>& accepted);

// The validated, defaulted parameters of one component, as the factory receives them.
class Params {
 public:
  Params() = default;
  Params(std::string component, std::map<std::string, ParamValue> values, int dimension)
      : component_(std::move(component)), values_(std::move(values)), dimension_(dimension) {}

  bool has(const std::string& key) const { return values_.count(key) != 0; }
  double number(const std::string& key) const;  // Float or Int
  std::int64_t integer(const std::string& key) const;
  bool boolean(const std::string& key) const;
  const std::string& string(const std::string& key) const;
  std::vector<double> numbers(const std::string& key) const;  // FloatArray or IntArray
  std::vector<std::int64_t> integers(const std::string& key) const;
  const std::vector<std::string>& strings(const std::string& key) const;

  int dimension() const { return dimension_; }
  const std::string& component() const { return component_; }  // e.g. "force[0] (lennard-jones)"
  const std::map<std::string, ParamValue>& values() const { return values_; }

 private:
  const ParamValue& get(const std::string& key) const;
  std::string component_;
  std::map<std::string, ParamValue> values_;
  int dimension_ = 3;
};

}  // namespace modmd
