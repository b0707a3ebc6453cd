#pragma once
// An X display for VTK's render windows. VTK 9.1 as Debian builds it renders through
// GLX, also off-screen, and aborts the process when no display can be opened; so a
// display is checked before any window exists and, for off-screen pictures on a headless
// machine, a private Xvfb server is started and stopped with this object.
#include <memory>
#include <string>

namespace semesh::view {

class Display {
 public:
  /// A usable display: $DISPLAY if it opens, else (when `may_start_xvfb`) a new Xvfb on a
  /// free display number. Throws DataError saying what is missing, naming `purpose`.
  static std::unique_ptr<Display> acquire(const std::string& purpose, bool may_start_xvfb);
  ~Display();
  Display(const Display&) = delete;
  Display& operator=(const Display&) = delete;

  const std::string& name() const { return name_; }  ///< ":0", ":99"
  bool startedXvfb() const { return xvfb_pid_ > 0; }

 private:
  Display() = default;
  std::string name_;
  int xvfb_pid_ = -1;
  std::string previous_;  ///< $DISPLAY before, restored when the Xvfb stops
  bool had_previous_ = false;
};

/// True when $DISPLAY is set and an X connection to it opens.
bool displayOpens();

/// Makes Xlib safe to use from a thread other than the main one (XInitThreads), once,
/// before the first connection that thread opens.
void enableXThreads();

}  // namespace semesh::view
