#include "api/memory_budget.h"

namespace verbd::api {

MemoryBudget::Reservation::~Reservation() {
  if (budget_ != nullptr) budget_->in_use_.fetch_sub(bytes_);
}

std::optional<MemoryBudget::Reservation> MemoryBudget::reserve(std::size_t bytes) {
  std::size_t used = in_use_.load();
  do {
    if (capacity_ != 0 && (bytes > capacity_ || used > capacity_ - bytes)) return std::nullopt;
  } while (!in_use_.compare_exchange_weak(used, used + bytes));
  return Reservation(this, bytes);
}

}  // namespace verbd::api
