#include "visual/fap/fap_table.hpp"


namespace m4f::visual {

const FapInfo* find_fap(std::string_view name, FapNaming preferred) {
  for (const FapNaming naming : {preferred, preferred == FapNaming::Iso ? FapNaming::Bifs : FapNaming::Iso}) {
    for (const FapInfo& fap : kFapTable) {
      if ((naming == FapNaming::Iso ? fap.name : fap.bifs_name) == name) return &fap;
    }
  }
  return nullptr;
}

std::string_view fapu_name(FapUnit unit) {
  switch (unit) {
    case FapUnit::None: return "";
    case FapUnit::IRISD: return "IRISD";
    case FapUnit::ES: return "ES";
    case FapUnit::ENS: return "ENS";
    case FapUnit::MNS: return "MNS";
    case FapUnit::MW: return "MW";
    case FapUnit::AU: return "AU";
  }
  return "";
}

}  // namespace m4f::visual
