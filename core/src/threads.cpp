// The run's OpenMP thread count (modmd/parallel.hpp).
#include <cstdlib>

#include "modmd/parallel.hpp"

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

}  // namespace modmd
