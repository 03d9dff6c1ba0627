#pragma once
#include <chrono>
#include <cstddef>
#include <string>

namespace modmd {

// Whether long CLI work shows a progress line on stderr: automatic (when stderr is a terminal,
// the default), always (--progress) or never (-q). One setting for the process: the CLI sets it,
// and the run, the sweep, the comparisons and the packers (plugins) all ask it, so that a log
// file never gets carriage-return lines.
enum class ProgressMode { automatic, always, never };
void set_progress_mode(ProgressMode mode);
bool progress_shown();

// One progress line, rewritten in place ("\r"): "<text>  elapsed 12 s  ETA 30 s". Shown only when
// `on` (usually progress_shown()), at most every half second (due()) and once more at the end.
// Callers build the text only when due(), so a step loop pays one clock read per step.
class ProgressLine {
 public:
  using Clock = std::chrono::steady_clock;
  explicit ProgressLine(bool on);
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  ~ProgressLine();  // ends the line (end())
  bool on() const { return on_; }
  // The line is due: shown, and half a second since the last one (or `last`: the final update).
  bool due(bool last = false, Clock::time_point now = Clock::now()) const;
  // Rewrites the line; `fraction` (0..1) of the work done gives the ETA (none when negative).
  void show(const std::string& text, double fraction = -1, Clock::time_point now = Clock::now());
  void restart(Clock::time_point t0 = Clock::now());  // elapsed time and ETA count from t0
  void end();    // the newline after the last line shown (once)
  void clear();  // blanks the line shown, for output on stdout to follow on the terminal

 private:
  bool on_;
  bool shown_ = false;
  std::size_t width_ = 0;  // of the line shown
  Clock::time_point t0_, last_{};
};

}  // namespace modmd
