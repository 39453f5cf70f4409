// strict command-line values (tools/cli/strict_values.h) and usage exit codes
#include "tools/cli/strict_values.h"

#include <gtest/gtest.h>

#include <CLI/CLI.hpp>

#include "tests/reliability/test_support.h"
#include "tests/tools/test_util.h"
#include "tools/cli/cli.h"

namespace vild::cli {
namespace {

TEST(StrictValues, IntegerTextIsCheckedBeforeConversion) {
  EXPECT_EQ(check_integer_text("3000", 0, 1000000000000), "");
  EXPECT_EQ(check_integer_text("+7", 0, 10), "");
  EXPECT_EQ(check_integer_text("99999999999999999999", 0, 1000000000000),
            "99999999999999999999 is out of range; accepted: 0 to 1000000000000");
  EXPECT_EQ(check_integer_text("9223372036854775808", 0, INT64_MAX),
            "9223372036854775808 is out of range; accepted: 0 to 9223372036854775807");
  EXPECT_EQ(check_integer_text("-1", 0, INT64_MAX),
            "-1 is out of range; accepted: 0 to 9223372036854775807");
  EXPECT_EQ(check_integer_text("100000000", 1, 4096),
            "100000000 is out of range; accepted: 1 to 4096");
  EXPECT_NE(check_integer_text("1e3", 0, 10), "");
  EXPECT_NE(check_integer_text("", 0, 10), "");
  EXPECT_NE(check_integer_text("12abc", 0, 100), "");
}

TEST(StrictValues, AppliedToRegisteredOptions) {
  CLI::App app;
  int64_t steps = 0;
  uint64_t seed = 1;
  int envs = 1;
  app.add_option("--steps", steps)->check(CLI::NonNegativeNumber);
  app.add_option("--seed", seed);
  app.add_option("--num-envs", envs)->check(CLI::PositiveNumber);
  apply_strict_values(app);
  auto parse = [&](std::vector<std::string> a) -> std::string {
    std::reverse(a.begin(), a.end());
    try {
      app.parse(a);
      return "";
    } catch (const CLI::ParseError& e) {
      return e.what();
    }
  };
  EXPECT_EQ(parse({"--steps", "5"}), "");
  EXPECT_EQ(steps, 5);
  const std::string big = parse({"--steps", "99999999999999999999"});
  EXPECT_NE(big.find("accepted: 0 to 1000000000000"), std::string::npos) << big;
  EXPECT_LT(big.size(), 200u) << "no 300-digit bound: " << big;
  EXPECT_NE(parse({"--seed", "-1"}).find("accepted: 0 to 9223372036854775807"), std::string::npos);
  EXPECT_NE(parse({"--seed", "18446744073709551616"}).find("out of range"), std::string::npos);
  const std::string zero = parse({"--num-envs", "0"});
  EXPECT_NE(zero.find("accepted: 1 to 4096"), std::string::npos) << zero;
  EXPECT_LT(zero.size(), 200u) << zero;
}

TEST(StrictValues, OptionFilesNameFileLineAndKey) {
  const std::string dir = test::fresh_dir("toml");
  CLI::App app;
  int64_t steps = 0;
  std::string env;
  app.add_option("--steps", steps);
  app.add_option("--env", env);
  app.add_option("--sac.batch-size", steps);
  const std::string ok = dir + "/ok.toml";
  test::spit(ok, "# comment\nenv=\"Pendulum-v0\"\nsteps = 3000\n[sac]\nbatch-size=64\n");
  EXPECT_NO_THROW(check_option_file(ok, &app, "--config"));
  const std::string bad = dir + "/bad.toml";
  test::spit(bad, "env=\"Pendulum-v0\"\nsteps = [3000\n");
  try {
    check_option_file(bad, &app, "--config");
    FAIL();
  } catch (const UsageError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(bad + ":2:"), std::string::npos) << m;
    EXPECT_NE(m.find("key 'steps'"), std::string::npos) << m;
  }
  test::spit(bad, "env=\"Pendulum-v0\"\nthis line is not toml\n");
  EXPECT_THROW(check_option_file(bad, &app, "--config"), UsageError);
  test::spit(bad, "env=\"Pendulum-v0\"\n\nstepz = 4\n");
  try {
    check_option_file(bad, &app, "--config");
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ":3: key 'stepz' is not an option"),
              std::string::npos)
        << e.what();
  }
  try {
    check_option_file(dir, &app, "--config");
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(check_option_file(dir + "/missing.toml", &app, "--config"), UsageError);
}

