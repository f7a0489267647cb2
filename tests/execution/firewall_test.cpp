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
NB_HAS_NULLARY_MEMBER(HasReleases, releases);
NB_HAS_NULLARY_MEMBER(HasPhysicsEvent, physicsEvent);
NB_HAS_NULLARY_MEMBER(HasAwaitHold, awaitHold);
NB_HAS_NULLARY_MEMBER(HasReferee, referee);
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
// ... nor of the referee's record: the release records hold the true needle motion and the
// injected perturbation, the physics events the verdict, the drop window is the runner's ...
static_assert(!HasReleases<ExecutionContext>::value, "the release records are the referee's");
static_assert(!HasPhysicsEvent<ExecutionContext>::value, "the verdict is the referee's");
static_assert(!HasAwaitHold<ExecutionContext>::value, "the end-of-trial window is the runner's");
static_assert(!HasReferee<ExecutionContext>::value, "the referee is the runner's");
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
  TruthTracker truth{world};
  std::unique_ptr<Judge> judge;

  ExecutionWiring wiring(bool privileged) {
    ExecutionWiring w = judge->wiring(truth);
    w.privileged = privileged;
    return w;
  }
};

TEST(Firewall, PrivilegedCallsThrowUnlessTheConditionAskedForThem) {
  Firewall f;
  const auto [s, unused] = f.handoffSituation(3);
  f.place(s);
  f.judge = std::make_unique<Judge>(f, s.arm);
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
