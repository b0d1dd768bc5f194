#pragma once
// What the logger writes into a recording so that it explains itself: the IDL of every recorded
// type (table `idl`), with the struct names each file defines.
#include <regex>
#include <string>
#include <vector>

#include "recording/idl_sources.hpp"
#include "recording/store.hpp"

namespace ceac::recording {

/// The IDL files of this build, with the fully qualified struct names each defines
/// ("ceac::msg::MocapFrame", ...; every IDL file declares `module ceac { module msg {`).
inline std::vector<IdlRow> idl_rows() {
  std::vector<IdlRow> rows;
  const std::regex struct_re(R"(\bstruct\s+(\w+)\s*\{)");
  for (const IdlSource& source : kIdlSources) {
    IdlRow row{source.file, "", source.text};
    for (auto it = std::sregex_iterator(row.text.begin(), row.text.end(), struct_re);
         it != std::sregex_iterator(); ++it)
      row.types += (row.types.empty() ? "" : ",") + std::string("ceac::msg::") + (*it)[1].str();
    rows.push_back(std::move(row));
  }
  return rows;
}

/// Stores the IDL of this build into `store` (replacing an older build's text).
inline void write_schema(StoreWriter& store) {
  for (const IdlRow& row : idl_rows()) store.set_idl(row);
}

}  // namespace ceac::recording
