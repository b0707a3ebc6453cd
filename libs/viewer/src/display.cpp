#include "semesh/viewer/display.hpp"

#include <X11/Xlib.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>

#include "semesh/errors.hpp"

namespace semesh::view {

bool displayOpens() {
  const char* d = std::getenv("DISPLAY");
  if (!d || !*d) return false;
  ::Display* x = XOpenDisplay(d);
  if (!x) return false;
  XCloseDisplay(x);
  return true;
}

void enableXThreads() {
  static const int once = XInitThreads();
  (void)once;
}

namespace {

/// The Xvfb executable on PATH, or "".
std::string findXvfb() {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  std::size_t at = 0;
  while (at <= dirs.size()) {
    std::size_t end = dirs.find(':', at);
    if (end == std::string::npos) end = dirs.size();
    const std::string candidate = dirs.substr(at, end - at) + "/Xvfb";
    if (end > at && access(candidate.c_str(), X_OK) == 0) return candidate;
    at = end + 1;
  }
  return "";
}

}  // namespace

std::unique_ptr<Display> Display::acquire(const std::string& purpose, bool may_start_xvfb) {
  std::unique_ptr<Display> d(new Display());
  if (displayOpens()) {
    d->name_ = std::getenv("DISPLAY");
    return d;
  }
  const char* current = std::getenv("DISPLAY");
  const std::string why = current && *current ? std::string("DISPLAY=") + current + " does not open" : "DISPLAY is not set";
  if (!may_start_xvfb)
    throw DataError(purpose, "needs an X display and " + why + " (on a machine without a screen, write pictures with "
                                                             "`semesh view FILE --screenshot out.png`, which starts Xvfb itself)");
  const std::string xvfb = findXvfb();
  if (xvfb.empty())
    throw DataError(purpose, why + " and Xvfb is not installed: install it (apt-get install xvfb) for off-screen pictures");
  int fds[2];
  if (pipe(fds) != 0) throw DataError(purpose, std::string("cannot create a pipe for Xvfb: ") + std::strerror(errno));
  const pid_t pid = fork();
  if (pid < 0) throw DataError(purpose, std::string("cannot start Xvfb: ") + std::strerror(errno));
  if (pid == 0) {
    close(fds[0]);
    const std::string fd = std::to_string(fds[1]);
    // -displayfd: Xvfb picks a free display number and writes it to the pipe when ready.
    execl(xvfb.c_str(), "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", "2560x1600x24", "-nolisten", "tcp", "-noreset",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  d->xvfb_pid_ = pid;
  std::string number;
  pollfd p{fds[0], POLLIN, 0};
  while (poll(&p, 1, 15000) > 0) {
    char buf[16];
    const ssize_t n = read(fds[0], buf, sizeof(buf));
    if (n <= 0) break;
    number.append(buf, static_cast<std::size_t>(n));
    if (number.find('\n') != std::string::npos) break;
  }
  close(fds[0]);
  while (!number.empty() && (number.back() == '\n' || number.back() == ' ')) number.pop_back();
  if (number.empty()) throw DataError(purpose, why + " and the Xvfb started for it did not report a display within 15 s");
  d->had_previous_ = current != nullptr;
  if (current) d->previous_ = current;
  d->name_ = ":" + number;
  setenv("DISPLAY", d->name_.c_str(), 1);
  return d;
}

Display::~Display() {
  if (xvfb_pid_ <= 0) return;
  kill(xvfb_pid_, SIGTERM);
  int status = 0;
  waitpid(xvfb_pid_, &status, 0);
  if (had_previous_) setenv("DISPLAY", previous_.c_str(), 1);
  else unsetenv("DISPLAY");
}

}  // namespace semesh::view
