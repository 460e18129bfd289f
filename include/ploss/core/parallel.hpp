#pragma once
// parallel_for: an OpenMP loop whose iterations may throw. The first exception is carried out of
// the parallel region and rethrown (an exception escaping an OpenMP region would terminate).
// Iterations must write only to their own outputs, so results do not depend on the schedule.
#include <exception>
#include <omp.h>

namespace ploss::detail {

// threads <= 0: OpenMP's default.
template <class F>
void parallel_for(long long count, int threads, F&& body) {
  std::exception_ptr error;
  const int nt = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
  for (long long k = 0; k < count; ++k) {
    try {
      body(k);
    } catch (...) {
#pragma omp critical(ploss_parallel_for_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace ploss::detail
