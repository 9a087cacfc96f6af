// The mapping schedule: the paper's algorithm box when every bound is off, and the bounds
// (replacement of the periodic mapping, cooldowns) checked against a brute-force count.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "slam/mapping/schedule.h"

namespace unislam {
namespace {

MappingOptions paper_schedule(int every) {
  MappingOptions c;
  c.every = every;
  c.replace_periodic = false;
  c.local_ba_cooldown_frames = 0;
  c.llco_cooldown_frames = 0;
  return c;
}

TEST(MappingSchedule, PaperScheduleRunsEveryTriggeredMappingAndEveryPeriodicOne) {
  const MappingOptions c = paper_schedule(4);
  MappingScheduleHistory h;
  for (int64_t i = 1; i <= 40; ++i) {
    const bool uncertain = i % 3 == 0, loop = i % 5 == 0;
    const FrameSchedule s = schedule_frame(c, i, uncertain, loop, &h);
    EXPECT_EQ(s.periodic, i % 4 == 0) << i;
    EXPECT_FALSE(s.periodic_replaced);
    EXPECT_FALSE(s.cooled_down);
    // Local BA wins over LLCO ("else co-visibility check"); LLCO only when local BA did not run.
    const ExtraMapping want = uncertain ? ExtraMapping::kLocalBa : loop ? ExtraMapping::kLlco : ExtraMapping::kNone;
    EXPECT_EQ(s.extra, want) << i;
    EXPECT_EQ(s.llco_triggered, !uncertain && loop) << i;
  }
}

TEST(MappingSchedule, ExtraMappingReplacesThePeriodicOneOnlyWhenAsked) {
  MappingOptions c = paper_schedule(4);
  c.replace_periodic = true;
  MappingScheduleHistory h;
  FrameSchedule s = schedule_frame(c, 8, /*uncertain=*/true, false, &h);
  EXPECT_EQ(s.extra, ExtraMapping::kLocalBa);
  EXPECT_FALSE(s.periodic);
  EXPECT_TRUE(s.periodic_replaced);
  s = schedule_frame(c, 12, false, /*loop_found=*/true, &h);
  EXPECT_EQ(s.extra, ExtraMapping::kLlco);
  EXPECT_FALSE(s.periodic);
  // Off a periodic frame nothing is replaced; on one with no extra mapping the periodic runs.
  s = schedule_frame(c, 13, true, false, &h);
  EXPECT_EQ(s.extra, ExtraMapping::kLocalBa);
  EXPECT_FALSE(s.periodic_replaced);
  s = schedule_frame(c, 16, false, false, &h);
  EXPECT_TRUE(s.periodic);
  EXPECT_FALSE(s.periodic_replaced);
}

TEST(MappingSchedule, CooldownSpacesLocalBaAndLetsLlcoRunInItsPlace) {
  MappingOptions c = paper_schedule(4);
  c.local_ba_cooldown_frames = 3;
  MappingScheduleHistory h;
  std::vector<int64_t> local;
  int cooled = 0;
  for (int64_t i = 1; i <= 20; ++i) {
    const FrameSchedule s = schedule_frame(c, i, true, false, &h);
    if (s.extra == ExtraMapping::kLocalBa) local.push_back(i);
    cooled += s.cooled_down;
  }
  EXPECT_EQ(local, (std::vector<int64_t>{1, 5, 9, 13, 17}));
  EXPECT_EQ(cooled, 15);
  EXPECT_EQ(h.last_local_ba_frame, 17);
  // A loop on a frame whose local BA is cooling down gets its LLCO.
  const FrameSchedule s = schedule_frame(c, 18, true, true, &h);
  EXPECT_TRUE(s.local_ba_triggered);
  EXPECT_EQ(s.extra, ExtraMapping::kLlco);
}

TEST(MappingSchedule, CooldownsBoundTheExtraMappingsOfAnyTriggerSequence) {
  std::mt19937 gen(7);
  for (int trial = 0; trial < 200; ++trial) {
    MappingOptions c;
    c.every = 1 + static_cast<int>(gen() % 6);
    c.replace_periodic = gen() % 2;
    c.local_ba_cooldown_frames = static_cast<int>(gen() % 6);
    c.llco_cooldown_frames = static_cast<int>(gen() % 12);
    const int n = 150;
    std::vector<FrameSchedule> s(n + 1);
    MappingScheduleHistory h;
    const double p_unc = (gen() % 100) / 100.0, p_loop = (gen() % 100) / 100.0;
    std::bernoulli_distribution unc(p_unc), loop(p_loop);
    std::vector<bool> u(n + 1), l(n + 1);
    for (int i = 1; i <= n; ++i) {
      u[i] = unc(gen);
      l[i] = loop(gen);
      s[i] = schedule_frame(c, i, u[i], l[i], &h);
    }
    // Brute force: in every window of cooldown + 1 frames at most one local BA / one LLCO.
    for (int i = 1; i <= n; ++i) {
      int local = 0, llco = 0;
      for (int j = i; j <= std::min(n, i + c.local_ba_cooldown_frames); ++j) local += s[j].extra == ExtraMapping::kLocalBa;
      for (int j = i; j <= std::min(n, i + c.llco_cooldown_frames); ++j) llco += s[j].extra == ExtraMapping::kLlco;
      ASSERT_LE(local, 1) << "trial " << trial << " frame " << i;
      ASSERT_LE(llco, 1) << "trial " << trial << " frame " << i;
      // Never a mapping without its trigger, never two on one frame, and a trigger runs unless
      // it is inside its cooldown.
      if (s[i].extra == ExtraMapping::kLocalBa) {
        ASSERT_TRUE(u[i]);
      }
      if (s[i].extra == ExtraMapping::kLlco) {
        ASSERT_TRUE(l[i]);
      }
      int last_local = -1;
      for (int j = i - 1; j >= 1 && last_local < 0; --j)
        if (s[j].extra == ExtraMapping::kLocalBa) last_local = j;
      const bool local_free = last_local < 0 || i - last_local > c.local_ba_cooldown_frames;
      ASSERT_EQ(s[i].extra == ExtraMapping::kLocalBa, u[i] && local_free) << trial << " " << i;
      // Periodic mapping: due frames only, and then exactly when nothing replaced it.
      const bool due = i % c.every == 0;
      ASSERT_EQ(s[i].periodic, due && !(c.replace_periodic && s[i].extra != ExtraMapping::kNone));
    }
  }
}

TEST(MappingSchedule, CheckNamesTheKey) {
  MappingOptions c;
  EXPECT_TRUE(c.Check().ok());
  c.local_ba_cooldown_frames = -1;
  EXPECT_NE(c.Check().message().find("mapping.local_ba_cooldown_frames"), std::string::npos);
  c = MappingOptions{};
  c.llco_cooldown_frames = -2;
  EXPECT_NE(c.Check().message().find("mapping.llco_cooldown_frames"), std::string::npos);
  c = MappingOptions{};
  c.every = 0;
  EXPECT_NE(c.Check().message().find("mapping.every"), std::string::npos);
}

}  // namespace
}  // namespace unislam
