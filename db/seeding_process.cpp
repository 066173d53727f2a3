#include "db/seeding_process.hpp"

#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace mppi::db {
namespace {

// The wire between the server and its helper is text, one field per line, numbers printed so
// that they read back bit for bit: a request is
//   seed / model / name / tolerance_m time_step nodes max_iterations max_cpu_s ipopt_tol print_level
//   obstacle_clearance_m max_wall_s deadline_unix_s course_tolerance_m /
//   start / n / n waypoints / m / m obstacles ("shape cx cy cz radius hx hy hz z_min z_max")
// and the replies are "outcome k stored already id flight_time reason" lines, then one of
// "done", "invalid <message>" (a request refused) or "error <message>".

void sendAll(int fd, const std::string& text) {
  size_t sent = 0;
  while (sent < text.size()) {
    const ssize_t n = ::send(fd, text.data() + sent, text.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw SeedingHelperGone("the seeding helper is gone");
    sent += static_cast<size_t>(n);
  }
}

std::string number(double v) {
  if (!std::isfinite(v)) v = 0.0;  // a failed solve's time: nothing to read back
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string vec(core::Vec3 v) { return number(v.x) + " " + number(v.y) + " " + number(v.z); }

/// One line without its newline; false at the end of the stream.
bool readLine(std::FILE* in, std::string* line) {
  char* buf = nullptr;
  size_t cap = 0;
  const ssize_t n = ::getline(&buf, &cap, in);
  if (n < 0) {
    std::free(buf);
    return false;
  }
  line->assign(buf, static_cast<size_t>(n));
  std::free(buf);
  if (!line->empty() && line->back() == '\n') line->pop_back();
  return true;
}

struct Request {
  core::Track track;
  SeedParams params;
};

bool readVec(std::FILE* in, core::Vec3* v) {
  std::string line;
  if (!readLine(in, &line)) return false;
  std::istringstream s(line);
  double x, y, z;
  if (!(s >> x >> y >> z)) return false;
  *v = {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)};
  return true;
}

bool readRequest(std::FILE* in, Request* r) {
  std::string line;
  if (!readLine(in, &line) || line != "seed") return false;
  if (!readLine(in, &r->params.model) || !readLine(in, &r->track.name) || !readLine(in, &line)) return false;
  std::istringstream s(line);
  double step = 0;
  if (!(s >> r->params.tolerance_m >> step >> r->params.solver.nodes_per_segment >> r->params.solver.max_iterations >>
        r->params.solver.max_cpu_seconds >> r->params.solver.tolerance >> r->params.solver.print_level >>
        r->params.obstacle_clearance_m >> r->params.max_wall_s >> r->params.deadline_unix_s >>
        r->params.course_tolerance_m))
    return false;
  r->params.time_step_s = static_cast<float>(step);
  if (!readVec(in, &r->track.start) || !readLine(in, &line)) return false;
  const long n = std::strtol(line.c_str(), nullptr, 10);
  if (n < 0 || n > 100000) return false;
  r->track.waypoints.resize(static_cast<size_t>(n));
  for (core::Vec3& w : r->track.waypoints)
    if (!readVec(in, &w)) return false;
  if (!readLine(in, &line)) return false;
  const long m = std::strtol(line.c_str(), nullptr, 10);
  if (m < 0 || m > 100000) return false;
  r->track.obstacles.resize(static_cast<size_t>(m));
  for (core::Obstacle& o : r->track.obstacles) {
    if (!readLine(in, &line)) return false;
    std::istringstream fields(line);
    int shape = 0;
    double v[9];
    if (!(fields >> shape >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6] >> v[7] >> v[8]) || shape < 0 ||
        shape > 2)
      return false;
    o.shape = static_cast<core::ObstacleShape>(shape);
    o.center = {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
    o.radius = static_cast<float>(v[3]);
    o.half_size = {static_cast<float>(v[4]), static_cast<float>(v[5]), static_cast<float>(v[6])};
    o.z_min = static_cast<float>(v[7]);
    o.z_max = static_cast<float>(v[8]);
  }
  return true;
}

std::string oneLine(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  return text;
}

/// The solve, in a child of the helper: the outcomes, then "done" (or why not).
[[noreturn]] void solveInChild(const std::string& path, const Request& r, int out, pid_t helper) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);        // the helper gone: stop, never run on orphaned
  if (getppid() != helper) std::_Exit(1);  // it died before the line above
  try {
    std::ostringstream progress;  // the server logs one line per mission, not one per triplet
    std::string reply;
    for (const SeedOutcome& o : seedTrackPrimitives(path, r.track, r.params, progress))
      reply += "outcome " + std::to_string(o.triplet) + " " + (o.stored ? "1" : "0") + " " +
               (o.already_there ? "1" : "0") + " " + std::to_string(o.primitive_id) + " " + number(o.flight_time_s) +
               " " + oneLine(o.reason) + "\n";
    sendAll(out, reply + "done\n");
  } catch (const std::invalid_argument& e) {
    sendAll(out, "invalid " + oneLine(e.what()) + "\n");
  } catch (const std::exception& e) {
    sendAll(out, "error " + oneLine(e.what()) + "\n");
  }
  std::_Exit(0);
}

