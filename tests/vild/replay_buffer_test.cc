#include "vild/replay_buffer.h"

#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "vild/error.h"

namespace vild {
namespace {

// row i has obs = (i, i + 0.5), act = (-i), reward = 10 i, next_obs = obs + 1, flags from i
void add_rows(ReplayBuffer& buf, int64_t first, int64_t n, bool with_ids = false) {
  std::vector<float> obs, act, rew, next;
  std::vector<uint8_t> term, trunc;
  std::vector<int64_t> ids;
  for (int64_t i = first; i < first + n; ++i) {
    obs.push_back(static_cast<float>(i));
    obs.push_back(static_cast<float>(i) + 0.5f);
    act.push_back(static_cast<float>(-i));
    rew.push_back(10.0f * static_cast<float>(i));
    next.push_back(static_cast<float>(i) + 1.0f);
    next.push_back(static_cast<float>(i) + 1.5f);
    term.push_back(i % 3 == 0);
    trunc.push_back(i % 5 == 0);
    ids.push_back(i % 4);
  }
  buf.add(obs.data(), act.data(), rew.data(), next.data(), term.data(), trunc.data(),
          with_ids ? ids.data() : nullptr, n);
}

std::vector<float> column0(const at::Tensor& t) {
  at::Tensor c = t.dim() == 2 ? t.select(1, 0).contiguous() : t.contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (name + "_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed())))
      .string();
}

// ---- construction and add ----

TEST(ReplayBufferTest, RejectsBadConstruction) {
  EXPECT_THROW(ReplayBuffer(0, 2, 1), vild::Error);
  EXPECT_THROW(ReplayBuffer(10, 0, 1), vild::Error);
  ReplayBuffer buf(4, 2, 1, true);
  float x[2] = {0, 0}, a = 0;
  EXPECT_THROW(buf.add(x, &a, &a, x, nullptr, nullptr, nullptr, 1), vild::Error);
}

TEST(ReplayBufferTest, AllInTimeOrderBeforeWrapIsAView) {
  ReplayBuffer buf(10, 2, 1);
  add_rows(buf, 0, 4);
  EXPECT_EQ(buf.size(), 4);
  TransitionBatch b = buf.all();
  EXPECT_EQ(b.size(), 4);
  EXPECT_EQ(column0(b.obs), (std::vector<float>{0, 1, 2, 3}));
  EXPECT_EQ(column0(b.reward), (std::vector<float>{0, 10, 20, 30}));
  EXPECT_EQ(column0(b.terminated), (std::vector<float>{1, 0, 0, 1}));
  EXPECT_EQ(column0(b.truncated), (std::vector<float>{1, 0, 0, 0}));
  EXPECT_FLOAT_EQ(b.next_obs[2][1].item<float>(), 3.5f);
  EXPECT_FALSE(b.ids.defined());
  // a view: no copy of the storage
  TransitionBatch b2 = buf.all();
  EXPECT_EQ(b.obs.data_ptr(), b2.obs.data_ptr());
}

TEST(ReplayBufferTest, WrapAroundKeepsNewestRowsInTimeOrder) {
  ReplayBuffer buf(5, 2, 1, true);
  add_rows(buf, 0, 3, true);
  add_rows(buf, 3, 4, true);  // 7 rows into 5 slots: 2..6 survive
  EXPECT_EQ(buf.size(), 5);
  TransitionBatch b = buf.all();
  EXPECT_EQ(column0(b.obs), (std::vector<float>{2, 3, 4, 5, 6}));
  EXPECT_EQ(column0(b.act), (std::vector<float>{-2, -3, -4, -5, -6}));
  EXPECT_EQ(b.ids[4].item<int64_t>(), 6 % 4);
  // one call larger than the capacity keeps its last rows
  add_rows(buf, 100, 12, true);
  EXPECT_EQ(column0(buf.all().obs), (std::vector<float>{107, 108, 109, 110, 111}));
  // add_one wraps as well
  float o[2] = {-1, -1}, a = 9, n[2] = {0, 0};
  buf.add_one(o, &a, 1.0f, n, true, false, 3);
  b = buf.all();
  EXPECT_EQ(column0(b.obs), (std::vector<float>{108, 109, 110, 111, -1}));
  EXPECT_EQ(b.ids[4].item<int64_t>(), 3);
  EXPECT_FLOAT_EQ(b.terminated[4].item<float>(), 1.0f);
  buf.clear();
  EXPECT_EQ(buf.size(), 0);
  EXPECT_EQ(buf.all().size(), 0);
}

// ---- sampling ----

TEST(ReplayBufferTest, SampleBoundsAndFieldsConsistent) {
  ReplayBuffer buf(100, 2, 1, true);
  EXPECT_THROW(buf.sample(4), vild::Error);
  add_rows(buf, 0, 30, true);
  buf.seed(3);
  TransitionBatch b = buf.sample(1000);
  EXPECT_EQ(b.size(), 1000);
  EXPECT_GE(b.obs.select(1, 0).min().item<float>(), 0.0f);
  EXPECT_LE(b.obs.select(1, 0).max().item<float>(), 29.0f);
  // every field comes from the same row
  EXPECT_TRUE(at::equal(b.act.select(1, 0), -b.obs.select(1, 0)));
  EXPECT_TRUE(at::equal(b.reward, 10 * b.obs.select(1, 0)));
  EXPECT_TRUE(at::equal(b.next_obs, b.obs + 1));
  EXPECT_TRUE(at::equal(b.ids, b.obs.select(1, 0).to(at::kLong) % 4));
}

TEST(ReplayBufferTest, SampleIsUniformAndSeeded) {
  ReplayBuffer buf(10, 2, 1);
  add_rows(buf, 0, 13);  // wrapped: rows 3..12
  buf.seed(11);
  const int64_t n = 100000;
  at::Tensor rows = buf.sample(n).obs.select(1, 0).to(at::kLong) - 3;
  at::Tensor counts = at::bincount(rows, {}, 10).to(at::kDouble);
  // chi-square with 9 dof: the 99.9% quantile is 27.9
  const double expect = n / 10.0;
  const double chi2 = ((counts - expect).square() / expect).sum().item<double>();
  EXPECT_LT(chi2, 27.9);
  buf.seed(5);
  at::Tensor a = buf.sample(50).obs;
  buf.seed(5);
  EXPECT_TRUE(at::equal(a, buf.sample(50).obs));
  const std::string st = buf.rng_state();
  at::Tensor c = buf.sample(50).obs;
  buf.set_rng_state(st);
  EXPECT_TRUE(at::equal(c, buf.sample(50).obs));
  EXPECT_THROW(buf.set_rng_state("garbage"), vild::Error);
}

// ---- save / load ----

// the physical layout, the write position and every field of two buffers are equal
void expect_same_buffer(ReplayBuffer& a, ReplayBuffer& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.added(), b.added());
  TransitionBatch x = a.all(), y = b.all();
  EXPECT_TRUE(at::equal(x.obs, y.obs));
  EXPECT_TRUE(at::equal(x.act, y.act));
  EXPECT_TRUE(at::equal(x.reward, y.reward));
  EXPECT_TRUE(at::equal(x.next_obs, y.next_obs));
  EXPECT_TRUE(at::equal(x.terminated, y.terminated));
  EXPECT_TRUE(at::equal(x.truncated, y.truncated));
  if (a.stores_ids()) {
    EXPECT_TRUE(at::equal(x.ids, y.ids));
  }
  // the same physical rows: seeded samples agree, and the next write lands in the same slot
  a.seed(5), b.seed(5);
  EXPECT_TRUE(at::equal(a.sample(40).obs, b.sample(40).obs));
  add_rows(a, 900, 1, a.stores_ids());
  add_rows(b, 900, 1, b.stores_ids());
  EXPECT_TRUE(at::equal(a.all().obs, b.all().obs));
}

TEST(ReplayBufferTest, SaveLoadRoundTripRestoresContentsPositionAndSampler) {
  const std::string path = temp_path("vild_rb_roundtrip.pt");
  ReplayBuffer a(8, 2, 1, true);
  add_rows(a, 0, 11, true);  // wrapped
  a.seed(17);
  a.sample(3);
  a.save(path);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  ReplayBuffer b(8, 2, 1, true);
  b.load(path);
  // the sampler's stream too: the next draws agree (expect_same_buffer then reseeds both)
  EXPECT_TRUE(at::equal(a.sample(20).obs, b.sample(20).obs));
  expect_same_buffer(a, b);
  std::filesystem::remove(path);
}

TEST(ReplayBufferTest, LoadRejectsMismatchedBuffers) {
  const std::string path = temp_path("vild_rb_mismatch.pt");
  ReplayBuffer a(8, 2, 1);
  add_rows(a, 0, 3);
  a.save(path);
  ReplayBuffer wrong_obs(8, 3, 1), wrong_cap(9, 2, 1), wrong_ids(8, 2, 1, true);
  try {
    wrong_obs.load(path);
    FAIL() << "expected vild::Error";
  } catch (const vild::Error& e) {
    EXPECT_NE(std::string(e.what()).find("obs_dim 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(wrong_cap.load(path), vild::Error);
  EXPECT_THROW(wrong_ids.load(path), vild::Error);
  EXPECT_THROW(a.load(path + ".missing"), vild::Error);
  std::filesystem::remove(path);
}

// ---- incremental row files (off-policy checkpoints) ----

TEST(ReplayBufferTest, RowFilesRebuildTheBufferAcrossWrapArounds) {
  // capacity 8; files after 3, 7, 13 (wrapped), 14, 19 and 27 rows
  ReplayBuffer a(8, 2, 1, true);
  std::vector<std::string> files;
  int64_t saved = 0, next_row = 0;
  for (int64_t n : {3, 4, 6, 1, 5, 8}) {
    add_rows(a, next_row, n, true);
    next_row += n;
    files.push_back(temp_path("vild_rb_rows_" + std::to_string(saved) + ".pt"));
    a.save_rows(files.back(), saved);
    saved = a.added();
    EXPECT_EQ(a.added(), next_row);
    // the files so far rebuild the buffer as it was when the last one was written
    ReplayBuffer b(8, 2, 1, true), c(8, 2, 1, true);
    b.load_rows(files, a.added());
    add_rows(c, 0, next_row, true);
    expect_same_buffer(b, c);
  }
  // files whose rows were all overwritten may be left out: after 27 rows, rows 19..26 are stored
  for (size_t first : {4, 5}) {
    ReplayBuffer b(8, 2, 1, true), c(8, 2, 1, true);
    b.load_rows({files.begin() + static_cast<std::ptrdiff_t>(first), files.end()}, 27);
    add_rows(c, 0, 27, true);
    expect_same_buffer(b, c);
  }
  // more rows than the capacity since the last file: one file from the oldest stored row
  add_rows(a, 27, 9, true);
  files.push_back(temp_path("vild_rb_rows_gap.pt"));
  a.save_rows(files.back(), a.added() - a.size());
  ReplayBuffer b(8, 2, 1, true), c(8, 2, 1, true);
  b.load_rows({files.back()}, 36);
  add_rows(c, 0, 36, true);
  expect_same_buffer(b, c);
  for (const auto& f : files) std::filesystem::remove(f);
}

TEST(ReplayBufferTest, RowFilesRejectGapsOverlapsAndMismatches) {
  const std::string f0 = temp_path("vild_rb_gap0.pt"), f1 = temp_path("vild_rb_gap1.pt"),
                    f2 = temp_path("vild_rb_gap2.pt");
  ReplayBuffer a(8, 2, 1);
  add_rows(a, 0, 3);
  a.save_rows(f0, 0);  // rows 0..2
  add_rows(a, 3, 3);
  a.save_rows(f1, 3);  // rows 3..5
  a.save_rows(f2, 1);  // rows 1..5
  auto message = [](auto&& fn) {
    try {
      fn();
    } catch (const vild::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  ReplayBuffer b(8, 2, 1);
  // a missing file in the middle, the first file missing, files out of order, a wrong count
  EXPECT_NE(message([&] { b.load_rows({f1}, 6); }).find("older rows is missing"),
            std::string::npos);
  EXPECT_NE(message([&] { b.load_rows({f0, f0}, 6); }).find("none missing"), std::string::npos);
  EXPECT_NE(message([&] { b.load_rows({f0, f2}, 6); }).find("none missing"), std::string::npos);
  EXPECT_NE(message([&] { b.load_rows({f0}, 6); }).find("every file the checkpoint names"),
            std::string::npos);
  EXPECT_NE(message([&] { b.load_rows({f0, f1}, 5); }).find("later checkpoint"), std::string::npos);
  b.load_rows({f0, f1}, 6);
  EXPECT_EQ(b.size(), 6);
  // another buffer's shape, a whole-buffer file, rows already overwritten
  ReplayBuffer wrong(8, 3, 1);
  EXPECT_NE(message([&] { wrong.load_rows({f0, f1}, 6); }).find("obs_dim 2"), std::string::npos);
  a.save(f2);
  EXPECT_NE(message([&] { b.load_rows({f2}, 6); }).find("not a file of"), std::string::npos);
  add_rows(a, 6, 10);
  EXPECT_NE(message([&] { a.save_rows(f2, 3); }).find("overwritten"), std::string::npos);
  for (const auto& f : {f0, f1, f2}) std::filesystem::remove(f);
}

// a run resumed from a checkpoint of one whole-buffer file (older builds) goes on with row files:
// its next file holds every stored row and rebuilds the same buffer
TEST(ReplayBufferTest, RowFilesContinueABufferLoadedFromAWholeBufferFile) {
  const std::string whole = temp_path("vild_rb_whole.pt"), rows = temp_path("vild_rb_whole_rows.pt");
  for (int64_t n : {5, 8, 13}) {  // not full, exactly full, wrapped
    ReplayBuffer a(8, 2, 1);
    add_rows(a, 0, n);
    a.save(whole);
    ReplayBuffer b(8, 2, 1);
    b.load(whole);
    add_rows(a, 100, 2);
    add_rows(b, 100, 2);
    b.save_rows(rows, b.added() - b.size());
    ReplayBuffer c(8, 2, 1);
    c.load_rows({rows}, b.added());
    expect_same_buffer(c, a);
  }
  std::filesystem::remove(whole);
  std::filesystem::remove(rows);
}

}  // namespace
}  // namespace vild
