#include "core/qual/lisp_reader.h"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "core/qual/utf8.h"

namespace verbd {

namespace {

// A parsed s-expression: an atom (symbol or number), a string, or a list.
struct SExpr {
  enum class Kind { kAtom, kString, kList } kind = Kind::kAtom;
  std::string text;
  std::vector<SExpr> items;
  int line = 0;
};

constexpr int kMaxDepth = 32;  // Kerr's files nest 3 deep; bound recursion on hostile input

class Parser {
 public:
  Parser(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  Result<std::vector<SExpr>> parse_all() {
    std::vector<SExpr> top;
    while (true) {
      skip_space();
      if (pos_ >= text_.size()) return top;
      auto e = parse_expr(0);
      if (!e) return e.error();
      top.push_back(std::move(e).value());
    }
  }

  Error error_at(int line, const std::string& message) const {
    return Error{message, source_ + ":" + std::to_string(line)};
  }

 private:
  void skip_space() {
    while (pos_ < text_.size()) {
      char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        ++pos_;
      } else if (c == ';') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
      } else {
        return;
      }
    }
  }

  Result<SExpr> parse_expr(int depth) {
    skip_space();
    if (pos_ >= text_.size()) return error_at(line_, "unexpected end of file: expected an expression");
    char c = text_[pos_];
    SExpr e;
    e.line = line_;
    if (c == '(') {
      if (depth >= kMaxDepth) return error_at(line_, "lists nested deeper than 32 levels");
      ++pos_;
      e.kind = SExpr::Kind::kList;
      while (true) {
        skip_space();
        if (pos_ >= text_.size()) {
          return error_at(line_, "unexpected end of file: expected ')' to close the list opened on line " +
                                     std::to_string(e.line));
        }
        if (text_[pos_] == ')') {
          ++pos_;
          return e;
        }
        auto item = parse_expr(depth + 1);
        if (!item) return item.error();
        e.items.push_back(std::move(item).value());
      }
    }
    if (c == ')') return error_at(line_, "unbalanced ')': no list is open");
    if (c == '"') {
      ++pos_;
      e.kind = SExpr::Kind::kString;
      while (true) {
        if (pos_ >= text_.size()) {
          return error_at(e.line, "unterminated string: expected '\"'");
        }
        char s = text_[pos_++];
        if (s == '"') return e;
        if (s == '\n') ++line_;
        if (s == '\\') {
          if (pos_ >= text_.size()) return error_at(line_, "unterminated string after '\\'");
          s = text_[pos_++];
        }
        e.text.push_back(s);
      }
    }
    std::size_t start = pos_;
    while (pos_ < text_.size()) {
      char a = text_[pos_];
      if (a == '(' || a == ')' || a == '"' || a == ';' || a == ' ' || a == '\t' || a == '\n' ||
          a == '\r') {
        break;
      }
      ++pos_;
    }
    e.text = std::string(text_.substr(start, pos_ - start));
    return e;
  }

  std::string_view text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

std::string describe(const SExpr& e) {
  switch (e.kind) {
    case SExpr::Kind::kList: return "a list";
    case SExpr::Kind::kString: return "the string \"" + e.text + "\"";
    case SExpr::Kind::kAtom: return "'" + e.text + "'";
  }
  return "?";
}

}  // namespace

Result<std::vector<Episode>> parse_kerr_text(std::string_view text, const std::string& source,
                                             const std::string& label, SymbolTable& symbols) {
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);  // a UTF-8 byte-order mark
  if (const auto bad = first_invalid_utf8(text)) {
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(*bad), '\n');
    return Error{"not valid UTF-8 (byte " + std::to_string(*bad) + ")", source + ":" + std::to_string(line)};
  }
  Parser parser(text, source);
  auto top = parser.parse_all();
  if (!top) return top.error();
  std::vector<Episode> episodes;
  for (const SExpr& ep : *top) {
    if (ep.kind != SExpr::Kind::kList || ep.items.size() != 2 ||
        ep.items[0].kind == SExpr::Kind::kList || ep.items[1].kind != SExpr::Kind::kList) {
      return parser.error_at(ep.line, "expected an episode (id ((\"Prop(args)\" start end) ...)), got " +
                                          (ep.kind == SExpr::Kind::kList
                                               ? "a list of " + std::to_string(ep.items.size()) + " items"
                                               : describe(ep)));
    }
    Episode episode;
    episode.id = ep.items[0].text;
    episode.label = label;
    for (const SExpr& f : ep.items[1].items) {
      if (f.kind != SExpr::Kind::kList || f.items.size() != 3 ||
          f.items[0].kind != SExpr::Kind::kString) {
        return parser.error_at(f.line, "expected a fluent (\"Prop(args)\" start end) in episode " +
                                           episode.id + ", got " +
                                           (f.kind == SExpr::Kind::kList
                                                ? "a list of " + std::to_string(f.items.size()) + " items"
                                                : describe(f)));
      }
      std::int32_t bounds[2];
      for (int k = 0; k < 2; ++k) {
        const SExpr& num = f.items[1 + k];
        const char* first = num.text.data();
        const char* last = first + num.text.size();
        auto [ptr, ec] = std::from_chars(first, last, bounds[k]);
        if (num.kind != SExpr::Kind::kAtom || num.text.empty() || ec != std::errc() || ptr != last ||
            bounds[k] < 0) {
          return parser.error_at(num.line, std::string("expected a non-negative integer ") +
                                               (k == 0 ? "start" : "end") + " for \"" + f.items[0].text +
                                               "\", got " + describe(num));
        }
      }
      if (bounds[1] < bounds[0]) {
        return parser.error_at(f.line, "fluent \"" + f.items[0].text + "\" ends (" +
                                           std::to_string(bounds[1]) + ") before it starts (" +
                                           std::to_string(bounds[0]) + ")");
      }
      if (f.items[0].text.empty()) return parser.error_at(f.line, "empty proposition name");
      episode.fluents.push_back({symbols.intern(f.items[0].text), bounds[0], bounds[1]});
    }
    episode.length = trace_length(episode.fluents);
    episodes.push_back(std::move(episode));
  }
  return episodes;
}

Result<std::vector<Episode>> read_kerr_file(const std::string& path, SymbolTable& symbols) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"cannot open the file", path};
  std::ostringstream buf;
  buf << in.rdbuf();
  if (in.bad()) return Error{"read error", path};
  std::filesystem::path p(path);
  return parse_kerr_text(buf.str(), p.filename().string(), p.stem().string(), symbols);
}

Result<Dataset> read_kerr_dir(const std::string& dir, SymbolTable& symbols) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Error{"not a folder", dir};
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".lisp") files.push_back(entry.path());
  }
  if (ec) return Error{"cannot list the folder: " + ec.message(), dir};
  if (files.empty()) return Error{"no .lisp files (one per class) in the folder", dir};
  std::sort(files.begin(), files.end());
  Dataset data;
  data.name = fs::path(dir).lexically_normal().filename().string();
  if (data.name.empty()) data.name = fs::path(dir).lexically_normal().parent_path().filename().string();
  for (const auto& f : files) {
    auto eps = read_kerr_file(f.string(), symbols);
    if (!eps) return eps.error();
    data.classes.push_back(f.stem().string());
    for (auto& e : *eps) data.episodes.push_back(std::move(e));
  }
  return data;
}

}  // namespace verbd
