#pragma once
// Fixed-width text tables for the CLI (compare, eval, segment-eval, scan-stats): the first column
// left-aligned (names), the others right-aligned (numbers), every column as wide as its widest
// cell or header, columns separated by two spaces.
#include <string>
#include <vector>

namespace riw {

class TextTable {
 public:
  explicit TextTable(std::vector<std::string> headers);
  /// The first column's minimum width (e.g. to line up tables printed one after another).
  void setFirstColumnWidth(size_t width) { first_width_ = width; }
  /// The other columns' minimum width (a table whose layout does not move with its values).
  void setMinColumnWidth(size_t width) { min_width_ = width; }
  /// A row of cells, one per header (throws riw::Error otherwise).
  void addRow(std::vector<std::string> cells);
  size_t numRows() const { return rows_.size(); }
  /// The header line and the rows, each ending in '\n'.
  std::string render() const;

  /// `value` with `decimals` digits after the point; "n/a" when it is not finite.
  static std::string number(double value, int decimals);

 private:
  std::vector<std::string> headers_;
  std::vector<std::vector<std::string>> rows_;
  size_t first_width_ = 0, min_width_ = 0;
};

}  // namespace riw
