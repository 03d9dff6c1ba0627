#pragma once
// How OpenMP's idle threads wait, chosen once per process (defined in the core library).

namespace modmd {

// On a busy machine OpenMP's idle threads sleep at once instead of spinning
// (OMP_WAIT_POLICY=passive), unless the environment already chooses (OMP_WAIT_POLICY or
// GOMP_SPINCOUNT). With more threads than free cores a spinning thread holds the core that the
// thread it waits for needs, and a run on 2 threads becomes several times slower than on 1;
// sleeping makes it faster than on 1. On idle cores spinning saves the wake-ups (sleeping costs
// about a tenth of a granular step on 2 threads), so an idle machine keeps the runtime's default.
// docs/performance.md has the measurements. The OpenMP runtime reads the policy when it is
// loaded, so this re-executes the program (argv) with the variable set: call it first in main().
// Returns without re-executing when nothing is to change or the program cannot be re-executed.
void choose_wait_policy(char** argv);

// The rule: busy when the load average of the last minute is at least half the cores this
// process may run on.
bool wait_passively(double load_average, int cores);

}  // namespace modmd
