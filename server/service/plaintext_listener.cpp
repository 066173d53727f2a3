#include "server/service/plaintext_listener.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <grpcpp/server.h>
#include <grpcpp/server_posix.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <utility>

#include "server/service/log.hpp"

namespace mppi::service {
namespace {

int openReserve() { return ::open("/dev/null", O_RDONLY | O_CLOEXEC); }

/// "ipv4:1.2.3.4:5" / "ipv6:[::1]:5", as gRPC names the peers of its own listener.
std::string addressName(const sockaddr_storage& address) {
  char host[INET6_ADDRSTRLEN] = {};
  if (address.ss_family == AF_INET) {
    const auto& a = reinterpret_cast<const sockaddr_in&>(address);
    inet_ntop(AF_INET, &a.sin_addr, host, sizeof host);
    return std::string("ipv4:") + host + ":" + std::to_string(ntohs(a.sin_port));
  }
  const auto& a = reinterpret_cast<const sockaddr_in6&>(address);
  inet_ntop(AF_INET6, &a.sin6_addr, host, sizeof host);
  return std::string("ipv6:[") + host + "]:" + std::to_string(ntohs(a.sin6_port));
}

std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

std::unique_ptr<PlaintextListener> PlaintextListener::bind(const std::string& address, std::string* error) {
  const auto colon = address.rfind(':');
  if (colon == std::string::npos) {
    *error = "listen address " + address + " has no port (host:port)";
    return nullptr;
  }
  std::string host = address.substr(0, colon);
  const std::string port = address.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(host.empty() ? nullptr : host.c_str(), port.c_str(), &hints, &found); rc != 0) {
    *error = "cannot resolve " + address + ": " + gai_strerror(rc);
    return nullptr;
  }
  std::string last_error = "no address";
  for (addrinfo* a = found; a; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      last_error = std::strerror(errno);
      continue;
    }
    const int on = 1, off = 0;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
    if (a->ai_family == AF_INET6) setsockopt(fd, IPPROTO_IPV6, IPV6_V6ONLY, &off, sizeof off);  // dual stack
    if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 && ::listen(fd, SOMAXCONN) == 0) {
      sockaddr_storage bound{};
      socklen_t length = sizeof bound;
      getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &length);
      const int bound_port = ntohs(bound.ss_family == AF_INET ? reinterpret_cast<sockaddr_in&>(bound).sin_port
                                                              : reinterpret_cast<sockaddr_in6&>(bound).sin6_port);
      freeaddrinfo(found);
      int wake[2];
      if (pipe2(wake, O_CLOEXEC | O_NONBLOCK) != 0) {
        *error = std::string("pipe: ") + std::strerror(errno);
        ::close(fd);
        return nullptr;
      }
      return std::unique_ptr<PlaintextListener>(new PlaintextListener(fd, bound_port, wake[0], wake[1]));
    }
    last_error = std::strerror(errno);
    ::close(fd);
  }
  freeaddrinfo(found);
  *error = "cannot listen on " + address + ": " + last_error;
  return nullptr;
}

PlaintextListener::PlaintextListener(int listen_fd, int port, int wake_read, int wake_write)
    : listen_fd_(listen_fd), port_(port), wake_read_(wake_read), wake_write_(wake_write), reserve_fd_(openReserve()) {}

PlaintextListener::~PlaintextListener() {
  stop();
  for (int fd : {wake_read_, wake_write_, reserve_fd_})
    if (fd >= 0) ::close(fd);
}

void PlaintextListener::start(grpc::Server* server, std::function<void()> on_refused) {
  on_refused_ = std::move(on_refused);
  thread_ = std::thread([this, server] { acceptLoop(server); });
}

void PlaintextListener::stop() {
  if (thread_.joinable()) {
    const char byte = 1;
    [[maybe_unused]] const auto written = ::write(wake_write_, &byte, 1);
    thread_.join();
  }
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    listen_fd_ = -1;
  }
}

std::string PlaintextListener::peerName(const std::string& grpc_peer) const {
  if (grpc_peer.rfind("fd:", 0) != 0) return grpc_peer;
  std::lock_guard<std::mutex> lock(peers_mutex_);
  const auto it = peers_.find(std::atoi(grpc_peer.c_str() + 3));
  return it == peers_.end() ? grpc_peer : it->second;
}

void PlaintextListener::refuseOne() {
  if (reserve_fd_ >= 0) {
    ::close(reserve_fd_);
    reserve_fd_ = -1;
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd >= 0) {
      ::close(fd);
      ++refused_;
      if (on_refused_) on_refused_();
    }
    reserve_fd_ = openReserve();
  }
  if (reserve_fd_ < 0) {
    // Another thread took the freed descriptor: the waiting connection cannot be drained, so do
    // not spin on it; try for the reserve again shortly.
    ::poll(nullptr, 0, 50);
    reserve_fd_ = openReserve();
  }
  if (const auto now = nowNs(); now - last_refusal_log_ns_ > 1'000'000'000) {
    last_refusal_log_ns_ = now;
    logLine("descriptor limit reached (" + std::string(std::strerror(EMFILE)) + "): closing new connections, " +
            std::to_string(refused_) + " refused so far; raise LimitNOFILE or lower --max-sessions");
  }
}

void PlaintextListener::acceptLoop(grpc::Server* server) {
  pollfd watched[2] = {{listen_fd_, POLLIN, 0}, {wake_read_, POLLIN, 0}};
  for (;;) {
    if (::poll(watched, 2, -1) < 0 && errno != EINTR) ::poll(nullptr, 0, 10);
    if (watched[1].revents) return;
    if (!(watched[0].revents & POLLIN)) continue;
    for (;;) {  // take every waiting connection
      sockaddr_storage peer{};
      socklen_t length = sizeof peer;
      const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&peer), &length, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) {
        if (errno == EMFILE || errno == ENFILE) {
          refuseOne();
          if (reserve_fd_ < 0) break;  // back to poll(), which also watches for stop()
          continue;
        }
        if (errno == EINTR || errno == ECONNABORTED || errno == EPROTO) continue;
        if (errno == ENOBUFS || errno == ENOMEM) ::poll(nullptr, 0, 10);  // let memory come back
        break;                                                            // EAGAIN: none left
      }
      const int on = 1;
      setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);  // gRPC's own listener does this
      {
        std::lock_guard<std::mutex> lock(peers_mutex_);
        peers_[fd] = addressName(peer);
      }
      grpc::AddInsecureChannelFromFd(server, fd);
    }
  }
}

}  // namespace mppi::service
