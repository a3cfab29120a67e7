// A fixed team of threads that runs one loop body over [0, n) at a time, the caller's
// thread among them; each takes the next run of items until none is left (a leader's step
// costs more than a follower's). What a body does to item i
// must not depend on any other item of the same run: then the result does not depend on
// the number of threads, and skein sim's output is the same bytes at any count.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace skein::sim {

class Workers {
 public:
  /// threads >= 1; 1 runs everything on the caller's thread.
  explicit Workers(int threads);
  ~Workers();
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;

  int threads() const { return static_cast<int>(team_.size()) + 1; }
  /// f(i) for every i in [0, n); returns when all are done, rethrowing the first exception.
  void run(std::size_t n, const std::function<void(std::size_t)>& f);

 private:
  void serve();
  void share(std::size_t n, const std::function<void(std::size_t)>& f);
  std::vector<std::thread> team_;
  std::mutex m_;
  std::condition_variable start_, done_;
  std::size_t generation_ = 0, n_ = 0;
  const std::function<void(std::size_t)>* f_ = nullptr;
  int busy_ = 0;
  std::atomic<std::size_t> next_{0};  // the first item not yet taken
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace skein::sim
