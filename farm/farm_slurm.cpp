#include "farm/farm_slurm.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace projmark {

namespace {

std::string trim(const std::string& s) {
  std::size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  std::size_t e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

std::string joinIds(const std::vector<std::string>& ids) {
  std::string s;
  for (const std::string& id : ids) {
    if (!s.empty()) s += ',';
    s += id;
  }
  return s;
}

// "123_4" -> {"123", 4}; "123" -> {"123", nullopt}; pending ranges such as
// "123_[5-7]" are expanded by the callers asking squeue for one row per task.
void splitArrayId(const std::string& id, JobStatus& st) {
  std::size_t u = id.find('_');
  if (u == std::string::npos) {
    st.jobId = id;
    return;
  }
  st.jobId = id.substr(0, u);
  std::string task = id.substr(u + 1);
  if (!task.empty() && task.find_first_not_of("0123456789") == std::string::npos)
    st.arrayTask = std::stoi(task);
}

}  // namespace

ProcessResult PosixProcessRunner::run(const std::vector<std::string>& argv) {
  if (argv.empty()) throw std::invalid_argument("PosixProcessRunner: empty argv");
  int outPipe[2], errPipe[2];
  if (::pipe2(outPipe, O_CLOEXEC) != 0)
    throw std::runtime_error("pipe: " + std::string(std::strerror(errno)));
  if (::pipe2(errPipe, O_CLOEXEC) != 0) {
    ::close(outPipe[0]);
    ::close(outPipe[1]);
    throw std::runtime_error("pipe: " + std::string(std::strerror(errno)));
  }
  std::vector<char*> cargv;
  for (const std::string& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    ::dup2(outPipe[1], STDOUT_FILENO);
    ::dup2(errPipe[1], STDERR_FILENO);
    int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
    ::execvp(cargv[0], cargv.data());
    const char* msg = "cannot run program\n";
    ssize_t ignored = ::write(STDERR_FILENO, msg, std::strlen(msg));
    (void)ignored;
    ::_exit(127);
  }
  ::close(outPipe[1]);
  ::close(errPipe[1]);
  // Read both pipes without deadlocking on a full one.
  ProcessResult r;
  pollfd fds[2] = {{outPipe[0], POLLIN, 0}, {errPipe[0], POLLIN, 0}};
  int open = 2;
  char buf[4096];
  while (open > 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
      if (n > 0) {
        (i == 0 ? r.out : r.err).append(buf, static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open;
      }
    }
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

std::string shellQuote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                        "0123456789_-+=./:,@%") == std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

std::string batchScript(const BatchJob& job) {
  std::ostringstream s;
  s << "#!/bin/sh\n";
  if (!job.name.empty()) s << "#SBATCH --job-name=" << job.name << "\n";
  if (!job.array.empty()) s << "#SBATCH --array=" << job.array << "\n";
  if (!job.partition.empty()) s << "#SBATCH --partition=" << job.partition << "\n";
  if (!job.time.empty()) s << "#SBATCH --time=" << job.time << "\n";
  if (!job.mem.empty()) s << "#SBATCH --mem=" << job.mem << "\n";
  s << "#SBATCH --nodes=1\n#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=" << job.cpus << "\n";
  // Without --requeue Slurm still requeues after a node failure on some
  // clusters (JobRequeue=1); say it either way so the script means one thing.
  s << (job.requeue ? "#SBATCH --requeue\n" : "#SBATCH --no-requeue\n");
  if (!job.output.empty()) {
    s << "#SBATCH --output=" << job.output.string() << "\n";
    // A requeued task reruns with the same output file: keep the first log.
    s << "#SBATCH --open-mode=append\n";
  }
  if (!job.workdir.empty()) s << "#SBATCH --chdir=" << job.workdir.string() << "\n";
  s << "set -eu\n";
  for (const std::string& c : job.commands) s << c << "\n";
  return s.str();
}

JobState parseJobState(const std::string& slurmState) {
  // sacct prints e.g. "CANCELLED by 0"; the first word is the state.
  std::string w = trim(slurmState);
  w = w.substr(0, w.find(' '));
  if (w == "PENDING" || w == "REQUEUED" || w == "REQUEUE_HOLD" || w == "REQUEUE_FED" ||
      w == "CONFIGURING" || w == "RESV_DEL_HOLD" || w == "SUSPENDED")
    return JobState::Pending;
  if (w == "RUNNING" || w == "COMPLETING" || w == "STAGE_OUT" || w == "RESIZING" ||
      w == "SIGNALING")
    return JobState::Running;
  if (w == "COMPLETED") return JobState::Completed;
  if (w == "CANCELLED" || w == "REVOKED") return JobState::Cancelled;
  if (w == "FAILED" || w == "TIMEOUT" || w == "NODE_FAIL" || w == "OUT_OF_MEMORY" ||
      w == "BOOT_FAIL" || w == "DEADLINE" || w == "PREEMPTED" || w == "SPECIAL_EXIT")
    return JobState::Failed;
  return JobState::Unknown;
}

std::vector<std::string> SlurmClient::sbatchArgv(const BatchJob& job,
                                                 const std::filesystem::path& script) {
  std::vector<std::string> argv = {"sbatch", "--parsable"};
  if (!job.afterOk.empty()) {
    std::string dep = "--dependency=afterok";
    for (const std::string& id : job.afterOk) dep += ":" + id;
    argv.push_back(dep);
    if (job.killInvalidDependency) argv.push_back("--kill-on-invalid-dep=yes");
  }
  argv.push_back(script.string());
  return argv;
}

std::string SlurmClient::parseSubmitOutput(const std::string& out) {
  // --parsable prints "ID" or "ID;CLUSTER"; sbatch may print warnings before it.
  std::string last;
  for (const std::string& line : split(out, '\n'))
    if (!trim(line).empty()) last = trim(line);
  std::string id = last.substr(0, last.find(';'));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch printed no job id (output: '" + trim(out) + "')");
  return id;
}

std::string SlurmClient::submit(const BatchJob& job, const std::filesystem::path& script) {
  std::vector<std::string> argv = sbatchArgv(job, script);
  ProcessResult r = runner_->run(argv);
  if (r.exitCode != 0)
    throw std::runtime_error("sbatch failed for " + script.string() + " (exit " +
                             std::to_string(r.exitCode) + "): " + trim(r.err + r.out));
  return parseSubmitOutput(r.out);
}

std::vector<std::string> SlurmClient::squeueArgv(const std::vector<std::string>& jobIds) {
  // --states=all also lists jobs that ended recently (kept for MinJobAge);
  // --array gives one row per array task; %i is "JOB_TASK" for array tasks.
  return {"squeue",        "--noheader", "--array", "--states=all", "--jobs=" + joinIds(jobIds),
          "--format=%i|%T"};
}

std::vector<JobStatus> SlurmClient::parseQueueOutput(const std::string& out) {
  std::vector<JobStatus> rows;
  for (const std::string& raw : split(out, '\n')) {
    std::string line = trim(raw);
    if (line.empty()) continue;
    std::vector<std::string> f = split(line, '|');
    if (f.size() < 2) continue;
    JobStatus st;
    splitArrayId(trim(f[0]), st);
    st.slurmState = trim(f[1]);
    st.state = parseJobState(st.slurmState);
    rows.push_back(st);
  }
  return rows;
}

std::vector<JobStatus> SlurmClient::queue(const std::vector<std::string>& jobIds) {
  if (jobIds.empty()) return {};
  ProcessResult r = runner_->run(squeueArgv(jobIds));
  // squeue exits 1 when none of the ids is known any more; that is "no rows".
  if (r.exitCode != 0) return {};
  return parseQueueOutput(r.out);
}

std::vector<std::string> SlurmClient::sacctArgv(const std::vector<std::string>& jobIds) {
  return {"sacct",
          "--noheader",
          "--parsable2",
          "--allocations",
          "--jobs=" + joinIds(jobIds),
          "--format=JobID,State,Elapsed"};
}

std::vector<JobStatus> SlurmClient::parseAccountingOutput(const std::string& out) {
  std::vector<JobStatus> rows;
  for (const std::string& raw : split(out, '\n')) {
    std::string line = trim(raw);
    if (line.empty()) continue;
    std::vector<std::string> f = split(line, '|');
    if (f.size() < 3) continue;
    JobStatus st;
    splitArrayId(trim(f[0]), st);
    st.slurmState = trim(f[1]);
    st.state = parseJobState(st.slurmState);
    st.elapsed = trim(f[2]);
    rows.push_back(st);
  }
  return rows;
}

std::vector<JobStatus> SlurmClient::accounting(const std::vector<std::string>& jobIds) {
  if (jobIds.empty()) return {};
  ProcessResult r = runner_->run(sacctArgv(jobIds));
  if (r.exitCode != 0) return {};  // no accounting storage on this cluster
  return parseAccountingOutput(r.out);
}

void SlurmClient::cancel(const std::vector<std::string>& ids) {
  if (ids.empty()) return;
  std::vector<std::string> argv = {"scancel"};
  argv.insert(argv.end(), ids.begin(), ids.end());
  ProcessResult r = runner_->run(argv);
  if (r.exitCode != 0)
    throw std::runtime_error("scancel " + joinIds(ids) + " failed: " + trim(r.err + r.out));
}

}  // namespace projmark
