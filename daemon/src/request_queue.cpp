#include "request_queue.hpp"

namespace hgpd {

RequestQueue::RequestQueue(int capacity, size_t slot_bytes)
    : slot_bytes_(slot_bytes), slots_(size_t(capacity)), ready_(size_t(capacity)) {
  free_.reserve(size_t(capacity));
  for (int i = capacity - 1; i >= 0; --i) {
    slots_[size_t(i)].bytes.resize(slot_bytes);
    free_.push_back(i);
  }
}

RequestSlot* RequestQueue::acquire() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_ || free_.empty()) return nullptr;
  const int i = free_.back();
  free_.pop_back();  // never reallocates: capacity reserved at start
  slots_[size_t(i)].batch_share = nullptr;
  return &slots_[size_t(i)];
}

void RequestQueue::push(RequestSlot* slot) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ready_[size_t((ready_head_ + ready_count_) % capacity())] = index_of(slot);
    ++ready_count_;
  }
  ready_cv_.notify_one();
}

void RequestQueue::release(RequestSlot* slot) {
  std::lock_guard<std::mutex> lock(mutex_);
  free_.push_back(index_of(slot));
}

RequestSlot* RequestQueue::pop() {
  std::unique_lock<std::mutex> lock(mutex_);
  ready_cv_.wait(lock, [this] { return ready_count_ > 0 || closed_; });
  if (ready_count_ == 0) return nullptr;
  const int i = ready_[size_t(ready_head_)];
  ready_head_ = (ready_head_ + 1) % capacity();
  --ready_count_;
  return &slots_[size_t(i)];
}

void RequestQueue::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  ready_cv_.notify_all();
}

int RequestQueue::depth() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ready_count_;
}

}  // namespace hgpd
