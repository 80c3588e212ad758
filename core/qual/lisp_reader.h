// Reader for Kerr's Lisp fluent files: a file holds the episodes of one
// class as `(id ( ("Prop(args)" start end) ... ))`, end exclusive, with `;`
// comments. A malformed file is an error naming the file, the line and what
// was expected — never a crash and never a partial read.
//
// Stateless functions; thread-safe as long as each call has its own
// SymbolTable (or the table is not shared while reading).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/qual/episode.h"
#include "core/qual/result.h"
#include "core/qual/symbol_table.h"

namespace verbd {

// Parses the text of one file. `source` names it in errors ("approach.lisp");
// every episode gets `label`. Propositions are interned into `symbols`.
Result<std::vector<Episode>> parse_kerr_text(std::string_view text, const std::string& source,
                                             const std::string& label, SymbolTable& symbols);

// Reads one file; the label is the file name without its extension.
Result<std::vector<Episode>> read_kerr_file(const std::string& path, SymbolTable& symbols);

// Reads every *.lisp file of a folder, one class per file, in name order.
// Errors when the folder is missing or holds no .lisp file.
Result<Dataset> read_kerr_dir(const std::string& dir, SymbolTable& symbols);

}  // namespace verbd
