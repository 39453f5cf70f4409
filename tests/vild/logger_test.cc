#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "vild/error.h"
#include "vild/logger.h"
#include "vild/run_dir.h"

namespace vild {
namespace {

std::string temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("vild_test_" + name + "_" +
                                                           std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

TEST(CsvLogger, WritesAppendsAndTruncates) {
  const std::string dir = temp_dir("csv");
  const std::string path = dir + "/progress.csv";
  {
    CsvLogger log(path, {"step", "value"}, false);
    log.write({0, 1.5});
    log.write({10, std::nan("")});
    EXPECT_THROW(log.write({1}), Error);
  }
  {
    CsvLogger log(path, {"step", "value"}, true);
    log.write({20, -3});
  }
  EXPECT_EQ(read_text_file(path), "step,value\n0,1.5\n10,\n20,-3\n");
  EXPECT_THROW(CsvLogger(path, {"step", "other"}, true), Error);
  EXPECT_THROW(CsvLogger(path, {"step"}, true), Error);  // columns dropped: refused
  EXPECT_THROW(CsvLogger(path, {"step", "valu", "x"}, true), Error);
  EXPECT_EQ(read_text_file(path), "step,value\n0,1.5\n10,\n20,-3\n");  // refusals change nothing
  CsvLogger::truncate_after(path, 10);
  EXPECT_EQ(read_text_file(path), "step,value\n0,1.5\n10,\n");
  // a file written before two columns were added at the end: the new header, empty fields
  {
    CsvLogger log(path, {"step", "value", "time/a_ms", "time/b_ms"}, true);
    log.write({30, 2, 0.5, 0.25});
  }
  EXPECT_EQ(read_text_file(path), "step,value,time/a_ms,time/b_ms\n0,1.5,,\n10,,,\n30,2,0.5,0.25\n");
}

TEST(RunDir, CreatesLayoutAndWritesAtomically) {
  const std::string dir = temp_dir("run");
  RunDir rd{dir + "/a/b"};
  rd.create();
  EXPECT_TRUE(std::filesystem::is_directory(rd.checkpoints()));
  atomic_write_file(rd.summary_json(), "{}");
  EXPECT_EQ(read_text_file(rd.summary_json()), "{}");
  EXPECT_FALSE(file_exists(rd.summary_json() + ".tmp"));
  std::ofstream(dir + "/file") << "x";
  EXPECT_THROW(RunDir{dir + "/file"}.create(), Error);
}

TEST(Format, Duration) {
  EXPECT_EQ(format_duration(5), "5s");
  EXPECT_EQ(format_duration(125), "2m05s");
  EXPECT_EQ(format_duration(3720), "1h02m");
}

}  // namespace
}  // namespace vild
