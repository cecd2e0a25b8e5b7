// C++ timings of the Scout II stride (the problem of benchmarks/bench_strides.py):
// P(z) and P(z) with its exact Jacobian for each backend, called directly on the
// core, so that bench_strides.py can report the Python binding's overhead as the
// difference to the same call made from Python. Prints one JSON object.
//
//   bench_core [--quick]
#include <algorithm>
#include <chrono>
#include <functional>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "stridemap/analysis/return_map.hpp"
#include "stridemap/control/fixed_controls.hpp"
#include "stridemap/models/bounding.hpp"

using namespace stridemap;

namespace {

double seconds_per_call(const std::function<void()>& fn, int iters, int repeats) {
  fn();
  std::vector<double> s;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < iters; ++i) fn();
    const auto t1 = std::chrono::steady_clock::now();
    s.push_back(std::chrono::duration<double>(t1 - t0).count() / iters);
  }
  std::sort(s.begin(), s.end());
  return s[s.size() / 2];
}

const char* name(IntegratorKind k) {
  return k == IntegratorKind::kDop853 ? "dop853" : k == IntegratorKind::kCvodes ? "cvodes" : "arkode";
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int iters = quick ? 200 : 2000, repeats = quick ? 5 : 9;
  auto model = std::make_shared<Bounding>();
  auto policy = std::make_shared<FixedControls>(
      *model, std::vector<std::string>{"touchdown_anterior", "touchdown_posterior"},
      (Vec(2) << 0.20, 0.26).finished());
  Vec z(5);
  z << 0.322965936451375, -0.023206545975564, 1.2, -0.048585848929677, -4.685648620654215;
  std::printf("{");
  bool first = true;
  for (IntegratorKind kind : {IntegratorKind::kDop853, IntegratorKind::kCvodes, IntegratorKind::kArkode}) {
    SimulationOptions opt;
    opt.integrator = kind;
    ReturnMap P(model, policy, model->anterior_touchdown_section(), opt);
    Workspace ws;
    StrideEvaluation ev;
    const Vec& alpha = P.alpha();
    const int k = kind == IntegratorKind::kDop853 ? 1 : 20;  // SUNDIALS: fewer calls
    const double t_stride = seconds_per_call(
        [&] { P.evaluate_into(z, alpha, Derivatives::kNone, ws, ev); }, iters / k, repeats);
    const double t_jac = seconds_per_call(
        [&] { P.evaluate_into(z, alpha, Derivatives::kState, ws, ev); }, std::max(1, iters / (4 * k)), repeats);
    std::printf("%s\"%s\": {\"stride_s\": %.6e, \"jacobian_s\": %.6e}", first ? "" : ", ", name(kind),
                t_stride, t_jac);
    first = false;
  }
  std::printf("}\n");
  return 0;
}
