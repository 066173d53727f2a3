#pragma once
// The plaintext TCP listener, owned here instead of by gRPC (issue 12, finding 3): gRPC 1.51's
// accept loop stops for good the first time accept4 fails with EMFILE, and the process lives on
// deaf. This one keeps a reserve descriptor: at the limit it frees the reserve, accepts the
// waiting connection and closes it at once (the client sees a closed connection, not a hang),
// takes the reserve back, and goes on listening; a refused connection is logged (at most once a
// second) and counted. Accepted sockets go to gRPC through AddInsecureChannelFromFd.
//
// gRPC names such a connection's peer "fd:N"; peerName() maps it back to the client's address,
// which admission (sessions per peer) and the logs need. TLS stays on gRPC's own listener (its
// from-fd call takes plaintext only): there the headroom is LimitNOFILE=65536 in the unit, the
// raised soft limit, the session caps, and the idle timeouts (docs/operations.md).
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace grpc {
class Server;
}

namespace mppi::service {

class PlaintextListener {
 public:
  /// Binds and listens on "host:port" (port 0: the OS picks; "[::]" also takes IPv4); nullptr and
  /// `error` set when the address cannot be resolved or bound.
  static std::unique_ptr<PlaintextListener> bind(const std::string& address, std::string* error);
  ~PlaintextListener();
  PlaintextListener(const PlaintextListener&) = delete;
  PlaintextListener& operator=(const PlaintextListener&) = delete;

  int port() const { return port_; }
  /// Starts accepting into `server` (built without listening ports) on a thread of its own;
  /// `on_refused` (optional) is called for each connection refused at the descriptor limit.
  void start(grpc::Server* server, std::function<void()> on_refused = {});
  /// Stops accepting and closes the listening socket; connections already handed over stay.
  void stop();

  /// The client address of a connection this listener accepted ("ipv4:10.0.0.7:41234"), or
  /// `grpc_peer` itself when it names no such connection.
  std::string peerName(const std::string& grpc_peer) const;

 private:
  PlaintextListener(int listen_fd, int port, int wake_read, int wake_write);
  void acceptLoop(grpc::Server* server);
  /// accept4 failed with EMFILE/ENFILE: spend the reserve on the waiting connection.
  void refuseOne();

  int listen_fd_ = -1;
  int port_ = 0;
  int wake_read_ = -1, wake_write_ = -1;  ///< a pipe: stop() wakes the loop out of poll()
  int reserve_fd_ = -1;
  std::uint64_t refused_ = 0;  ///< connections closed at the limit (for the log; the accept thread's)
  std::function<void()> on_refused_;
  std::int64_t last_refusal_log_ns_ = 0;
  mutable std::mutex peers_mutex_;
  std::map<int, std::string> peers_;  ///< descriptor -> client address; a reused number overwrites
  std::thread thread_;
};

}  // namespace mppi::service