/// The helper: single-threaded, one request at a time, each solved in a fresh child.
[[noreturn]] void helperMain(const std::string& path, int fd, pid_t server) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != server) std::_Exit(0);  // the server died before the line above
  std::signal(SIGINT, SIG_IGN);            // a Ctrl-C on the server's terminal is the server's to handle
  prctl(PR_SET_NAME, "mppi-seeding");      // what ps -o comm and top show
  std::FILE* in = fdopen(fd, "r");
  if (!in) std::_Exit(1);
  Request r;
  while (readRequest(in, &r)) {
    std::fflush(nullptr);
    const pid_t self = getpid();
    const pid_t child = fork();
    if (child == 0) solveInChild(path, r, fd, self);
    if (child < 0) {
      sendAll(fd, "error cannot start a solver process: " + std::string(std::strerror(errno)) + "\n");
      continue;
    }
    sendAll(fd, "child " + std::to_string(child) + "\n");  // so that the server can cancel it
    int status = 0;
    while (waitpid(child, &status, 0) < 0 && errno == EINTR) {
    }
    if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0))
      sendAll(fd, "error the solver process died (" +
                      (WIFSIGNALED(status) ? "signal " + std::to_string(WTERMSIG(status))
                                           : "exit " + std::to_string(WEXITSTATUS(status))) +
                      "); the primitives solved before are stored\n");
    r = Request{};
  }
  std::_Exit(0);
}

}  // namespace

SeedingProcess::SeedingProcess(std::string db_path) : path_(std::move(db_path)) {
  int fds[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0)
    throw std::runtime_error(std::string("cannot start the seeding helper: ") + std::strerror(errno));
  const pid_t server = getpid();
  std::fflush(nullptr);
  helper_ = fork();
  if (helper_ < 0) {
    const int e = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    throw std::runtime_error(std::string("cannot start the seeding helper: ") + std::strerror(e));
  }
  if (helper_ == 0) {
    ::close(fds[0]);
    helperMain(path_, fds[1], server);
  }
  ::close(fds[1]);
  socket_ = fds[0];
  replies_ = fdopen(socket_, "r");
  if (!replies_) {
    const int e = errno;
    stop();
    ::close(socket_);
    waitpid(helper_, nullptr, 0);
    throw std::runtime_error(std::string("cannot start the seeding helper: ") + std::strerror(e));
  }
}

SeedingProcess::~SeedingProcess() {
  stop();
  {
    std::lock_guard<std::mutex> lock(call_mutex_);
    if (replies_) std::fclose(replies_);  // closes socket_
    replies_ = nullptr;
  }
  int status = 0;
  while (waitpid(helper_, &status, 0) < 0 && errno == EINTR) {
  }
}

