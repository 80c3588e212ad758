#include "api/memory_budget.h"

namespace verbd::api {

MemoryBudget::Reservation::~Reservation() {
  if (budget_ != nullptr) budget_->in_use_.fetch_sub(bytes_);
}

bool MemoryBudget::Reservation::grow_to(std::size_t bytes) {
  if (budget_ == nullptr) return false;  // moved from
  if (bytes <= bytes_) return true;
  if (!budget_->take(bytes - bytes_)) return false;
  bytes_ = bytes;
  return true;
}

bool MemoryBudget::take(std::size_t bytes) {
  std::size_t used = in_use_.load();
  do {
    if (capacity_ != 0 && (bytes > capacity_ || used > capacity_ - bytes)) return false;
  } while (!in_use_.compare_exchange_weak(used, used + bytes));
  return true;
}

std::optional<MemoryBudget::Reservation> MemoryBudget::reserve(std::size_t bytes) {
  if (!take(bytes)) return std::nullopt;
  return Reservation(this, bytes);
}

}  // namespace verbd::api
