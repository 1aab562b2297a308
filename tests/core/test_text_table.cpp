#include <riw/core/error.hpp>
#include <riw/core/text_table.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace riw {
namespace {

TEST(TextTable, ColumnsAreAsWideAsTheirWidestCell) {
  TextTable t({"segmenter", "t_err[%]", "SA[%]"});
  t.addRow({"none", TextTable::number(0.8812, 4), TextTable::number(99.021, 2)});
  t.addRow({"oracle-long-name", TextTable::number(0.156, 4), TextTable::number(NAN, 2)});
  EXPECT_EQ(t.render(),
            "segmenter         t_err[%]  SA[%]\n"
            "none                0.8812  99.02\n"
            "oracle-long-name    0.1560    n/a\n");
}

TEST(TextTable, FirstColumnWidthAndWideCellsWidenTheHeader) {
  TextTable t({"x", "v"});
  t.setFirstColumnWidth(4);
  t.addRow({"a", "12345"});
  EXPECT_EQ(t.render(), "x         v\na     12345\n");
  t.setMinColumnWidth(7);
  EXPECT_EQ(t.render(), "x           v\na       12345\n");
  EXPECT_EQ(t.numRows(), 1u);
}

TEST(TextTable, NumbersAndBadRows) {
  EXPECT_EQ(TextTable::number(2.5, 0), "2");  // printf rounds half to even
  EXPECT_EQ(TextTable::number(-1.25, 1), "-1.2");
  EXPECT_EQ(TextTable::number(INFINITY, 3), "n/a");
  TextTable t({"a", "b"});
  EXPECT_THROW(t.addRow({"only one"}), Error);
  EXPECT_THROW(TextTable({}), Error);
}

}  // namespace
}  // namespace riw
