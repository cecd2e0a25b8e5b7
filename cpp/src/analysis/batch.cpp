#include "stridemap/analysis/batch.hpp"

#include <limits>
#include <thread>

namespace stridemap {

BatchResult batch_evaluate(const ReturnMap& map, const Mat& z, const Mat* alphas, bool jacobian,
                           int threads, const std::atomic<bool>* cancel) {
  const int nz = map.dim();
  const Eigen::Index N = z.rows();
  if (z.cols() != nz) throw InvalidArgument("z", "expected " + std::to_string(nz) + " columns");
  if (alphas && (alphas->rows() != N || alphas->cols() != map.num_alpha()))
    throw InvalidArgument("alphas", "expected shape (N, " + std::to_string(map.num_alpha()) + ")");
  if (threads < 0) throw InvalidArgument("threads", "must be >= 0");
  if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = static_cast<int>(std::min<Eigen::Index>(threads, std::max<Eigen::Index>(N, 1)));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  BatchResult out;
  out.z = Mat::Constant(N, nz, nan);
  if (jacobian) out.jacobians = Mat::Constant(N, nz * nz, nan);
  out.period = Vec::Constant(N, nan);
  out.status.assign(static_cast<std::size_t>(N), static_cast<int>(StrideStatus::kOk));
  out.message.assign(static_cast<std::size_t>(N), "");
  std::atomic<Eigen::Index> next{0};
  auto worker = [&] {
    Workspace ws;
    for (;;) {
      const Eigen::Index i = next.fetch_add(1);
      if (i >= N) return;
      const auto si = static_cast<std::size_t>(i);
      if (cancel && cancel->load()) {
        out.status[si] = static_cast<int>(StrideStatus::kIntegratorFailure);
        out.message[si] = "cancelled";
        continue;
      }
      try {
        const Vec zi = z.row(i).transpose();
        const Vec ai = alphas ? Vec(alphas->row(i).transpose()) : map.alpha();
        StrideEvaluation ev =
            map.evaluate(zi, ai, jacobian ? Derivatives::kState : Derivatives::kNone, ws);
        out.z.row(i) = ev.z.transpose();
        out.period[i] = ev.period;
        if (jacobian)
          for (int r = 0; r < nz; ++r)
            out.jacobians.block(i, r * nz, 1, nz) = ev.jacobian.row(r);
      } catch (const StrideError& e) {
        out.status[si] = static_cast<int>(e.status());
        out.message[si] = e.what();
      } catch (const InvalidArgument& e) {
        out.status[si] = static_cast<int>(StrideStatus::kInvalidState);
        out.message[si] = e.what();
      } catch (const std::exception& e) {
        out.status[si] = static_cast<int>(StrideStatus::kIntegratorFailure);
        out.message[si] = e.what();
      }
    }
  };
  if (threads == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
    for (auto& th : pool) th.join();
  }
  return out;
}

}  // namespace stridemap
