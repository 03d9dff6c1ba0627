// The run's OpenMP thread count (modmd/parallel.hpp) and wait policy (modmd/wait_policy.hpp).
#include <sched.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

#include "modmd/parallel.hpp"
#include "modmd/wait_policy.hpp"

namespace modmd {

int resolve_threads(int requested) {
  int n = requested;
  if (n <= 0) {
    const char* env = std::getenv("OMP_NUM_THREADS");
    n = env && *env ? std::atoi(env) : 1;  // "4" or "4,2": the first level
    if (n <= 0) n = 1;
  }
#ifdef _OPENMP
  omp_set_num_threads(n);
  return omp_get_max_threads();
#else
  return 1;
#endif
}

bool wait_passively(double load_average, int cores) { return cores > 0 && load_average >= 0.5 * cores; }

namespace {
// The load average of the last minute (/proc/loadavg), or -1 if it cannot be read.
double load_average() {
  double load = -1;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1;
    std::fclose(f);
  }
  return load;
}
int usable_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  return sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : 0;
}
}  // namespace

void choose_wait_policy(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;
  if (!wait_passively(load_average(), usable_cores())) return;
  if (setenv("OMP_WAIT_POLICY", "passive", 1) != 0) return;
  execv("/proc/self/exe", argv);  // returns only on failure: go on with the runtime's default
}

}  // namespace modmd
