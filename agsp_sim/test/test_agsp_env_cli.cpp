#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace {

struct CliRun {
  int status = -1;
  std::string out;
};

CliRun run(const std::string& args) {
  CliRun r;
  const std::string cmd = std::string(AGSP_ENV_BIN) + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

int countLines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace

TEST(AgspEnvCli, InfoReportsTheThesisDimensions) {
  const CliRun four = run("--legs 4 --info");
  ASSERT_EQ(four.status, 0);
  EXPECT_NE(four.out.find("\"obs_dim_per_leg\": 30"), std::string::npos) << four.out;
  EXPECT_NE(four.out.find("\"action_dim_per_leg\": 2"), std::string::npos);
  EXPECT_NE(four.out.find("\"centralized_obs_dim\": 27"), std::string::npos);
  EXPECT_NE(four.out.find("\"dt\": 0.05"), std::string::npos);
  EXPECT_NE(four.out.find("\"frame_skip\": 5"), std::string::npos);
  EXPECT_NE(four.out.find("\"max_steps\": 1000"), std::string::npos);
  EXPECT_NE(four.out.find("\"leg_order\": [45, -45, -135, 135]"), std::string::npos) << four.out;
  EXPECT_NE(four.out.find("\"hip_0\", \"knee_0\", \"hip_1\""), std::string::npos);
  const CliRun eight = run("--legs 8 --info");
  ASSERT_EQ(eight.status, 0);
  EXPECT_NE(eight.out.find("\"obs_dim_per_leg\": 46"), std::string::npos) << eight.out;
  EXPECT_NE(eight.out.find("\"leg_order\": [45, 0, -45, -90, -135, 180, 135, 90]"), std::string::npos);
}

TEST(AgspEnvCli, RolloutPrintsOneRowPerStep) {
  const CliRun r = run("--legs 4 --rollout --steps 25 --seed 3 --policy sine");
  ASSERT_EQ(r.status, 0);
  EXPECT_EQ(r.out.rfind("step,x,y,z,qw,qx,qy,qz,vx,vy,vz,reward,forward,healthy,ctrl,contact,terminated,truncated\n", 0), 0u);
  EXPECT_EQ(countLines(r.out), 26);
  EXPECT_EQ(run("--legs 4 --rollout --steps 25 --seed 3 --policy sine").out, r.out);  // seeded
  EXPECT_NE(run("--legs 4 --rollout --steps 25 --seed 4 --policy sine").out, r.out);
  for (const char* p : {"zero", "random", "constant:0.3"}) {
    const CliRun q = run(std::string("--legs 8 --rollout --steps 5 --seed 1 --policy ") + p);
    EXPECT_EQ(q.status, 0) << p;
    EXPECT_EQ(countLines(q.out), 6) << p;
  }
}

TEST(AgspEnvCli, WritesModelFiles) {
  const std::string mjcf = testing::TempDir() + "agsp_cli_ant.xml";
  const std::string urdf = testing::TempDir() + "agsp_cli_ant.urdf";
  ASSERT_EQ(run("--legs 6 --rollout --steps 1 --policy zero --no-reset-noise --mjcf-out " + mjcf +
                " --urdf-out " + urdf).status, 0);
  std::stringstream a, b;
  a << std::ifstream(mjcf).rdbuf();
  b << std::ifstream(urdf).rdbuf();
  EXPECT_NE(a.str().find("<mujoco model=\"ant6\">"), std::string::npos);
  EXPECT_NE(b.str().find("<robot name=\"ant6\">"), std::string::npos);
}

TEST(AgspEnvCli, BadArgumentsFailWithNonZeroExit) {
  for (const char* args : {"--legs 5 --info", "--legs 2 --info", "--legs 4 --rollout --steps 0",
                           "--legs 4 --rollout --steps 10 --policy dance", "--legs 4 --rollout --steps -3",
                           "--legs four --info", "--legs 4 --bogus", "--legs 4",
                           "--legs 4 --rollout --policy constant:x"}) {
    const CliRun r = run(args);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_TRUE(r.out.empty()) << args;
  }
}
