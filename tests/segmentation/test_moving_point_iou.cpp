#include <riw/core/error.hpp>
#include <riw/segmentation/moving_point_iou.hpp>

#include <gtest/gtest.h>

namespace riw {
namespace {

// SemanticKITTI label = instance << 16 | class.
uint32_t label(uint16_t cls, uint16_t instance = 0) { return (static_cast<uint32_t>(instance) << 16) | cls; }

TEST(MovingPointIou, HandCountedScan) {
  // 252 moving-car, 253 moving-bicyclist, 10 car (parked), 40 road, 0 unlabeled, 1 outlier.
  const std::vector<uint32_t> truth = {label(252, 7), label(252, 7), label(253, 2), label(10, 3), label(40),
                                       label(40),     label(0),      label(1),      label(252, 9)};
  const std::vector<uint8_t> predicted = {1, 1, 0, 1, 0, 0, 1, 1, 0};
  const MovingPointCounts c = countMovingPoints(truth, predicted);
  EXPECT_EQ(c.true_positives, 2u);   // the two points of instance 7
  EXPECT_EQ(c.false_positives, 1u);  // the parked car
  EXPECT_EQ(c.false_negatives, 2u);  // the bicyclist and instance 9
  EXPECT_EQ(c.ignored, 2u);          // unlabeled and outlier, whatever was predicted
  EXPECT_EQ(c.scored, 7u);
  EXPECT_DOUBLE_EQ(c.iou(), 2.0 / 5.0);
  EXPECT_EQ(c.frames, 1u);
}

TEST(MovingPointIou, PoolsOverFramesAndHandlesEmptyCases) {
  MovingPointCounts total = countMovingPoints({label(252), label(40)}, {1, 0});  // TP 1
  total += countMovingPoints({label(252), label(40)}, {0, 1});                   // FN 1, FP 1
  EXPECT_EQ(total.frames, 2u);
  EXPECT_DOUBLE_EQ(total.iou(), 1.0 / 3.0);  // pooled counts, not the mean of 1 and 0
  EXPECT_DOUBLE_EQ(countMovingPoints({label(40)}, {0}).iou(), 1.0);  // nothing moving, nothing predicted
  EXPECT_DOUBLE_EQ(countMovingPoints({label(40)}, {1}).iou(), 0.0);
  EXPECT_DOUBLE_EQ(countMovingPoints({}, {}).iou(), 1.0);
  EXPECT_THROW(countMovingPoints({label(40)}, {}), Error);
  EXPECT_EQ(movingFlags({label(252, 1), label(259), label(251), label(260), label(10)}),
            (std::vector<uint8_t>{1, 1, 0, 0, 0}));
}

}  // namespace
}  // namespace riw
