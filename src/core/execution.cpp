#include "ploss/core/execution.hpp"

#include <omp.h>

#include "ploss/core/error.hpp"

namespace ploss {

int default_threads() { return omp_get_max_threads(); }

void ExecutionContext::agreed_check_cancel() const {
  agreed(communicator(), [&] {
    if (cancel && cancel->load()) throw Cancelled();
  });
}

}  // namespace ploss
