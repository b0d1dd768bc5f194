#pragma once
// The data dictionary `ceac export` writes next to every export: each file and column with its
// unit, source and conventions (data_dictionary.json for programs, data_dictionary.md for people).
#include <string>

namespace ceac::recording {

/// Writes DIR/data_dictionary.json and DIR/data_dictionary.md. Throws std::runtime_error.
void write_data_dictionary(const std::string& dir);

/// The dictionary as JSON text (what data_dictionary.json holds).
std::string data_dictionary_json();

}  // namespace ceac::recording
