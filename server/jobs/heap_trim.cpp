#include "server/jobs/heap_trim.h"

#include <cstddef>  // brings in <features.h>, which defines __GLIBC__ for the test below

#if defined(__GLIBC__) && !defined(VERBD_SANITIZER_ALLOCATOR)
#include <malloc.h>
#endif

namespace verbd::jobs {

void release_free_heap() noexcept {
#if defined(__GLIBC__) && !defined(VERBD_SANITIZER_ALLOCATOR)
  malloc_trim(0);  // every arena, free pages inside the heap too, not only its top
#endif
}

}  // namespace verbd::jobs
