// vild/replay_buffer.h: the transition store every trainer shares.
//
// FIFO with a fixed capacity. Off-policy trainers sample uniformly with replacement; on-policy
// trainers read the whole buffer in time order and clear it after each update.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "vild/transition.h"

namespace vild {

class ReplayBuffer {
 public:
  ReplayBuffer(int64_t capacity, int obs_dim, int act_dim, bool store_ids = false);

  /// appends n rows (row-major arrays; ids may be null when ids are not stored)
  void add(const float* obs, const float* act, const float* reward, const float* next_obs,
           const uint8_t* terminated, const uint8_t* truncated, const int64_t* ids, int64_t n);
  /// appends one row
  void add_one(const float* obs, const float* act, float reward, const float* next_obs,
               bool terminated, bool truncated, int64_t id = 0);

  /// n rows drawn uniformly with replacement (one index tensor, one gather per field)
  TransitionBatch sample(int64_t n);
  /// every stored row, oldest first (a view without copies when the buffer has not wrapped)
  TransitionBatch all() const;
  void clear();

  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }
  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }
  bool stores_ids() const { return store_ids_; }

  /// the sampler's random stream
  void seed(uint64_t seed) { gen_.seed(seed); }
  std::string rng_state() const;
  void set_rng_state(const std::string& state);

  /// save/load everything (contents, position, sampler state) to/from a file
  void save(const std::string& path) const;
  void load(const std::string& path);

  /// rows added since construction or the last clear() (the rows' logical indices 0, 1, ...;
  /// row L sits at physical row L mod capacity)
  int64_t added() const { return added_; }
  /// incremental saves for a buffer that is only ever appended to (off-policy runs): writes the
  /// rows with logical indices [from, added()) to `path` (atomically, with a checksum); `from`
  /// must not be older than the oldest row still stored (added() - size())
  void save_rows(const std::string& path, int64_t from) const;
  /// rebuilds the buffer from files of save_rows, oldest first, each starting where the one
  /// before it ended, the first at or before the oldest row still stored: exactly the buffer
  /// (contents, position) that had `added` rows when the last file was written. The sampler's
  /// state is not in these files (set_rng_state).
  void load_rows(const std::vector<std::string>& paths, int64_t added);

 private:
  /// calls fn(name, field) for each stored field of `self` (a ReplayBuffer, const or not), in the
  /// files' order, ids when stored: the one field list of save, load, save_rows and load_rows
  template <typename Self, typename Fn>
  static void for_each_field(Self& self, Fn&& fn);

  int64_t capacity_;
  int obs_dim_, act_dim_;
  bool store_ids_;
  int64_t size_ = 0, next_ = 0;  // rows stored, next write position
  int64_t added_ = 0;            // rows added since construction or clear()
  at::Tensor obs_, act_, reward_, next_obs_, terminated_, truncated_, ids_;
  std::mt19937_64 gen_{0};
};

}  // namespace vild
