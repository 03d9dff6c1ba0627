// Schedule (core/src/schedule.hpp), the trigger the step loop asks once per step for analyzer
// samples, trajectory frames and checkpoints.
#include <doctest/doctest.h>

#include <chrono>
#include <csignal>

#include "schedule.hpp"

using modmd::Schedule;
using namespace std::chrono_literals;

TEST_CASE("a step schedule is due on multiples of N, step 0 included") {
  const Schedule s = Schedule::every_steps(10);
  CHECK(s.due(0));
  CHECK(!s.due(1));
  CHECK(!s.due(9));
  CHECK(s.due(10));
  CHECK(!s.due(15));
  CHECK(s.due(1000));
  CHECK(s.periodic());
  const Schedule each = Schedule::every_steps(1);
  for (std::uint64_t step = 0; step < 5; ++step) CHECK(each.due(step));
}

TEST_CASE("N = 0 and a default schedule are never due") {
  const Schedule zero = Schedule::every_steps(0), none;
  for (std::uint64_t step : {0ull, 1ull, 7ull, 100ull, 1ull << 40}) {
    CHECK(!zero.due(step));
    CHECK(!none.due(step, Schedule::Clock::now()));
  }
  CHECK(!zero.periodic());
  CHECK(!none.periodic());
}

TEST_CASE("a wall-time schedule is due once T has passed since the clock was restarted") {
  const auto t0 = Schedule::Clock::now();
  Schedule s = Schedule::every_steps(0).or_every_seconds(2.0);
  s.restart_clock(t0);
  CHECK(s.periodic());
  CHECK(!s.due(1, t0));
  CHECK(!s.due(2, t0 + 1999ms));
  CHECK(s.due(3, t0 + 2s));
  CHECK(s.due(4, t0 + 5s));  // due until the clock is restarted
  s.restart_clock(t0 + 5s);
  CHECK(!s.due(5, t0 + 6s));
  CHECK(s.due(6, t0 + 7s));
  // combined with steps: either trigger makes the step due
  Schedule both = Schedule::every_steps(100).or_every_seconds(10.0);
  both.restart_clock(t0);
  CHECK(both.due(100, t0));
  CHECK(!both.due(101, t0 + 1s));
  CHECK(both.due(101, t0 + 10s));
  // seconds <= 0: no wall-time trigger
  Schedule off = Schedule::every_steps(0).or_every_seconds(0.0);
  off.restart_clock(t0);
  CHECK(!off.due(1, t0 + 1000s));
}

TEST_CASE("a request makes exactly one step due and is consumed") {
  volatile std::sig_atomic_t flag = 0;
  const Schedule s = Schedule::every_steps(0).or_on_request(&flag);
  CHECK(!s.periodic());
  CHECK(!s.due(1));
  flag = 1;
  CHECK(s.due(2));
  CHECK(flag == 0);
  CHECK(!s.due(3));
  // consumed even when the step is due anyway, so it does not fire again on the next step
  const Schedule every5 = Schedule::every_steps(5).or_on_request(&flag);
  flag = 1;
  CHECK(every5.due(5));
  CHECK(flag == 0);
  CHECK(!every5.due(6));
}
