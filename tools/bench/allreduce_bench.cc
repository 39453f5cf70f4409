// tools/bench/allreduce_bench.cc (build/vild_bench_allreduce): what data-parallel training of one
// run would pay per update. Two ranks on this machine (forked, a c10d::FileStore rendezvous,
// c10d::ProcessGroupGloo over TCP on 127.0.0.1) allreduce (sum) one flat float32 gradient buffer
// of each size, as DistributedDataParallel would after each backward; the median of the repeats
// per size is printed in microseconds, to set against an update's time (`vild bench vild`,
// `vild bench rl`; docs/scaling.md).
//   vild_bench_allreduce [repeats]   (default 200)
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <torch/csrc/distributed/c10d/FileStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <vector>

namespace {

// floats per buffer: one 2x100-unit net of HalfCheetah (~13k parameters), VILD's three nets
// (policy, reward, posterior), Humanoid's three (376 inputs), and a larger one for the trend
const std::vector<int64_t> kSizes = {13'000, 40'000, 150'000, 1'000'000};

int rank_main(int rank, const std::string& store_path, int repeats) {
  torch::set_num_threads(1);
  auto store = c10::make_intrusive<c10d::FileStore>(store_path, 2);
  auto options = c10d::ProcessGroupGloo::Options::create();
  options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
  options->threads = 1;
  c10d::ProcessGroupGloo pg(store, rank, 2, options);
  for (const int64_t n : kSizes) {
    std::vector<at::Tensor> grads = {torch::full({n}, static_cast<float>(rank + 1))};
    std::vector<double> us;
    for (int i = 0; i < repeats + 10; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      pg.allreduce(grads)->wait();
      const auto t1 = std::chrono::steady_clock::now();
      if (i >= 10)
        us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());  // warm-up
      grads[0].fill_(static_cast<float>(rank + 1));
    }
    pg.allreduce(grads)->wait();
    if (grads[0][0].item<float>() != 3.0f) {  // 1 + 2: the sum really crossed the ranks
      std::fprintf(stderr, "rank %d: allreduce gave %f, expected 3\n", rank,
                   grads[0][0].item<float>());
      return 1;
    }
    std::sort(us.begin(), us.end());
    if (rank == 0)
      std::printf("%10lld floats (%7.1f KB): median %8.1f us, p90 %8.1f us over %d allreduces\n",
                  static_cast<long long>(n), 4.0 * static_cast<double>(n) / 1024.0,
                  us[us.size() / 2], us[us.size() * 9 / 10], repeats);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) try {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 200;
  char dir[] = "/tmp/vild_allreduce_XXXXXX";
  if (mkdtemp(dir) == nullptr) throw std::runtime_error("cannot create a temporary directory");
  const std::string store = std::string(dir) + "/store";
  std::fflush(nullptr);
  const pid_t child = fork();
  if (child < 0) throw std::runtime_error("fork failed");
  if (child == 0) _exit(rank_main(1, store, repeats));
  std::printf("Gloo allreduce (sum) between 2 ranks on 127.0.0.1, 1 thread each\n");
  const int rc = rank_main(0, store, repeats);
  int status = 0;
  waitpid(child, &status, 0);
  std::remove(store.c_str());
  rmdir(dir);
  return rc != 0 ? rc : (WIFEXITED(status) ? WEXITSTATUS(status) : 1);
} catch (const std::exception& e) {
  std::fprintf(stderr, "vild_bench_allreduce: %s\n", e.what());
  return 1;
}
