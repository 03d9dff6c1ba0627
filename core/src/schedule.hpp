#pragma once
// When something periodic in the step loop happens: every N steps, every T seconds of wall time,
// on request (a flag a signal handler sets), or any combination of these. The step loop asks
// `due(step, now)` once per step and thing; each question is O(1).
#include <chrono>
#include <csignal>
#include <cstdint>

namespace modmd {

class Schedule {
 public:
  using Clock = std::chrono::steady_clock;

  // Never due.
  Schedule() = default;
  // Due on every step divisible by n (step 0 included); n = 0: never.
  static Schedule every_steps(std::uint64_t n) {
    Schedule s;
    s.steps_ = n;
    return s;
  }
  // Also due once `seconds` of wall time have passed since the clock was last restarted
  // (restart_clock); seconds <= 0: no wall-time trigger.
  Schedule& or_every_seconds(double seconds) {
    seconds_ = seconds;
    return *this;
  }
  // Also due when *flag is set (asynchronously, e.g. by a SIGUSR1 handler). The request is
  // consumed: due() clears the flag, so one request makes one step due. nullptr: no request.
  Schedule& or_on_request(volatile std::sig_atomic_t* flag) {
    request_ = flag;
    return *this;
  }
  // The wall-time trigger counts from `now` (the start of the loop, the last time it fired).
  void restart_clock(Clock::time_point now) { last_ = now; }

  // Whether step `step` is due at wall time `now` (now matters only with a wall-time trigger).
  // A pending request is consumed whether or not another trigger fires too.
  bool due(std::uint64_t step, Clock::time_point now = {}) const {
    bool d = steps_ > 0 && step % steps_ == 0;
    d |= seconds_ > 0 && std::chrono::duration<double>(now - last_).count() >= seconds_;
    if (request_ && *request_) {
      *request_ = 0;
      d = true;
    }
    return d;
  }
  // Whether it fires by itself (steps or wall time), without requests.
  bool periodic() const { return steps_ > 0 || seconds_ > 0; }

 private:
  std::uint64_t steps_ = 0;
  double seconds_ = 0;
  Clock::time_point last_{};
  volatile std::sig_atomic_t* request_ = nullptr;
};

}  // namespace modmd
