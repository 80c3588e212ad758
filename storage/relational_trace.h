// transitional: removed in the merge sweep. The relational trace and its
// functions moved to core (core/qual/relational_trace.h), the training
// recipe to core/learn/training.h and the JSON codec to storage/codecs.h;
// these names keep api/ code written against storage:: compiling until the
// sweep of issue #15 points it at the new places.
#pragma once

#include "core/learn/training.h"
#include "core/qual/relational_trace.h"
#include "storage/codecs.h"

namespace verbd::storage {

// transitional: removed in the merge sweep
using verbd::NamedFluent;
using verbd::RelationalTrace;
using verbd::lift;
using verbd::pmts_of;
using verbd::relational_of;
using verbd::sequence_of;
using verbd::default_signature_options;
using verbd::train_signature;
using verbd::train_vfsm_body;
using verbd::kVfsmFraction;

}  // namespace verbd::storage
