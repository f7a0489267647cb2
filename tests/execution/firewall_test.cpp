// The truth firewall: an executor reaches the trial only through ExecutionContext, which has no
// public way to the World, the tracker or the wiring (checked at compile time), and whose
// privileged calls (the truth) throw unless the condition asked for them by name.
#include <gtest/gtest.h>

#include <type_traits>
#include <utility>

#include "execution/executor.hpp"
#include "scene_bench.hpp"

namespace needlebench::execution {
namespace {

// Detects a callable member `name()` of T (any return type, no arguments).
#define NB_HAS_NULLARY_MEMBER(trait, name) \
  template <class T, class = void>         \
  struct trait : std::false_type {};       \
  template <class T>                       \
  struct trait<T, std::void_t<decltype(std::declval<T&>().name())>> : std::true_type {}

NB_HAS_NULLARY_MEMBER(HasWiring, wiring);
NB_HAS_NULLARY_MEMBER(HasWorld, world);
NB_HAS_NULLARY_MEMBER(HasTracker, tracker);
NB_HAS_NULLARY_MEMBER(HasScene, scene);
NB_HAS_NULLARY_MEMBER(HasValidity, validity);
NB_HAS_NULLARY_MEMBER(HasWatch, watch);
NB_HAS_NULLARY_MEMBER(HasTrueNeedlePose, trueNeedlePose);
#undef NB_HAS_NULLARY_MEMBER

template <class T, class = void>
struct HasOtherContacts : std::false_type {};
template <class T>
struct HasOtherContacts<T, std::void_t<decltype(std::declval<T&>().other_contacts)>>
    : std::true_type {};

// What an executor holds (ExecutionContext&) has no accessor of the trial's internals ...
static_assert(!HasWiring<ExecutionContext>::value, "the wiring is the trial's, not the executor's");
static_assert(!HasWorld<ExecutionContext>::value, "the World is the trial's");
static_assert(!HasTracker<ExecutionContext>::value, "the tracker sees the truth");
static_assert(!HasScene<ExecutionContext>::value, "the scene model holds the World's model");
static_assert(!HasValidity<ExecutionContext>::value, "the validity checker is the planner's");
static_assert(!HasWatch<ExecutionContext>::value, "the hold watch reads the true needle");
// ... the contact summary reports what the jaws feel only ...
static_assert(!HasOtherContacts<ContactSummary>::value, "no sensor names what touches the needle");
// ... the truth has its own, named call ...
static_assert(HasTrueNeedlePose<ExecutionContext>::value, "the privileged call exists");
// ... and the context cannot be copied out of the trial.
static_assert(!std::is_copy_constructible_v<ExecutionContext>);
static_assert(!std::is_copy_assignable_v<ExecutionContext>);
// Whatever an accessor returns is a value or a nominal model, never the World.
static_assert(
    std::is_same_v<decltype(std::declval<ExecutionContext&>().arms()), const motion::ArmSetup&>);
static_assert(!std::is_base_of_v<sim::World, motion::ArmSetup>);

struct Firewall : SceneBench {
  struct Truth : vision::NeedleTracker {
    geometry::Pose observe(const sim::World& w) override { return w.needlePose(); }
  } truth;
  util::Rng rng{1};
  PerturbationInjector injector{uncertainty::PerturbationSpec{}, PerturbationMode::kInjected, rng};
  EventLog log;
  HoldWatch watch{closure, grasp::SlipTolerance{}, grasps};

  ExecutionWiring wiring(bool privileged) {
    ExecutionWiring w{world,    setup, grasps,   closure, watch,
                      validity, truth, injector, log,     planning::PlannerConfig{},
                      nullptr,  {},    {},       {}};
    w.privileged = privileged;
    return w;
  }
};

TEST(Firewall, PrivilegedCallsThrowUnlessTheConditionAskedForThem) {
  Firewall f;
  const auto [s, unused] = f.handoffSituation(3);
  f.place(s);
  {
    ExecutionContext ctx(f.wiring(false), ExecutorParams{});
    EXPECT_FALSE(ctx.privileged());
    EXPECT_THROW(ctx.trueNeedlePose(), PrivilegedAccess);
    EXPECT_THROW(ctx.trueContacts(), PrivilegedAccess);
    try {
      ctx.trueNeedlePose();
    } catch (const PrivilegedAccess& e) {
      EXPECT_NE(std::string(e.what()).find("executor: {privileged: true}"), std::string::npos);
    }
    // What a robot has still answers.
    EXPECT_TRUE(ctx.contacts().holds[static_cast<std::size_t>(s.arm)]);
    EXPECT_EQ(ctx.joints(s.arm), f.world.armJoints(s.arm));
  }
  ExecutionContext ctx(f.wiring(true), ExecutorParams{});
  EXPECT_TRUE(ctx.privileged());
  EXPECT_TRUE(ctx.trueNeedlePose().isApprox(f.world.needlePose(), 1e-12));
  ctx.holdWith(s.arm);
  EXPECT_EQ(ctx.trueContacts(), "");  // held in the air: nothing else touches it
}

}  // namespace
}  // namespace needlebench::execution
