// The fused step's slot words (backend/kernel_data.hpp, slot_word): neighbour offset, spring type
// and broken flag packed in one int32, and the cases build_slot_model must refuse.
#include <gtest/gtest.h>

#include "backend/device_arrays.hpp"
#include "model/topology.hpp"

using namespace culsm;

namespace {

// A chain of n particles, spring s joining s and s + 1 with spring type types[s].
FlatModel chain(int64_t n, const std::vector<int32_t>& types) {
  FlatModel fm;
  fm.n = n;
  fm.m = static_cast<int64_t>(types.size());
  for (int64_t s = 0; s < fm.m; ++s) {
    fm.si.push_back(static_cast<int32_t>(s));
    fm.sj.push_back(static_cast<int32_t>(s + 1));
  }
  fm.stype = types;
  fm.adj = build_adjacency(fm.n, fm.si, fm.sj);
  fm.k.assign(types.size(), 1);
  fm.r0.assign(types.size(), 1);
  fm.code.assign(types.size(), 1.1 * 1.1);
  for (auto* a : {&fm.si, &fm.sj}) a->push_back(0);  // padding spring
  for (auto* a : {&fm.k, &fm.r0, &fm.code}) a->push_back(0);
  return fm;
}

}  // namespace

TEST(SlotModel, WordKeepsOffsetTypeAndFlagAtTheirLimits) {
  for (const int64_t offset : {int64_t{0}, int64_t{1}, int64_t{-1}, kSlotMaxOffset, -kSlotMaxOffset})
    for (const int32_t type : {0, 1, kSlotTypeMask})
      for (const bool broken : {false, true}) {
        const int32_t w = slot_word(offset, type, broken);
        const int64_t i = kSlotMaxOffset + 5;
        EXPECT_EQ(slot_neighbour(i, w), i + offset) << offset << " " << type << " " << broken;
        EXPECT_EQ(w & kSlotTypeMask, type);
        EXPECT_EQ((w & kSlotBroken) != 0, broken);
        EXPECT_EQ(slot_neighbour(i, w | kSlotBroken), i + offset) << "setting the flag moved the neighbour";
      }
}

TEST(SlotModel, WordsNameEachSlotsNeighbourParametersAndBrokenSprings) {
  FlatModel fm = chain(5, {1, 2, 1, 3});
  fm.k[1] = 2;     // type 2: its own parameter set
  fm.code[1] = 0;  // and broken for good; type 3 has type 1's parameters and shares its set
  SlotModel slots;
  ASSERT_TRUE(build_slot_model(fm, slots));
  ASSERT_EQ(fm.adj.width, 2);
  for (int64_t slot = 0; slot < fm.adj.width; ++slot)
    for (int64_t i = 0; i < fm.n; ++i) {
      const int32_t e = fm.adj.entry[slot * fm.n + i], s = e >> 1, w = slots.word[slot * fm.n + i];
      if (s == fm.m) {  // padding: the particle itself, the never-engaged type 0
        EXPECT_EQ(slot_neighbour(i, w), i);
        EXPECT_EQ(w & kSlotTypeMask, 0);
        continue;
      }
      EXPECT_EQ(slot_neighbour(i, w), (e & 1) ? fm.si[s] : fm.sj[s]);
      const int32_t set = w & kSlotTypeMask;
      EXPECT_EQ(slots.params[set].k, fm.k[s]);
      EXPECT_EQ(slots.params[set].r0, fm.r0[s]);
      if (s != 1) {
        EXPECT_EQ(slots.params[set].code, fm.code[s]);
      }
      EXPECT_EQ((w & kSlotBroken) != 0, s == 1);
    }
  EXPECT_EQ(slots.params.size(), 3u) << "padding, type 1 with type 3, type 2";
}

TEST(SlotModel, RefusesWhatOneWordCannotHold) {
  SlotModel slots;
  std::vector<int32_t> many(kSlotTypeMask + 1);
  for (size_t s = 0; s < many.size(); ++s) many[s] = static_cast<int32_t>(s + 1);
  FlatModel same = chain(static_cast<int64_t>(many.size()) + 1, many);
  EXPECT_TRUE(build_slot_model(same, slots)) << "128 spring types of one material (an ensemble's)";
  EXPECT_EQ(slots.params.size(), 2u);
  FlatModel distinct = same;
  for (size_t s = 0; s < many.size(); ++s) distinct.k[s] = 1 + double(s);
  EXPECT_FALSE(build_slot_model(distinct, slots)) << "128 distinct parameter sets";

  FlatModel far = chain(2, {1});  // one spring between particles kSlotMaxOffset + 1 apart
  far.n = kSlotMaxOffset + 2;
  far.sj[0] = static_cast<int32_t>(kSlotMaxOffset + 1);
  EXPECT_FALSE(build_slot_model(far, slots)) << "offset beyond the word's range";
}
