// request_queue.hpp - the bounded queue between the LCM receive thread and the workers.
// Every slot's buffer is allocated at start for the largest valid request; a full queue
// refuses at once (the caller answers "overloaded"), so nothing queues without bound and
// nothing is allocated per request.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <vector>

#include "request_validator.hpp"

namespace hgpd {

struct RequestSlot {
  std::vector<uint8_t> bytes;  // (slot_bytes), sized once
  size_t size = 0;             // bytes of this request
  RequestView view;            // offsets into bytes, from validation
  int64_t received_ns = 0;     // CLOCK_MONOTONIC at receipt
  // Not a request: a worker's call for help with a batch (worker.hpp, BatchShare).
  void* batch_share = nullptr;
  uint64_t batch_generation = 0;
};

class RequestQueue {
 public:
  RequestQueue(int capacity, size_t slot_bytes);

  // Producer side. acquire() returns a free slot or nullptr when all are taken; a slot
  // is either push()ed to the workers or given back with release().
  RequestSlot* acquire();
  void push(RequestSlot* slot);
  void release(RequestSlot* slot);

  // Consumer side: blocks for the next request; nullptr once close()d and empty.
  RequestSlot* pop();
  void recycle(RequestSlot* slot) { release(slot); }

  // No more pushes; pop() hands out what is queued, then nullptr (drain).
  void close();

  int capacity() const { return int(slots_.size()); }
  int depth() const;
  size_t slot_bytes() const { return slot_bytes_; }

 private:
  int index_of(const RequestSlot* slot) const { return int(slot - slots_.data()); }

  size_t slot_bytes_;
  std::vector<RequestSlot> slots_;
  std::vector<int> free_;   // stack of free slot indices
  std::vector<int> ready_;  // ring of queued slot indices, FIFO
  int ready_head_ = 0;
  int ready_count_ = 0;
  bool closed_ = false;
  mutable std::mutex mutex_;
  std::condition_variable ready_cv_;
};

}  // namespace hgpd
