// Episode: one labelled trace at the fluent level — the unit of the
// classification data sets (Kerr's files) and of demonstrations.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/qual/fluent.h"

namespace verbd {

struct Episode {
  std::string id;     // as given by the source (Kerr's episode number)
  std::string label;  // the class (a verb, a letter)
  std::vector<Fluent> fluents;
  std::int32_t length = 0;  // number of steps: at least the largest fluent end
};

// A labelled data set: episodes and the sorted list of distinct labels.
struct Dataset {
  std::string name;
  std::vector<std::string> classes;
  std::vector<Episode> episodes;
};

}  // namespace verbd
