// "Did you mean": the closest of a set of names to a misspelled word, for every message
// that names an unknown key, option, command or value.
#pragma once

#include <string>
#include <vector>

namespace skein::process {

/// Levenshtein distance (insertions, deletions, substitutions of one character each).
std::size_t edit_distance(const std::string& a, const std::string& b);

/// " (did you mean 'X'?)" for the closest of names within a third of the word (plus two),
/// else "".
std::string suggestion(const std::string& word, const std::vector<std::string>& names);

}  // namespace skein::process
