#include <riw/core/error.hpp>
#include <riw/core/text_table.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace riw {

TextTable::TextTable(std::vector<std::string> headers) : headers_(std::move(headers)) {
  if (headers_.empty()) throw Error("TextTable: no columns");
}

void TextTable::addRow(std::vector<std::string> cells) {
  if (cells.size() != headers_.size())
    throw Error("TextTable: a row of " + std::to_string(cells.size()) + " cells for " +
                std::to_string(headers_.size()) + " columns");
  rows_.push_back(std::move(cells));
}

std::string TextTable::render() const {
  std::vector<size_t> width(headers_.size());
  for (size_t c = 0; c < headers_.size(); ++c) {
    width[c] = std::max(headers_[c].size(), c > 0 ? min_width_ : size_t{0});
    for (const auto& row : rows_) width[c] = std::max(width[c], row[c].size());
  }
  width[0] = std::max(width[0], first_width_);
  auto line = [&](const std::vector<std::string>& cells) {
    std::string out;
    for (size_t c = 0; c < cells.size(); ++c) {
      const std::string pad(width[c] - cells[c].size(), ' ');
      if (c == 0) out += cells[c] + pad;
      else out += "  " + pad + cells[c];
    }
    // No trailing blanks (a short last name in the only column).
    out.erase(out.find_last_not_of(' ') + 1);
    return out + '\n';
  };
  std::string out = line(headers_);
  for (const auto& row : rows_) out += line(row);
  return out;
}

std::string TextTable::number(double value, int decimals) {
  if (!std::isfinite(value)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", std::clamp(decimals, 0, 17), value);
  return buf;
}

}  // namespace riw
