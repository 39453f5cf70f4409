// tests for vild/hdf5_file.{h,cc}: the HDF5 layer under the demonstration files (datasets,
// scalar strings, root attributes, and the errors for files it cannot read or write).
#include "vild/hdf5_file.h"
#include "vild/hdf5_probe.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/vild/demo_test_util.h"
#include "vild/error.h"

namespace vild {
namespace {

using namespace demo_test;  // NOLINT(google-build-using-namespace)

TEST_F(DemoTest, Hdf5WriteReadRoundTrip) {
  const std::string file = path("round.h5");
  const std::vector<float> m = {1.5f, -2.0f, 3.25f, 0.0f, 1e-3f, -7.0f};
  const std::vector<int32_t> v = {0, 1, -5};
  const int64_t big = (int64_t{1} << 53) + 1;  // not a double
  {
    hdf5::WriteFile w(file);
    w.write_f32("matrix", {2, 3}, m.data());
    w.write_i32("vector", {3}, v.data());
    w.attr_string("name", "Toy-v0 \xc3\xa9");
    w.attr_f64("level", 0.1);
    w.attr_i64("seed", big);
    w.close();
  }
  EXPECT_TRUE(hdf5::is_hdf5_file(file));
  const hdf5::ReadFile r(file);
  EXPECT_EQ(r.path(), file);
  EXPECT_TRUE(r.has("matrix"));
  EXPECT_FALSE(r.has("missing"));
  EXPECT_EQ(r.keys(), "matrix, vector");
  const hdf5::NumericArray a = r.read_numeric("matrix");
  EXPECT_EQ(a.dims, (std::vector<uint64_t>{2, 3}));
  ASSERT_EQ(a.values.size(), 6u);
  for (size_t i = 0; i < m.size(); ++i) EXPECT_EQ(a.values[i], static_cast<double>(m[i])) << i;
  const hdf5::NumericArray b = r.read_numeric("vector");
  EXPECT_EQ(b.dims, (std::vector<uint64_t>{3}));
  EXPECT_EQ(b.values, (std::vector<double>{0, 1, -5}));
  EXPECT_EQ(hdf5::shape_string(a.dims), "[2, 3]");

  std::string name;
  double level = 0;
  int64_t seed = 0;
  EXPECT_TRUE(r.attr_string("name", &name));
  EXPECT_EQ(name, "Toy-v0 \xc3\xa9");
  EXPECT_TRUE(r.attr_double("level", &level));
  EXPECT_EQ(level, 0.1);
  EXPECT_TRUE(r.attr_int64("seed", &seed));
  EXPECT_EQ(seed, big);
  // absent attributes: false, the output untouched
  std::string untouched = "keep";
  EXPECT_FALSE(r.attr_string("absent", &untouched));
  EXPECT_EQ(untouched, "keep");
  EXPECT_FALSE(r.attr_double("absent", &level));
  EXPECT_FALSE(r.attr_int64("absent", &seed));
}

TEST_F(DemoTest, Hdf5AttributeConversions) {
  const std::string file = path("attrs.h5");
  {
    hdf5::WriteFile w(file);
    w.attr_string("number_text", "12.75");
    w.attr_string("word", "abc");
    w.attr_f64("float", 3.9);
    w.attr_i64("int", -4);
    w.close();
  }
  const hdf5::ReadFile r(file);
  double x = 0;
  int64_t n = 0;
  std::string s;
  EXPECT_TRUE(r.attr_double("number_text", &x));
  EXPECT_EQ(x, 12.75);
  EXPECT_TRUE(r.attr_int64("float", &n));  // a float attribute is truncated
  EXPECT_EQ(n, 3);
  EXPECT_TRUE(r.attr_double("int", &x));
  EXPECT_EQ(x, -4.0);
  expect_error([&] { r.attr_double("word", &x); },
               {"attrs.h5", "attribute 'word'", "not a readable scalar number"});
  expect_error([&] { r.attr_int64("word", &n); }, {"attribute 'word'", "scalar number"});
  expect_error([&] { r.attr_string("float", &s); },
               {"attrs.h5", "attribute 'float'", "not a readable scalar string"});
}

TEST_F(DemoTest, Hdf5ReadErrors) {
  // a dataset of strings is not numeric; a scalar string reads as one
  RawFile raw = raw_from(make_data({2}));
  write_raw(path("raw.h5"), raw);
  const hdf5::ReadFile r(path("raw.h5"));
  std::string text;
  EXPECT_TRUE(r.read_string("expert_source_path", &text));
  EXPECT_EQ(text, raw.source_path);
  EXPECT_FALSE(r.read_string("expert_masks", &text));  // numeric, not a string
  EXPECT_FALSE(r.read_string("absent", &text));
  expect_error([&] { r.read_numeric("expert_source_path"); },
               {"raw.h5", "'expert_source_path' has type string", "expected a numeric"});
  expect_error([&] { r.read_numeric("absent"); },
               {"raw.h5", "cannot open 'absent' as a dataset", hdf5::kRecreateHint});

  std::ofstream(path("text.h5")) << "not hdf5";
  EXPECT_FALSE(hdf5::is_hdf5_file(path("text.h5")));
  EXPECT_FALSE(hdf5::is_hdf5_file(path("missing.h5")));
  expect_error([&] { hdf5::ReadFile bad(path("text.h5")); },
               {"text.h5", "cannot open the HDF5 file", hdf5::kRecreateHint});
}

TEST_F(DemoTest, Hdf5WriteErrors) {
  expect_error([&] { hdf5::WriteFile w(path("no/such/dir/x.h5")); },
               {"no/such/dir/x.h5", "cannot create the HDF5 file", "writable"});
  hdf5::WriteFile w(path("twice.h5"));
  const float x = 1.0f;
  w.write_f32("a", {1}, &x);
  expect_error([&] { w.write_f32("a", {1}, &x); },
               {"twice.h5", "cannot write dataset 'a'", "disk space"});
  w.attr_i64("seed", 1);
  expect_error([&] { w.attr_i64("seed", 2); }, {"twice.h5", "cannot write attribute 'seed'"});
  w.close();
  EXPECT_TRUE(hdf5::is_hdf5_file(path("twice.h5")));
}

// the file's bytes, and writing them back
std::string file_bytes(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
void put_bytes(const std::string& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
}
std::string le64(uint64_t v) {
  std::string b(8, '\0');
  for (int i = 0; i < 8; ++i) b[static_cast<size_t>(i)] = static_cast<char>(v >> (8 * i));
  return b;
}

TEST_F(DemoTest, Hdf5CorruptShapeIsAnErrorNotAnAllocation) {
  // a dataspace claiming 2^40 rows: libhdf5 opens the dataset; the values would need 24 TiB
  RawFile raw = raw_from(make_data({7}));
  write_raw(path("shape.h5"), raw);
  std::string b = file_bytes(path("shape.h5"));
  const std::string dims = le64(7) + le64(3);  // expert_states [7, 3] in its dataspace message
  const size_t at = b.find(dims);
  ASSERT_NE(at, std::string::npos);
  b.replace(at, 8, le64(uint64_t{1} << 40));
  put_bytes(path("shape.h5"), b);
  const hdf5::ReadFile r(path("shape.h5"));
  expect_error(
      [&] { r.read_numeric("expert_states"); },
      {"shape.h5", "'expert_states' declares the shape [1099511627776, 3]", "can hold", "corrupt"});
}

TEST_F(DemoTest, Hdf5VariableLengthStringHeapIsCheckedBeforeReading) {
  RawFile raw = raw_from(make_data({2}));
  raw.vlen_source_path = true;
  write_raw(path("vlen.h5"), raw);
  {
    const hdf5::ReadFile r(path("vlen.h5"));
    std::string text;
    EXPECT_TRUE(r.read_string("expert_source_path", &text));
    EXPECT_EQ(text, raw.source_path);
  }
  const std::string good = file_bytes(path("vlen.h5"));
  const size_t heap = good.find("GCOL");
  ASSERT_NE(heap, std::string::npos);
  // collection header: "GCOL", version, 3 reserved, 8-byte size; object 1: 2-byte index,
  // 2-byte refcount, 4 reserved, 8-byte size, data; then the free-space object (index 0)
  const size_t object = heap + 16;
  ASSERT_EQ(good[object], 1);
  const uint64_t length = raw.source_path.size();
  ASSERT_EQ(good.substr(object + 8, 8), le64(length));
  auto corrupt = [&](size_t at, const std::string& bytes, const std::vector<std::string>& parts) {
    std::string b = good;
    b.replace(at, bytes.size(), bytes);
    put_bytes(path("vlen.h5"), b);
    const hdf5::ReadFile r(path("vlen.h5"));
    std::string text;
    std::vector<std::string> all = {"vlen.h5", "cannot read the string 'expert_source_path'"};
    all.insert(all.end(), parts.begin(), parts.end());
    expect_error([&] { r.read_string("expert_source_path", &text); }, all);
  };
  // an object size past the collection (libhdf5 read past its buffer: SIGSEGV in H5HG_read)
  corrupt(object + 8, le64(~uint64_t{0} >> 8), {"heap object 1", "do not fit in the collection"});
  // a zero-sized free-space object (libhdf5 looped forever decoding the collection)
  const size_t free_space = object + 16 + ((length + 7) & ~size_t{7});
  ASSERT_EQ(good[free_space], 0);
  corrupt(free_space + 8, le64(0), {"heap object 0", "claims 0 bytes"});
  // a collection larger than the file, a heap address outside it, a missing object index
  corrupt(heap + 8, le64(1 << 30), {"heap collection claims 1073741824 bytes"});
  corrupt(heap, "GCOX", {"does not point at a heap collection"});
  corrupt(object, std::string("\x05\x00", 2), {"heap object 1 is not in its collection"});
  // a string longer than its object: the element (4-byte length, heap address, index)
  std::string element(4, '\0');
  for (int i = 0; i < 4; ++i)
    element[static_cast<size_t>(i)] = static_cast<char>(length >> (8 * i));
  element += le64(heap);
  const size_t at = good.find(element);
  ASSERT_NE(at, std::string::npos);
  corrupt(at, std::string(1, static_cast<char>(length + 9)),
          {"length " + std::to_string(length + 9), "exceeds its heap object's"});
}

TEST(Hdf5SurviveInChild, ACrashOrHangInTheChildBecomesAnError) {
  const std::string file = "some/file.h5";
  // a crash: the message names the file and the signal
  try {
    hdf5::survive_in_child(file, [] { ::raise(SIGSEGV); });
    ADD_FAILURE() << "no error for a crashing read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("some/file.h5: libhdf5 crashed reading the file"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("Segmentation fault"), std::string::npos) << e.what();
  }
  // a hang: killed at the timeout
  const auto t0 = std::chrono::steady_clock::now();
  try {
    hdf5::survive_in_child(
        file, [] { ::pause(); }, 1);
    ADD_FAILURE() << "no error for a read that hangs";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("did not finish reading the file within 1 s"),
              std::string::npos)
        << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
  // a read that throws or returns: the parent goes on (and meets the error itself); a child
  // stopped from outside is not the file's fault
  EXPECT_NO_THROW(hdf5::survive_in_child(file, [] { throw Error("corrupt"); }));
  EXPECT_NO_THROW(hdf5::survive_in_child(file, [] {}));
  EXPECT_NO_THROW(hdf5::survive_in_child(file, [] { ::raise(SIGTERM); }));
}

}  // namespace
}  // namespace vild
