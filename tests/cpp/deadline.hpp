#pragma once
/// @file
/// Runs a simulation in a forked child process under a deadline, so that a
/// simulation that never returns fails its test within seconds instead of
/// hanging the whole suite. The result, or the exception thrown, is sent back
/// through a pipe and rebuilt in the parent (StrideError subclasses keep their
/// class, status, phase, time and state; InvalidArgument keeps its name).
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <typeinfo>

#include "stridemap/core/errors.hpp"
#include "stridemap/hybrid/simulator.hpp"

namespace stridemap_test {

/// The child did not finish before the deadline (it was killed).
class DeadlineExceeded : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Deadline for one small simulation: the guarded ones take ~10 ms in a Release
/// build and ~0.1 s under the sanitizers, so these leave a margin of ~50-200x.
inline double default_deadline_seconds() {
#if defined(__SANITIZE_ADDRESS__)
  return 5.0;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  return 5.0;
#else
  return 2.0;
#endif
#else
  return 2.0;
#endif
}

namespace detail {

struct Writer {
  std::string buf;
  void raw(const void* p, std::size_t n) {
    if (n > 0) buf.append(static_cast<const char*>(p), n);  // empty Eigen objects have data() == nullptr
  }
  void i(long v) { raw(&v, sizeof v); }
  void d(double v) { raw(&v, sizeof v); }
  void s(const std::string& v) {
    i(static_cast<long>(v.size()));
    raw(v.data(), v.size());
  }
  void vec(const stridemap::Vec& v) {
    i(static_cast<long>(v.size()));
    raw(v.data(), sizeof(double) * static_cast<std::size_t>(v.size()));
  }
  void mat(const stridemap::Mat& m) {
    i(static_cast<long>(m.rows()));
    i(static_cast<long>(m.cols()));
    raw(m.data(), sizeof(double) * static_cast<std::size_t>(m.size()));
  }
};

struct Reader {
  const std::string& buf;
  std::size_t pos = 0;
  void raw(void* p, std::size_t n) {
    if (pos + n > buf.size()) throw std::runtime_error("deadline runner: truncated message");
    if (n > 0) std::memcpy(p, buf.data() + pos, n);  // p may be nullptr when n == 0
    pos += n;
  }
  long i() {
    long v;
    raw(&v, sizeof v);
    return v;
  }
  double d() {
    double v;
    raw(&v, sizeof v);
    return v;
  }
  std::string s() {
    std::string v(static_cast<std::size_t>(i()), '\0');
    raw(&v[0], v.size());
    return v;
  }
  stridemap::Vec vec() {
    stridemap::Vec v(i());
    raw(v.data(), sizeof(double) * static_cast<std::size_t>(v.size()));
    return v;
  }
  stridemap::Mat mat() {
    const long r = i(), c = i();
    stridemap::Mat m(r, c);
    raw(m.data(), sizeof(double) * static_cast<std::size_t>(m.size()));
    return m;
  }
};

enum Tag : long { kResult = 0, kStride = 1, kInvalid = 2, kConvergence = 3, kOther = 4 };

inline void write_result(Writer& w, const stridemap::SimulationResult& r) {
  w.i(kResult);
  w.i(r.reached_section ? 1 : 0);
  w.d(r.t);
  w.i(r.phase);
  w.vec(r.x);
  w.vec(r.q);
  w.mat(r.S);
  w.vec(r.dt);
  w.i(static_cast<long>(r.phases.size()));
  for (int ph : r.phases) w.i(ph);
  w.i(static_cast<long>(r.events.size()));
  for (const auto& e : r.events) {
    w.i(e.guard);
    w.i(e.from_phase);
    w.i(e.to_phase);
    w.d(e.t);
    w.vec(e.x);
    w.vec(e.p);
    w.mat(e.S);
    w.vec(e.dt);
  }
}

inline stridemap::SimulationResult read_result(Reader& rd) {
  stridemap::SimulationResult r;
  r.reached_section = rd.i() != 0;
  r.t = rd.d();
  r.phase = static_cast<int>(rd.i());
  r.x = rd.vec();
  r.q = rd.vec();
  r.S = rd.mat();
  r.dt = rd.vec();
  for (long n = rd.i(); n > 0; --n) r.phases.push_back(static_cast<int>(rd.i()));
  for (long n = rd.i(); n > 0; --n) {
    stridemap::EventRecord e;
    e.guard = static_cast<int>(rd.i());
    e.from_phase = static_cast<int>(rd.i());
    e.to_phase = static_cast<int>(rd.i());
    e.t = rd.d();
    e.x = rd.vec();
    e.p = rd.vec();
    e.S = rd.mat();
    e.dt = rd.vec();
    r.events.push_back(std::move(e));
  }
  return r;
}

}  // namespace detail

/// Runs @p fn (returning a SimulationResult) in a child process and returns its
/// result, or rethrows its exception; throws DeadlineExceeded if it has not
/// finished after @p seconds.
template <class Fn>
stridemap::SimulationResult with_deadline(Fn&& fn, double seconds = default_deadline_seconds()) {
  using namespace detail;
  int fd[2];
  if (pipe(fd) != 0) throw std::runtime_error("deadline runner: pipe failed");
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("deadline runner: fork failed");
  if (pid == 0) {
    close(fd[0]);
    Writer w;
    try {
      write_result(w, fn());
    } catch (const stridemap::StrideError& e) {
      w.i(kStride);
      w.i(typeid(e) == typeid(stridemap::StrideError) ? 1 : 0);  // the base class itself?
      w.i(static_cast<long>(e.status()));
      w.s(e.what());
      w.s(e.phase());
      w.d(e.time());
      w.vec(e.state());
    } catch (const stridemap::InvalidArgument& e) {
      w.i(kInvalid);
      w.s(e.name());
      w.s(e.what());
    } catch (const stridemap::ConvergenceError& e) {
      w.i(kConvergence);
      w.s(e.what());
    } catch (const std::exception& e) {
      w.i(kOther);
      w.s(e.what());
    }
    std::size_t off = 0;
    while (off < w.buf.size()) {
      const ssize_t n = write(fd[1], w.buf.data() + off, w.buf.size() - off);
      if (n <= 0) break;
      off += static_cast<std::size_t>(n);
    }
    close(fd[1]);
    _exit(0);  // no atexit handlers, no stdio flush: the parent owns those
  }
  close(fd[1]);
  std::string msg;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  bool timed_out = false;
  char chunk[65536];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd pfd{fd[0], POLLIN, 0};
    const int pr = poll(&pfd, 1, static_cast<int>(left));
    if (pr < 0) continue;  // EINTR
    if (pr == 0) {
      timed_out = true;
      break;
    }
    const ssize_t n = read(fd[0], chunk, sizeof chunk);
    if (n <= 0) break;  // EOF: the child is done
    msg.append(chunk, static_cast<std::size_t>(n));
  }
  close(fd[0]);
  if (timed_out) kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  if (timed_out)
    throw DeadlineExceeded("the simulation did not return within " + std::to_string(seconds) +
                           " s (killed; an infinite loop?)");
  if (msg.empty())
    throw std::runtime_error("deadline runner: the child died without an answer (status " +
                             std::to_string(status) + ")");
  Reader rd{msg};
  switch (rd.i()) {
    case kResult:
      return read_result(rd);
    case kStride: {
      const bool base = rd.i() != 0;
      const auto st = static_cast<stridemap::StrideStatus>(rd.i());
      const std::string what = rd.s(), phase = rd.s();
      const double t = rd.d();
      const stridemap::Vec x = rd.vec();
      // Rebuild the same class: the subclass matching the status, or the base
      // class if that is what was thrown.
      if (base) throw stridemap::StrideError(st, what, phase, t, x);
      stridemap::StrideError::raise(st, what, phase, t, x);
    }
    case kInvalid: {
      const std::string name = rd.s(), what = rd.s();
      throw stridemap::InvalidArgument(name, what.substr(std::min(what.size(), name.size() + 2)));
    }
    case kConvergence:
      throw stridemap::ConvergenceError(rd.s());
    default:
      throw std::runtime_error(rd.s());
  }
}

}  // namespace stridemap_test
