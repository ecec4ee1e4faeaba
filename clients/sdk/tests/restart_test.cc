// The SDK when its target server restarts under the same id (kill -9, a new process): the
// first process, a child of this test, takes the request and dies with it unanswered; the
// second, which never saw the job, must get it again from the waiting client.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "modeshaper/sdk/client.h"
#include "scripted_server.h"

namespace {

using namespace std::chrono_literals;
using namespace scripted;
namespace sdk = modeshaper::sdk;

// Kills the first server's process whatever the test's outcome.
struct Child {
  pid_t pid = -1;
  void Kill() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
      pid = -1;
    }
  }
  ~Child() { Kill(); }
};

// The first server: run by the test below in a child process of its own (this binary again,
// so that it never inherits another test's Fast DDS threads through a fork), told its domain
// and the pipe to report on by the environment. It takes one request and holds it unanswered
// until it is killed.
TEST(RestartHelper, DISABLED_FirstServer) {
  const char* arg = std::getenv("MODESHAPER_SDK_TEST_FIRST_SERVER");
  if (arg == nullptr) GTEST_SKIP() << "runs only as the restart test's first server";
  int domain = 0, fd = -1;
  ASSERT_EQ(std::sscanf(arg, "%d:%d", &domain, &fd), 2);
  Script script;
  std::string error;
  if (Start(&script, "restarting", domain, &error) == nullptr) _exit(2);
  if (!WaitFor([&] { return script.Waiting() > 0; }, 60s)) _exit(3);
  const char took = 'r';
  if (write(fd, &took, 1) != 1) _exit(4);
  for (;;) pause();
}

TEST(Restart, AJobWaitingOnARestartedServerIsResubmittedToTheNewProcess) {
  const int domain = Domain();
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  // Everything the child needs is built before the fork (only exec runs after it).
  std::vector<std::string> env_text;
  for (char** e = environ; *e != nullptr; ++e) env_text.emplace_back(*e);
  env_text.push_back("MODESHAPER_SDK_TEST_FIRST_SERVER=" + std::to_string(domain) + ":" + std::to_string(ready[1]));
  std::vector<char*> envp;
  for (auto& e : env_text) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string name = "sdk_tests", all = "--gtest_also_run_disabled_tests",
              filter = "--gtest_filter=RestartHelper.DISABLED_FirstServer";
  char* argv[] = {name.data(), all.data(), filter.data(), nullptr};
  Child first;
  first.pid = fork();
  ASSERT_GE(first.pid, 0);
  if (first.pid == 0) {
    close(ready[0]);
    execve("/proc/self/exe", argv, envp.data());
    _exit(127);
  }
  close(ready[1]);

  sdk::ClientOptions options;
  options.client_id = "restart-test";
  options.domain = domain;
  sdk::Client client(options);
  ASSERT_TRUE(client.WaitForServers(1, 20s));
  const std::string job = R"({"kind":"simulate","spec":{"duration":1.0}})";
  sdk::SubmitOptions submit;
  submit.target = "restarting";
  submit.job_id = sdk::NewJobId();
  // One attempt of 60 s: without the restart rule the client waits it out (the restarted
  // server never hears of the job) and returns "timeout".
  auto run = std::async(std::launch::async, [&] { return client.Run(job, submit, 60s, 1); });

  pollfd took{ready[0], POLLIN, 0};
  ASSERT_EQ(poll(&took, 1, 20000), 1) << "the first server never got the request";
  char c = 0;
  ASSERT_EQ(read(ready[0], &c, 1), 1) << "the first server exited before it got the request";
  first.Kill();
  Script script;
  std::string error;
  msb_server* second = Start(&script, "restarting", domain, &error);
  ASSERT_NE(second, nullptr) << error;
  const Seen again = script.Next();  // within 10 s
  EXPECT_TRUE(std::equal(again.id.begin(), again.id.end(), submit.job_id->begin()));
  EXPECT_EQ(again.job_json, job);
  ASSERT_EQ(Answer(second, again, options.client_id, R"({"status":"ok"})", &again.identity), 0);
  const sdk::Outcome o = run.get();
  EXPECT_TRUE(o.ok) << o.error_code << ": " << o.error_message;
  EXPECT_EQ(o.result_json, R"({"status":"ok"})");
  EXPECT_EQ(script.Waiting(), 0u) << "resubmitted more than once";
  msb_server_free(second);
  close(ready[0]);
}

}  // namespace
