// C++ timings of the Scout II stride (the problem of benchmarks/bench_strides.py):
// P(z) and P(z) with its exact Jacobian for each backend, called directly on the
// core at its default settings (rtol = atol = 1e-10), so that bench_strides.py can
// report the Python binding's overhead as the difference to the same call made from
// Python. Prints one JSON object:
//
//   {"dop853": {"stride_s": median, "stride_min_s": min,
//               "jacobian_s": median, "jacobian_min_s": min, "z": P(z), "jacobian": DP}, ...}
//
// "z" and "jacobian" (row by row, 17 digits) let the caller check that it runs the same
// computation as this executable.
//
//   bench_core [--quick] [--only dop853|cvodes|arkode] [--iters N] [--repeats R]
//              [--model bounding|pronking]
//
// --iters is the number of dop853 stride calls per repeat (the Jacobian loop makes a
// quarter of it, the SUNDIALS backends a twentieth); --repeats the number of repeats.
// --model pronking times the controlled pronk instead (seed 000: PronkPitchControl at
// 0.8 m/s and 0.29 m apex height, the default gains, on the apex section, from the
// steady gait of tests/cpp/pronking_cases.hpp), for its P+DP / P ratio.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "stridemap/analysis/return_map.hpp"
#include "stridemap/control/fixed_controls.hpp"
#include "stridemap/control/pronk_pitch_control.hpp"
#include "stridemap/models/bounding.hpp"
#include "stridemap/models/pronking.hpp"

using namespace stridemap;

namespace {

// (median, min) of the seconds per call over `repeats` loops of `iters` calls, after one warm-up call.
std::pair<double, double> seconds_per_call(const std::function<void()>& fn, int iters, int repeats) {
  fn();
  std::vector<double> s;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < iters; ++i) fn();
    const auto t1 = std::chrono::steady_clock::now();
    s.push_back(std::chrono::duration<double>(t1 - t0).count() / iters);
  }
  std::sort(s.begin(), s.end());
  return {s[s.size() / 2], s.front()};
}

const char* name(IntegratorKind k) {
  return k == IntegratorKind::kDop853 ? "dop853" : k == IntegratorKind::kCvodes ? "cvodes" : "arkode";
}

int usage() {
  std::fprintf(stderr, "usage: bench_core [--quick] [--only dop853|cvodes|arkode] [--iters N] [--repeats R] "
                       "[--model bounding|pronking]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int iters = 2000, repeats = 9;
  std::string only, model_name = "bounding";
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--quick") == 0) {
      iters = 200;
      repeats = 5;
    } else if (std::strcmp(argv[i], "--only") == 0 && has_value) {
      only = argv[++i];
    } else if (std::strcmp(argv[i], "--iters") == 0 && has_value) {
      iters = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--repeats") == 0 && has_value) {
      repeats = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--model") == 0 && has_value) {
      model_name = argv[++i];
    } else {
      return usage();
    }
  }
  if (iters < 1 || repeats < 1 || !(only.empty() || only == "dop853" || only == "cvodes" || only == "arkode") ||
      !(model_name == "bounding" || model_name == "pronking"))
    return usage();

  std::shared_ptr<const HybridSystem> model;
  std::shared_ptr<const StridePolicy> policy;
  std::shared_ptr<const Section> section;
  Vec z;
  if (model_name == "bounding") {
    auto b = std::make_shared<Bounding>();
    policy = std::make_shared<FixedControls>(
        *b, std::vector<std::string>{"touchdown_anterior", "touchdown_posterior"}, (Vec(2) << 0.20, 0.26).finished());
    section = b->anterior_touchdown_section();
    model = b;
    z = (Vec(5) << 0.322965936451375, -0.023206545975564, 1.2, -0.048585848929677, -4.685648620654215).finished();
  } else {
    auto pr = std::make_shared<Pronking>();
    policy = std::make_shared<PronkPitchControl>(*pr, PronkingParameters(), PronkControlGains(), true);
    section = pr->apex_section();
    model = pr;
    z = (Vec(6) << 0.2864, -0.0012, 0.7003, 0.0325, 0.1492, 0.1956).finished();
  }
  std::printf("{");
  bool first = true;
  for (IntegratorKind kind : {IntegratorKind::kDop853, IntegratorKind::kCvodes, IntegratorKind::kArkode}) {
    if (!only.empty() && only != name(kind)) continue;
    SimulationOptions opt;  // the defaults: rtol = atol = 1e-10
    opt.integrator = kind;
    ReturnMap P(model, policy, section, opt);
    Workspace ws;
    StrideEvaluation ev;
    const Vec& alpha = P.alpha();
    const int k = kind == IntegratorKind::kDop853 ? 1 : 20;  // SUNDIALS: fewer calls
    const auto stride = seconds_per_call(
        [&] { P.evaluate_into(z, alpha, Derivatives::kNone, ws, ev); }, std::max(1, iters / k), repeats);
    const Vec z1 = ev.z;
    const auto jac = seconds_per_call(
        [&] { P.evaluate_into(z, alpha, Derivatives::kState, ws, ev); }, std::max(1, iters / (4 * k)), repeats);
    const Mat J = ev.jacobian;
    std::printf("%s\"%s\": {\"stride_s\": %.6e, \"stride_min_s\": %.6e, \"jacobian_s\": %.6e, "
                "\"jacobian_min_s\": %.6e, \"z\": [",
                first ? "" : ", ", name(kind), stride.first, stride.second, jac.first, jac.second);
    for (Eigen::Index i = 0; i < z1.size(); ++i) std::printf("%s%.17g", i ? ", " : "", z1[i]);
    std::printf("], \"jacobian\": [");
    for (Eigen::Index i = 0; i < J.rows(); ++i) {
      std::printf("%s[", i ? ", " : "");
      for (Eigen::Index j = 0; j < J.cols(); ++j) std::printf("%s%.17g", j ? ", " : "", J(i, j));
      std::printf("]");
    }
    std::printf("]}");
    first = false;
  }
  std::printf("}\n");
  return 0;
}
