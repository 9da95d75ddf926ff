// A progress line for long runs, one line at a time so that it reads well in a batch log.
#pragma once
#include <chrono>
#include <cstdio>
#include <string>

namespace ngrid {

class Progress {
 public:
  Progress(long totalSteps, double dt, double everySeconds, bool enabled);
  // Prints a line if `everySeconds` have passed since the last one (or force).
  void update(long step, double recall, bool force = false);

 private:
  long total_;
  double dt_, every_;
  bool enabled_;
  std::chrono::steady_clock::time_point start_, last_;
  long lastStep_ = 0;
};

std::string formatDuration(double seconds);

}  // namespace ngrid
