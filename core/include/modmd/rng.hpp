#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace modmd {

// xoshiro256** (Blackman & Vigna 2018): small state, fast, statistically strong; the state is
// four words that a checkpoint can store. Each component gets its own stream derived from the
// scene seed and the component's place in the scene (Rng::derive), so adding an analyzer does
// not change the random numbers a thermostat draws.
class Rng {
 public:
  using result_type = std::uint64_t;
  explicit Rng(std::uint64_t seed = 0) { seed_with(seed); }
  static Rng derive(std::uint64_t scene_seed, std::string_view stream_name) {
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a of the stream name
    for (char c : stream_name) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
    return Rng(scene_seed ^ (h * 0x9E3779B97F4A7C15ull));
  }
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type(0); }
  result_type operator()() {
    const std::uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }
  double uniform() { return static_cast<double>((*this)() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() {  // standard normal, Box-Muller (no cached second value: stateless beyond s_)
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  const std::array<std::uint64_t, 4>& state() const { return s_; }
  void set_state(const std::array<std::uint64_t, 4>& s) { s_ = s; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  void seed_with(std::uint64_t seed) {  // splitmix64 fills the state
    for (auto& w : s_) {
      std::uint64_t z = (seed += 0x9E3779B97F4A7C15ull);
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      w = z ^ (z >> 31);
    }
  }
  std::array<std::uint64_t, 4> s_{};
};

}  // namespace modmd
