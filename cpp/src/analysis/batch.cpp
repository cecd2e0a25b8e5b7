#include "stridemap/analysis/batch.hpp"

#include <algorithm>
#include <limits>
#include <system_error>
#include <thread>

namespace stridemap {

namespace {

/// Stops a worker's current stride when the batch is cancelled.
class CancelFlag final : public Interrupter {
 public:
  explicit CancelFlag(const std::atomic<bool>* cancel) : cancel_(cancel) {}
  bool interrupted() override { return cancel_ != nullptr && cancel_->load(std::memory_order_relaxed); }

 private:
  const std::atomic<bool>* cancel_;
};

}  // namespace

int batch_threads(int requested, Eigen::Index rows) {
  if (requested < 0) throw InvalidArgument("threads", "must be >= 0, got " + std::to_string(requested));
  const int hardware = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int t = requested == 0 ? hardware : std::min(requested, hardware);
  return static_cast<int>(std::max<Eigen::Index>(1, std::min<Eigen::Index>(t, rows)));
}

BatchResult batch_evaluate(const ReturnMap& map, const Mat& z, const Mat* alphas, bool jacobian,
                           int threads, const std::atomic<bool>* cancel) {
  const int nz = map.dim();
  const Eigen::Index N = z.rows();
  if (z.cols() != nz) throw InvalidArgument("z", "expected " + std::to_string(nz) + " columns");
  if (alphas && (alphas->rows() != N || alphas->cols() != map.num_alpha()))
    throw InvalidArgument("alphas", "expected shape (N, " + std::to_string(map.num_alpha()) + ")");
  threads = batch_threads(threads, N);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  BatchResult out;
  out.z = Mat::Constant(N, nz, nan);
  if (jacobian) out.jacobians = Mat::Constant(N, nz * nz, nan);
  out.period = Vec::Constant(N, nan);
  out.status.assign(static_cast<std::size_t>(N), static_cast<int>(StrideStatus::kOk));
  out.message.assign(static_cast<std::size_t>(N), "");
  out.refuted.assign(static_cast<std::size_t>(N), 0);
  std::atomic<Eigen::Index> next{0};
  std::atomic<bool> stop{false};  // set when the batch is cancelled or a thread cannot start
  auto cancelled = [&] { return stop.load(std::memory_order_relaxed) || (cancel && cancel->load()); };
  auto worker = [&] {
    Workspace ws;
    struct Either final : Interrupter {
      decltype(cancelled)& f;
      explicit Either(decltype(cancelled)& g) : f(g) {}
      bool interrupted() override { return f(); }
    } interrupter(cancelled);
    ws.set_interrupter(&interrupter, 0.0);
    Vec zi(nz), ai = map.alpha();
    StrideEvaluation ev;
    const Derivatives der = jacobian ? Derivatives::kState : Derivatives::kNone;
    for (;;) {
      const Eigen::Index i = next.fetch_add(1);
      if (i >= N) return;
      const auto si = static_cast<std::size_t>(i);
      if (cancelled()) {
        out.status[si] = static_cast<int>(StrideStatus::kCancelled);
        out.message[si] = "cancelled";
        continue;
      }
      try {
        zi = z.row(i).transpose();
        if (alphas) ai = alphas->row(i).transpose();
        map.evaluate_into(zi, ai, der, ws, ev);
        out.z.row(i) = ev.z.transpose();
        out.period[i] = ev.period;
        out.refuted[si] = ev.failure_refuted ? 1 : 0;
        if (jacobian)
          for (int r = 0; r < nz; ++r) out.jacobians.block(i, r * nz, 1, nz) = ev.jacobian.row(r);
      } catch (const Interrupted&) {
        out.status[si] = static_cast<int>(StrideStatus::kCancelled);
        out.message[si] = "cancelled";
      } catch (const StrideError& e) {
        out.status[si] = static_cast<int>(e.status());
        out.message[si] = e.what();
      } catch (const InvalidArgument& e) {
        // z rows are checked by the caller's shape; an invalid row is a bad sample:
        // non-finite z, or an alpha row that the model rejects.
        const bool parameter = e.name() != "z";
        out.status[si] = static_cast<int>(parameter ? StrideStatus::kInvalidParameter
                                                    : StrideStatus::kInvalidState);
        out.message[si] = e.what();
      } catch (const std::exception& e) {
        out.status[si] = static_cast<int>(StrideStatus::kIntegratorFailure);
        out.message[si] = e.what();
      }
    }
  };
  if (threads == 1) {
    worker();
    return out;
  }
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  std::system_error spawn_error(std::error_code(), "");
  bool spawn_failed = false;
  for (int t = 0; t < threads; ++t) {
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error& e) {
      spawn_error = e;
      spawn_failed = true;
      break;
    }
  }
  if (spawn_failed) stop = true;  // the started workers mark the rest cancelled and return
  for (auto& th : pool) th.join();
  if (spawn_failed)
    throw std::runtime_error(std::string("batch: could not start worker thread ") +
                             std::to_string(pool.size() + 1) + " of " + std::to_string(threads) +
                             ": " + spawn_error.what());
  return out;
}

}  // namespace stridemap