bool SeedingProcess::cancelSolve() {
  // The child is the helper's, of this program's user: a kill ends its solve, the helper answers
  // "the solver process died" and serves the next request. Between the child's exit and seed()
  // forgetting its pid only a reply in flight lies, so the pid cannot have been reused.
  const pid_t child = solving_child_.load();
  return child > 0 && ::kill(child, SIGKILL) == 0;
}

void SeedingProcess::stop() {
  if (helper_ > 0) ::kill(helper_, SIGKILL);  // its solver child follows (PR_SET_PDEATHSIG)
  // Wakes a seed() blocked on the replies whoever still holds the other end; the descriptor
  // stays open (closed by the destructor only), so its number cannot be reused meanwhile.
  ::shutdown(socket_, SHUT_RDWR);
}

std::vector<SeedOutcome> SeedingProcess::seed(const core::Track& track, const SeedParams& params) {
  for (const std::string* text : {&track.name, &params.model})
    if (text->find_first_of("\r\n") != std::string::npos)
      throw std::invalid_argument("a track name or model holds a line break");
  std::lock_guard<std::mutex> lock(call_mutex_);
  if (gone_) throw SeedingHelperGone("the seeding helper is gone; the primitives solved before are stored");
  std::string request = "seed\n" + params.model + "\n" + track.name + "\n" + number(params.tolerance_m) + " " +
                        number(params.time_step_s) + " " + std::to_string(params.solver.nodes_per_segment) + " " +
                        std::to_string(params.solver.max_iterations) + " " + number(params.solver.max_cpu_seconds) +
                        " " + number(params.solver.tolerance) + " " + std::to_string(params.solver.print_level) + " " +
                        number(params.obstacle_clearance_m) + " " + number(params.max_wall_s) + " " +
                        number(params.deadline_unix_s) + " " + number(params.course_tolerance_m) + "\n" +
                        vec(track.start) + "\n" + std::to_string(track.waypoints.size()) + "\n";
  for (const core::Vec3& w : track.waypoints) request += vec(w) + "\n";
  request += std::to_string(track.obstacles.size()) + "\n";
  for (const core::Obstacle& o : track.obstacles)
    request += std::to_string(static_cast<int>(o.shape)) + " " + vec(o.center) + " " + number(o.radius) + " " +
               vec(o.half_size) + " " + number(o.z_min) + " " + number(o.z_max) + "\n";
  sendAll(socket_, request);

  // Every reply is read up to its last line, even past a line that does not parse, so that the
  // next request never reads this one's rest.
  std::vector<SeedOutcome> outcomes;
  std::string line, garbled;
  while (readLine(replies_, &line)) {
    if (line == "done") {
      solving_child_ = 0;
      if (!garbled.empty()) throw std::runtime_error("the seeding helper sent '" + garbled + "'");
      return outcomes;
    }
    if (line.rfind("child ", 0) == 0) {
      solving_child_ = static_cast<pid_t>(std::strtol(line.c_str() + 6, nullptr, 10));
      continue;
    }
    if (line.rfind("invalid ", 0) == 0 || line.rfind("error ", 0) == 0) solving_child_ = 0;
    if (line.rfind("invalid ", 0) == 0) throw std::invalid_argument(line.substr(8));
    if (line.rfind("error ", 0) == 0) throw std::runtime_error(line.substr(6));
    SeedOutcome o;
    int stored = 0, there = 0, used = 0;
    long long id = 0;
    if (std::sscanf(line.c_str(), "outcome %d %d %d %lld %lf %n", &o.triplet, &stored, &there, &id, &o.flight_time_s,
                    &used) < 5) {
      if (garbled.empty()) garbled = line;
      continue;
    }
    o.stored = stored != 0;
    o.already_there = there != 0;
    o.primitive_id = id;
    o.reason = line.substr(static_cast<size_t>(used));
    outcomes.push_back(o);
  }
  solving_child_ = 0;
  gone_ = true;  // the helper is gone (stop(), a kill): no further request can be served
  throw SeedingHelperGone("the seeding helper is gone; the primitives solved before are stored");
}

}  // namespace mppi::db
