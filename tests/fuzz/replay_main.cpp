// A standalone driver for the libFuzzer harnesses in the normal (gcc) test
// build, where libFuzzer is not available: it runs every file of the seed
// corpus folders given on the command line through LLVMFuzzerTestOneInput,
// then, for a bounded time, simple random mutations of them (bit flips, byte
// changes, inserts, deletes, duplicated and spliced ranges). A crash, a
// sanitizer report or an uncaught exception fails the ctest test that runs it;
// the input that did it is written first to `<name>.last-input` in the working
// folder so it can be replayed.
//
// Usage: <harness>_replay [--seconds S] [--max-len N] [--seed K] DIR_OR_FILE...
// S defaults to $VERBD_FUZZ_SECONDS, else 3; 0 runs the seeds only.
// Single-threaded; deterministic for a given seed, corpus and time.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" __attribute__((weak)) int LLVMFuzzerInitialize(int* argc, char*** argv);

namespace {

namespace fs = std::filesystem;

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Keeps the input being run on disk, so a crash leaves it behind.
void remember(const std::string& path, const std::string& input) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(input.data(), static_cast<std::streamsize>(input.size()));
}

void run(const std::string& input) {
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
}

std::string mutate(std::string s, const std::vector<std::string>& seeds, std::mt19937_64& rng, std::size_t max_len) {
  auto pick = [&](std::size_t n) { return n == 0 ? std::size_t{0} : static_cast<std::size_t>(rng() % n); };
  static const char* const kInteresting[] = {"0", "-1", "1e308", "4294967296", "-9223372036854775809", "\"\"", "null",
                                             "[]", "{}", "\xff", "\xc3\x28", "\\u0000", "\r\n", "(", ")", "\""};
  const int rounds = 1 + static_cast<int>(pick(4));
  for (int r = 0; r < rounds; ++r) {
    switch (pick(7)) {
      case 0:  // flip a bit
        if (!s.empty()) s[pick(s.size())] ^= static_cast<char>(1u << pick(8));
        break;
      case 1:  // set a byte
        if (!s.empty()) s[pick(s.size())] = static_cast<char>(rng());
        break;
      case 2:  // insert a byte
        s.insert(s.begin() + static_cast<std::ptrdiff_t>(pick(s.size() + 1)), static_cast<char>(rng()));
        break;
      case 3:  // delete a range
        if (!s.empty()) {
          const auto at = pick(s.size());
          s.erase(at, 1 + pick(std::min<std::size_t>(16, s.size() - at)));
        }
        break;
      case 4:  // duplicate a range
        if (!s.empty()) {
          const auto at = pick(s.size());
          const auto part = s.substr(at, 1 + pick(64));
          s.insert(pick(s.size() + 1), part);
        }
        break;
      case 5: {  // splice in a range of another seed
        const std::string& other = seeds[pick(seeds.size())];
        if (!other.empty()) {
          const auto at = pick(other.size());
          s.insert(pick(s.size() + 1), other.substr(at, 1 + pick(256)));
        }
        break;
      }
      default:  // an interesting token
        s.insert(pick(s.size() + 1), kInteresting[pick(std::size(kInteresting))]);
        break;
    }
  }
  if (s.size() > max_len) s.resize(max_len);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (LLVMFuzzerInitialize) LLVMFuzzerInitialize(&argc, &argv);
  double seconds = 3;
  if (const char* env = std::getenv("VERBD_FUZZ_SECONDS")) seconds = std::atof(env);
  std::size_t max_len = 64 * 1024;
  std::uint64_t seed = 17;
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (a == "--max-len" && i + 1 < argc) {
      max_len = static_cast<std::size_t>(std::atoll(argv[++i]));
    } else if (a == "--seed" && i + 1 < argc) {
      seed = static_cast<std::uint64_t>(std::atoll(argv[++i]));
    } else {
      inputs.emplace_back(a);
    }
  }
  std::vector<std::string> seeds;
  for (const auto& p : inputs) {
    if (fs::is_directory(p)) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(p)) {
        if (e.is_regular_file()) files.push_back(e.path());
      }
      std::sort(files.begin(), files.end());
      for (const auto& f : files) seeds.push_back(read_all(f));
    } else if (fs::is_regular_file(p)) {
      seeds.push_back(read_all(p));
    } else {
      std::cerr << "no such corpus: " << p << "\n";
      return 2;
    }
  }
  if (seeds.empty()) seeds.emplace_back();
  const std::string last = fs::path(argv[0]).filename().string() + ".last-input";

  for (const auto& s : seeds) {
    remember(last, s);
    run(s);
  }
  std::mt19937_64 rng(seed);
  std::size_t execs = seeds.size();
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
    const std::string input = mutate(seeds[rng() % seeds.size()], seeds, rng, max_len);
    remember(last, input);
    run(input);
    ++execs;
  }
  std::remove(last.c_str());
  std::printf("%zu seeds, %zu runs in %.1f s: no crash\n", seeds.size(), execs, seconds);
  return 0;
}
