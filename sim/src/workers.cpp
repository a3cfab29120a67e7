#include "skein/sim/workers.hpp"

#include <algorithm>
#include <stdexcept>

namespace skein::sim {

Workers::Workers(int threads) {
  if (threads < 1) throw std::invalid_argument("threads: must be at least 1");
  for (int i = 1; i < threads; ++i) team_.emplace_back([this] { serve(); });
}

Workers::~Workers() {
  {
    std::lock_guard<std::mutex> lock(m_);
    stop_ = true;
  }
  start_.notify_all();
  for (std::thread& t : team_) t.join();
}

void Workers::share(std::size_t n, const std::function<void(std::size_t)>& f) {
  constexpr std::size_t kRun = 8;
  try {
    for (std::size_t from; (from = next_.fetch_add(kRun)) < n;)
      for (std::size_t j = from; j < std::min(n, from + kRun); ++j) f(j);
  } catch (...) {
    std::lock_guard<std::mutex> lock(m_);
    if (!error_) error_ = std::current_exception();
  }
}

void Workers::serve() {
  std::size_t seen = 0;
  for (;;) {
    std::size_t n;
    const std::function<void(std::size_t)>* f;
    {
      std::unique_lock<std::mutex> lock(m_);
      start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      n = n_;
      f = f_;
    }
    share(n, *f);
    {
      std::lock_guard<std::mutex> lock(m_);
      if (--busy_ == 0) done_.notify_one();
    }
  }
}

void Workers::run(std::size_t n, const std::function<void(std::size_t)>& f) {
  if (team_.empty()) {
    for (std::size_t j = 0; j < n; ++j) f(j);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(m_);
    n_ = n;
    f_ = &f;
    busy_ = static_cast<int>(team_.size());
    error_ = nullptr;
    next_ = 0;
    ++generation_;
  }
  start_.notify_all();
  share(n, f);
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(m_);
    done_.wait(lock, [&] { return busy_ == 0; });
    error = error_;
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace skein::sim
