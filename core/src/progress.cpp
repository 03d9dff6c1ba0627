#include "modmd/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace modmd {

namespace {
ProgressMode g_mode = ProgressMode::automatic;

std::string seconds_text(double s) {
  if (s < 120) return fmt::format("{:.0f} s", s);
  if (s < 7200) return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.1f} h", s / 3600);
}
}  // namespace

void set_progress_mode(ProgressMode mode) { g_mode = mode; }

bool progress_shown() {
  return g_mode == ProgressMode::always || (g_mode == ProgressMode::automatic && isatty(STDERR_FILENO));
}

ProgressLine::ProgressLine(bool on) : on_(on), t0_(Clock::now()) {}
ProgressLine::~ProgressLine() { end(); }

void ProgressLine::restart(Clock::time_point t0) { t0_ = last_ = t0; }

bool ProgressLine::due(bool last, Clock::time_point now) const {
  return on_ && (last || !shown_ || now - last_ > std::chrono::milliseconds(500));
}

void ProgressLine::show(const std::string& text, double fraction, Clock::time_point now) {
  if (!on_) return;
  const double elapsed = std::chrono::duration<double>(now - t0_).count();
  std::string line = text + "  elapsed " + seconds_text(elapsed);
  if (fraction > 0 && fraction <= 1) line += "  ETA " + seconds_text(elapsed * (1 - fraction) / fraction);
  line.resize(std::max(line.size(), width_), ' ');  // covers a longer line shown before
  std::fprintf(stderr, "\r%s", line.c_str());
  std::fflush(stderr);
  width_ = line.size();
  shown_ = true;
  last_ = now;
}

void ProgressLine::end() {
  if (on_ && shown_) std::fprintf(stderr, "\n");
  shown_ = false;
  width_ = 0;
}

void ProgressLine::clear() {
  if (on_ && shown_) std::fprintf(stderr, "\r%s\r", std::string(width_, ' ').c_str());
  std::fflush(stderr);
  shown_ = false;
  width_ = 0;
}

}  // namespace modmd
