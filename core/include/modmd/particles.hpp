#pragma once
#include <algorithm>
#include <cstdint>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "modmd/memory.hpp"
#include "modmd/vec.hpp"

namespace modmd {

// Names of the optional fields that the core itself knows about. Plugins may register any other
// name; a field exists (is allocated) only when some component asked for it.
namespace fields {
inline constexpr const char* radius = "radius";  // 1 component, length units
inline constexpr const char* energy = "energy";  // 1 component, per-particle potential energy
// Rotation of grains (modmd/rotation.hpp): rotational components each (3 in 3D, 1 in 2D).
inline constexpr const char* angular_velocity = "angular_velocity";  // 1/time
inline constexpr const char* torque = "torque";                      // energy
// 1 component, mass length^2; absent: from mass and radius (modmd/rotation.hpp)
inline constexpr const char* moment_of_inertia = "moment_of_inertia";
// Components of an angular quantity in D dimensions: an axial vector in 3D, a scalar in 2D.
template <int D>
inline constexpr int rotational = D == 3 ? 3 : 1;
// Components of a field the pipeline allocates by name (1 unless the name is angular).
template <int D>
int components_of(const std::string& name) {
  return name == angular_velocity || name == torque ? rotational<D> : 1;
}
}  // namespace fields

// Particle storage for D dimensions. Always present: position x, velocity v, force f, inverse
// mass and a stable id. Arrays of Vec<D> (AoS per particle, SoA per quantity): the pair loops
// read x[i] and x[j] and write f[i], f[j] as contiguous D-tuples. Indices may change when a
// component re-sorts the particles (reorder); ids never do.
template <int D>
class Particles {
 public:
  struct Field {
    int components = 1;
    std::vector<double> data;
  };

  std::vector<Vec<D>> x, v, f;
  std::vector<double> inv_mass;
  std::vector<std::int64_t> id;
  std::vector<IVec<D>> image;  // box crossings; empty unless enable_image() was called

  std::size_t size() const { return x.size(); }

  // Appends a particle; its id is the next free one (ids are 0..N-1 unless set otherwise).
  std::size_t add(const Vec<D>& pos, const Vec<D>& vel = {}, double inverse_mass = 1.0) {
    const std::size_t i = size();
    resize(i + 1);  // assigns the next id
    x[i] = pos;
    v[i] = vel;
    inv_mass[i] = inverse_mass;
    return i;
  }
  void resize(std::size_t n) {
    const std::size_t old = size();
    // large arrays on huge pages (modmd/memory.hpp)
    resize_large(x, n);
    resize_large(v, n);
    resize_large(f, n);
    resize_large(inv_mass, n, 1.0);
    resize_large(id, n);
    for (std::size_t i = old; i < n; ++i) id[i] = next_id_++;
    if (image_enabled_) resize_large(image, n);
    for (auto& [name, fld] : fields_) resize_large(fld.data, n * static_cast<std::size_t>(fld.components));
    ++generation_;
  }
  void clear() {
    resize(0);
    next_id_ = 0;
  }
  void set_next_id(std::int64_t next) { next_id_ = next; }
  std::int64_t next_id() const { return next_id_; }

  void enable_image() {
    image_enabled_ = true;
    resize_large(image, size());
  }
  bool has_image() const { return image_enabled_; }

  // Allocates (zero-filled) the named field if it does not exist yet and returns it.
  std::vector<double>& enable_field(const std::string& name, int components = 1) {
    auto it = fields_.find(name);
    if (it != fields_.end()) {
      if (it->second.components != components)
        throw std::logic_error("field '" + name + "' requested with " + std::to_string(components) +
                               " components, exists with " + std::to_string(it->second.components));
      return it->second.data;
    }
    Field fld;
    fld.components = components;
    resize_large(fld.data, size() * static_cast<std::size_t>(components), 0.0);
    return fields_.emplace(name, std::move(fld)).first->second.data;
  }
  bool has_field(const std::string& name) const { return fields_.count(name) != 0; }
  std::vector<double>& field(const std::string& name) { return lookup(name).data; }
  const std::vector<double>& field(const std::string& name) const {
    return const_cast<Particles*>(this)->lookup(name).data;
  }
  int field_components(const std::string& name) const {
    return const_cast<Particles*>(this)->lookup(name).components;
  }
  std::vector<std::string> field_names() const {
    std::vector<std::string> names;
    for (auto& kv : fields_) names.push_back(kv.first);
    return names;
  }

  // Permutes every array so that new index i holds what old index order[i] held.
  void reorder(const std::vector<std::uint32_t>& order) {
    permute(x, order);
    permute(v, order);
    permute(f, order);
    permute(inv_mass, order);
    permute(id, order);
    if (image_enabled_) permute(image, order);
    for (auto& [name, fld] : fields_) {
      std::vector<double> out;
      resize_large(out, fld.data.size());
      const std::size_t c = static_cast<std::size_t>(fld.components);
      for (std::size_t i = 0; i < order.size(); ++i)
        for (std::size_t k = 0; k < c; ++k) out[i * c + k] = fld.data[order[i] * c + k];
      fld.data.swap(out);
    }
    ++generation_;
  }
  // The indices sorted by id: the order frames are written in, whatever the memory order.
  std::vector<std::uint32_t> id_order() const {
    std::vector<std::uint32_t> o(size());
    std::iota(o.begin(), o.end(), 0u);
    std::sort(o.begin(), o.end(), [&](auto a, auto b) { return id[a] < id[b]; });
    return o;
  }
  // Changes whenever indices may have changed (resize, reorder); caches indexed by particle
  // index compare it to know when to rebuild.
  std::uint64_t generation() const { return generation_; }
  // Restarts only: the generation a checkpoint recorded, so that caches restored with it match.
  void restore_generation(std::uint64_t g) { generation_ = g; }

 private:
  Field& lookup(const std::string& name) {
    auto it = fields_.find(name);
    if (it == fields_.end())
      throw std::logic_error("particle field '" + name +
                             "' was not allocated: a component must declare it in its requirements");
    return it->second;
  }
  template <class T>
  static void permute(std::vector<T>& a, const std::vector<std::uint32_t>& order) {
    std::vector<T> out;
    resize_large(out, a.size());
    for (std::size_t i = 0; i < order.size(); ++i) out[i] = a[order[i]];
    a.swap(out);
  }

  std::map<std::string, Field> fields_;
  bool image_enabled_ = false;
  std::int64_t next_id_ = 0;
  std::uint64_t generation_ = 0;
};

}  // namespace modmd
