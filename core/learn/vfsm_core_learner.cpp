// The core-path learner: every labelled trace is a path, and only the most
// general paths are kept (see core/learn/vfsm.h).
#include "core/learn/vfsm.h"
#include "core/learn/vfsm_paths.h"

namespace verbd {

Vfsm learn_core_vfsm(const std::vector<Pmts>& traces) {
  std::vector<Pmts> paths;
  for (const Pmts& t : traces) add_most_general(paths, normalise_path(t));
  return Vfsm::from_paths(paths);
}

}  // namespace verbd
