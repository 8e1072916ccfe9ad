// A counting semaphore that admits waiters in arrival order: at most `slots` holders at once.
// The engine runs learning (posterior updates, query selection) through one, with as many slots
// as cores, so CPU-bound work queues fairly (first come, first served; one participant never has
// two requests waiting, their requests being serialised) instead of hundreds of threads
// time-slicing two cores, and cheap requests (steps, consent, media) are not starved by it.
#ifndef SERVER_STUDY_FIFO_GATE_H_
#define SERVER_STUDY_FIFO_GATE_H_

#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace scalestudy::study {

class FifoGate {
 public:
  explicit FifoGate(int slots) : free_(slots < 1 ? 1 : slots) {}

  // Holds a slot for its lifetime.
  class Pass {
   public:
    explicit Pass(FifoGate& gate) : gate_(gate) { gate_.Enter(); }
    Pass(const Pass&) = delete;
    Pass& operator=(const Pass&) = delete;
    ~Pass() { gate_.Leave(); }

   private:
    FifoGate& gate_;
  };

 private:
  void Enter() {
    std::unique_lock lock(mutex_);
    const std::uint64_t ticket = next_ticket_++;
    changed_.wait(lock, [&] { return ticket == serving_ && free_ > 0; });
    ++serving_;
    --free_;
    changed_.notify_all();  // the next ticket may enter too if a slot is free
  }
  void Leave() {
    {
      std::lock_guard lock(mutex_);
      ++free_;
    }
    changed_.notify_all();
  }

  std::mutex mutex_;
  std::condition_variable changed_;
  int free_;
  std::uint64_t next_ticket_ = 0;  // the ticket the next arrival takes
  std::uint64_t serving_ = 0;      // the ticket allowed in next
};

}  // namespace scalestudy::study

#endif  // SERVER_STUDY_FIFO_GATE_H_
