#pragma once
// Ids that become file or directory names: trial ids (task videos, snapshots, exports), session
// ids and participants (session directories).
#include <cctype>
#include <string>

namespace ceac::util {

/// Letters, digits, '-', '_', '.'; 1 to 128 characters; no "..", no leading '.': safe as one path
/// component (it cannot climb out of the folder it is put in, nor hide a file).
inline bool is_safe_file_name(const std::string& id) {
  if (id.empty() || id.size() > 128 || id.front() == '.') return false;
  for (const char c : id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'))
      return false;
  return id.find("..") == std::string::npos;
}

}  // namespace ceac::util
