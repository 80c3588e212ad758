// MemoryBudget: a server-wide bound on the memory all in-flight requests may
// hold. Each request reserves an estimate (its body size times the factor its
// parsing and processing measured at, kBodyMemoryFactor) before the first
// byte of its body is read (by its Content-Length; a chunked body grows its
// reservation as it arrives) and gives it back when its response is done; a
// reservation that would pass the capacity is refused, so the daemon answers
// 503 + Retry-After instead of running out of memory. An estimate larger than
// the whole capacity can never fit: the caller answers 413.
//
// Ownership: a Reservation returns its bytes when destroyed and must not
// outlive its MemoryBudget. Thread-safe: reserve() and in_use() may be called
// from every server thread at once.
#pragma once

#include <atomic>
#include <cstddef>
#include <optional>

namespace verbd::api {

// Peak RSS over body size of the costliest body formats (JSON traces, NDJSON,
// Kerr Lisp), measured on the daemon: 30-40x (docs/results.md#hardening has the figures).
inline constexpr std::size_t kBodyMemoryFactor = 40;

class MemoryBudget {
 public:
  class Reservation {
   public:
    Reservation(Reservation&& other) noexcept : budget_(other.budget_), bytes_(other.bytes_) { other.budget_ = nullptr; }
    Reservation(const Reservation&) = delete;
    Reservation& operator=(const Reservation&) = delete;
    Reservation& operator=(Reservation&&) = delete;
    ~Reservation();
    std::size_t bytes() const { return bytes_; }
    // Raises the reservation to `bytes` (no change when it holds that much
    // already); false, holding what it held, when that would pass the capacity.
    bool grow_to(std::size_t bytes);

   private:
    friend class MemoryBudget;
    Reservation(MemoryBudget* budget, std::size_t bytes) : budget_(budget), bytes_(bytes) {}
    MemoryBudget* budget_;
    std::size_t bytes_;
  };

  // capacity 0: unlimited (every reservation succeeds).
  explicit MemoryBudget(std::size_t capacity) : capacity_(capacity) {}
  MemoryBudget(const MemoryBudget&) = delete;
  MemoryBudget& operator=(const MemoryBudget&) = delete;

  // The reservation, or nothing when in_use() + bytes would pass capacity().
  std::optional<Reservation> reserve(std::size_t bytes);
  std::size_t in_use() const { return in_use_.load(); }
  std::size_t capacity() const { return capacity_; }

 private:
  // Adds `bytes` to in_use() unless that would pass the capacity.
  bool take(std::size_t bytes);

  const std::size_t capacity_;
  std::atomic<std::size_t> in_use_{0};
};

}  // namespace verbd::api