// the vild program: usage errors exit 2 with the range in plain numbers; nothing runs
TEST(StrictValues, VildRejectsBadValuesWithExitCode2) {
  const std::string dir = test::fresh_dir("cli");
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {"--steps 99999999999999999999", "accepted: 0 to 1000000000000"},
      {"--steps 9223372036854775808", "accepted: 0 to 1000000000000"},
      {"--seed -1", "accepted: 0 to 9223372036854775807"},
      {"--seed 18446744073709551616", "accepted: 0 to 9223372036854775807"},
      {"--num-envs 100000000", "accepted: 1 to 4096"},
      {"--sac.batch-size 0", "accepted: 1 to 1000000"},
      {"--demos x.h5", "applies to an imitation --method"},
      {"--is full", "applies to --method vild"},
      {"--algo ppo --sac.batch-size 64", "--sac.batch-size applies to --algo sac only"},
      {"--config " + dir, "not a regular file"},
  };
  for (const auto& c : cases) {
    const auto r =
        test::run_vild("train --env Pendulum-v0 --quiet --out " + dir + "/run " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_LT(r.output.size(), 400u) << c.args << "\n" << r.output;
  }
  const std::string toml = dir + "/bad.toml";
  test::spit(toml, "env = \"Pendulum-v0\"\nsteps = 30 00\n");
  const auto r = test::run_vild("train --quiet --out " + dir + "/run2 --config " + toml);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(toml + ":2: key 'steps'"), std::string::npos) << r.output;
  // a --config file's options that do not apply are errors naming the file, line and key, as on
  // the command line; a TOML section is the options' prefix; a run's own config.toml (every option
  // listed, the others at their defaults) stays usable
  struct FileCase {
    std::string text, expect;
  };
  const std::vector<FileCase> file_cases = {
      {"algo = \"ppo\"\n\n[sac]\ntau = 0.1\n", ":5: key 'sac.tau' applies to --algo sac only"},
      {"algo = \"ppo\"\nis = \"full\"\n", ":3: key 'is' applies to --method vild only"},
      {"algo = \"sac\"\nsac.batch-size = 32\nppo.epochs = 3\n",
       ":4: key 'ppo.epochs' applies to --algo ppo only"},
  };
  for (const auto& c : file_cases) {
    test::spit(toml, "env = \"Pendulum-v0\"\n" + c.text);
    const auto f = test::run_vild("train --quiet --out " + dir + "/run3 --config " + toml);
    EXPECT_EQ(f.exit_code, 2) << c.text << "\n" << f.output;
    EXPECT_NE(f.output.find(toml + c.expect), std::string::npos) << c.text << "\n" << f.output;
  }
  test::spit(toml,
             "env = \"Pendulum-v0\"\nsteps = 40\neval-every = 20\n\n[sac]\nrandom-steps = 20\ntau "
             "= 0.25\n");
  const auto ok = test::run_vild("train --quiet --out " + dir + "/run4 --config " + toml);
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const std::string written = test::slurp(dir + "/run4/config.toml");
  EXPECT_NE(written.find("sac.tau=0.25"), std::string::npos) << written;
  EXPECT_NE(written.find("ppo.epochs="), std::string::npos) << "config.toml lists every option";
  const auto again =
      test::run_vild("train --quiet --out " + dir + "/run5 --config " + dir + "/run4/config.toml");
  EXPECT_EQ(again.exit_code, 0) << again.output;
  const auto unknown = test::run_vild("train --env Pendulum-v0 --no-such-flag 3");
  EXPECT_EQ(unknown.exit_code, 2) << unknown.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/run"))
      << "a rejected command must not create its run directory";
}

}  // namespace
}  // namespace vild::cli
