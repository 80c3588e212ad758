#include "core/teach/reference_figures.h"

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

namespace verbd {

std::map<std::string, ReferenceFigure> parse_reference_figures(std::string_view notice) {
  std::map<std::string, ReferenceFigure> out;
  const std::string text(notice);
  const auto java = text.find("Java");
  if (java == std::string::npos) return out;
  // The paragraph (a blank line or the next list item ends it), on one line.
  auto end = std::min(text.find("\n\n", java), text.find("\n- ", java));
  if (end == std::string::npos) end = text.size();
  std::string para;
  for (char c : text.substr(java, end - java)) {
    if (c == '\n' || c == '\t' || c == '\r') c = ' ';
    if (c == ' ' && !para.empty() && para.back() == ' ') continue;
    para.push_back(c);
  }
  const auto knn_at = para.find("k-NN"), sig_at = para.find("signature");
  const bool signature_first = sig_at != std::string::npos && sig_at < knn_at;
  static const std::regex pair(R"(([A-Za-z][A-Za-z0-9_-]*) (\d+(?:\.\d+)?) ?/ ?(\d+(?:\.\d+)?) ?%)");
  for (std::sregex_iterator it(para.begin(), para.end(), pair), last; it != last; ++it) {
    const double a = std::stod((*it)[2]), b = std::stod((*it)[3]);
    auto& f = out[(*it)[1]];
    f.knn = signature_first ? b : a;
    f.signature = signature_first ? a : b;
  }
  static const std::regex unfinished(R"(on ([A-Za-z][A-Za-z0-9_-]*) it (did not finish[^;.]*))");
  for (std::sregex_iterator it(para.begin(), para.end(), unfinished), last; it != last; ++it) {
    out[(*it)[1]].note = (*it)[2];
  }
  return out;
}

std::map<std::string, ReferenceFigure> read_reference_figures(const std::string& pool_dir) {
  namespace fs = std::filesystem;
  fs::path pool = fs::path(pool_dir).lexically_normal();
  if (pool.filename().empty()) pool = pool.parent_path();  // "kerr/" names "kerr"
  for (const fs::path& dir : {pool, pool.parent_path()}) {
    for (const char* name : {"NOTICE", "NOTICE.md", "NOTICE.txt"}) {
      std::ifstream in(dir / name);
      if (!in) continue;
      std::ostringstream text;
      text << in.rdbuf();
      return parse_reference_figures(text.str());
    }
  }
  return {};
}

}  // namespace verbd
