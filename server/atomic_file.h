// Writing a file so that readers see the old content or the new, never a
// part: the text goes to "<path>.tmp" beside it, which is then renamed over
// `path` (rename is atomic within a file system). The CLI's result files use
// it so that an interrupted run leaves only whole files behind. Not
// synchronised: two writers of one path race on its temporary file.
#pragma once

#include <filesystem>
#include <string>

#include "core/qual/result.h"

namespace verbd::cli {

// Errors, naming the file, when the temporary file cannot be written or
// renamed.
Status write_file_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace verbd::cli
