#pragma once
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace modmd {

// A component's internal state for checkpoints: named arrays of doubles, unsigned or signed
// 64-bit integers. The pipeline writes one archive per component into the checkpoint file
// (/checkpoint/components/<section[N]>/<key>) and hands it back on a restart, after setup().
// Keys are the component's own business; a missing key or a wrong type on load is an error
// naming the key (a checkpoint from a different plugin version).
class StateArchive {
 public:
  using Value = std::variant<std::vector<double>, std::vector<std::uint64_t>, std::vector<std::int64_t>>;

  void put(const std::string& key, std::vector<double> v) { items_[key] = std::move(v); }
  void put(const std::string& key, std::vector<std::uint64_t> v) { items_[key] = std::move(v); }
  void put(const std::string& key, std::vector<std::int64_t> v) { items_[key] = std::move(v); }
  void put_number(const std::string& key, double v) { put(key, std::vector<double>{v}); }
  void put_count(const std::string& key, std::uint64_t v) { put(key, std::vector<std::uint64_t>{v}); }

  bool has(const std::string& key) const { return items_.count(key) != 0; }
  const std::vector<double>& doubles(const std::string& key) const { return get<std::vector<double>>(key, "doubles"); }
  const std::vector<std::uint64_t>& u64(const std::string& key) const {
    return get<std::vector<std::uint64_t>>(key, "unsigned integers");
  }
  const std::vector<std::int64_t>& i64(const std::string& key) const {
    return get<std::vector<std::int64_t>>(key, "signed integers");
  }
  double number(const std::string& key) const { return one(doubles(key), key); }
  std::uint64_t count(const std::string& key) const { return one(u64(key), key); }

  const std::map<std::string, Value>& items() const { return items_; }
  void set(const std::string& key, Value v) { items_[key] = std::move(v); }
  bool empty() const { return items_.empty(); }

 private:
  template <class T>
  const T& get(const std::string& key, const char* what) const {
    auto it = items_.find(key);
    if (it == items_.end()) throw std::runtime_error("checkpoint state has no entry '" + key + "'");
    const T* v = std::get_if<T>(&it->second);
    if (!v) throw std::runtime_error("checkpoint state entry '" + key + "' does not hold " + what);
    return *v;
  }
  template <class T>
  static T one(const std::vector<T>& v, const std::string& key) {
    if (v.size() != 1) throw std::runtime_error("checkpoint state entry '" + key + "' is not a single value");
    return v[0];
  }
  std::map<std::string, Value> items_;
};

}  // namespace modmd
