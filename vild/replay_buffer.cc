#include "vild/replay_buffer.h"

#include <ATen/Functions.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "vild/checkpoint_file.h"
#include "vild/error.h"

namespace vild {

namespace {

constexpr int64_t kFormatVersion = 1;
// the row files of save_rows (meta: version, capacity, obs_dim, act_dim, ids, from, to)
constexpr int64_t kRowsFormatVersion = 2;

// copies rows [src_row, src_row + m) of a row-major array with `cols` columns into rows
// [dst_row, dst_row + m) of `dst`, wrapping around at `capacity`
template <typename T>
void copy_rows_wrapped(const T* src, int64_t src_row, int64_t m, int64_t cols, T* dst,
                       int64_t dst_row, int64_t capacity) {
  const int64_t first = std::min(m, capacity - dst_row);
  std::memcpy(dst + dst_row * cols, src + src_row * cols,
              static_cast<size_t>(first * cols) * sizeof(T));
  if (m > first) {
    std::memcpy(dst, src + (src_row + first) * cols,
                static_cast<size_t>((m - first) * cols) * sizeof(T));
  }
}

// flags are stored as float 0/1 so that trainers can use them in arithmetic directly
void copy_flags_wrapped(const uint8_t* src, int64_t src_row, int64_t m, float* dst, int64_t dst_row,
                        int64_t capacity) {
  for (int64_t i = 0; i < m; ++i) {
    int64_t d = dst_row + i;
    if (d >= capacity) d -= capacity;
    dst[d] = src == nullptr ? 0.0f : (src[src_row + i] != 0 ? 1.0f : 0.0f);
  }
}

at::Tensor string_to_tensor(const std::string& s) {
  at::Tensor t = at::empty({static_cast<int64_t>(s.size())}, at::kByte);
  if (!s.empty()) std::memcpy(t.data_ptr<uint8_t>(), s.data(), s.size());
  return t;
}

std::string tensor_to_string(const at::Tensor& t) {
  at::Tensor c = t.contiguous();
  return std::string(reinterpret_cast<const char*>(c.data_ptr<uint8_t>()),
                     static_cast<size_t>(c.numel()));
}

// opens a file of ReplayBuffer::save or save_rows and returns its 7-entry header; `who` names the
// caller and `writer` the function that writes such files, for the errors
std::vector<int64_t> open_buffer_file(torch::serialize::InputArchive& ar, const std::string& path,
                                      const char* who, const char* writer) {
  try {
    load_checkpoint_file(ar, path);
  } catch (const std::exception& e) {
    throw Error(detail::concat(who, ": ", e.what(), " (pass a file written by ", writer, ")"));
  }
  at::Tensor meta;
  ar.read("meta", meta);
  VILD_CHECK(meta.numel() == 7 && meta.scalar_type() == at::kLong, who, ": '", path,
             "' has no valid header (not a file of ", writer, ")");
  return std::vector<int64_t>(meta.data_ptr<int64_t>(), meta.data_ptr<int64_t>() + 7);
}

// reads field `key` of a buffer file and checks it holds `rows` rows shaped like `dst`'s
at::Tensor read_field(torch::serialize::InputArchive& ar, const char* key, const at::Tensor& dst,
                      int64_t rows, const char* who, const std::string& path) {
  at::Tensor t;
  ar.read(key, t);
  VILD_CHECK(t.dim() >= 1 && t.size(0) == rows && t.scalar_type() == dst.scalar_type() &&
                 (dst.dim() == 1 || t.size(1) == dst.size(1)),
             who, ": field '", key, "' in '", path, "' has shape ", t.sizes(), " but ", rows,
             " rows like ", dst.sizes(), " were expected (corrupt file)");
  return t;
}

}  // namespace

template <typename Self, typename Fn>
void ReplayBuffer::for_each_field(Self& self, Fn&& fn) {
  fn("obs", self.obs_);
  fn("act", self.act_);
  fn("reward", self.reward_);
  fn("next_obs", self.next_obs_);
  fn("terminated", self.terminated_);
  fn("truncated", self.truncated_);
  if (self.store_ids_) fn("ids", self.ids_);
}

ReplayBuffer::ReplayBuffer(int64_t capacity, int obs_dim, int act_dim, bool store_ids)
    : capacity_(capacity), obs_dim_(obs_dim), act_dim_(act_dim), store_ids_(store_ids) {
  VILD_CHECK(capacity >= 1, "ReplayBuffer: capacity must be >= 1, got ", capacity,
             " (pass the number of transitions to keep, e.g. 1000000)");
  VILD_CHECK(obs_dim >= 1 && act_dim >= 1, "ReplayBuffer: obs_dim and act_dim must be >= 1, got ",
             obs_dim, " and ", act_dim, " (pass the env spec's dimensions)");
  const auto f = at::TensorOptions().dtype(at::kFloat);
  obs_ = at::zeros({capacity, obs_dim}, f);
  act_ = at::zeros({capacity, act_dim}, f);
  reward_ = at::zeros({capacity}, f);
  next_obs_ = at::zeros({capacity, obs_dim}, f);
  terminated_ = at::zeros({capacity}, f);
  truncated_ = at::zeros({capacity}, f);
  if (store_ids) ids_ = at::zeros({capacity}, at::TensorOptions().dtype(at::kLong));
}

void ReplayBuffer::add(const float* obs, const float* act, const float* reward,
                       const float* next_obs, const uint8_t* terminated, const uint8_t* truncated,
                       const int64_t* ids, int64_t n) {
  VILD_CHECK(n >= 0, "ReplayBuffer::add: row count must be >= 0, got ", n);
  if (n == 0) return;
  VILD_CHECK(obs != nullptr && act != nullptr && reward != nullptr && next_obs != nullptr,
             "ReplayBuffer::add: obs, act, reward and next_obs must not be null");
  VILD_CHECK(!store_ids_ || ids != nullptr,
             "ReplayBuffer::add: this buffer stores ids but ids is null (pass one id per row)");
  // only the last `capacity` rows survive a batch larger than the buffer
  const int64_t skip = n > capacity_ ? n - capacity_ : 0;
  const int64_t m = n - skip;
  if (skip > 0) next_ = (next_ + skip) % capacity_;
  copy_rows_wrapped(obs, skip, m, obs_dim_, obs_.data_ptr<float>(), next_, capacity_);
  copy_rows_wrapped(act, skip, m, act_dim_, act_.data_ptr<float>(), next_, capacity_);
  copy_rows_wrapped(reward, skip, m, 1, reward_.data_ptr<float>(), next_, capacity_);
  copy_rows_wrapped(next_obs, skip, m, obs_dim_, next_obs_.data_ptr<float>(), next_, capacity_);
  copy_flags_wrapped(terminated, skip, m, terminated_.data_ptr<float>(), next_, capacity_);
  copy_flags_wrapped(truncated, skip, m, truncated_.data_ptr<float>(), next_, capacity_);
  if (store_ids_) copy_rows_wrapped(ids, skip, m, 1, ids_.data_ptr<int64_t>(), next_, capacity_);
  next_ = (next_ + m) % capacity_;
  size_ = std::min(capacity_, size_ + n);
  added_ += n;
}

void ReplayBuffer::add_one(const float* obs, const float* act, float reward, const float* next_obs,
                           bool terminated, bool truncated, int64_t id) {
  const uint8_t term = terminated ? 1 : 0, trunc = truncated ? 1 : 0;
  add(obs, act, &reward, next_obs, &term, &trunc, store_ids_ ? &id : nullptr, 1);
}

TransitionBatch ReplayBuffer::sample(int64_t n) {
  VILD_CHECK(size_ > 0, "ReplayBuffer::sample: the buffer is empty (add transitions first)");
  VILD_CHECK(n >= 1, "ReplayBuffer::sample: n must be >= 1, got ", n);
  // stored rows are always the physical rows [0, size_)
  at::Tensor idx = at::empty({n}, at::TensorOptions().dtype(at::kLong));
  int64_t* p = idx.data_ptr<int64_t>();
  std::uniform_int_distribution<int64_t> uniform(0, size_ - 1);
  for (int64_t i = 0; i < n; ++i) p[i] = uniform(gen_);
  TransitionBatch b;
  b.obs = obs_.index_select(0, idx);
  b.act = act_.index_select(0, idx);
  b.reward = reward_.index_select(0, idx);
  b.next_obs = next_obs_.index_select(0, idx);
  b.terminated = terminated_.index_select(0, idx);
  b.truncated = truncated_.index_select(0, idx);
  if (store_ids_) b.ids = ids_.index_select(0, idx);
  return b;
}

TransitionBatch ReplayBuffer::all() const {
  TransitionBatch b;
  const bool wrapped = size_ == capacity_ && next_ != 0;
  auto in_order = [&](const at::Tensor& t) {
    if (!wrapped) return t.narrow(0, 0, size_);
    return at::cat({t.narrow(0, next_, capacity_ - next_), t.narrow(0, 0, next_)}, 0);
  };
  b.obs = in_order(obs_);
  b.act = in_order(act_);
  b.reward = in_order(reward_);
  b.next_obs = in_order(next_obs_);
  b.terminated = in_order(terminated_);
  b.truncated = in_order(truncated_);
  if (store_ids_) b.ids = in_order(ids_);
  return b;
}

void ReplayBuffer::clear() {
  size_ = 0;
  next_ = 0;
  added_ = 0;
}

std::string ReplayBuffer::rng_state() const {
  std::ostringstream os;
  os << gen_;
  return os.str();
}

void ReplayBuffer::set_rng_state(const std::string& state) {
  std::istringstream is(state);
  std::mt19937_64 g;
  is >> g;
  VILD_CHECK(!is.fail(), "ReplayBuffer::set_rng_state: could not parse the state (", state.size(),
             " characters; pass a string returned by rng_state())");
  gen_ = g;
}

void ReplayBuffer::save(const std::string& path) const {
  torch::serialize::OutputArchive ar;
  ar.write("meta", at::tensor(std::vector<int64_t>{kFormatVersion, capacity_, obs_dim_, act_dim_,
                                                   store_ids_ ? 1 : 0, size_, next_}));
  // physical rows [0, size_) and the write position, so that sampling resumes identically
  auto rows = [&](const at::Tensor& t) { return t.narrow(0, 0, size_).clone(); };
  for_each_field(*this, [&](const char* name, const at::Tensor& t) { ar.write(name, rows(t)); });
  ar.write("rng", string_to_tensor(rng_state()));
  // written atomically with a checksum: a crash leaves either the old file or the new one
  save_checkpoint_file(ar, path, /*keep_previous=*/false);
}

void ReplayBuffer::load(const std::string& path) {
  torch::serialize::InputArchive ar;
  const std::vector<int64_t> m =
      open_buffer_file(ar, path, "ReplayBuffer::load", "ReplayBuffer::save");
  VILD_CHECK(m[0] == kFormatVersion, "ReplayBuffer::load: '", path, "' has format version ", m[0],
             " but this build reads version ", kFormatVersion, " (re-save the buffer)");
  VILD_CHECK(m[2] == obs_dim_ && m[3] == act_dim_, "ReplayBuffer::load: '", path,
             "' holds obs_dim ", m[2], " / act_dim ", m[3], " but this buffer has obs_dim ",
             obs_dim_, " / act_dim ", act_dim_, " (construct the buffer for the same env)");
  VILD_CHECK(m[1] == capacity_, "ReplayBuffer::load: '", path, "' has capacity ", m[1],
             " but this buffer has capacity ", capacity_,
             " (construct the buffer with the saved capacity)");
  VILD_CHECK((m[4] != 0) == store_ids_, "ReplayBuffer::load: '", path, "' ",
             m[4] != 0 ? "stores" : "does not store", " ids but this buffer ",
             store_ids_ ? "does" : "does not",
             " (construct with store_ids = ", m[4] != 0 ? "true" : "false", ")");
  const int64_t size = m[5], next = m[6];
  VILD_CHECK(size >= 0 && size <= capacity_ && next >= 0 && next < capacity_,
             "ReplayBuffer::load: '", path, "' has an invalid position (size ", size, ", next ",
             next, ", capacity ", capacity_, ")");
  auto read_rows = [&](const char* key, at::Tensor& dst) {
    const at::Tensor t = read_field(ar, key, dst, size, "ReplayBuffer::load", path);
    if (size > 0) dst.narrow(0, 0, size).copy_(t);
  };
  for_each_field(*this, read_rows);
  at::Tensor rng;
  ar.read("rng", rng);
  set_rng_state(tensor_to_string(rng));
  size_ = size;
  next_ = next;
  // logical indices consistent with the physical rows (row L at L mod capacity)
  added_ = size < capacity_ ? size : capacity_ + next;
}

void ReplayBuffer::save_rows(const std::string& path, int64_t from) const {
  VILD_CHECK(from >= added_ - size_ && from <= added_, "ReplayBuffer::save_rows: rows from ", from,
             " asked, but the buffer holds rows ", added_ - size_, " .. ", added_ - 1,
             " (pass a first row in that range; older rows were overwritten)");
  const int64_t n = added_ - from, start = from % capacity_;
  // logical rows [from, added_) are physical rows start, start + 1, ... wrapping at capacity
  auto rows = [&](const at::Tensor& t) {
    const int64_t first = std::min(n, capacity_ - start);
    if (first == n) return t.narrow(0, start, n).clone();
    return at::cat({t.narrow(0, start, first), t.narrow(0, 0, n - first)}, 0);
  };
  torch::serialize::OutputArchive ar;
  ar.write("meta", at::tensor(std::vector<int64_t>{kRowsFormatVersion, capacity_, obs_dim_,
                                                   act_dim_, store_ids_ ? 1 : 0, from, added_}));
  for_each_field(*this, [&](const char* name, const at::Tensor& t) { ar.write(name, rows(t)); });
  save_checkpoint_file(ar, path, /*keep_previous=*/false);
}

void ReplayBuffer::load_rows(const std::vector<std::string>& paths, int64_t added) {
  VILD_CHECK(added >= 0, "ReplayBuffer::load_rows: added must be >= 0, got ", added);
  const int64_t size = std::min(capacity_, added);
  int64_t expected_from = -1;  // where the next file must start (-1: the first file)
  for (const std::string& path : paths) {
    torch::serialize::InputArchive ar;
    const std::vector<int64_t> m =
        open_buffer_file(ar, path, "ReplayBuffer::load_rows", "ReplayBuffer::save_rows");
    VILD_CHECK(m[0] == kRowsFormatVersion, "ReplayBuffer::load_rows: '", path,
               "' is not a file of ReplayBuffer::save_rows (format version ", m[0], ", expected ",
               kRowsFormatVersion, ")");
    VILD_CHECK(
        m[1] == capacity_ && m[2] == obs_dim_ && m[3] == act_dim_ && (m[4] != 0) == store_ids_,
        "ReplayBuffer::load_rows: '", path, "' holds capacity ", m[1], ", obs_dim ", m[2],
        ", act_dim ", m[3], m[4] != 0 ? " with ids" : " without ids",
        " but this buffer has capacity ", capacity_, ", obs_dim ", obs_dim_, ", act_dim ", act_dim_,
        store_ids_ ? " with ids" : " without ids",
        " (construct the buffer as the run that wrote it)");
    const int64_t from = m[5], to = m[6];
    VILD_CHECK(expected_from < 0 || from == expected_from, "ReplayBuffer::load_rows: '", path,
               "' holds rows ", from, " .. ", to - 1, " but the file before it ended at row ",
               expected_from - 1, " (pass the files of one run, oldest first, none missing)");
    VILD_CHECK(expected_from >= 0 || from <= added - size,
               "ReplayBuffer::load_rows: the first "
               "file '",
               path, "' starts at row ", from, " but the buffer holds rows from ", added - size,
               " on (a file with the older rows is missing)");
    VILD_CHECK(0 <= from && from <= to && to <= added, "ReplayBuffer::load_rows: '", path,
               "' holds rows ", from, " .. ", to - 1, ", outside the ", added,
               " rows the checkpoint counts (a file of a later checkpoint?)");
    const int64_t n = to - from;
    auto read_rows = [&](const char* key, at::Tensor& dst) {
      const at::Tensor t = read_field(ar, key, dst, n, "ReplayBuffer::load_rows", path);
      // only the rows still stored at the end matter; later files overwrite older ones
      const int64_t keep_from = std::max(from, added - size);
      for (int64_t l = keep_from; l < to;) {
        const int64_t p = l % capacity_, len = std::min(to - l, capacity_ - p);
        dst.narrow(0, p, len).copy_(t.narrow(0, l - from, len));
        l += len;
      }
    };
    for_each_field(*this, read_rows);
    expected_from = to;
  }
  VILD_CHECK(expected_from == added || (paths.empty() && added == 0),
             "ReplayBuffer::load_rows: the files end at row ", expected_from - 1,
             " but the "
             "checkpoint counts ",
             added, " rows (pass every file the checkpoint names)");
  size_ = size;
  next_ = added % capacity_;
  added_ = added;
}

}  // namespace vild
