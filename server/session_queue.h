// A session's serial executor: its tasks run one at a time, in the order
// they were posted, on the compute pool — or, when nothing else holds the
// session, right away on the thread that asks (DESIGN.md §7: an update read
// by an I/O thread then runs there, with no hand-off to the pool and back).
// Different sessions' tasks run in parallel; the engine takes no locks.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <vector>

namespace sigmad::server {

// Runs a task on some thread of a pool, later (no order promised).
using TaskSpawner = std::function<void(std::function<void()>)>;

class SessionQueue : public std::enable_shared_from_this<SessionQueue> {
 public:
  using Task = std::function<void()>;

  explicit SessionQueue(TaskSpawner spawn) : spawn_(std::move(spawn)) {}
  // A queue whose every task runs on the thread that posts it (a session
  // used by one thread: replays, tools, tests).
  static std::shared_ptr<SessionQueue> Inline();
  SessionQueue(const SessionQueue&) = delete;
  SessionQueue& operator=(const SessionQueue&) = delete;

  // Runs `task` on the pool after every task posted before it.
  void Post(Task task);
  // Runs `task` on the calling thread, before returning, when no task of
  // the session is running or waiting; else as Post. The tasks posted while
  // it runs go to the pool afterwards, so the caller is held by one task.
  void RunHereOrPost(Task task);

 private:
  // Runs the tasks waiting now, in order; spawns itself again for those
  // posted meanwhile (one session cannot keep a pool thread forever), or
  // lets go of the session.
  void Drain();
  void ReleaseOrSpawn();
  // Spawns Drain. A drain the pool destroys without running it (a stopped
  // pool: the daemon is going away) drops the tasks waiting then, which
  // hold the session and through it this queue: kept, they would keep each
  // other, and their callers' replies, alive for good.
  void SpawnDrain();
  void Abandon();
  static void RunGuarded(Task& task);

  TaskSpawner spawn_;
  std::mutex mutex_;
  std::vector<Task> waiting_;  // empty, unallocated, while idle
  bool busy_ = false;          // a task runs or is about to
};

}  // namespace sigmad::server
