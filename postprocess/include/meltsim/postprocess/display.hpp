#pragma once
// An X display for VTK's off-screen rendering (Debian's VTK has no EGL or OSMesa backend): the
// caller's DISPLAY if it is set, else a private Xvfb started here and stopped when this object
// goes out of scope.
#include <string>

namespace meltsim::postprocess {

class VirtualDisplay {
 public:
  // Throws std::runtime_error with what to install when DISPLAY is unset and Xvfb cannot be started.
  VirtualDisplay();
  ~VirtualDisplay();
  VirtualDisplay(const VirtualDisplay&) = delete;
  VirtualDisplay& operator=(const VirtualDisplay&) = delete;

  bool started() const { return pid_ > 0; }  // true: our own Xvfb, false: the caller's DISPLAY
  const std::string& name() const { return name_; }  // e.g. ":93"

 private:
  int pid_ = -1;
  std::string name_;
};

}  // namespace meltsim::postprocess
