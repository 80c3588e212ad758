// The authors' own accuracies for a data set pool, read from the pool's NOTICE
// so that `verbd classify-cv` can print them beside its own. The NOTICE of
// ../shared/data says, in prose, "the authors' own Java (…) reached, k-NN /
// signature …: ecg 84.00 / 69.43 %, wafer 97.66 / 87.53 %, …; on vowels it
// did not finish a single fold in 22 minutes." Pure functions.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>

namespace verbd {

struct ReferenceFigure {
  std::optional<double> knn, signature;  // percent
  std::string note;                      // e.g. "did not finish a single fold in 22 minutes"
};

// The figures of the paragraph that mentions "Java", by set name: each
// "NAME A / B %" (A, B in the order the paragraph names the methods, "k-NN /
// signature" or "signature / k-NN") and each "on NAME it did not finish …".
// Empty when the text has no such paragraph.
std::map<std::string, ReferenceFigure> parse_reference_figures(std::string_view notice);

// The figures from the NOTICE in `pool_dir` or its parent folder; empty when
// neither has one.
std::map<std::string, ReferenceFigure> read_reference_figures(const std::string& pool_dir);

}  // namespace verbd
