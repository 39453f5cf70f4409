#include "vild/tensor_bridge.h"

#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>
#include <gtest/gtest.h>

#include <vector>

#include "vild/error.h"
#include "vild/malloc_tuning.h"

namespace vild {
namespace {

TEST(TensorBridgeTest, ViewRowsIsZeroCopy) {
  std::vector<float> buf = {1, 2, 3, 4, 5, 6};
  at::Tensor t = view_rows(buf.data(), 2, 3);
  EXPECT_EQ(t.sizes(), (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(t.data_ptr<float>(), buf.data());
  EXPECT_FLOAT_EQ(t[1][2].item<float>(), 6.0f);
  buf[4] = 50;  // the view sees writes to the buffer
  EXPECT_FLOAT_EQ(t[1][1].item<float>(), 50.0f);
  const std::vector<float>& cbuf = buf;
  EXPECT_EQ(view_rows(cbuf.data(), 3, 2).size(0), 3);
  EXPECT_EQ(view_vector(cbuf.data(), 6).dim(), 1);
  EXPECT_THROW(view_rows(static_cast<float*>(nullptr), 2, 2), vild::Error);
}

TEST(TensorBridgeTest, CopyToHandlesStridesAndDtypes) {
  at::Tensor t = at::arange(6, at::kFloat).view({2, 3});
  std::vector<float> out(6);
  copy_to(t.t(), out.data(), 6);  // non-contiguous
  EXPECT_EQ(out, (std::vector<float>{0, 3, 1, 4, 2, 5}));
  copy_to(t.to(at::kDouble) * 2, out.data(), 6);
  EXPECT_EQ(out, (std::vector<float>{0, 2, 4, 6, 8, 10}));
  EXPECT_THROW(copy_to(t, out.data(), 5), vild::Error);
  EXPECT_EQ(to_vector(t), (std::vector<float>{0, 1, 2, 3, 4, 5}));
}

TEST(MallocTuningTest, AppliesOnGlibc) {
#if defined(__GLIBC__)
  EXPECT_TRUE(tune_malloc_for_tensors());
#else
  EXPECT_FALSE(tune_malloc_for_tensors());
#endif
}

}  // namespace
}  // namespace vild
