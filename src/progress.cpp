#include "progress.hpp"

#include <cmath>

namespace ngrid {

std::string formatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  const long t = long(std::llround(s));
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

Progress::Progress(long totalSteps, double dt, double everySeconds, bool enabled)
    : total_(totalSteps), dt_(dt), every_(everySeconds), enabled_(enabled) {
  start_ = last_ = std::chrono::steady_clock::now();
}

void Progress::update(long step, double recall, bool force) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (!force && since < every_) return;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = since > 0 ? double(step - lastStep_) / since : 0.0;
  const double overall = elapsed > 0 ? double(step) / elapsed : 0.0;
  const double eta = overall > 0 ? double(total_ - step) / overall : NAN;
  char rbuf[32] = "";
  if (recall >= 0) std::snprintf(rbuf, sizeof rbuf, "  recall %.4f", recall);
  std::printf("[ngrid] step %ld/%ld (%.1f%%)  t = %.4f s  %.1f steps/s  elapsed %s  ETA %s%s\n", step, total_,
              total_ > 0 ? 100.0 * double(step) / double(total_) : 100.0, double(step) * dt_, rate,
              formatDuration(elapsed).c_str(), formatDuration(eta).c_str(), rbuf);
  std::fflush(stdout);
  last_ = now;
  lastStep_ = step;
}

}  // namespace ngrid
