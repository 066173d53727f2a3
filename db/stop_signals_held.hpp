#pragma once
// Holds Ctrl-C (SIGINT), SIGTERM and SIGHUP back from the calling thread while a file is written
// and moved into place, so an export stopped by the user leaves the old file or the new one and
// never a stray FILE.tmp (before: a Ctrl-C during `mppi-db export` did). A signal that comes
// meanwhile stays pending and takes effect as soon as the guard ends: the stop is only delayed by
// the write itself.
#include <signal.h>

namespace mppi::db {

class StopSignalsHeld {
 public:
  StopSignalsHeld() {
    sigset_t stop;
    sigemptyset(&stop);
    sigaddset(&stop, SIGINT);
    sigaddset(&stop, SIGTERM);
    sigaddset(&stop, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &stop, &before_);
  }
  ~StopSignalsHeld() { pthread_sigmask(SIG_SETMASK, &before_, nullptr); }
  StopSignalsHeld(const StopSignalsHeld&) = delete;
  StopSignalsHeld& operator=(const StopSignalsHeld&) = delete;

 private:
  sigset_t before_;
};

}  // namespace mppi::db
